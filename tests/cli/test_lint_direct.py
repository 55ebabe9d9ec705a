"""`etkb lint PATH ...` run without click prints what click's command prints, byte for
byte, and exits alike; everything else goes through click.

Each case runs in a child process twice through ``etkb.cli.main``: as the entry point
runs it, and with the direct way switched off (every run through click). Standard
output and error are compared as bytes, on their own and interleaved in one stream
(``2>&1``), with the exit status, over the hostile corpus's files (valid, invalid,
binary, over the cap), the shipped rule files, folders, missing files, a FIFO, a
folder holding links, and three working folders: no settings, usable settings, and a
pyproject.toml that cannot be used.
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
from pathlib import Path

import pytest

from etkb.lang.paper import paper_rules_path
from tests.cli.test_hostile_corpus import GOOD, hostile_texts

RULES = Path(paper_rules_path()).parent.parent  # the shipped rules/ folder

CHILD = r"""
import io, json, sys
import etkb.cli

def run(args, direct):
    handed = []

    def spy(args):
        ran = REAL(args)  # SystemExit when it ran the lint itself
        handed.append(True)
        return ran

    etkb.cli._lint_directly = spy if direct else (lambda args: False)
    raw_out, raw_err, raw_both = io.BytesIO(), io.BytesIO(), io.BytesIO()
    results = []
    for streams in ((raw_out, raw_err), (raw_both, raw_both)):
        wrappers = [io.TextIOWrapper(s, encoding="utf-8", errors="strict") for s in streams]
        sys.stdout, sys.stderr = wrappers
        sys.argv = ["etkb", *args]
        status = 0
        try:
            etkb.cli.main()
        except SystemExit as exit:
            status = exit.code
        for w in wrappers:
            w.flush()
            w.detach()  # the bytes stay readable
        results.append(status)
    sys.stdout, sys.stderr = sys.__stdout__, sys.__stderr__
    return {"status": results, "out": raw_out.getvalue().hex(),
            "err": raw_err.getvalue().hex(), "both": raw_both.getvalue().hex(),
            "handed": bool(handed)}

REAL = etkb.cli._lint_directly
cases = json.loads(sys.stdin.read())
out = []
for args in cases:
    direct = run(args, True)
    out.append({"args": args, "direct": direct, "click": run(args, False)})
sys.__stdout__.write(json.dumps(out))
"""


def _compare(cases: list[list[str]], cwd: Path) -> list[dict]:
    """Run each case both ways in one child (in ``cwd``); assert they print and exit alike."""
    run = subprocess.run([sys.executable, "-c", CHILD], input=json.dumps(cases), cwd=cwd,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    results = json.loads(run.stdout)
    for r in results:
        a, b = r["direct"], r["click"]
        for key in ("status", "out", "err", "both"):
            assert a[key] == b[key], (r["args"], key, bytes.fromhex(a[key])[:400],
                                      bytes.fromhex(b[key])[:400])
    return results


@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> Path:
    """The hostile corpus's files, each as a rule file, beside the odd paths."""
    folder = tmp_path_factory.mktemp("corpus")
    for name, (data, _) in hostile_texts(random.Random(26)).items():
        (folder / f"{name}.etr").write_bytes(data)
    (folder / "escape.etr").write_bytes(b"rule: robot 1 ball 12 -> \x1b[31m6-2\n")
    (folder / "\x1b[31mcoloured\x1b[0m.etr").write_text("rule: robot 1 ball 12 -> 6\n")
    linked = folder / "linked"
    linked.mkdir()
    (linked / "a.etr").write_text(GOOD)
    (linked / "b.etr").symlink_to(linked / "a.etr")
    (linked / "in").symlink_to(folder)
    os.mkfifo(folder / "fifo.etr")
    return folder


def test_each_file_of_the_corpus_alone_and_all_at_once(corpus, tmp_path):
    files = sorted(str(p) for p in corpus.glob("*.etr"))
    cases = [["lint", f] for f in files]
    cases += [["lint", str(corpus)], ["lint", str(corpus / "linked")],
              ["lint", str(corpus / "missing.etr")], ["lint", str(tmp_path / "no" / "x.etr")],
              ["lint", "x" * 5000], ["lint", str(paper_rules_path())],
              ["lint", str(RULES / "learned" / "4x4.etr"), str(corpus / "missing.etr"),
               str(corpus / "linked"), str(paper_rules_path())]]
    results = _compare(cases, tmp_path)
    assert not any(r["direct"]["handed"] for r in results)  # all run without click
    statuses = {tuple(r["args"][1:]): r["direct"]["status"][0] for r in results}
    assert statuses[(str(paper_rules_path()),)] == 0
    assert statuses[(str(corpus / "missing.etr"),)] == 1
    assert statuses[(str(corpus / "huge-field.etr"),)] == 1
    long = next(r for r in results if r["args"] == ["lint", "x" * 5000])["direct"]
    assert b"E002 cannot read the file: File name too long" in bytes.fromhex(long["out"])
    assert {0, 1} <= set(statuses.values())


def test_settings_usable_and_unusable(tmp_path):
    path = tmp_path / "r.etr"
    path.write_text("row 7: robot 1 ball 5 -> 2-6-1<>5 count 2\n")  # W202 and W302
    (tmp_path / "pyproject.toml").write_text('[tool.etkb.lint]\nignore = ["W2"]\n')
    [result] = _compare([["lint", str(path)]], tmp_path)
    assert b"W302" in bytes.fromhex(result["direct"]["out"])
    assert b"W202" not in bytes.fromhex(result["direct"]["out"])
    (tmp_path / "pyproject.toml").write_text('[tool.etkb.lint]\nignore = ["X9"]\n')
    [result] = _compare([["lint", str(path)]], tmp_path)
    assert result["direct"]["status"] == [2, 2] and result["direct"]["handed"]


def test_options_stdin_and_help_go_to_click(tmp_path):
    path = tmp_path / "r.etr"
    path.write_text(GOOD)
    cases = [["lint", "--select", "W", str(path)], ["lint", "-"], ["lint", "--help"],
             ["lint"], ["lint", "--", str(path)], ["lint", str(path), "--json"]]
    for r in _compare(cases, tmp_path):
        assert r["direct"]["handed"], r["args"]


def test_an_unreadable_file_goes_to_click(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root reads every file")
    path = tmp_path / "r.etr"
    path.write_text(GOOD)
    path.chmod(0)
    [result] = _compare([["lint", str(path)]], tmp_path)
    assert result["direct"]["status"] == [2, 2] and result["direct"]["handed"]

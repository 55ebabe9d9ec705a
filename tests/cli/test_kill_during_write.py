"""kill -9 at any moment of a write leaves the old file or the new one, never a partial one;
``match --out`` and ``reproduce --out`` leave every file they did not create byte-identical."""

from __future__ import annotations

import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from click.testing import CliRunner

from etkb.cli import cli

KILLS = 12
"""kill -9 runs of `etkb fmt` on a large file; half wait for the write to begin."""


def large_rule_file() -> bytes:
    """About 4 MB: long comment lines (cheap to parse, costly to write) and rules that
    fmt rewrites (extra spaces), so that the write is a long part of the run."""
    comment = "# " + "tables 2-17 " * 700 + "\n"
    rules = "".join(f"rule:  robot 1   ball 12 -> 6-2-5   # {i}\n" for i in range(200))
    return (comment * 400 + rules).encode()


def _fmt(path: Path) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "etkb", "fmt", str(path)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def test_kill_9_during_fmt_leaves_the_old_or_the_new_file(tmp_path):
    old = large_rule_file()
    reference = tmp_path / "reference" / "r.etr"
    reference.parent.mkdir()
    reference.write_bytes(old)
    assert _fmt(reference).wait(timeout=120) == 0
    new = reference.read_bytes()
    assert new != old
    rng = random.Random(14)
    during_write = outcomes_old = outcomes_new = 0
    for i in range(KILLS):
        folder = tmp_path / f"run{i}"
        folder.mkdir()
        target = folder / "r.etr"
        target.write_bytes(old)
        proc = _fmt(target)
        if i % 2 == 0:
            # Wait for the temporary file beside the target: the write has begun.
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and proc.poll() is None:
                if any(n.endswith(".tmp") for n in os.listdir(folder)):
                    during_write += 1
                    break
                time.sleep(0.0005)
            time.sleep(rng.uniform(0, 0.02))
        else:
            time.sleep(rng.uniform(0.2, 2.5))
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
        data = target.read_bytes()
        assert data in (old, new), f"run {i}: a partial file of {len(data)} bytes"
        outcomes_old += data == old
        outcomes_new += data == new
    print(f"kill -9 of fmt: {KILLS} kills, {during_write} timed to the write; "
          f"old file {outcomes_old}, new file {outcomes_new}, partial 0")
    assert during_write >= 1


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_match_out_never_replaces_a_knowledge_base_the_user_grew(tmp_path):
    out = tmp_path / "out"
    grown = CliRunner().invoke(cli, ["match", "--ticks", "20", "--kb", str(out / "kb.sqlite"),
                                     "--out", str(out)])
    assert grown.exit_code == 0, grown.output
    (out / "notes.txt").write_text("mine")
    mine = {k: v for k, v in _tree(out).items() if k in ("kb.sqlite", "notes.txt")}
    again = CliRunner().invoke(cli, ["match", "--ticks", "20", "--out", str(out)])
    assert again.exit_code == 1
    assert "a knowledge base etkb did not create" in again.output
    assert "Traceback" not in again.output
    assert {k: v for k, v in _tree(out).items() if k in mine} == mine


def test_match_out_writes_beside_the_users_files_and_replaces_only_its_own(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "kb").mkdir()
    (out / "kb" / "mine.sqlite").write_bytes(b"not etkb's")
    before = _tree(out)
    for _ in range(2):  # the second run replaces the first run's files, not the user's
        result = CliRunner().invoke(cli, ["match", "--ticks", "20", "--out", str(out)])
        assert result.exit_code == 0, result.output
    after = _tree(out)
    assert {k: after[k] for k in before} == before
    assert {"replay.html", "match.json", "kb.sqlite", "figure5.png"} <= set(after)


def test_reproduce_out_refuses_before_it_starts_over_a_page_of_the_users(tmp_path):
    out = tmp_path / "out"
    (out / "kb").mkdir(parents=True)
    (out / "index.html").write_text("<p>my page</p>")
    (out / "kb" / "paper.sqlite").write_bytes(b"my knowledge base")
    before = _tree(out)
    result = CliRunner().invoke(cli, ["reproduce", "--quick", "--no-progress", "--out",
                                      str(out)])
    assert result.exit_code == 1 and "index.html: exists and was not written by etkb" in \
        result.output
    assert _tree(out) == before


def test_reproduce_out_refuses_a_knowledge_base_of_the_users_in_a_stage_folder(tmp_path):
    from etkb.files import OutputFolder, discard
    from etkb.stages import knowledge

    out = tmp_path / "out"
    (out / "kb").mkdir(parents=True)
    (out / "kb" / "paper.sqlite").write_bytes(b"my knowledge base")
    (out / "kb" / "mine.sqlite").write_bytes(b"mine too")
    before = _tree(out)
    with OutputFolder(out):
        try:
            knowledge.reproduce_stage(out / "kb", seed=0, quick=True)
        except FileExistsError as err:
            assert "paper.sqlite: exists and was not written by etkb" in str(err)
        else:
            raise AssertionError("the stage wrote over a file it did not create")
        discard(out / "kb" / "nothing-here.sqlite")  # nothing to delete: fine
    assert _tree(out) == before
    shutil.rmtree(out)

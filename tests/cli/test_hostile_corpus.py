"""The hostile corpus: every command, fed what a hostile user would feed it.

A generated corpus (random bytes, bad encodings, NUL, CR/LF variants, deep nesting,
huge lines, numbers and fields, duplicates by the thousand, FIFOs, links to devices,
folders, hand-edited knowledge bases, bad arguments, hostile output folders) runs
through ``etkb.cli.main`` in child processes whose memory and CPU time are capped
with ``resource.setrlimit`` and whose every case has a wall-clock alarm. Each case
must end with a clear message and, where the input is bad, a non-zero exit; none
may print a traceback, hang, run out of memory or change a file it should not.
The cases that need an unprivileged user (read-only files and folders) run under
``setpriv`` when the tests run as root.
"""

from __future__ import annotations

import json
import os
import random
import resource
import shutil
import sqlite3
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from etkb.field import MAX_FIELD_HOMES
from etkb.lang.parser import MAX_FILE_BYTES, MAX_LINE_LENGTH

CHILD = Path(__file__).with_name("corpus_child.py")
CASE_SECONDS = 30
"""Wall-clock alarm of one case: far above what any case needs (a hang, not a slow case)."""
MEMORY_BYTES = 3 * 1024 ** 3
"""Address-space cap of a child (numpy and numba reserve much virtual memory at import)."""
CPU_SECONDS = 240
"""CPU cap of one child, which runs a batch of cases."""

GOOD = ("field 4x4 goal 2 3\n"
        "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n"
        "row 19: robot 2 ball 6 -> 2<>6-(3-7-11-10-5-9) count 1\n")
PAPER_RULE = "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n"


@dataclass
class Case:
    id: str
    argv: list[str]
    bad: bool
    """the input is bad: the exit status must not be 0"""
    protect: list[str] = field(default_factory=list)
    """files (and folders: every file in them) that must be byte-identical afterwards"""
    result: dict | None = None


# -- the texts -------------------------------------------------------------------------


def hostile_texts(rng: random.Random) -> dict[str, tuple[bytes, bool]]:
    """name -> (bytes, kind): ``ok``; ``syntax`` (no command may accept it: it does not
    read or parse); ``lint`` (parses, but lint reports an error: lint and import refuse
    it); ``fmt`` (lints clean, but its canonical form would not parse); None (random:
    no verdict is asked, only a message, no traceback, no hang)."""
    texts: dict[str, tuple[bytes, str | None]] = {
        "good": (GOOD.encode(), "ok"),
        "bom": (b"\xef\xbb\xbf" + GOOD.encode(), "ok"),
        "crlf": (GOOD.replace("\n", "\r\n").encode(), "ok"),
        "lone-cr": (GOOD.replace("\n", "\r").encode(), "syntax"),
        "cr-cr-lf": (GOOD.replace("\n", "\r\r\n").encode(), "ok"),
        "no-final-newline": (GOOD.rstrip("\n").encode(), "ok"),
        "empty": (b"", "ok"),
        "only-comments": (b"# nothing here\n#\n", "ok"),
        "nul": (PAPER_RULE.replace("->", "\0->").encode(), "syntax"),
        "nul-only": (b"\0" * 1000, "syntax"),
        "latin-1": ("# café\n".encode("latin-1") + PAPER_RULE.encode(), "syntax"),
        "utf-16": (GOOD.encode("utf-16"), "syntax"),
        "surrogate": (b"# \xed\xa0\x80\n", "syntax"),
        "deep-nesting": (f"rule: robot 1 ball 12 -> 6-2-5 count {'(' * 5000}1{')' * 5000}=1\n"
                         .encode(), "syntax"),
        "deep-blocks": (f"rule: robot 1 ball 12 -> {'(' * 3000}6{')' * 3000}\n".encode(), "syntax"),
        "huge-number": (f"rule: robot 1 ball 12 -> {'9' * 5000}\n".encode(), "syntax"),
        "huge-count": (f"rule: robot 1 ball 12 -> 6-2-5 count {'9' * 100}\n".encode(), "syntax"),
        "huge-line": (("rule: robot 1 ball 12 -> 6-2-5 # " + "x" * (MAX_LINE_LENGTH * 3)
                       + "\n").encode(), "syntax"),
        "long-line-grows-in-fmt": (("rule:robot 1 ball 12->6-2-5#"
                                    + "x" * (MAX_LINE_LENGTH - 28) + "\n").encode(), "fmt"),
        "huge-field": (b"field 100000x100000\n" + PAPER_RULE.encode(), "lint"),
        "googol-field": (f"field {10 ** 100}x2\n".encode() + PAPER_RULE.encode(), "syntax"),
        "field-over-limit": (f"field {MAX_FIELD_HOMES + 1}x1\n".encode(), "lint"),
        "big-field": (b"field 16x16\nrule: robot 1 ball 18 -> 2-17-18\n", "ok"),
        "home-off-field": (b"rule: robot 99 ball 12 -> 6-2-5\n", "lint"),
        "duplicates": ((PAPER_RULE * 2000).encode(), "ok"),
        "conflicts": ("".join(f"rule: robot 1 ball 12 -> {t}\n"
                              for t in ("6-2-5", "2-6-5", "5-6-2") * 300).encode(), "lint"),
        "many-lines-of-junk": ("".join(f"junk {i}\n" for i in range(3000)).encode(), "syntax"),
        "unicode-digits": ("rule: robot ١ ball 12 -> 6-2-5\n".encode(), "syntax"),
        "underscore-number": (b"rule: robot 1_0 ball 12 -> 6-2-5\n", "syntax"),
        "script": (b"rule: robot 1 ball 12 -> 6-2-5 # </script><!--<script>alert(1)\n", "ok"),
        "sql": (b"rule: robot 1 ball 12 -> 6-2-5 # '); drop table rules; --\n", "ok"),
        "over-the-cap": (b"#" * (MAX_FILE_BYTES + 10), "syntax"),
    }
    for i in range(12):
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 3000)))
        texts[f"random-bytes-{i}"] = (data, None)  # almost surely bad; no verdict asked
    alphabet = "robt al->0123456789<u>/[]()x×=+#:Goal\n\r\t "
    for i in range(12):
        text = "".join(rng.choice(alphabet) for _ in range(rng.randrange(1, 400)))
        texts[f"random-tokens-{i}"] = (text.encode(), None)  # may or may not parse
    lines = GOOD.splitlines(keepends=True)
    for i in range(6):
        mutated = list(lines)
        j = rng.randrange(len(mutated))
        k = rng.randrange(len(mutated[j]))
        mutated[j] = mutated[j][:k] + rng.choice("-<>[]()x#\r\0é") + mutated[j][k:]
        texts[f"mutated-{i}"] = ("".join(mutated).encode(), None)
    return texts


# -- hand-edited knowledge bases --------------------------------------------------------


def make_kb(path: Path) -> None:
    from etkb.kb.store import KnowledgeBase

    with KnowledgeBase(path) as kb:
        kb.import_file(write_bytes(path.with_suffix(".etr"), GOOD.encode()))


def write_bytes(path: Path, data: bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path


def edited_kb(path: Path, *sql: str) -> Path:
    make_kb(path)
    conn = sqlite3.connect(path)
    for statement in sql:
        conn.execute(statement)
    conn.commit()
    conn.execute("PRAGMA journal_mode=DELETE")  # one file, no -wal beside it
    conn.close()
    return path


def hostile_kbs(root: Path, rng: random.Random) -> dict[str, Path]:
    kbs = {
        "zero-bytes": write_bytes(root / "zero.sqlite", b""),
        "random-bytes": write_bytes(root / "random.sqlite",
                                    bytes(rng.randrange(256) for _ in range(4096))),
        "text-file": write_bytes(root / "text.sqlite", GOOD.encode()),
        "no-field": edited_kb(root / "nofield.sqlite", "delete from meta where key = 'field'"),
        "bad-field": edited_kb(root / "badfield.sqlite",
                               "update meta set value = 'banana' where key = 'field'"),
        "huge-field": edited_kb(root / "hugefield.sqlite",
                                "update meta set value = '100000x100000 goal 1' "
                                "where key = 'field'"),
        "newer-schema": edited_kb(root / "newer.sqlite",
                                  "update meta set value = '99' where key = 'schema_version'"),
        "dangling-source": edited_kb(root / "dangling.sqlite",
                                     "update rules set source_id = 999"),
        "text-robot": edited_kb(root / "textrobot.sqlite",
                                "update conditions set robot = 'banana'"),
        "robot-99": edited_kb(root / "robot99.sqlite",
                              "update rules set text = replace(text, 'robot 1 ', 'robot 99 ')"),
        "text-not-a-rule": edited_kb(root / "notarule.sqlite", "update rules set text = 'hello'"),
        "text-two-lines": edited_kb(root / "twolines.sqlite",
                                    "update rules set text = text || char(10) || text"),
        "bad-q-values": edited_kb(root / "badq.sqlite", "update rules set q_values = '[oops'"),
        "bad-tiers": edited_kb(root / "badtiers.sqlite", "update rules set tiers = 'oops'"),
        "no-conditions": edited_kb(root / "noconditions.sqlite", "drop table conditions"),
    }
    only_rules = root / "onlyrules.sqlite"
    conn = sqlite3.connect(only_rules)
    conn.execute("create table rules (id integer primary key, text text)")
    conn.commit()
    conn.close()
    kbs["only-rules-table"] = only_rules
    other = root / "other.sqlite"
    conn = sqlite3.connect(other)
    conn.execute("create table notes (t text)")
    conn.commit()
    conn.close()
    kbs["foreign-sqlite"] = other
    return kbs


# -- the cases -------------------------------------------------------------------------


def build_cases(root: Path) -> list[Case]:
    rng = random.Random(14)
    cases: list[Case] = []
    good_kb = root / "good.sqlite"
    make_kb(good_kb)
    with sqlite3.connect(good_kb) as conn:
        conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")

    def add(name: str, argv: list[str], bad: bool | None, protect: list[Path] = ()) -> None:
        cases.append(Case(f"{len(cases):03d}-{name}", [str(a) for a in argv],
                          bool(bad), [str(p) for p in protect]))

    heavy = {"duplicates", "conflicts", "over-the-cap", "many-lines-of-junk"}
    for name, (data, kind) in hostile_texts(rng).items():
        folder = root / "texts" / name
        src = write_bytes(folder / "r.etr", data)
        commands = [["lint", src], ["fmt", "--check", src], ["kb", "import", src, "--kb",
                                                             folder / "new.sqlite"]]
        if name not in heavy:
            commands += [["show", src, "--format", "json"], ["mirror", src],
                         ["symmetry", src], ["decide", "--rules", src, "--robot", "1",
                                             "--ball", "12"],
                         ["explain", "--rules", src, "--robot", "1", "--ball", "12"],
                         ["kb", "diff", src, "--kb", good_kb]]
        for argv in commands:
            must_fail = kind == "syntax" or (kind == "lint" and argv[0] in ("lint", "kb") and
                                             argv[1] != "diff")
            add(f"{name}-{argv[0]}-{argv[1]}", argv, must_fail, [src])
        if kind is not None:
            copy = write_bytes(folder / "copy.etr", data)
            refused = kind in ("syntax", "fmt")
            add(f"{name}-fmt", ["fmt", copy], refused, [copy] if refused else [])
        if kind in ("syntax", "lint"):  # into a KB with rules: a bad file changes nothing
            kb = folder / "grown.sqlite"
            shutil.copyfile(good_kb, kb)
            add(f"{name}-import-into", ["kb", "import", src, "--kb", kb], True, [kb])

    # special files
    special = root / "special"
    special.mkdir()
    fifo = special / "pipe.etr"
    os.mkfifo(fifo)
    link = special / "zero.etr"
    link.symlink_to("/dev/zero")
    folder = special / "folder.etr"
    folder.mkdir()
    missing = special / "missing.etr"
    for path in (fifo, link, folder, missing):
        for argv in (["lint", path], ["fmt", path], ["show", path], ["mirror", path],
                     ["symmetry", path], ["kb", "import", path, "--kb", special / "k.sqlite"],
                     ["decide", "--rules", path, "--robot", "1", "--ball", "12"],
                     ["kb", "diff", path, "--kb", good_kb],
                     ["match", "--rules", path, "--ticks", "3", "--out", special / "m"]):
            # lint and fmt take folders (every *.etr under them): an empty one is no error
            bad = not (path == folder and argv[0] in ("lint", "fmt"))
            add(f"special-{path.name}-{argv[0]}", argv, bad)
    add("special-kb-is-a-fifo", ["kb", "stats", "--kb", fifo], True)
    add("special-kb-is-dev-zero", ["kb", "stats", "--kb", link], True)

    # hand-edited knowledge bases: read-only commands change nothing, and every one fails
    kbs = hostile_kbs(root / "kbs", rng)
    loads_rules = {"list", "export", "decide", "explain"}
    # Damage in a stored rule's text or values shows where rules are loaded (list,
    # export, decide, explain); stats and diff read the indexed columns, and an import
    # adds rules beside the damaged one without reading it.
    only_where_loaded = {"robot-99": loads_rules, "text-not-a-rule": loads_rules,
                         "text-two-lines": loads_rules, "bad-q-values": loads_rules,
                         "bad-tiers": {"stats"}}
    for name, kb in kbs.items():
        for argv in (["kb", "stats"], ["kb", "list"], ["kb", "export"],
                     ["kb", "diff", root / "texts" / "good" / "r.etr"],
                     ["decide", "--robot", "1", "--ball", "12"],
                     ["explain", "--robot", "1", "--ball", "12"],
                     ["kb", "import", root / "texts" / "good" / "r.etr"]):
            verb = argv[1] if argv[0] == "kb" else argv[0]
            target = kb
            if name == "zero-bytes" and verb == "import":
                # An empty file may become a knowledge base; nothing is lost.
                target = write_bytes(kb.with_name("zero-import.sqlite"), b"")
            must_fail = name != "zero-bytes" or verb != "import"
            if name in only_where_loaded:
                must_fail = verb in only_where_loaded[name]
            protect = [] if verb == "import" and not must_fail else [target]
            add(f"kb-{name}-{verb}", [*argv, "--kb", target], must_fail, protect)
        add(f"kb-{name}-as-diff-other", ["kb", "diff", kb, "--kb", good_kb],
            name not in only_where_loaded, [kb])

    # arguments
    init = root / "init"
    for spec in ("100000x100000", f"{10 ** 100}x2", "banana", "1x1", "0x5", "-3x4", "4x4x4",
                 "١x4", "1_0x4", "16x17"):
        add(f"init-field-{spec[:12]}", ["kb", "init", "--field", spec, "--kb",
                                        init / f"{len(cases)}.sqlite"], True)
    for argv in (["decide", "--robot", "١", "--ball", "12", "--kb", good_kb],
                 ["decide", "--robot", "1_0", "--ball", "12", "--kb", good_kb],
                 ["decide", "--robot", "1", "--ball", "12", "--occupied", "banana", "--kb",
                  good_kb],
                 ["decide", "--robot", "99", "--ball", "12", "--kb", good_kb],
                 ["decide", "--robot", "9" * 40, "--ball", "12", "--kb", good_kb],
                 ["kb", "list", "--ball", "1", "--kb", good_kb],
                 ["kb", "list", "--robot", "banana", "--kb", good_kb],
                 ["kb", "stats", "--kb", root / "nope.sqlite"],
                 ["match", "--ticks", "10000000", "--out", root / "m1"],
                 ["match", "--ticks", "0", "--out", root / "m2"],
                 ["match", "--out", "/proc/etkb-corpus", "--ticks", "3"],
                 ["match", "--out", root / "texts" / "good" / "r.etr" / "sub", "--ticks", "3"],
                 ["reproduce", "--quick", "--out", root / "texts" / "good" / "r.etr"],
                 ["mirror", root / "texts" / "good" / "r.etr", "-o", "/proc/etkb-corpus"],
                 ["kb", "export", "--kb", good_kb, "-o", root / "no" / "such" / "x.etr"]):
        add(f"args-{argv[0]}-{len(cases)}", argv, True, [good_kb])

    # output folders holding the user's files: refused, or written beside, never touched
    for kind in ("kb", "notes"):
        out = root / f"out-{kind}"
        out.mkdir()
        if kind == "kb":
            shutil.copyfile(good_kb, out / "kb.sqlite")  # a KB the user grew here
            add("out-user-kb-match", ["match", "--ticks", "5", "--out", out], True, [out])
        else:
            write_bytes(out / "notes.txt", b"mine")
            write_bytes(out / "kb" / "mine.sqlite", b"mine too")
            write_bytes(out / "index.html", b"<p>my page</p>")
            add("out-user-index-reproduce", ["reproduce", "--quick", "--no-progress", "--out",
                                             out], True, [out])
    beside = root / "out-beside"
    write_bytes(beside / "notes.txt", b"mine")
    add("out-beside-match", ["match", "--ticks", "5", "--out", beside], False,
        [beside / "notes.txt"])
    return cases


# -- running ----------------------------------------------------------------------------


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))
    resource.setrlimit(resource.RLIMIT_CPU, (CPU_SECONDS, CPU_SECONDS))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def run_batch(cases: list[Case], cwd: Path, prefix: list[str] = (),
              extra_env: dict[str, str] | None = None) -> None:
    request = json.dumps({"cwd": str(cwd), "seconds": CASE_SECONDS,
                          "cases": [{"id": c.id, "argv": c.argv, "protect": c.protect}
                                    for c in cases]})
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path), "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1", "COLUMNS": "100"}
    env.pop("ETKB_TRACEBACK", None)
    env.update(extra_env or {})
    proc = subprocess.run([*prefix, sys.executable, str(CHILD)], input=request, text=True,
                          capture_output=True, cwd=cwd, env=env, preexec_fn=_limits,
                          timeout=CASE_SECONDS * len(cases) + 120)
    results = {}
    for line in proc.stdout.splitlines():
        if line.startswith("{"):
            r = json.loads(line)
            results[r["id"]] = r
    for c in cases:
        c.result = results.get(c.id, {"status": None, "hung": False, "stdout": "",
                                      "stderr": f"the child died before this case: "
                                                f"{proc.returncode} {proc.stderr[-2000:]}"})


def verdict(case: Case) -> str:
    r = case.result
    assert r is not None
    text = r["stdout"] + r["stderr"]
    if r["hung"]:
        return "hang"
    if "Traceback" in text or "failed unexpectedly" in text:
        return "traceback"
    if "out of memory" in text or r["status"] is None:
        return "out of memory"
    if r.get("changed"):
        return "data lost"
    if case.bad and r["status"] == 0:
        return "accepted bad input"
    if r["status"] != 0 and not r["stderr"].strip() and not r["stdout"].strip():
        return "no message"
    return "clear error" if r["status"] != 0 else "accepted"


def run_corpus(cases: list[Case], cwd: Path, prefix: list[str] = (), batch: int = 60,
               extra_env: dict[str, str] | None = None) -> dict[str, list[str]]:
    outcome: dict[str, list[str]] = {}
    for i in range(0, len(cases), batch):
        chunk = cases[i:i + batch]
        run_batch(chunk, cwd, prefix, extra_env)
        for c in chunk:
            outcome.setdefault(verdict(c), []).append(c.id)
    return outcome


def test_the_hostile_corpus_gives_clear_errors_and_loses_nothing(tmp_path):
    cases = build_cases(tmp_path)
    outcome = run_corpus(cases, tmp_path)
    totals = {k: len(v) for k, v in sorted(outcome.items())}
    print(f"hostile corpus: {len(cases)} cases tried: {totals}")
    failures = {k: v for k, v in outcome.items()
                if k in ("hang", "traceback", "out of memory", "data lost", "accepted bad input",
                         "no message")}
    details = {k: [(c, next(x.result for x in cases if x.id == c)) for c in v[:3]]
               for k, v in failures.items()}
    assert not failures, json.dumps(details, indent=1)[:8000]
    assert len(cases) >= 300


# -- read-only files and folders, as an unprivileged user ---------------------------------

SETPRIV = shutil.which("setpriv")


def _unprivileged() -> list[str] | None:
    if os.geteuid() != 0:
        return []
    if SETPRIV is None:
        return None
    return [SETPRIV, "--reuid=65534", "--regid=65534", "--clear-groups", "--"]


@pytest.mark.skipif(_unprivileged() is None, reason="needs setpriv to drop root")
def test_read_only_files_and_folders_give_clear_errors_and_stay_as_they_were():
    prefix = _unprivileged()
    assert prefix is not None
    # pytest's own temporary folders are private to their owner; the unprivileged
    # user needs to reach this one.
    tmp_path = Path(tempfile.mkdtemp(prefix="etkb-read-only-"))
    try:
        os.chmod(tmp_path, 0o755)
        _read_only_corpus(tmp_path, prefix)
    finally:
        shutil.rmtree(tmp_path, ignore_errors=True)


def _read_only_corpus(tmp_path: Path, prefix: list[str]) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    rule = write_bytes(ro / "r.etr", b"rule:  robot 1 ball 12 -> 6-2-5\n")
    kb = ro / "kb.sqlite"
    make_kb(kb)  # a WAL-mode knowledge base, in a folder the user may not write
    shutil.copyfile(kb, ro / "plain.sqlite")
    for p in ro.rglob("*"):
        os.chmod(p, 0o444)
    os.chmod(ro, 0o555)
    cases = [
        Case("ro-fmt", ["fmt", str(rule)], True, [str(ro)]),
        Case("ro-import", ["kb", "import", str(rule), "--kb", str(kb)], True, [str(ro)]),
        Case("ro-init", ["kb", "init", "--kb", str(ro / "new.sqlite")], True, [str(ro)]),
        Case("ro-mirror-out", ["mirror", str(rule), "-o", str(ro / "m.etr")], True, [str(ro)]),
        Case("ro-match-out", ["match", "--ticks", "3", "--out", str(ro / "m")], True, [str(ro)]),
        Case("ro-reproduce-out", ["reproduce", "--quick", "--out", str(ro / "o")], True,
             [str(ro)]),
        Case("ro-export-out", ["kb", "export", "--kb", str(kb), "-o", str(ro / "x.etr")], True,
             [str(ro)]),
    ]
    for command in (["kb", "stats"], ["kb", "list"], ["kb", "export"],
                    ["decide", "--robot", "1", "--ball", "12"],
                    ["explain", "--robot", "1", "--ball", "12"]):
        for name in ("kb.sqlite", "plain.sqlite"):
            cases.append(Case(f"ro-read-{name}-{command[-1]}", [*command, "--kb", str(ro / name)],
                              False, [str(ro)]))
    # The compiled learner caches its machine code; the unprivileged user's cache
    # goes where that user may write (its home, here root's, may not be writable).
    cache = tmp_path / "numba-cache"
    cache.mkdir(mode=0o777)
    os.chmod(cache, 0o777)
    outcome = run_corpus(cases, tmp_path, prefix, extra_env={"NUMBA_CACHE_DIR": str(cache),
                                                             "HOME": str(cache)})
    print(f"read-only corpus: {len(cases)} cases tried: "
          f"{ {k: len(v) for k, v in sorted(outcome.items())} }")
    bad = {k: v for k, v in outcome.items() if k not in ("clear error", "accepted")}
    assert not bad, {k: [(c.id, c.result) for c in cases if c.id in v] for k, v in bad.items()}
    assert sorted(outcome.get("accepted", [])) == sorted(c.id for c in cases if not c.bad)

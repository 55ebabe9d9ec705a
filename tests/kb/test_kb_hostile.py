"""The hostile corpus of the knowledge base: files that lie, paths that are not files.

Every case runs ``etkb`` on a knowledge base a hostile user made (a tree that
disagrees with its text, a field shrunk under its rules, a trigger, a view, a rule
id at SQLite's limit, a damaged page, a missing column) or on a path SQLite would
read as something other than a file (``:memory:``, ``file:x?mode=memory``). Each
runs in a child process with its memory and CPU time capped and a wall-clock alarm
(``tests/cli/corpus_child.py``), and must end in the exact class the case names:

* ``refused``: a non-zero exit and one clear line naming the file (and the rule id
  where one is to blame), the files protected byte-identical;
* ``accepted``: exit 0 with the right result, checked in the output and on disk.

Anything else is counted as what it is (``traceback``, ``hang``, ``out of memory``,
``lied``: accepted with a wrong result or a file not kept). ``python
tests/kb/test_kb_hostile.py`` prints the count per class for the etkb on
``PYTHONPATH`` (how the counts before and after a fix are taken).

Disk-full cases follow, in-process: SQLite's ``max_page_count`` and a failing
``fsync`` stand in for a full disk (and, run as root where a tmpfs can be mounted,
a real full file system).
"""

from __future__ import annotations

import json
import os
import re
import resource
import shutil
import sqlite3
import subprocess
import sys
import tempfile
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest

CHILD = Path(__file__).parent.parent / "cli" / "corpus_child.py"
CASE_SECONDS = 30
"""Wall-clock alarm of one case: far above what any case needs (a hang, not a slow case)."""
MEMORY_BYTES = 3 * 1024 ** 3
"""Address-space cap of the child (numpy and numba reserve much virtual memory)."""
CPU_SECONDS = 240

RULES = "rule: robot 3 ball 9 occupied 2 -> 4 count 1\nrule: robot 1 ball 12 occupied 2 6 -> 5\n"
"""Two rules the paper's tables do not hold."""
LIMIT = 2**63 - 1


@dataclass
class Case:
    id: str
    argv: list[str]
    expect: str
    """``refused`` or ``accepted``"""
    says: str = ""
    """a regular expression the output must match"""
    protect: list[str] = field(default_factory=list)
    after: Callable[[], bool] | None = None
    """checked after the case: what an accepted case must have kept"""
    result: dict | None = None


# -- the knowledge bases ----------------------------------------------------------------


def paper_kb(path: Path) -> Path:
    from etkb.kb.store import KnowledgeBase
    from etkb.lang.paper import paper_rules_path

    with KnowledgeBase(path) as kb:
        kb.import_file(paper_rules_path())
    return path


def edited(base: Path, name: str, *sql: str, params: tuple = ()) -> Path:
    path = base.with_name(name)
    shutil.copyfile(base, path)
    with sqlite3.connect(path) as db:
        for statement in sql:
            db.execute(statement, params if "?" in statement else ())
    db.close()
    return path


def corrupt_index(base: Path, name: str) -> Path:
    """A copy whose index of whole conditions has a page of junk (rules and their
    texts untouched): ``PRAGMA integrity_check`` fails, plain reads of the rules
    do not notice."""
    path = base.with_name(name)
    shutil.copyfile(base, path)
    with sqlite3.connect(path) as db:
        db.execute("pragma journal_mode = delete")
        page = db.execute("pragma page_size").fetchone()[0]
        root = db.execute("select rootpage from sqlite_master where name = "
                          "'idx_conditions_whole'").fetchone()[0]
    db.close()
    with open(path, "r+b") as f:
        f.seek((root - 1) * page)
        f.write(b"\x0d" + b"\xff" * 64)
    return path


def paper_tree(rule_id_sql: str, old: str, new: str) -> str:
    return f"update rules set parsed = replace(parsed, '{old}', '{new}') where {rule_id_sql}"


def kb_holds(path: Path, rules: int) -> Callable[[], bool]:
    def check() -> bool:
        from etkb.kb.store import KnowledgeBase

        if not path.is_file():
            return False
        with KnowledgeBase(path, readonly=True) as kb:
            return len(kb) == rules
    return check


def build_cases(root: Path) -> list[Case]:
    base = paper_kb(root / "paper.sqlite")
    rules = root / "new.etr"
    rules.write_text(RULES, encoding="utf-8")
    cases: list[Case] = []
    row3 = "row = 3 and robot = 1"

    def kb_case(name: str, kb: Path, argv: list[str], expect: str, says: str = "") -> None:
        verb = argv[0] if argv[0] != "kb" else argv[1]
        case_id = f"{name}-{verb}" + ("-filtered" if "--ball" in argv and verb == "list" else "")
        # A refused command must leave the file as it was; an accepted import changes it.
        protect = [str(kb)] if expect == "refused" or argv[:2] != ["kb", "import"] else []
        cases.append(Case(case_id, [*argv, "--kb", str(kb)], expect, says, protect))

    decide = ["decide", "--robot", "1", "--ball", "12", "--occupied", "2", "--json"]
    listing = ["kb", "list", "--robot", "1", "--ball", "12"]
    importing = ["kb", "import", str(rules)]
    # The paper's row 3: robot 1 ball 12 -> <u>6-2</u>-5; with 2 occupied, the robot goes to 6.
    named = r"\.sqlite: stored rule id 3\b"
    lies = {
        "tree-other-trace": edited(base, "tree-other.sqlite", paper_tree(
            row3, '"t":[{"tie":[6,2]},5]', '"t":[5,{"tie":[6,2]}]')),
        "tree-robot-99": edited(base, "tree-99.sqlite", paper_tree(row3, '"c":[1,', '"c":[99,')),
        "tree-ball-off-field": edited(base, "tree-ball.sqlite", paper_tree(
            row3, '[12]', '[12,17]')),
        "tree-other-row": edited(base, "tree-row.sqlite", paper_tree(row3, '"id":3', '"id":4')),
        "tree-other-count": edited(base, "tree-count.sqlite", paper_tree(
            row3, '"n":[2,', '"n":[3,')),
        "tree-contested": edited(base, "tree-contested.sqlite", paper_tree(
            row3, '[12],[],[]', '[12],[],[],1')),
        "tree-comment": edited(base, "tree-comment.sqlite", paper_tree(
            row3, '}]}', '}],"#":"hello"}')),
    }
    for name, kb in lies.items():
        kb_case(name, kb, decide, "refused", named)
        kb_case(name, kb, ["explain", "--robot", "1", "--ball", "12", "--occupied", "2"],
                "refused", named)
        kb_case(name, kb, ["kb", "export"], "refused", named)
        # Listing rules reads the texts alone, which are the truth.
        kb_case(name, kb, listing[:4], "accepted", r"row 3: robot 1 ball 12 -> <u>6-2</u>-5")
        kb_case(name, kb, listing, "refused", named)
    # A tree too deep for JSON, too long to be a rule's, or not a tree: never read, the
    # text is read instead, correctly.
    huge = '{"c":[1,[12],[' + ",".join(["7"] * 100_000) + '],[]],"t":[{"tie":[6,2]},5],"id":3}'
    for name, tree in (("tree-deep", "[" * 50_000), ("tree-junk", "{\"c\": 1}"),
                       ("tree-100000-occupied", huge)):
        kb = edited(base, f"{name}.sqlite", f"update rules set parsed = ? where {row3}",
                    params=(tree,))
        kb_case(name, kb, decide, "accepted", r'"robot_to": 6\b')
    both = edited(base, "text-99.sqlite",
                  f"update rules set text = replace(text, 'robot 1 ', 'robot 99 '), "
                  f"parsed = replace(parsed, '\"c\":[1,', '\"c\":[99,') where {row3}")
    kb_case("text-and-tree-robot-99", both, decide, "refused", named)
    shrunk = edited(base, "shrunk.sqlite", "update meta set value = '3x3 goal 2' "
                                           "where key = 'field'")
    for argv in (decide[:-3] + ["--json"], listing[:2], ["kb", "stats"], importing):
        kb_case("field-shrunk", shrunk, argv, "refused", r"shrunk\.sqlite: stored rule id \d+")
    conditions_99 = edited(base, "conditions-99.sqlite",
                           "update conditions set robot = 99 where rule_id = 3")
    kb_case("condition-row-robot-99", conditions_99, listing[:2], "refused",
            r"conditions-99\.sqlite: stored rule id 3\b")
    for name, sql in (
            ("trigger-empties-rules", "create trigger wipe after insert on conditions "
                                      "begin delete from rules; end"),
            ("trigger-on-rules", "create trigger keep before insert on rules "
                                 "begin select raise(ignore); end"),
            ("view", "create view everything as select * from rules")):
        kb = edited(base, f"{name}.sqlite", sql)
        for argv in (importing, listing[:2], decide):
            kb_case(name, kb, argv, "refused", rf"{name}\.sqlite: holds a (trigger|view)")
    at_limit = edited(base, "limit.sqlite",
                      f"update conditions set rule_id = {LIMIT} where rule_id = 211",
                      f"update rules set id = {LIMIT} where id = 211")
    kb_case("rule-id-at-limit", at_limit, importing, "refused",
            rf"limit\.sqlite: nothing imported: stored rule id {LIMIT} leaves no room")
    kb_case("rule-id-at-limit", at_limit, decide, "accepted", r'"robot_to": 6\b')
    damaged = corrupt_index(base, "damaged.sqlite")
    for argv in (importing, listing[:2], ["kb", "stats"]):
        kb_case("damaged-page", damaged, argv, "refused",
                r"damaged\.sqlite: a damaged SQLite file")
    for name, sql in (("index-dropped", "drop index idx_conditions_whole"),
                      ("table-of-my-own", "create table notes (what text)")):
        kb = edited(base, f"{name}.sqlite", sql)
        # Nothing etkb reads or writes changes: the import works, and right.
        kb_case(name, kb, importing, "accepted", r"2 rules added")
        kb_case(name, kb, decide, "accepted", r'"robot_to": 6\b')
    no_tree = edited(base, "no-tree-column.sqlite", "alter table rules drop column parsed")
    for argv in (listing[:2], importing):
        kb_case("missing-column", no_tree, argv, "refused",
                r"no-tree-column\.sqlite: a damaged knowledge base, the rules table has no "
                r"column parsed")

    # -- paths that are not files (run in the folder ``root``) -------------------------
    for name in (":memory:", ""):
        for argv in (["kb", "init"], importing, ["kb", "stats"], decide):
            cases.append(Case(f"path-{name or 'empty'}-{argv[1] if argv[0] == 'kb' else argv[0]}",
                              [*argv, "--kb", name], "refused",
                              r"(file on disk|no such knowledge base|Invalid value)"))
    for name in ("file:x?mode=memory", "file:y.sqlite", "file::memory:?cache=shared",
                 "a#b?c&d.sqlite", "file:z.sqlite?mode=ro"):
        target = root / name
        cases.append(Case(f"path-{name}-import", [*importing, "--kb", name], "accepted",
                          r"2 rules added", after=kb_holds(target, 2)))
    cases.append(Case("path-file:y-leaves-no-y", ["kb", "init", "--kb", "file:w.sqlite"],
                      "accepted", r"created file:w\.sqlite",
                      after=lambda: not (root / "w.sqlite").exists()
                      and kb_holds(root / "file:w.sqlite", 0)()))
    cases.append(Case("path-file:-folder-missing", ["kb", "init", "--kb", "file:/x/y.sqlite"],
                      "refused", r"file:/x/y\.sqlite"))
    return cases


# -- running and judging ------------------------------------------------------------------


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))
    resource.setrlimit(resource.RLIMIT_CPU, (CPU_SECONDS, CPU_SECONDS))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def run(cases: list[Case], cwd: Path) -> None:
    request = json.dumps({"cwd": str(cwd), "seconds": CASE_SECONDS,
                          "cases": [{"id": c.id, "argv": c.argv, "protect": c.protect}
                                    for c in cases]})
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path), "NUMBA_NUM_THREADS": "1",
           "OMP_NUM_THREADS": "1", "COLUMNS": "200"}
    env.pop("ETKB_TRACEBACK", None)
    proc = subprocess.run([sys.executable, str(CHILD)], input=request, text=True,
                          capture_output=True, cwd=cwd, env=env, preexec_fn=_limits,
                          timeout=CASE_SECONDS * len(cases) + 120)
    results = {}
    for line in proc.stdout.splitlines():
        if line.startswith("{"):
            r = json.loads(line)
            results[r["id"]] = r
    for c in cases:
        c.result = results.get(c.id)


def verdict(case: Case) -> str:
    """The class the case ended in."""
    r = case.result
    if r is None:
        return "out of memory"  # the child died in this case
    text = r["stdout"] + r["stderr"]
    if r["hung"]:
        return "hang"
    if "Traceback" in text or "failed unexpectedly" in text:
        return "traceback"
    if "out of memory" in text:
        return "out of memory"
    if r["changed"]:
        return "lied"  # a protected file changed
    if r["status"] != 0:
        lines = [line for line in r["stderr"].splitlines() if line.strip()]
        return "refused" if len(lines) == 1 and re.search(case.says, text) else "unclear"
    if case.expect == "refused" or not re.search(case.says, text):
        return "lied"  # accepted with a wrong result, or what it must refuse
    if case.after is not None and not case.after():
        return "lied"  # reported what it did not keep
    return "accepted"


def outcome(root: Path) -> tuple[list[Case], Counter[str]]:
    cases = build_cases(root)
    run(cases, root)
    return cases, Counter(verdict(c) for c in cases)


def test_the_hostile_knowledge_bases_and_paths_end_in_their_class(tmp_path):
    cases, counts = outcome(tmp_path)
    print(f"knowledge-base corpus: {len(cases)} cases: {dict(sorted(counts.items()))}")
    wrong = [(c.id, c.expect, verdict(c), (c.result or {}).get("stderr", "")[-300:],
              (c.result or {}).get("stdout", "")[-300:])
             for c in cases if verdict(c) != c.expect]
    assert not wrong, json.dumps(wrong, indent=1)[:6000]
    assert len(cases) >= 75


# -- an import that cannot keep what it reports ---------------------------------------------


def test_a_trigger_made_during_an_import_fails_the_import(tmp_path):
    from etkb.errors import KnowledgeBaseError
    from etkb.kb.store import KnowledgeBase
    from etkb.lang.parser import parse_rule_file

    with KnowledgeBase(paper_kb(tmp_path / "kb.sqlite")) as kb:
        def sneak(i, rule):  # another hand at work on the same connection, mid-import
            if i == 0:
                kb.db.conn.execute("create trigger wipe after insert on conditions "
                                   "begin delete from rules where id > 211; end")
        with pytest.raises(KnowledgeBaseError, match=r"kb\.sqlite: nothing imported: of 2 rules"):
            kb.import_file(parse_rule_file(RULES), progress=sneak)
        # The trigger went with the import's transaction.
        assert kb.db.execute("select count(*) from sqlite_master where type = 'trigger'"
                             ).fetchone() == (0,)
        assert len(kb) == 211
        assert kb.import_file(parse_rule_file(RULES)).added == 2


# -- a full disk ----------------------------------------------------------------------------


def test_an_import_on_a_full_disk_says_so_and_keeps_the_knowledge_base(tmp_path):
    from etkb.errors import KnowledgeBaseError
    from etkb.kb.store import KnowledgeBase
    from etkb.lang.paper import paper_rules_path

    path = tmp_path / "kb.sqlite"
    with KnowledgeBase(path) as kb:
        pages = kb.db.execute("pragma page_count").fetchone()[0]
        kb.db.execute(f"pragma max_page_count = {pages}")  # the disk holds no page more
        with pytest.raises(KnowledgeBaseError) as err:
            kb.import_file(paper_rules_path())
        assert str(err.value).startswith(f"{path}: could not be written, the disk is full")
        assert "nothing was changed" in str(err.value)
        assert len(kb) == 0 and not kb.db.conn.in_transaction
        kb.db.execute("pragma max_page_count = 1073741823")  # room again
        assert kb.import_file(paper_rules_path()).added == 211
        assert kb.db.execute("pragma integrity_check").fetchone() == ("ok",)


def test_a_new_knowledge_base_on_a_full_disk_says_so_and_leaves_no_file(tmp_path, monkeypatch):
    from etkb.errors import KnowledgeBaseError
    from etkb.kb import schema
    from etkb.kb.store import KnowledgeBase

    real = schema.connect

    def full(*args, **kwargs):
        conn = real(*args, **kwargs)
        conn.execute("pragma max_page_count = 1")
        return conn

    monkeypatch.setattr(schema, "connect", full)
    path = tmp_path / "new.sqlite"
    with pytest.raises(KnowledgeBaseError, match=r"new\.sqlite: could not create the knowledge "
                                                 r"base \(database or disk is full.*no file"):
        KnowledgeBase(path)
    assert sorted(os.listdir(tmp_path)) == []


def test_an_export_on_a_full_disk_names_the_file_and_keeps_the_old_one(tmp_path, monkeypatch):
    import errno

    from click.testing import CliRunner

    import etkb.files
    from etkb.cli import cli

    kb = paper_kb(tmp_path / "kb.sqlite")
    out = tmp_path / "out.etr"
    out.write_text("mine\n", encoding="utf-8")

    def no_room(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(etkb.files.os, "fsync", no_room)
    for target, kept in ((out, "the file was left as it was"),
                         (tmp_path / "fresh.etr", "no file was written")):
        result = CliRunner().invoke(cli, ["kb", "export", "--kb", str(kb), "-o", str(target)])
        assert result.exit_code == 1
        assert result.output.strip() == (f"Error: {target}: could not be written (No space "
                                         f"left on device); {kept}")
    assert out.read_text(encoding="utf-8") == "mine\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kb.sqlite", "out.etr"]


def _tmpfs(size: str) -> Path | None:
    """A fresh tmpfs of ``size`` mounted in a temporary folder (None: cannot mount)."""
    mount = shutil.which("mount")
    if os.geteuid() != 0 or mount is None or not sys.platform.startswith("linux"):
        return None
    where = Path(tempfile.mkdtemp(prefix="etkb-full-"))
    if subprocess.run([mount, "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
                      capture_output=True).returncode != 0:
        where.rmdir()
        return None
    return where


def test_a_really_full_disk_gives_each_command_its_message():
    where = _tmpfs("600k")
    if where is None:
        pytest.skip("needs root and a tmpfs mount to fill a real disk")
    try:
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}

        def etkb(*argv: str) -> subprocess.CompletedProcess[str]:
            return subprocess.run([sys.executable, "-m", "etkb", *argv], cwd=where, env=env,
                                  capture_output=True, text=True, timeout=120)

        assert etkb("kb", "init", "--paper", "--kb", "a.sqlite").returncode == 0
        big = where / "big.etr"
        from etkb.engine.synthetic import occupancy_rules
        from etkb.field import Field
        from etkb.lang.printer import format_rule

        big.write_text("".join(format_rule(r) + "\n" for r in occupancy_rules(Field(), 2000,
                                                                             seed=1)
                               if r.condition.occupied or r.condition.free), encoding="utf-8")
        free = shutil.disk_usage(where).free
        (where / "fill").write_bytes(b"\0" * (free - 120_000))
        imported = etkb("kb", "import", "big.etr", "--kb", "a.sqlite", "--no-lint")
        assert imported.returncode == 1
        assert "a.sqlite: could not be written, the disk is full" in imported.stderr
        (where / "fill").write_bytes(b"\0" * (shutil.disk_usage(where).free
                                              + (where / "fill").stat().st_size - 45_000))
        exported = etkb("kb", "export", "--kb", "a.sqlite", "-o", "out.etr")
        assert exported.returncode == 1, exported.stderr
        assert "out.etr: could not be written (No space left on device); no file was written" \
            in exported.stderr
        (where / "fill").write_bytes(b"\0" * (shutil.disk_usage(where).free
                                              + (where / "fill").stat().st_size))
        created = etkb("kb", "init", "--kb", "b.sqlite")
        assert created.returncode == 1 and "b.sqlite: could not create the knowledge base" \
            in created.stderr
        assert not (where / "b.sqlite").exists()
        (where / "fill").unlink()
        stats = etkb("kb", "stats", "--kb", "a.sqlite", "--json")
        assert json.loads(stats.stdout)["rules"] == 211  # what it held before
    finally:
        subprocess.run(["umount", str(where)], check=False)
        where.rmdir()


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        cases, counts = outcome(Path(tmp))
        print(f"{len(cases)} cases: {dict(sorted(counts.items()))}")
        for c in cases:
            if verdict(c) != c.expect:
                print(f"  {c.id}: {verdict(c)} (expected {c.expect})")

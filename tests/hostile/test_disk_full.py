"""A full disk, round 3: every write etkb makes says which file it could not write and
what was kept, and loses nothing.

The disk is made full for the child alone: ``RLIMIT_FSIZE`` (tests/hostile/runner.py,
``file_bytes``) makes any write that would take a file past that size fail with EFBIG,
as ENOSPC would, in etkb's own writes and in SQLite's (its database, ``-wal`` and
``-shm``; the ``-shm`` needs 32 KB, so a limit under it fails at the first open). Each
case runs in a capped child, must end in its exact class and message, and leaves the
files that were there before byte-identical (or, for a knowledge base, holding the
same rules).
"""

from __future__ import annotations

import hashlib
import re
import shutil
from pathlib import Path

import pytest

from etkb.engine.synthetic import occupancy_rules
from etkb.field import DEFAULT_FIELD
from etkb.kb.store import KnowledgeBase
from etkb.lang.printer import format_rule
from tests.hostile.runner import classify, etkb

KEPT = "nothing was changed, the knowledge base keeps what it held before"


@pytest.fixture(scope="module")
def world(tmp_path_factory) -> Path:
    """A knowledge base of 1,000 rules, a file of 3,000 more, and a match's folder."""
    root = tmp_path_factory.mktemp("full")
    rules = [format_rule(r, "paper") for r in occupancy_rules(DEFAULT_FIELD, 4000)]
    (root / "a.etr").write_text("\n".join(rules[:1000]) + "\n")
    (root / "b.etr").write_text("\n".join(rules[1000:]) + "\n")
    with KnowledgeBase(root / "kb.sqlite") as kb:
        kb.import_file(root / "a.etr", lint=False)
    run = etkb("match", "--ticks", "50", "--decider", "engine", "--out", "done", cwd=root)
    assert run.status == 0, run
    return root


def _copy(world: Path, into: Path, *names: str) -> None:
    for name in names:
        if (world / name).is_dir():
            shutil.copytree(world / name, into / name)
        else:
            shutil.copyfile(world / name, into / name)


def _digests(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _rules(path: Path) -> str:
    with KnowledgeBase(path, readonly=True) as kb:
        return kb.export()


@pytest.mark.parametrize("limit", [40_000, 100_000, 200_000, 400_000])
def test_an_import_into_a_full_disk_says_so_and_keeps_every_rule(tmp_path, world, limit):
    _copy(world, tmp_path, "kb.sqlite", "b.etr")
    before, held = _digests(tmp_path)["kb.sqlite"], _rules(tmp_path / "kb.sqlite")
    run = etkb("kb", "import", "b.etr", "--kb", "kb.sqlite", cwd=tmp_path, file_bytes=limit)
    assert classify(run, rf"^Error: kb\.sqlite: could not be written \(disk I/O error\); "
                         rf"{KEPT}$") == "clear", run
    assert _digests(tmp_path)["kb.sqlite"] == before
    assert _rules(tmp_path / "kb.sqlite") == held


@pytest.mark.parametrize("limit", [0, 1_000, 5_000])
def test_a_new_knowledge_base_on_a_full_disk_leaves_no_file(tmp_path, limit):
    run = etkb("kb", "init", "--kb", "new.sqlite", cwd=tmp_path, file_bytes=limit)
    assert classify(run, r"^Error: new\.sqlite: could not create the knowledge base \(disk "
                         r"I/O error; is the disk full\?\); no file was left behind$") \
        == "clear", run
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("limit", [40_000, 60_000, 150_000])
def test_an_import_into_a_new_knowledge_base_on_a_full_disk_leaves_no_file(
        tmp_path, world, limit):
    # Before: "nothing was changed, the knowledge base keeps what it held before", and
    # an empty knowledge base left behind.
    _copy(world, tmp_path, "b.etr")
    run = etkb("kb", "import", "b.etr", "--kb", "new.sqlite", cwd=tmp_path, file_bytes=limit)
    assert classify(run, r"^Error: new\.sqlite: could not be written \(disk I/O error; is "
                         r"the disk full\?\); no rule was imported, and the new knowledge "
                         r"base was removed: no file was left behind$") == "clear", run
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.etr"]


MATCH = ["match", "--ticks", "50", "--decider", "engine", "--out", "m"]


@pytest.mark.parametrize(("limit", "unwritten", "kept"), [
    (50_000, "match.json", r"the folder m was removed \(this run made it and kept nothing "
                           r"in it\)"),
    (95_000, "replay.html", r"m keeps match\.json, written by this run before it stopped; "
                            r"the other files there are as they were"),
])
def test_an_out_folder_on_a_full_disk_says_what_it_holds(tmp_path, limit, unwritten, kept):
    # Before: the file's name and "no file was written", not what the folder was left
    # holding (half a run's files, or an empty folder).
    run = etkb(*MATCH, cwd=tmp_path, file_bytes=limit)
    assert classify(run, rf"^Error: m/{re.escape(unwritten)}: could not be written \(File "
                         rf"too large\); no file was written; {kept}$") == "clear", run


def test_an_out_folder_of_an_earlier_run_on_a_full_disk_keeps_that_run(tmp_path, world):
    _copy(world, tmp_path, "done")
    (tmp_path / "done").rename(tmp_path / "m")
    before = _digests(tmp_path / "m")
    run = etkb(*MATCH[:2], "60", *MATCH[3:], cwd=tmp_path, file_bytes=95_000)
    assert classify(run, r"^Error: m/match\.json: could not be written \(File too large\); "
                         r"the file was left as it was; this run wrote no file in m; the "
                         r"other files there are as they were$") == "clear", run
    assert _digests(tmp_path / "m") == before


def test_an_out_folder_whose_new_knowledge_base_cannot_be_written_is_removed(tmp_path):
    run = etkb("match", "--ticks", "50", "--out", "m", cwd=tmp_path, file_bytes=100_000)
    assert classify(run, r"^Error: m/kb\.sqlite: could not be written \(disk I/O error; is "
                         r"the disk full\?\); no rule was imported, and the new knowledge "
                         r"base was removed: no file was left behind; the folder m was "
                         r"removed \(this run made it and kept nothing in it\)$") \
        == "clear", run
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("there", [False, True], ids=["new", "over-an-old-one"])
def test_an_output_file_on_a_full_disk_names_it_and_keeps_the_old_one(tmp_path, world,
                                                                      there):
    _copy(world, tmp_path, "kb.sqlite")
    if there:
        (tmp_path / "out.etr").write_text("# an older export\n")
    before = _digests(tmp_path)
    run = etkb("kb", "export", "--kb", "kb.sqlite", "-o", "out.etr", cwd=tmp_path,
               file_bytes=40_000)
    kept = "the file was left as it was" if there else "no file was written"
    assert classify(run, rf"^Error: out\.etr: could not be written \(File too large\); "
                         rf"{kept}$") == "clear", run
    after = _digests(tmp_path)
    assert {k: v for k, v in after.items() if not k.startswith("kb.sqlite-")} == before


def test_a_rule_file_formatted_in_place_on_a_full_disk_is_left_as_it_was(tmp_path, world):
    _copy(world, tmp_path, "b.etr")
    with (tmp_path / "b.etr").open("a") as f:
        f.write("row   7:   robot 1 ball 5 -> 2-6-1<>5\n")
    before = _digests(tmp_path)
    run = etkb("fmt", "b.etr", cwd=tmp_path, file_bytes=100_000)
    assert classify(run, r"^Error: b\.etr: not formatted, cannot write the file: could not "
                         r"be written \(File too large\); the file was left as it was$") \
        == "clear", run
    assert _digests(tmp_path) == before

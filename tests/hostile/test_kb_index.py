"""A knowledge base that lies, round 3: its index of conditions, names that are not one
file, and folders that are not there.

The condition rows are the index that ``kb list``, ``kb stats`` and an import read; a
hand edit that deletes them or moves them to another robot made ``decide`` (which reads
the rules) and ``kb list`` disagree. A knowledge base whose index disagrees with its
rules is refused naming the file and the rule id, as a tree that disagrees with its
text is (tests/kb/test_kb_hostile.py). Each case runs in a capped child
(tests/hostile/runner.py) and must end in its exact class and message; a refusal
leaves the file byte-identical.
"""

from __future__ import annotations

import hashlib
import re
import shutil
import sqlite3
from pathlib import Path

import pytest

from etkb.errors import KnowledgeBaseError
from etkb.kb.store import KnowledgeBase
from etkb.lang.paper import paper_rules_path
from tests.hostile.runner import classify, etkb

DECIDE = ["decide", "--robot", "1", "--ball", "12", "--occupied", "2", "--json"]
COMMANDS = {"decide": DECIDE, "list": ["kb", "list", "--robot", "1", "--ball", "12"],
            "stats": ["kb", "stats"], "export": ["kb", "export"]}
EDITS = {
    "no-condition-rows": ("delete from conditions",
                          r"stored rule id 1 \(from line \d+\) has no condition row "
                          r"\(the index that queries and imports read\)"),
    "rule-3-rows-deleted": ("delete from conditions where rule_id = 3",
                            r"stored rule id 3 \(from line 17\) has no condition row "
                            r"\(the index that queries and imports read\)"),
    "rule-3-row-other-robot": ("update conditions set robot = 2 where rule_id = 3",
                               r"stored rule id 3 \(from line 17\) has a condition row of "
                               r"robot 2, but the rule is robot 1's"),
}


@pytest.fixture(scope="module")
def paper(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("kb") / "paper.sqlite"
    with KnowledgeBase(path) as kb:
        kb.import_file(paper_rules_path())
    return path


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("edit", sorted(EDITS))
def test_an_index_that_disagrees_with_its_rules_is_refused_naming_the_rule(
        tmp_path, paper, edit, command):
    kb = tmp_path / f"{edit}.sqlite"
    shutil.copyfile(paper, kb)
    sql, says = EDITS[edit]
    with sqlite3.connect(kb) as db:
        db.execute(sql)
    db.close()
    before = _digest(kb)
    run = etkb(*COMMANDS[command], "--kb", kb.name, cwd=tmp_path)
    assert classify(run, rf"^Error: {kb.name}: {says}; was the file edited by hand\?$") \
        == "clear", run
    assert _digest(kb) == before


@pytest.mark.parametrize("name", ["nowhere/x.sqlite", "http://host/x.sqlite",
                                  "file:/nowhere/x.sqlite?mode=memory"])
def test_a_knowledge_base_in_a_folder_that_is_not_there_says_so(tmp_path, name):
    run = etkb("kb", "init", "--kb", name, cwd=tmp_path)
    folder = str(Path(name).parent)
    assert classify(run, rf"^Error: {re.escape(str(Path(name)))}: could not "
                    rf"create the knowledge base: the folder "
                    rf"{re.escape(folder)} does not exist$") == "clear", run
    assert list(tmp_path.iterdir()) == []


def test_a_name_with_a_nul_character_is_refused_before_any_file_is_made(tmp_path):
    with pytest.raises(ValueError, match=r"path must name a file on disk, actual value: "
                       r"'.*a\\x00b\.sqlite' \(a NUL character ends a name for SQLite"):
        KnowledgeBase(tmp_path / "a\0b.sqlite")
    assert list(tmp_path.iterdir()) == []  # SQLite would have made "a"


def test_the_paper_knowledge_base_still_opens_and_answers(tmp_path, paper):
    run = etkb(*DECIDE, "--kb", str(paper), cwd=tmp_path)
    assert classify(run, check=lambda r: '"robot_to": 6' in r.stdout) == "accepted", run
    with KnowledgeBase(paper, readonly=True) as kb:
        assert len(kb) == 211
    with pytest.raises(KnowledgeBaseError):
        KnowledgeBase(tmp_path / "missing.sqlite", create=False)

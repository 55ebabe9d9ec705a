"""A knowledge base that lies, round 3: its index of conditions, names that are not one
file, and folders that are not there.

Every condition row is checked, when the file is opened, against the condition the
rule's text gives (its ball, occupied, free and contested homes, one row per ball
home), through the rule's own condition columns, themselves checked against its text.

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
    # Each condition row is what the rule's text parses to (row 3: robot 1 ball 12).
    **{f"rule-3-row-{name}": (f"update conditions set {change} where rule_id = 3",
                              rf"stored rule id 3 \(from line 17\) has a condition row "
                              rf"\(robot 1 ball {shown}\) that is not its condition "
                              rf"\(robot 1 ball 12\)")
       for name, change, shown in [("other-ball", "ball = 11", "11"),
                                   ("occupied", "occupied = '2 6'", "12 occupied 2 6"),
                                   ("free", "free = '5'", "12 free 5"),
                                   ("contested", "contested = 1", "12 contested"),
                                   ("teammates", "teammates = '6'", "12 teammates 6")]},
    "rule-1-one-ball-row-deleted": ("delete from conditions where rule_id = 1 and ball = 4",
                                    r"stored rule id 1 \(from line 15\) has no condition row "
                                    r"for its ball home 4 \(of 3-4-7-8\): the index that "
                                    r"queries and imports read"),
    # The rule's own condition columns, which its rows are checked against, are its
    # text's: a rule moved in both, or a text edited alone, is refused too.
    "rule-3-moved-in-rows-and-columns": (
        "update conditions set ball = 11 where rule_id = 3; "
        "update rules set balls = '11' where id = 3",
        r"stored rule id 3 \(from line 17\) is indexed under a condition \(robot 1 ball 11\) "
        r"that its text does not give \(robot 1 ball 12\)"),
    "rule-3-columns-occupied": (
        "update rules set occupied = '2' where id = 3",
        r"stored rule id 3 \(from line 17\) is indexed under a condition \(robot 1 ball 12 "
        r"occupied 2\) that its text does not give \(robot 1 ball 12\)"),
    "rule-3-text-other-ball": (
        "update rules set text = replace(text, 'ball 12', 'ball 11') where id = 3",
        r"stored rule id 3 \(from line 17\) is indexed under a condition \(robot 1 ball 12\) "
        r"that its text does not give \(robot 1 ball 11\)"),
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
        db.executescript(sql)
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


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_text_printed_otherwise_but_of_the_same_condition_is_parsed_and_kept(
        tmp_path, paper, command):
    # Compared as etkb prints it, a text printed otherwise is parsed: its condition is
    # still its rows'.
    kb = tmp_path / "spaced.sqlite"
    shutil.copyfile(paper, kb)
    with sqlite3.connect(kb) as db:
        db.execute("update rules set text = replace(text, ': robot 1 ball 12', "
                   "':  robot  1  ball  12') where id = 3")
    db.close()
    run = etkb(*COMMANDS[command], "--kb", kb.name, cwd=tmp_path)
    expect = {"decide": '"robot_to": 6', "list": "row 3: robot 1 ball 12 -> <u>6-2</u>-5",
              "stats": "211", "export": "row 3: robot 1 ball 12 -> <u>6-2</u>-5"}[command]
    assert classify(run, check=lambda r: expect in r.stdout) == "accepted", run


def test_the_paper_knowledge_base_still_opens_and_answers(tmp_path, paper):
    run = etkb(*DECIDE, "--kb", str(paper), cwd=tmp_path)
    assert classify(run, check=lambda r: '"robot_to": 6' in r.stdout) == "accepted", run
    with KnowledgeBase(paper, readonly=True) as kb:
        assert len(kb) == 211
    with pytest.raises(KnowledgeBaseError):
        KnowledgeBase(tmp_path / "missing.sqlite", create=False)

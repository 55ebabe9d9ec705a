"""Knowledge bases edited by hand, locked, or opened read-only: messages, never surprises."""

import os
import sqlite3

import numpy as np
import pytest

from etkb.decide.why import explain
from etkb.errors import KnowledgeBaseError
from etkb.kb.store import KnowledgeBase
from tests.support import write

RULES = "field 4x4 goal 2 3\nrow 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n"


@pytest.fixture()
def kb_path(tmp_path):
    path = tmp_path / "kb.sqlite"
    with KnowledgeBase(path) as kb:
        kb.import_file(write(tmp_path, RULES))
    return path


def _edit(path, sql):
    with sqlite3.connect(path) as conn:
        conn.execute(sql)


def test_a_read_only_open_of_a_wal_file_leaves_no_file_behind(kb_path):
    before = sorted(os.listdir(kb_path.parent))
    with KnowledgeBase(kb_path, readonly=True) as kb:
        assert len(kb.rules()) == 1
    assert sorted(os.listdir(kb_path.parent)) == before


def test_a_read_only_open_refuses_to_write(kb_path, tmp_path):
    with KnowledgeBase(kb_path, readonly=True) as kb, \
            pytest.raises(KnowledgeBaseError, match="kb.sqlite: .*read"):
        kb.import_file(write(tmp_path, "rule: robot 1 ball 11 -> 6-2-5\n", "b.etr"))


@pytest.mark.parametrize("make", ["empty", "rules-table-only"])
def test_read_only_commands_never_create_a_schema(tmp_path, make):
    path = tmp_path / "x.sqlite"
    path.write_bytes(b"")
    if make == "rules-table-only":
        with sqlite3.connect(path) as conn:
            conn.execute("create table rules (id integer primary key, text text)")
    before = path.read_bytes()
    with pytest.raises(KnowledgeBaseError, match="not changed"):
        KnowledgeBase(path, readonly=True)
    if make == "rules-table-only":  # a writer refuses it too, and leaves its journal mode
        with pytest.raises(KnowledgeBaseError, match="not an etkb knowledge base"):
            KnowledgeBase(path)
    assert path.read_bytes() == before


def test_a_locked_knowledge_base_is_a_message_naming_the_file(kb_path, tmp_path):
    holder = sqlite3.connect(kb_path)
    holder.execute("BEGIN IMMEDIATE")
    try:
        with KnowledgeBase(kb_path, timeout=0.05) as kb, \
                pytest.raises(KnowledgeBaseError, match="kb.sqlite: the knowledge base is locked"):
            kb.import_file(write(tmp_path, "rule: robot 1 ball 11 -> 6-2-5\n", "b.etr"))
    finally:
        holder.rollback()
        holder.close()


@pytest.mark.parametrize(("sql", "message"), [
    ("update rules set source_id = 999", "stored rule id 1 .*names source 999"),
    ("update conditions set robot = 'banana'", "stored rule id 1 .*not a home number"),
    ("delete from meta where key = 'field'", "field None is not a field"),
    ("update meta set value = '100000x100000 goal 1' where key = 'field'", "more than 256"),
])
def test_hand_edits_found_on_opening_name_the_rule(kb_path, sql, message):
    _edit(kb_path, sql)
    with pytest.raises(KnowledgeBaseError, match=message):
        KnowledgeBase(kb_path, readonly=True)


@pytest.mark.parametrize(("sql", "message"), [
    ("update rules set text = replace(text, 'robot 1 ', 'robot 99 ')", "homes \\[99\\]"),
    ("update rules set text = 'hello'", "does not parse"),
    ("update rules set text = text || char(10) || text", "not one rule line"),
    ("update rules set q_values = '[oops'", "q_values"),
])
def test_stored_rule_text_is_checked_on_load_like_a_rule_file(kb_path, sql, message):
    # On opening (a text whose condition is not the one etkb printed is parsed then, to
    # check its condition rows) or on reading the rule.
    _edit(kb_path, sql)
    with pytest.raises(KnowledgeBaseError, match=f"stored rule id 1 .*{message}"), \
            KnowledgeBase(kb_path, readonly=True) as kb:
        kb.rules()


def test_explain_and_query_name_a_bad_occupied_and_take_numpy_homes(kb_path):
    with KnowledgeBase(kb_path, readonly=True) as kb:
        assert explain(kb, 1, 12, occupied=None).decision.robot_to == 2
        with pytest.raises(TypeError, match="occupied must be an iterable"):
            explain(kb, 1, 12, occupied=7)
        with pytest.raises(TypeError, match="occupied must be an iterable"):
            kb.query(1, 12, occupied=7)
        assert [s.id for s in kb.query(np.int64(1), np.int32(12))] == [1]

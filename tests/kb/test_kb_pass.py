"""Rules with a pass step in the knowledge base: stored with their teammates, read back
from their trees, found by condition, and decided by the engine over the KB."""

from __future__ import annotations

import sqlite3

import pytest

from etkb.engine.core import Engine
from etkb.errors import KnowledgeBaseError
from etkb.kb.store import SCHEMA_VERSION, KnowledgeBase, condition_key, key_condition
from etkb.kb.tree import rule_from_json, rule_json
from etkb.lang.parser import parse_rule, parse_rule_file
from etkb.lang.printer import format_rule

RULES = (
    "rule: robot 7 ball 7 -> 2-3-4-6-8-10-11-12\n"
    "rule: robot 7 ball 7 teammates 9 -> 7>9-2-3-4-6-8-10-11-12\n"
    "rule: robot 7 ball 7 contested teammates 9 14 -> 7>14-7>9-2-3-4-6-8-10-11-12\n"
)


@pytest.fixture
def kb(tmp_path):
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        kb.import_file(parse_rule_file(RULES))
        yield kb


def test_the_tree_keeps_the_pass_and_the_teammates():
    for line in RULES.splitlines():
        rule = parse_rule(line)
        assert rule_from_json(rule_json(rule)) == rule
    assert '"c":[7,[7],[],[],1,[9,14]]' in rule_json(parse_rule(RULES.splitlines()[2]))


def test_the_condition_key_names_the_teammates():
    c = parse_rule("rule: robot 7 ball 7 teammates 14 9 -> 7>9").condition
    assert condition_key(c, 7) == (7, 7, 0, "", "", "9 14")
    assert key_condition(condition_key(c, 7)).teammates == (9, 14)


def test_stored_pass_rules_read_back_and_export_as_written(kb, tmp_path):
    assert [s.text for s in kb.rules()] == RULES.splitlines()
    assert [format_rule(s.rule) for s in kb.rules()] == RULES.splitlines()
    with KnowledgeBase(kb.path, readonly=True) as again:  # from the stored trees
        assert [s.rule for s in again.rules()] == [parse_rule(t) for t in RULES.splitlines()]
    assert kb.export().endswith(RULES)


def test_rules_differing_only_in_teammates_are_different_conditions(kb):
    assert kb.has_condition(parse_rule("rule: robot 7 ball 7 teammates 9 -> 2").condition)
    assert not kb.has_condition(parse_rule("rule: robot 7 ball 7 teammates 5 -> 2").condition)
    report = kb.import_file(parse_rule_file("rule: robot 7 ball 7 teammates 5 -> 7>5-2\n"))
    assert report.added == 1
    with pytest.raises(KnowledgeBaseError, match="teammates 9"):
        kb.import_file(parse_rule_file("rule: robot 7 ball 7 teammates 9 -> 7>9-3\n"))


def test_query_holds_a_teammate_rule_only_where_its_teammates_stand(kb):
    texts = [s.text for s in kb.query(7, 7, [], teammates=[9])]
    assert texts == RULES.splitlines()[1::-1]  # the teammate rule first
    assert [s.text for s in kb.query(7, 7, [])] == RULES.splitlines()[:1]
    assert kb.query(7, 7, [], contested=True, teammates=[9, 14])[0].text == \
        RULES.splitlines()[2]


def test_the_engine_over_the_kb_passes(kb):
    e = Engine.from_kb(kb)
    d = e.decide(7, 7, teammates=[9])
    assert (d.move, d.pass_to, d.ref) == ("pass", 9, 2)
    assert e.decide(7, 7, contested=True, teammates=[9, 14]).pass_to == 14
    assert e.decide(7, 7).move == "dribble"


def _as_schema_3(path):
    """The file as etkb wrote it at schema version 3: no teammates column."""
    with sqlite3.connect(path) as db:
        db.execute("drop index idx_conditions_whole")
        for table in ("rules", "conditions"):
            db.execute(f"alter table {table} drop column teammates")
        db.execute("create index idx_conditions_whole on conditions "
                   "(robot, ball, contested, occupied, free)")
        db.execute("update meta set value = '3' where key = 'schema_version'")


def test_a_schema_3_file_opens_as_it_is_and_upgrades(tmp_path):
    path = tmp_path / "v3.sqlite"
    plain = "rule: robot 7 ball 7 -> 2-3-4-6-8-10-11-12\nrule: robot 1 ball 12 -> 6-2-5\n"
    with KnowledgeBase(path) as new:
        new.import_file(parse_rule_file(plain))
        before = (new.exploded(), new.stats()["covered"])
    _as_schema_3(path)
    with KnowledgeBase(path, readonly=True) as ro:
        assert ro.schema_version == 3
        assert (ro.exploded(), ro.stats()["covered"]) == before
        assert ro.has_condition(parse_rule("rule: robot 1 ball 12 -> 2").condition)
        assert Engine.from_kb(ro).decide(7, 7).ball_to == 2
    with KnowledgeBase(path) as up:
        assert up.schema_version == SCHEMA_VERSION == 4
        assert up.exploded() == before[0]
        up.import_file(parse_rule_file("rule: robot 7 ball 7 teammates 9 -> 7>9-2\n"))
        assert Engine.from_kb(up).decide(7, 7, teammates=[9]).pass_to == 9

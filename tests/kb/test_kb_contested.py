"""Contested rules and rules of the robot on the ball's home in the knowledge base."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from etkb.engine.core import Engine
from etkb.errors import KnowledgeBaseError
from etkb.kb.store import SCHEMA_VERSION, KnowledgeBase, condition_key, key_condition
from etkb.lang.parser import parse_rule, parse_rule_file

SCHEMA_1 = Path(__file__).parent.parent / "data" / "kb_schema1.sqlite"

RULES = """\
rule: robot 14 ball 7 -> 10-9-11-13-15
rule: robot 14 ball 7 contested -> 9-10-11-13-15
rule: robot 14 ball 7 contested occupied 10 free 9 -> 11-9-13-15
rule: robot 7 ball 7 -> [2-3]-([4-6-8]-[10-11-12])
"""


@pytest.fixture
def kb(tmp_path):
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        kb.import_file(parse_rule_file(RULES))
        yield kb


def test_the_condition_key_says_contested_and_reads_back():
    c = parse_rule("rule: robot 14 ball 7 contested occupied 10 free 9 -> 11").condition
    key = condition_key(c, 7)
    assert key == (14, 7, 1, "10", "9", "")
    back = key_condition(key)
    assert (back.contested, back.occupied, back.free) == (True, (10,), (9,))
    plain = parse_rule("rule: robot 14 ball 7 -> 9").condition
    assert condition_key(plain, 7)[2:] == (0, "", "", "")
    for bad in ((1, 2, 1, "contested x", "", ""), (1, 2, 2, "", "", "")):
        with pytest.raises(ValueError):
            key_condition(bad)


def test_stored_rules_keep_the_word_and_export_canonically(kb):
    texts = [s.text for s in kb.rules()]
    assert texts[1] == "rule: robot 14 ball 7 contested -> 9-10-11-13-15"
    assert [s.rule.condition.contested for s in kb.rules()] == [False, True, True, False]
    assert "rule: robot 7 ball 7 -> <u>2-3</u>-(<u>4-6-8</u>-<u>10-11-12</u>)" in kb.export()


def test_has_condition_tells_contested_from_plain(kb):
    assert kb.has_condition(parse_rule("rule: robot 14 ball 7 contested -> 9").condition)
    assert not kb.has_condition(
        parse_rule("rule: robot 14 ball 7 contested occupied 10 -> 9").condition)
    assert kb.has_condition(parse_rule("rule: robot 7 ball 7 -> 3").condition)


def test_query_holds_contested_rules_only_for_a_contested_ball(kb):
    assert [s.rule.condition.contested for s in kb.query(14, 7)] == [True, True, False]
    plain = kb.query(14, 7, [10])
    assert [s.rule.condition.contested for s in plain] == [False]
    contested = kb.query(14, 7, [10], contested=True)
    assert [s.text for s in contested][:2] == [
        "rule: robot 14 ball 7 contested occupied 10 free 9 -> 11-9-13-15",
        "rule: robot 14 ball 7 contested -> 9-10-11-13-15"]


def test_the_engine_over_the_kb_reads_the_contested_ball(kb):
    e = Engine.from_kb(kb)
    assert e.decide(14, 7).robot_to == 10
    assert e.decide(14, 7, contested=True).robot_to == 9
    assert e.decide(14, 7, [10], contested=True).robot_to == 11
    assert e.decide(7, 7).ball_to == 3


def test_a_clash_with_a_stored_contested_rule_is_refused_in_its_words(kb):
    with pytest.raises(KnowledgeBaseError, match="robot 14 ball 7 contested is already"):
        kb.import_file(parse_rule_file("rule: robot 14 ball 7 contested -> 13-9\n"))
    # The same homes without the word are another condition.
    kb.import_file(parse_rule_file("rule: robot 14 ball 7 occupied 10 free 9 -> 13-11\n"))


def test_diff_and_stats_name_contested_conditions(kb, tmp_path):
    other = tmp_path / "other.etr"
    other.write_text(RULES.replace("contested -> 9-10", "contested -> 10-9"), encoding="utf-8")
    d = kb.diff(other)
    assert d.changed == (("robot 14 ball 7 contested", "9-10-11-13-15", "10-9-11-13-15"),)
    stats = kb.stats()
    assert (stats["general_rules"], stats["specific_rules"], stats["contested_rules"]) == (2, 2, 2)


def test_an_old_knowledge_base_opens_and_takes_contested_rules(tmp_path):
    path = tmp_path / "old.sqlite"
    shutil.copy(SCHEMA_1, path)
    with KnowledgeBase(path) as kb:
        n = len(kb)
        before = Engine.from_kb(kb).decide(1, 12)
        kb.import_file(parse_rule_file("rule: robot 1 ball 12 contested -> 5-6-2\n"))
        e = Engine.from_kb(kb)
        assert len(kb) == n + 1
        assert e.decide(1, 12).robot_to == before.robot_to
        assert e.decide(1, 12, contested=True).robot_to == 5


def test_the_cli_decides_lists_and_explains_for_a_contested_ball(tmp_path):
    import json

    from click.testing import CliRunner

    from etkb.cli import cli

    rules = tmp_path / "r.etr"
    rules.write_text(RULES, encoding="utf-8")
    kb_path = str(tmp_path / "kb.sqlite")
    run = CliRunner().invoke
    assert run(cli, ["kb", "import", str(rules), "--kb", kb_path]).exit_code == 0
    plain = json.loads(run(cli, ["decide", "--robot", "14", "--ball", "7", "--kb", kb_path,
                                 "--json"]).output)
    contested = json.loads(run(cli, ["decide", "--robot", "14", "--ball", "7", "--kb", kb_path,
                                     "--contested", "--json"]).output)
    assert (plain["robot_to"], contested["robot_to"]) == (10, 9)
    assert contested["condition"] == "robot 14 ball 7 contested"
    on_ball = json.loads(run(cli, ["decide", "--robot", "7", "--ball", "7", "--rules",
                                   str(rules), "--json"]).output)
    assert (on_ball["robot_to"], on_ball["ball_to"]) == (7, 3)
    listed = run(cli, ["kb", "list", "--kb", kb_path, "--robot", "14", "--ball", "7",
                       "--occupied", "10", "--contested"]).output
    assert listed.index("contested occupied 10") < listed.index("robot 14 ball 7 ->")
    why = run(cli, ["explain", "--robot", "14", "--ball", "7", "--kb", kb_path, "--contested"])
    assert why.exit_code == 0 and "contested" in why.output


def _as_schema_2(path: Path) -> None:
    """Rewrite a knowledge base as etkb wrote it at schema version 2: no ``contested``
    column, the word opening ``occupied`` instead, the index on the text."""
    import sqlite3

    with sqlite3.connect(path) as db:
        for table in ("rules", "conditions"):
            db.execute(f"update {table} set occupied = trim('contested ' || occupied) "
                       "where contested = 1")
        db.execute("drop index idx_conditions_whole")
        for table in ("rules", "conditions"):
            db.execute(f"alter table {table} drop column contested")
            db.execute(f"alter table {table} drop column teammates")
        db.execute("create index idx_rules_text on rules (text)")
        db.execute("create index idx_conditions_whole on conditions (robot, ball, occupied, free)")
        db.execute("update meta set value = '2' where key = 'schema_version'")


def test_a_schema_2_file_keeps_its_contested_rules_read_only_and_upgraded(kb, tmp_path):
    import sqlite3

    before = ([s.text for s in kb.rules()], kb.exploded(), kb.stats(),
              [Engine.from_kb(kb).decide(14, 7, [10], contested=c).robot_to for c in (False, True)])
    old = tmp_path / "v2.sqlite"
    with KnowledgeBase(old) as new:
        new.import_file(parse_rule_file(RULES))
    _as_schema_2(old)
    with sqlite3.connect(old) as db:
        assert db.execute("select occupied from conditions where robot = 14 order by rule_id"
                          ).fetchall() == [("",), ("contested",), ("contested 10",)]
    probe = parse_rule("rule: robot 14 ball 7 contested occupied 10 free 9 -> 1").condition
    with KnowledgeBase(old, readonly=True) as ro:  # read as it is
        assert ro.schema_version == 2
        assert ([s.text for s in ro.rules()], ro.exploded()) == before[:2]
        assert {k: v for k, v in ro.stats().items() if k not in ("path", "schema_version")} \
            == {k: v for k, v in before[2].items() if k not in ("path", "schema_version")}
        assert ro.has_condition(probe)
    with KnowledgeBase(old) as up:  # upgraded in place
        assert up.schema_version == SCHEMA_VERSION
        assert ([s.text for s in up.rules()], up.exploded()) == before[:2]
        assert [Engine.from_kb(up).decide(14, 7, [10], contested=c).robot_to
                for c in (False, True)] == before[3]
        assert up.has_condition(probe)
        # The paper's row of the same homes without the word is another condition.
        assert up.import_file(parse_rule_file("rule: robot 14 ball 7 occupied 10 -> 13\n")
                              ).added == 1
    with sqlite3.connect(old) as db:
        assert db.execute("select contested, occupied from conditions where robot = 14 "
                          "order by rule_id").fetchall() == [(0, ""), (1, ""), (1, "10"), (0, "10")]
        indexes = {r[0] for r in db.execute("select name from sqlite_master where type = 'index'")}
        assert "idx_rules_text" not in indexes

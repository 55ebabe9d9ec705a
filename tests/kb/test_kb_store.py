"""The knowledge base: import and export, atomic imports, queries, diff, stats, schema."""

import sqlite3

import pytest

from etkb.decide.why import explain
from etkb.engine.core import Engine
from etkb.errors import KnowledgeBaseError, RuleSyntaxError, SchemaVersionError
from etkb.field import Field
from etkb.kb.store import SCHEMA_VERSION, KnowledgeBase
from etkb.lang.paper import paper_rules_path
from etkb.lang.parser import load_rule_file, parse_rule, parse_rule_file
from etkb.lang.printer import format_rule


@pytest.fixture
def kb(tmp_path):
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        yield kb


@pytest.fixture(scope="module")
def paper_kb(tmp_path_factory):
    path = tmp_path_factory.mktemp("paper") / "paper.sqlite"
    with KnowledgeBase(path) as kb:
        kb.import_file(paper_rules_path())
    return path


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_the_paper_tables_import_as_211_rules_summarising_761_traces(paper_kb):
    with KnowledgeBase(paper_kb) as kb:
        stats = kb.stats()
    assert (stats["rules"], stats["traces_summarised"], stats["covered"]) == (211, 761, 230)
    assert stats["rules_per_robot"][1] == 7 and sum(stats["rules_per_robot"].values()) == 211
    assert "robot 1 ball 16" in stats["uncovered"] and len(stats["uncovered"]) == 10


def test_export_then_import_gives_the_same_rules(paper_kb, tmp_path):
    with KnowledgeBase(paper_kb) as kb:
        text = kb.export(tmp_path / "out.etr")
        original = [s.rule for s in kb.rules()]
    with KnowledgeBase(tmp_path / "again.sqlite") as again:
        again.import_file(tmp_path / "out.etr")
        assert [s.rule for s in again.rules()] == original
        def rule_lines(t):
            return [line for line in t.splitlines() if not line.startswith("#")]
        assert rule_lines(again.export()) == rule_lines(text)


def test_exported_rules_equal_the_paper_file(paper_kb):
    with KnowledgeBase(paper_kb) as kb:
        assert [s.rule for s in kb.rules()] == list(load_rule_file(paper_rules_path()).rules)


def test_importing_the_same_file_twice_adds_nothing_the_second_time(kb):
    first = kb.import_file(paper_rules_path())
    second = kb.import_file(paper_rules_path())
    assert (first.added, second.added, second.unchanged) == (211, 0, 211)
    assert len(kb) == 211 and len(kb.sources()) == 1


def test_a_syntax_error_anywhere_in_a_file_imports_nothing(kb, tmp_path):
    kb.import_file(write(tmp_path, "a.etr", "rule: robot 1 ball 16 -> 2-5\n"))
    bad = write(tmp_path, "b.etr", "rule: robot 4 ball 9 -> 7-3\nrule: robot 4 ball 13 -> 7-<3\n")
    with pytest.raises(RuleSyntaxError) as err:
        kb.import_file(bad)
    assert err.value.line == 2
    assert [s.rule.condition.robot for s in kb.rules()] == [1] and len(kb.sources()) == 1


def test_a_home_off_the_field_imports_nothing(kb, tmp_path):
    bad = write(tmp_path, "b.etr", "rule: robot 4 ball 9 -> 7-3\nrule: robot 4 ball 13 -> 7-33\n")
    with pytest.raises(KnowledgeBaseError, match=r"b.etr:2:7: E101 homes 33 are not on the 4x4"):
        kb.import_file(bad)
    assert len(kb) == 0


def test_a_conflict_with_a_stored_rule_rolls_the_whole_import_back(kb, tmp_path):
    kb.import_file(write(tmp_path, "a.etr", "rule: robot 4 ball 9 -> [7-3]-8\n"))
    clash = write(tmp_path, "b.etr", "rule: robot 1 ball 16 -> 2-5\nrule: robot 4 ball 9 -> 8-7\n")
    with pytest.raises(KnowledgeBaseError, match="robot 4 ball 9 is already answered"):
        kb.import_file(clash)
    assert len(kb) == 1 and len(kb.sources()) == 1 and kb.query(1, 16) == []


def test_a_file_for_another_field_is_refused(kb, tmp_path):
    other = write(tmp_path, "o.etr", "field 5x3 goal 3\nrule: robot 7 ball 15 -> 8\n")
    with pytest.raises(KnowledgeBaseError, match="written for the field 5x3 goal 3"):
        kb.import_file(other)


def test_a_kb_keeps_the_field_it_was_created_for(tmp_path):
    path = tmp_path / "five.sqlite"
    KnowledgeBase(path, field=Field(5, 3)).close()
    with KnowledgeBase(path) as kb:
        assert (kb.field.width, kb.field.height, kb.field.goals) == (5, 3, (3,))
    with pytest.raises(KnowledgeBaseError, match="written for the field 5x3"):
        KnowledgeBase(path, field=Field())


def test_query_by_condition_lists_the_followed_rule_first(kb):
    kb.import_file(parse_rule_file("row 3: robot 1 ball 12 -> [6-2]-5\n"
                                   "rule: robot 1 ball 12 occupied 6 -> 2-5\n"))
    assert [len(s.condition.occupied) for s in kb.query(1, 12)] == [1, 0]
    assert [s.rule.id for s in kb.query(1, 12, occupied=[2])] == [3]
    assert kb.query(1, 12, occupied=[6])[0].condition.occupied == (6,)
    assert kb.query(2, 12) == []


def test_rules_of_one_file_may_disagree_and_the_engine_follows_the_first(paper_kb):
    # The paper's rows 206 and 208 both answer robot 16, ball 5.
    with KnowledgeBase(paper_kb) as kb:
        assert [s.rule.id for s in kb.query(16, 5)] == [206, 208]
        assert Engine.from_kb(kb).decide(16, 5).rule_id == 206


def test_the_kb_engine_cites_file_and_line(paper_kb):
    with KnowledgeBase(paper_kb) as kb:
        d = Engine.from_kb(kb).decide(1, 12)
    assert d.source == (str(paper_rules_path()), 17) or d.source[1] == 17
    assert d.ref == 3


def test_diff_reports_added_removed_and_changed_conditions(kb, tmp_path):
    kb.import_file(parse_rule_file("rule: robot 1 ball 12 -> [6-2]-5\nrule: robot 4 ball 9 -> 7\n"))
    other = write(tmp_path, "o.etr", "rule: robot 1 ball 12 -> 6-2-5\nrule: robot 1 ball 16 -> 2\n")
    diff = kb.diff(other)
    assert diff.added == (("robot 1 ball 16", "2"),)
    assert diff.removed == (("robot 4 ball 9", "7"),)
    assert diff.changed == (("robot 1 ball 12", "<u>6-2</u>-5", "6-2-5"),)
    assert kb.diff(kb).empty


def test_a_newer_schema_version_is_refused_with_a_clear_message(tmp_path):
    path = tmp_path / "new.sqlite"
    KnowledgeBase(path).close()
    with sqlite3.connect(path) as conn:
        conn.execute("update meta set value = ? where key = 'schema_version'",
                     [str(SCHEMA_VERSION + 1)])
    before = path.read_bytes()
    with pytest.raises(SchemaVersionError) as err:
        KnowledgeBase(path)
    assert f"schema version {SCHEMA_VERSION + 1}" in str(err.value)
    assert "Upgrade etkb" in str(err.value)
    assert path.read_bytes() == before


def test_a_file_that_is_not_sqlite_is_a_knowledge_base_error(tmp_path):
    path = write(tmp_path, "junk.sqlite", "this is not a database" * 100)
    with pytest.raises(KnowledgeBaseError, match="not a knowledge base"):
        KnowledgeBase(path)


def test_another_sqlite_file_is_not_taken_for_a_knowledge_base(tmp_path):
    path = tmp_path / "other.sqlite"
    with sqlite3.connect(path) as conn:
        conn.execute("create table people (name text)")
    with pytest.raises(KnowledgeBaseError, match="not an etkb knowledge base"):
        KnowledgeBase(path)


def test_the_file_is_in_wal_mode(kb):
    assert kb.db.journal_mode == "wal"


def test_a_missing_file_is_not_created_when_create_is_false(tmp_path):
    with pytest.raises(KnowledgeBaseError, match="no such knowledge base"):
        KnowledgeBase(tmp_path / "missing.sqlite", create=False)
    assert not (tmp_path / "missing.sqlite").exists()


def test_learned_rules_keep_their_run_and_values(kb):
    rule = parse_rule("rule: robot 1 ball 16 occupied 6 -> [2-5] count 2x1=2")
    rid = kb.add_rule(rule, algorithm="sarsa-lambda", params={"lambda": 0.9}, seed=3,
                      episodes=2000, q_values=[-5.0])
    stored = kb.get(rid)
    assert stored.rule == rule and stored.q_values == (-5.0,)
    assert (stored.source.kind, stored.source.algorithm, stored.source.seed,
            stored.source.episodes, stored.source.params) == (
        "learned", "sarsa-lambda", 3, 2000, {"lambda": 0.9})
    with pytest.raises(KnowledgeBaseError, match="already stored"):
        kb.add_rule(rule, algorithm="sarsa-lambda")


def test_explain_shows_rule_source_and_values(kb):
    kb.import_file(parse_rule_file("row 3: robot 1 ball 12 -> [6-2]-5\n"))
    kb.add_rule(parse_rule("rule: robot 1 ball 12 occupied 6 -> 2-5"), algorithm="value-iteration",
                params={"gamma": 1.0}, q_values=[-3.0, -4.0])
    why = explain(kb, 1, 12, occupied=[6]).text()
    assert "learned by value-iteration" in why and "learning run: gamma 1\n" in why
    assert "tier 1 (2): -3; tier 2 (5): -4" in why
    assert "also for this robot and ball" in why and "row 3" in why
    assert "not recorded" in explain(kb, 1, 12).text()


def test_a_file_the_linter_finds_an_error_in_imports_nothing(kb, tmp_path):
    # 14 is not a neighbour of the robot's home 1: lint error E201.
    bad = write(tmp_path, "b.etr", "rule: robot 4 ball 9 -> [7-3]-8\nrule: robot 1 ball 16 -> 14\n")
    with pytest.raises(KnowledgeBaseError, match="E201"):
        kb.import_file(bad)
    assert len(kb) == 0
    assert kb.import_file(bad, lint=False).added == 2


def test_a_stored_rule_builds_its_rule_when_asked_and_pickles_without_its_kb(tmp_path):
    import copy
    import pickle

    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        kb.import_file(paper_rules_path())
        stored = kb.rules()
        first = stored[0]
        assert first._rule is None  # read from the tree: no rule built yet
        assert first.text == format_rule(first.rule, "paper") and first._rule is not None
        again = pickle.loads(pickle.dumps(stored[1]))
        assert again == stored[1] and again.text == stored[1].text
        assert copy.copy(stored[2]) == stored[2]
        with pytest.raises(AttributeError):
            first.id = 5


def test_a_rule_already_stored_under_another_head_is_present_not_stored_twice(tmp_path):
    # Row 3 of Table 2 is robot 1 ball 12 -> <u>6-2</u>-5; the same condition and trace
    # with another head (and no count) adds nothing.
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        kb.import_file(paper_rules_path())
        same = write(tmp_path, "same.etr", "rule: robot 1 ball 12 -> <u>6-2</u>-5\n"
                                           "rule: robot 1 ball 12 occupied 2 6 -> 5\n")
        report = kb.import_file(same)
        assert (report.added, report.unchanged) == (1, 1)
        assert [s.text for s in kb.query(1, 12)].count(
            "rule: robot 1 ball 12 -> <u>6-2</u>-5") == 0
        assert len(kb) == 212
        # A learned rule of a stored condition and trace is refused as already stored.
        with pytest.raises(KnowledgeBaseError, match="already stored"):
            kb.add_rule(parse_rule("rule: robot 1 ball 12 -> <u>6-2</u>-5"), algorithm="exact")


def test_the_cli_reports_a_rule_already_stored_as_present(tmp_path):
    from click.testing import CliRunner

    from etkb.cli import cli

    kb_path = str(tmp_path / "kb.sqlite")
    run = CliRunner().invoke
    assert run(cli, ["kb", "init", "--paper", "--kb", kb_path]).exit_code == 0
    rule = write(tmp_path, "r.etr", "rule: robot 1 ball 12 -> <u>6-2</u>-5\n")
    out = run(cli, ["kb", "import", str(rule), "--kb", kb_path])
    assert out.exit_code == 0 and "0 rules added, 1 already present" in out.output
    with KnowledgeBase(kb_path) as kb:
        assert len(kb) == 211

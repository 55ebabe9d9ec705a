"""Schema version 2: stored syntax trees read back without parsing, indexes, the upgrade."""

from __future__ import annotations

import shutil
import sqlite3
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.engine.core import Engine
from etkb.kb.store import SCHEMA_VERSION, KnowledgeBase
from etkb.kb.tree import rule_from_json, rule_json, text_digest
from etkb.lang.paper import paper_rules_path
from etkb.lang.parser import load_rule_file, parse_rule
from etkb.lang.printer import format_rule
from etkb.lang.strategies import rules
from etkb.lang.syntax import Block, Group, Home, Joint, Num, Pass, Sum, Tie

SCHEMA_1 = Path(__file__).parent.parent / "data" / "kb_schema1.sqlite"
"""The paper's 211 rules and one learned rule, written by etkb's schema-1 store."""


@settings(max_examples=300, deadline=None)
@given(rules())
def test_a_rule_tree_reads_back_as_the_same_rule(rule):
    assert rule_from_json(rule_json(rule)) == rule


def _json_tree(rule):
    """The tree as :func:`json.dumps` writes it: what ``rule_json`` writes directly."""
    import json

    def step(s):
        if isinstance(s, Pass):
            return {">": [s.first, s.second]}
        return s.number if isinstance(s, Home) else [s.first, s.second]

    def item(i):
        if isinstance(i, (Home, Joint, Pass)):
            return step(i)
        if isinstance(i, Tie):
            return {"tie": [step(s) for s in i.members]}
        if isinstance(i, Block):
            return {"block": [item(s) for s in i.items]}
        return "Goal"

    def expr(e):
        if isinstance(e, Num):
            return e.value
        if isinstance(e, Group):
            return {"()": expr(e.inner)}
        return {"+": [expr(t) for t in e.terms]} if isinstance(e, Sum) else \
            {"*": [expr(f) for f in e.factors]}

    c = rule.condition
    data = {"c": [c.robot, list(c.balls), list(c.occupied), list(c.free)]
            + ([int(c.contested), list(c.teammates)] if c.teammates else
               [1] if c.contested else []),
            "t": [item(i) for i in rule.trace.items]}
    if rule.id is not None:
        data["id"] = rule.id
    if rule.count is not None:
        data["n"] = [rule.count.total, None if rule.count.expr is None else expr(rule.count.expr)]
    if rule.comment is not None:
        data["#"] = rule.comment
    return json.dumps(data, ensure_ascii=False, separators=(",", ":"))


def _json_tiers(rule):
    import json

    if rule.trace.is_goal:
        return json.dumps(["Goal"])
    return json.dumps([[s.number if isinstance(s, Home) else f"{s.first}>{s.second}"
                        if isinstance(s, Pass) else f"{s.first}<>{s.second}"
                        for s in tier] for tier in rule.trace.ranked()])


@settings(max_examples=300, deadline=None)
@given(rules())
def test_the_trees_and_tiers_written_directly_are_what_json_dumps_writes(rule):
    from etkb.kb.importer import tiers_json

    assert rule_json(rule) == _json_tree(rule)
    assert tiers_json(rule.trace) == _json_tiers(rule)


def test_the_paper_rules_read_back_from_their_trees():
    for rule in load_rule_file(paper_rules_path()).rules:
        assert rule_from_json(rule_json(rule)) == rule


def test_reading_uses_the_stored_tree_and_not_the_parser(tmp_path, monkeypatch):
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        kb.import_file(paper_rules_path())
    import etkb.kb.reads as store

    def refuse(*args, **kwargs):
        raise AssertionError("the stored trees should be read, not the texts parsed")

    monkeypatch.setattr(store, "parse_rule_file", refuse)
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        stored = kb.rules()
        assert [s.rule for s in stored] == list(load_rule_file(paper_rules_path()).rules)
        assert Engine.from_kb(kb).decide(1, 12, [2]).robot_to == 6


def test_a_hand_edited_text_is_the_truth_its_stale_tree_is_not_used(tmp_path):
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        kb.import_file(paper_rules_path())
        first = kb.rules(robot=1)[0]
        rid = first.id
    # The same condition (what its condition rows index), another trace.
    edited = first.text.split(" -> ")[0] + " -> 5-<u>6-2</u>"
    with sqlite3.connect(tmp_path / "kb.sqlite") as db:
        db.execute("update rules set text = ? where id = ?", [edited, rid])
        # A damaged tree whose digest matches its text: the text decides too.
        other = db.execute("select id, text from rules where id = ?", [rid + 1]).fetchone()
        db.execute("update rules set parsed = '{\"c\": 1}', parsed_from = ? where id = ?",
                   [text_digest(other[1]), other[0]])
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        assert kb.get(rid).rule == parse_rule(edited)
        assert format_rule(kb.get(other[0]).rule, "paper") == other[1]


def test_a_schema_1_file_is_upgraded_in_place_and_reads_the_same(tmp_path):
    path = tmp_path / "old.sqlite"
    shutil.copy(SCHEMA_1, path)
    with sqlite3.connect(path) as db:
        assert db.execute("select value from meta where key = 'schema_version'").fetchone() \
            == ("1",)
        before = db.execute("select id, text, source_id, line, q_values from rules "
                            "order by id").fetchall()
    with KnowledgeBase(path) as kb:
        assert kb.schema_version == SCHEMA_VERSION == 4
        stored = kb.rules()
        assert [(s.id, format_rule(s.rule, "paper"), s.source.id, s.line) for s in stored] \
            == [(i, t, src, line) for i, t, src, line, _ in before]
        assert stored[-1].source.kind == "learned" and stored[-1].q_values == (-3.0,)
        assert Engine.from_kb(kb).decide(1, 12, [2, 6]).robot_to == 5  # the learned rule
        report = kb.import_file(paper_rules_path())
        assert (report.added, report.unchanged) == (0, 211)
    with sqlite3.connect(path) as db:
        indexes = {r[1] for r in db.execute("select * from sqlite_master where type = 'index'")}
        assert "idx_conditions_whole" in indexes and "idx_rules_text" not in indexes
        assert db.execute("select count(*) from rules where parsed is null or parsed_from "
                          "is null").fetchone() == (0,)
    with KnowledgeBase(path) as kb:  # opening again changes nothing
        assert kb.schema_version == SCHEMA_VERSION and len(kb) == len(before)


def test_an_import_writes_every_rule_in_one_go_and_refuses_a_clash_whole(tmp_path):
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        kb.import_file(paper_rules_path())
        n = len(kb)
        clash = tmp_path / "clash.etr"
        clash.write_text("rule: robot 1 ball 12 -> 5 count 1\n"
                         "rule: robot 3 ball 9 occupied 2 -> 4 count 1\n", encoding="utf-8")
        try:
            kb.import_file(clash, lint=False)
        except Exception as err:  # noqa: BLE001 - the message is what is checked
            assert "already answered by another trace" in str(err)
        assert len(kb) == n
        fine = tmp_path / "fine.etr"
        fine.write_text("rule: robot 1 ball 12 occupied 2 6 -> 5 count 1\n"
                        "rule: robot 3 ball 9 occupied 2 -> 4 count 1\n", encoding="utf-8")
        assert kb.import_file(fine, lint=False).added == 2
        assert [s.id for s in kb.rules()][-2:] == [n + 1, n + 2]
        assert kb.query(1, 12, [2, 6])[0].rule.trace == parse_rule(
            "rule: robot 1 ball 12 occupied 2 6 -> 5 count 1").trace


@settings(max_examples=20, deadline=None)
@given(st.lists(st.sampled_from(range(200)), min_size=1, max_size=30, unique=True))
def test_importing_any_part_of_the_paper_then_the_rest_gives_the_paper(tmp_path_factory, picks):
    # (Rows 206 and 208, near the end, disagree: the second import would refuse one.)
    from etkb.lang.syntax import RuleFile

    paper = load_rule_file(paper_rules_path())
    first = RuleFile(tuple(paper.rules[i] for i in sorted(picks)))
    with KnowledgeBase(tmp_path_factory.mktemp("kb") / "kb.sqlite") as kb:
        assert kb.import_file(first, lint=False).added == len(picks)
        report = kb.import_file(paper, lint=False)
        assert (report.added, report.unchanged) == (211 - len(picks), len(picks))
        assert sorted(format_rule(s.rule, "paper") for s in kb.rules()) == \
            sorted(format_rule(r, "paper") for r in paper.rules)


_ROW = ("select row, robot, balls, occupied, free, specificity, trace, tiers, count, count_text, "
        "comment, text, line, q_values, parsed, parsed_from from rules order by id")


def _loose(line: str, k: int) -> str:
    """A rule line written otherwise than etkb prints it (every third line): plain style
    or extra blanks, which the grammar reads and the canonical scanner leaves to it."""
    if k % 3 == 1:
        return line.replace("<u>", "[").replace("</u>", "]").replace("×", "x")
    if k % 3 == 2:
        return line.replace(" -> ", "  ->  ", 1) + "   "
    return line


def test_a_file_import_stores_what_the_same_rules_given_as_a_tree_store(tmp_path):
    """Importing a file (canonical lines stored as they are, each trace's JSON worked out
    once) writes the same rows as importing its parsed rules (every rule printed and
    serialised on its own)."""
    from etkb.engine.synthetic import occupancy_rules
    from etkb.field import Field

    f = Field()
    rules_ = occupancy_rules(f, 3000, seed=3)
    lines = ["field 4x4 goal 2 3", "# generated", ""]
    lines += [_loose(format_rule(r), k) for k, r in enumerate(rules_)]
    paper = paper_rules_path().read_text(encoding="utf-8").splitlines()
    for name, text in (("synthetic", "\n".join(lines) + "\n"),
                       ("paper", "\n".join(paper) + "\n"),
                       ("crlf", "\r\n".join(paper[:40]) + "\r\n")):
        path = tmp_path / f"{name}.etr"
        path.write_bytes(text.encode("utf-8"))
        with KnowledgeBase(tmp_path / f"{name}-file.sqlite") as a, \
                KnowledgeBase(tmp_path / f"{name}-tree.sqlite") as b:
            a.import_file(path, lint=False)
            b.import_file(load_rule_file(path), lint=False)
            rows_a = a.db.execute(_ROW).fetchall()
            assert rows_a == b.db.execute(_ROW).fetchall()
            assert len(rows_a) == len(load_rule_file(path).rules)
            for row in rows_a:
                assert row[11] == format_rule(parse_rule(row[11]))  # stored canonical

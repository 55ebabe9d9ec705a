"""Passing in the trace language: the pass step ``a>b`` and the condition's ``teammates``,
in the grammar, the canonical reader, the printer and the linter."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.errors import RuleSyntaxError
from etkb.lang.canonical import scan_rule
from etkb.lang.fixes import apply_edit, fix_edit
from etkb.lang.lint import lint_text
from etkb.lang.parser import parse_rule, parse_rule_file, parse_trace
from etkb.lang.printer import canonical_text, format_rule, format_trace
from etkb.lang.strategies import passes, rules, traces
from etkb.lang.syntax import Home, Pass, Tie
from etkb.lang.transform import mirror_rule

CLEAN = "rule: robot 7 ball 7 teammates 9 -> 7>9-2-3-4-6-8-10-11-12\n"


def found(text: str) -> list[tuple[int, int, str]]:
    return [(d.line, d.column, d.code) for d in lint_text(text, path="p.etr")]


def test_a_pass_is_a_step_and_teammates_are_part_of_the_condition():
    r = parse_rule("rule:  robot 7 ball 7 teammates 9  14 occupied 10 -> 7>9 -<u>2-7>14</u>-3")
    assert r.condition.teammates == (9, 14) and r.condition.occupied == (10,)
    assert r.trace.items[0] == Pass(7, 9)
    assert r.trace.items[1] == Tie((Home(2), Pass(7, 14)))
    assert r.trace.passes() == (Pass(7, 9), Pass(7, 14))
    assert r.condition.precedence == (2, 0, 1)
    assert format_rule(r) == ("rule: robot 7 ball 7 teammates 9 14 occupied 10 -> "
                              "7>9-<u>2-7>14</u>-3")


def test_teammates_stand_after_contested_and_before_the_occupancy():
    assert parse_rule("rule: robot 7 ball 7 contested teammates 9 -> 7>9").condition.contested
    for bad in ("rule: robot 7 ball 7 teammates 9 contested -> 7>9\n",
                "rule: robot 7 ball 7 occupied 10 teammates 9 -> 7>9\n",
                "rule: robot 7 ball 7 teammates -> 7>9\n",
                "rule: robot 7 ball 7 -> 7>>9\n", "rule: robot 7 ball 7 -> 7>\n"):
        with pytest.raises(RuleSyntaxError) as err:
            parse_rule_file(bad)
        assert err.value.code == "E001" and err.value.line == 1


def test_the_canonical_reader_gives_the_grammars_tree_with_its_spans():
    text = "rule: robot 6 ball 7 contested teammates 9 14 -> 7>9-(7>14-<u>2-3</u>)-8 count 2"
    fast, slow = scan_rule(text, 4), parse_rule_file("\n\n\n" + text).rules[0]
    assert fast == slow
    assert [s.span for s in fast.trace.steps()] == [s.span for s in slow.trace.steps()]
    assert fast.condition.span == slow.condition.span


@settings(max_examples=300, deadline=None)
@given(rules())
def test_print_then_parse_is_the_identity_with_passes_and_teammates(rule):
    for style in ("paper", "plain"):
        text = format_rule(rule, style)
        assert parse_rule(text) == rule
        assert format_rule(parse_rule(text), style) == text
    assert scan_rule(format_rule(rule)) in (None, rule)


@settings(max_examples=200, deadline=None)
@given(st.lists(passes(99), min_size=1, max_size=4), traces(99))
def test_canonical_traces_with_passes_read_the_same_without_the_grammar(ps, tail):
    text = "-".join(f"{p.first}>{p.second}" for p in ps)
    if not tail.is_goal:
        text += "-" + format_trace(tail)
    rule_text = f"rule: robot 1 ball 1 teammates 2 -> {text}"
    assert scan_rule(rule_text) == parse_rule(rule_text)
    assert format_trace(parse_trace(text)) == text


def test_fmt_writes_a_pass_canonically():
    text = "rule: robot 7  ball 7 teammates  9 -> 7 > 9-2\n"
    assert canonical_text(parse_rule_file(text)) == "rule: robot 7 ball 7 teammates 9 -> 7>9-2\n"


def test_mirroring_maps_the_pass_and_the_teammates():
    r = mirror_rule(parse_rule("rule: robot 7 ball 7 teammates 9 -> 7>9-2"))
    assert format_rule(r) == "rule: robot 6 ball 6 teammates 12 -> 6>12-3"


def test_a_clean_pass_rule_lints_clean():
    assert found(CLEAN) == []
    assert found("rule: robot 6 ball 7 teammates 9 -> 7>9-2-3-4-8-10-11-12-6<>7\n") == []


def test_a_pass_to_a_home_with_no_teammate_is_E208_at_the_step():
    text = "rule: robot 7 ball 7 teammates 9 -> 7>14-2-3-4-6-8-10-11-12\n"
    assert found(text) == [(1, 37, "E208")]
    (d,) = lint_text(text)
    assert "home 14" in d.message and d.fix == "teammates 9 14"
    assert found("rule: robot 7 ball 7 -> 7>9-2-3-4-6-8-10-11-12\n") == [(1, 25, "E208")]


def test_a_pass_from_a_home_the_robot_does_not_hold_the_ball_in_is_E209():
    # The ball is in 7, next to the robot in 6: the pass must start from 7.
    text = "rule: robot 6 ball 7 teammates 9 -> 6>9-2-3-4-8-10-11-12-6<>7\n"
    assert found(text) == [(1, 37, "E209")]
    (d,) = lint_text(text)
    assert d.fix == "7>9" and "ball is in home 7" in d.message
    # The ball apart from the robot: nothing to pass.
    assert ("E209" in [c for _, _, c in
                       found("rule: robot 1 ball 12 teammates 9 -> 12>9-2-5-6\n")])


def test_a_teammate_on_the_robots_or_the_balls_home_is_E501_and_fixed():
    text = "rule: robot 6 ball 7 teammates 7 9 -> 7>9-2-3-4-8-10-11-12-6<>7\n"
    diags = lint_text(text)
    assert [(d.line, d.column, d.code) for d in diags] == [(1, 7, "E501")]
    edit = fix_edit(diags[0], text)
    assert edit is not None
    assert apply_edit(text, edit) == text.replace("teammates 7 9", "teammates 9")


def test_a_teammate_on_a_free_home_is_E502():
    text = "rule: robot 7 ball 7 teammates 9 free 9 -> 7>9-2-3-4-6-8-10-11-12\n"
    assert "E502" in [c for _, _, c in found(text)]


def test_rules_for_different_teammates_clash_only_at_equal_precedence():
    base = "rule: robot 7 ball 7 -> 2-3-4-6-8-10-11-12\n"
    assert found(base + CLEAN) == []  # a rule naming a teammate beats one naming none
    other = "rule: robot 7 ball 7 teammates 10 -> 7>10-2-3-4-6-8-11-12\n"
    # Both hold where teammates stand on 9 and 10: the first decides, a warning ...
    assert [c for _, _, c in found(CLEAN + other)] == ["W407"]
    # ... unless a rule naming both decides there.
    both = "rule: robot 7 ball 7 teammates 9 10 -> 7>10-2-3-4-6-8-11-12\n"
    assert found(CLEAN + other + both) == []
    # Equal teammates, different traces: an error, as without teammates.
    again = "rule: robot 7 ball 7 teammates 9 -> 2-3-4-6-8-10-11-12-7>9\n"
    assert [c for _, _, c in found(CLEAN + again)] == ["E402"]

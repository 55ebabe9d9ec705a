"""The contested ball and the robot on the ball's home in the grammar, printer and linter."""

from __future__ import annotations

import pytest
from hypothesis import given, settings

from etkb.errors import RuleSyntaxError
from etkb.lang.lint import lint_text
from etkb.lang.parser import parse_rule, parse_rule_file
from etkb.lang.printer import canonical_text, format_rule
from etkb.lang.strategies import rules
from etkb.lang.transform import mirror_rule


def codes(text: str) -> list[str]:
    return [d.code for d in lint_text(text)]


def test_contested_parses_into_the_condition_and_prints_canonically():
    r = parse_rule("rule:  robot 14 ball 7   contested occupied 10 -> 9-11")
    c = r.condition
    assert (c.contested, c.occupied, c.specificity, c.precedence) == (True, (10,), 1, (0, 1, 1))
    assert format_rule(r) == "rule: robot 14 ball 7 contested occupied 10 -> 9-11"
    assert not parse_rule("rule: robot 14 ball 7 -> 9").condition.contested


def test_contested_stands_before_the_occupancy():
    with pytest.raises(RuleSyntaxError) as err:
        parse_rule_file("rule: robot 14 ball 7 occupied 10 contested -> 9\n")
    assert err.value.code == "E001" and err.value.column == 35


def test_fmt_keeps_the_word():
    text = "rule: robot 14  ball 7 contested   -> 9-10\n"
    assert canonical_text(parse_rule_file(text)) == "rule: robot 14 ball 7 contested -> 9-10\n"


@settings(max_examples=200, deadline=None)
@given(rules())
def test_print_then_parse_is_the_identity_with_contested_rules(rule):
    for style in ("paper", "plain"):
        assert parse_rule(format_rule(rule, style)) == rule


def test_mirroring_keeps_the_contested_ball():
    r = mirror_rule(parse_rule("rule: robot 14 ball 7 contested -> 9-10"))
    assert r.condition.contested and format_rule(r).startswith("rule: robot 15 ball 6 contested")


def test_the_robot_on_the_balls_home_is_a_rule_not_an_error():
    assert codes("rule: robot 7 ball 7 -> [2-3]-([4-6-8]-[10-11-12])\n") == []
    assert codes("rule: robot 3 ball 3 -> Goal\n") == []
    assert "E205" in codes("rule: robot 7 ball 7 -> Goal\n")
    assert "W206" in codes("rule: robot 3 ball 3 -> 2-4-6-7-8\n")
    assert "E201" in codes("rule: robot 7 ball 7 -> 7-2-3-4-6-8-10-11-12\n")
    assert "E204" in codes("rule: robot 7 ball 7 -> 7<>7-2-3-4-6-8-10-11-12\n")
    assert "W202" in codes("rule: robot 7 ball 7 -> 2-3\n")


def test_e102_is_the_robots_home_among_several_ball_homes():
    found = lint_text("row 1: robot 6 ball 6-7 -> 2\n")
    (d,) = [d for d in found if d.code == "E102"]
    assert "among the ball homes 6-7" in d.message and d.fix == "remove 6 from the ball homes"


def test_w405_a_contested_rule_without_the_uncontested_one():
    assert codes("rule: robot 14 ball 7 contested -> 9-10-11-13-15\n") == ["W405"]
    both = ("rule: robot 14 ball 7 -> 10-9-11-13-15\n"
            "rule: robot 14 ball 7 contested -> 9-10-11-13-15\n")
    assert codes(both) == []
    # A whole file of contested rules meant to go beside a base says so.
    from etkb.lang.selection import lint_selected

    quiet = "# etkb: noqa: W405\nrule: robot 14 ball 7 contested -> 9-10-11-13-15\n"
    assert lint_selected(quiet.encode(), "x.etr") == []


def test_w406_contested_where_the_robot_scores_anyway():
    text = "rule: robot 2 ball 3 -> Goal\nrule: robot 2 ball 3 contested -> Goal\n"
    (d,) = lint_text(text)
    assert d.code == "W406" and d.line == 2


def test_contested_and_uncontested_rules_never_clash_but_two_contested_ones_do():
    plain_and_contested = ("rule: robot 14 ball 7 occupied 10 -> 11-9-13-15\n"
                           "rule: robot 14 ball 7 contested -> 9-10-11-13-15\n")
    assert "E402" not in codes(plain_and_contested)
    two = ("rule: robot 14 ball 7 -> 10-9-11-13-15\n"
           "rule: robot 14 ball 7 contested occupied 10 -> 11-9-13-15\n"
           "rule: robot 14 ball 7 contested occupied 9 -> 10-11-13-15\n")
    assert codes(two).count("E402") == 1
    dup = ("rule: robot 14 ball 7 -> 10-9-11-13-15\n"
           "rule: robot 14 ball 7 contested -> 9-10-11-13-15\n" * 2)
    assert "W401" in codes(dup)


def test_coverage_asks_for_uncontested_rules():
    text = "field 2x2 goal 1\nrule: robot 1 ball 2 contested -> Goal\n"
    assert any(d.code == "W601" and "robot 1 ball 2" in d.message
               for d in lint_text(text, coverage=True))

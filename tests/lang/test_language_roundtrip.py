"""``parse(print(ast)) == ast`` for every AST, in both styles."""

import pytest
from hypothesis import given, settings

from etkb.lang import strategies as s
from etkb.lang.parser import parse_rule, parse_rule_file, parse_trace
from etkb.lang.printer import STYLES, format_rule, format_rule_file, format_trace
from etkb.lang.syntax import Block, Joint, Tie

EXAMPLES = settings(max_examples=150, deadline=None)


@pytest.mark.parametrize("style", STYLES)
@EXAMPLES
@given(trace=s.traces())
def test_every_trace_survives_print_then_parse(style, trace):
    assert parse_trace(format_trace(trace, style)) == trace


@pytest.mark.parametrize("style", STYLES)
@EXAMPLES
@given(rule=s.rules())
def test_every_rule_survives_print_then_parse(style, rule):
    assert parse_rule(format_rule(rule, style)) == rule


@pytest.mark.parametrize("style", STYLES)
@EXAMPLES
@given(rule_file=s.rule_files())
def test_every_rule_file_survives_print_then_parse(style, rule_file):
    assert parse_rule_file(format_rule_file(rule_file, style)) == rule_file


@EXAMPLES
@given(trace=s.traces())
def test_printing_is_stable_under_reparsing(trace):
    once = format_trace(trace, "paper")
    assert format_trace(parse_trace(once), "paper") == once


def test_the_two_tie_notations_parse_to_one_tree():
    assert parse_trace("<u>6-2</u>-5") == parse_trace("[6-2]-5") == parse_trace(" [ 6 - 2 ] -5 ")


def test_joints_parse_inside_blocks_and_ties():
    trace = parse_trace("2-3-(7-5-1<>6-[10-11]-9)")
    block = trace.items[2]
    assert isinstance(block, Block)
    assert block.items[2] == Joint(1, 6) and isinstance(block.items[3], Tie)
    assert parse_trace("[2<>6-3]").items[0] == Tie((Joint(2, 6), parse_trace("3").items[0]))


@pytest.mark.parametrize("times", ["×", "x", "*"])
def test_every_times_sign_means_the_same_product(times):
    rule = parse_rule(f"rule: robot 1 ball 9 -> [6-5]-2 count (1+1){times}(2{times}1)=4")
    assert rule == parse_rule("rule: robot 1 ball 9 -> [6-5]-2 count (1+1)×(2×1)=4")
    assert rule.count.value == 4

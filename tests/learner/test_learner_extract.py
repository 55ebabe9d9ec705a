"""learner.algorithm.extract and .compress: ties, the paper's conventions, the round trip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from etkb.lang.lint import lint_text
from etkb.lang.parser import parse_rule_file
from etkb.lang.printer import format_rule_file, format_trace
from etkb.learner.algorithm.compress import compress, expand, learned_traces, rule_file, totals
from etkb.learner.algorithm.extract import extract_trace, rank, trace_from_tiers
from etkb.learner.algorithm.mdp import HalfFieldMDP
from etkb.learner.synthesis.solve import solve
from tests.support import ROOT


@pytest.fixture(scope="module")
def exact():
    mdp = HalfFieldMDP()
    q = np.asarray(solve(mdp))
    return mdp, q, learned_traces(mdp, q)


def test_equal_values_form_one_tie_and_the_order_inside_is_nearest_the_ball(exact):
    mdp, _, _ = exact
    tiers = rank(mdp, {2: -3.0, 5: -4.0, 6: -3.0}, 1, 12)
    assert [t.targets for t in tiers] == [(6, 2), (5,)]
    assert [t.value for t in tiers] == [-3.0, -4.0]


def test_ties_are_decided_with_a_documented_tolerance_not_raw_floats(exact):
    mdp, _, _ = exact
    near = rank(mdp, {2: -3.0, 5: -4.0, 6: -3.0 + 1e-12}, 1, 12)
    assert len(near) == 2
    apart = rank(mdp, {2: -3.0, 5: -4.0, 6: -2.9}, 1, 12, tol=1e-9)
    assert len(apart) == 3
    assert len(rank(mdp, {2: -math.inf, 5: -math.inf}, 1, 12)) == 1


def test_apart_trace_prints_ties_in_rank_order(exact):
    mdp, q, _ = exact
    trace, _ = extract_trace(mdp, q, 1, 12)
    assert format_trace(trace) == "<u>6-2</u>-5"


def test_next_to_the_ball_best_tier_comes_before_a_descending_block(exact):
    mdp, q, _ = exact
    trace, tiers = extract_trace(mdp, q, 5, 10)
    assert format_trace(trace, "plain") == "[6-7-5<>10]-([11-9]-[14-15-13])"
    assert [t.value for t in tiers] == [-1.0, -2.0, -3.0]


def test_a_single_best_home_next_to_the_ball_is_printed_alone(exact):
    mdp, q, _ = exact
    trace, _ = extract_trace(mdp, q, 4, 8)
    assert format_trace(trace, "plain") == "3-([4<>8-7]-[11-12])"


def test_a_terminal_condition_is_goal(exact):
    mdp, q, _ = exact
    assert extract_trace(mdp, q, 6, 3)[0].is_goal
    assert trace_from_tiers((), 6, 3, True, terminal=True).is_goal


def test_greedy_rollout_returns_give_the_same_traces_as_exact_values(exact):
    mdp, q, traces = exact
    assert learned_traces(mdp, q, exact=False) == traces


def test_compress_merges_ball_homes_with_identical_traces(exact):
    _, _, traces = exact
    rules = compress(traces)
    row = next(r for r in rules if r.condition.robot == 1 and 3 in r.condition.balls)
    assert row.condition.balls == (3, 4)
    assert row.count is not None and row.count.total == 4  # (1+1)×(2×1)
    t = totals(rules)
    assert t["conditions"] == 240 and t["rows"] < 240


def test_compress_print_parse_expand_gives_the_same_traces(exact):
    mdp, _, traces = exact
    for style in ("paper", "plain"):
        text = format_rule_file(rule_file(compress(traces), mdp.field, ("header",)), style)
        assert expand(parse_rule_file(text)) == traces


def test_expand_refuses_a_condition_named_twice(exact):
    _, _, traces = exact
    rules = compress(traces)
    with pytest.raises(ValueError, match="each condition once"):
        expand(rules + rules[:1])


def test_the_committed_learned_rules_are_current_and_lint_clean(exact):
    mdp, _, traces = exact
    path = ROOT / "rules" / "learned" / "4x4.etr"
    text = path.read_text(encoding="utf-8")
    assert expand(parse_rule_file(text)) == traces
    assert lint_text(text, str(path), coverage=True) == []


@pytest.mark.parametrize("size", ["8x6", "8x8", "10x7"])
def test_the_committed_rules_of_finer_fields_are_current_and_lint_clean(size, tmp_path, runner):
    """rules/learned/WxH.etr is what `etkb learn rules --field WxH` writes, lint-clean."""
    import json

    from etkb.cli import cli
    from etkb.field import Field
    from etkb.lang.parser import load_rule_file
    from etkb.match.play import rule_file_field

    path = ROOT / "rules" / "learned" / f"{size}.etr"
    out = tmp_path / f"{size}.etr"
    got = runner.invoke(cli, ["learn", "rules", "--field", size, "--out", str(out), "--json"])
    assert got.exit_code == 0, got.output
    assert json.loads(got.output)["lint"] == []
    assert out.read_bytes() == path.read_bytes()
    w, h = map(int, size.split("x"))
    assert rule_file_field(load_rule_file(path)) == Field(w, h)


def _conditions():
    from hypothesis import strategies as st

    pairs = st.tuples(st.integers(1, 16), st.integers(1, 16)).filter(lambda p: p[0] != p[1])
    return pairs


def test_compress_round_trips_any_assignment_of_traces():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from etkb.lang.strategies import traces

    @settings(max_examples=60, deadline=None)
    @given(st.dictionaries(_conditions(), st.sampled_from(range(4)), min_size=1, max_size=30),
           st.lists(traces(16), min_size=4, max_size=4))
    def check(assignment, pool):
        mapping = {k: pool[i] for k, i in assignment.items()}
        rules = compress(mapping)
        text = format_rule_file(rule_file(rules, HalfFieldMDP().field))
        assert expand(parse_rule_file(text)) == mapping
        assert sum(len(r.condition.balls) for r in rules) == len(mapping)

    check()


def test_paper_notation_prints_dribbling_rows_without_ties_like_row_6(exact):
    from etkb.learner.algorithm.extract import paper_notation

    mdp, q, _ = exact
    trace, _ = extract_trace(mdp, q, 1, 6)
    assert format_trace(paper_notation(trace)) == "2-3-(1<>6-7-5-10-11-9)"
    apart, _ = extract_trace(mdp, q, 1, 12)
    assert paper_notation(apart) == apart

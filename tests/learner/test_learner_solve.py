"""etkb.learner.synthesis.solve.learn_rule: the trace learned on a knowledge-base miss."""

from __future__ import annotations

import dataclasses

import pytest

from etkb.field import DEFAULT_FIELD, Field
from etkb.lang.printer import format_trace
from etkb.lang.syntax import Trace
from etkb.learner.algorithm.mdp import Rewards
from etkb.learner.synthesis.solve import LearnedRule, learn_rule


def test_learn_rule_ranks_the_papers_row_3_with_exact_tie_values():
    rule = learn_rule(DEFAULT_FIELD, robot=1, ball=12)
    assert isinstance(rule, LearnedRule)
    assert format_trace(rule.trace) == "<u>6-2</u>-5"
    assert rule.tier_values == (-3.0, -4.0)
    assert rule.reaches_goal
    assert rule.rollout[0] == (1, 12)
    assert rule.rollout[-1][1] in DEFAULT_FIELD.goals
    assert rule.algorithm == "value-iteration"
    assert rule.params["gamma"] == 1.0
    assert rule.params["metric"] == "euclidean"


def test_learn_rule_leaves_occupied_candidates_out_and_routes_around_them():
    rule = learn_rule(DEFAULT_FIELD, 1, 12, frozenset({2, 6}))
    assert format_trace(rule.trace) == "5"
    assert rule.tier_values == (-4.0,)
    assert rule.reaches_goal
    assert all(r not in {2, 6} and b not in {2, 6} for r, b in rule.rollout)


def test_learn_rule_next_to_the_ball_prints_best_tier_then_descending_block():
    rule = learn_rule(DEFAULT_FIELD, 10, 11)
    assert format_trace(rule.trace, "plain") == "[6-7-8]-([10<>11-12]-[14-15-16])"
    assert rule.tier_values == (-1.0, -2.0, -3.0)


def test_learn_rule_on_a_goal_condition_is_goal():
    rule = learn_rule(DEFAULT_FIELD, 2, 3)
    assert rule.trace.is_goal
    assert rule.reaches_goal and rule.rollout == ((2, 3),)


def test_learn_rule_reports_a_blocked_goal_as_not_reaching_it():
    rule = learn_rule(DEFAULT_FIELD, 9, 5, frozenset({2, 3}))
    assert not rule.reaches_goal


def test_learn_rule_with_no_free_move_gives_an_empty_trace():
    rule = learn_rule(DEFAULT_FIELD, 1, 12, frozenset({2, 5, 6}))
    assert rule.trace == Trace(()) and not rule.reaches_goal


def test_learn_rule_is_frozen_and_takes_rewards():
    rule = learn_rule(Field(5, 4), 1, 20, rewards=Rewards(away=-10.0))
    with pytest.raises(dataclasses.FrozenInstanceError):
        rule.reaches_goal = False  # type: ignore[misc]
    assert rule.params["rewards"]["away"] == -10.0  # type: ignore[index]
    assert rule.reaches_goal


@pytest.mark.parametrize("kwargs, message", [
    ({"robot": 0, "ball": 3}, "robot must be a home 1..16 of the field, actual value: 0"),
    ({"robot": 3, "ball": 3}, "robot and ball must be on different homes"),
    ({"robot": 1, "ball": 3, "occupied": frozenset({1})}, "robot must be on a free home"),
    ({"robot": 1, "ball": 3, "occupied": frozenset({17})}, "occupied must be a home 1..16"),
])
def test_learn_rule_rejects_bad_input_naming_the_argument(kwargs, message):
    with pytest.raises(ValueError, match=message):
        learn_rule(DEFAULT_FIELD, **kwargs)

"""etkb.learner.algorithm.values: exact Q* against hand-computed values, and percent_optimal."""

from __future__ import annotations

import numpy as np
import pytest

from etkb.learner.algorithm.mdp import HalfFieldMDP
from etkb.learner.algorithm.values import percent_optimal, value_iteration


@pytest.fixture(scope="module")
def setup():
    mdp = HalfFieldMDP()
    return mdp, value_iteration(mdp)


def q(setup, robot, ball, target):
    mdp, qs = setup
    mover = ball if mdp.adjacent(robot, ball) else robot
    return qs[mdp.index(robot, ball), mdp.action_to(mover, target)]


def test_one_push_into_the_goal_is_worth_the_goal_reward(setup):
    assert q(setup, 2, 6, 2) == 0.0  # the joint swap 2<>6 scores
    assert q(setup, 4, 8, 3) == 0.0


def test_two_moves_from_the_goal_cost_one_step(setup):
    # Robot 10, ball 11: push to 7 (-1), then 7 -> 3 scores (0).
    assert q(setup, 10, 11, 7) == -1.0


def test_row_3_values_by_hand(setup):
    # Robot 1, ball 12: via 6 or 2 the robot reaches 7 next to the ball, pushes 12 -> 8
    # and 8 -> 3: three steps of -1 and a goal; via 5 one step more.
    assert q(setup, 1, 12, 6) == -3.0
    assert q(setup, 1, 12, 2) == -3.0
    assert q(setup, 1, 12, 5) == -4.0


def test_moving_away_first_costs_100_plus_the_rest(setup):
    # Robot 6, ball 16, to 1: -100, then 1 -> 6 -> 11, push 16 -> 12 -> 8 -> 3.
    assert q(setup, 6, 16, 1) == -104.0


def test_values_are_whole_numbers_undiscounted(setup):
    _, qs = setup
    finite = qs[np.isfinite(qs)]
    assert np.array_equal(finite, np.round(finite))


def test_discounted_values_follow_the_discount():
    mdp = HalfFieldMDP()
    qs = value_iteration(mdp, 0.5)
    s = mdp.index(10, 11)
    assert qs[s, mdp.action_to(11, 7)] == pytest.approx(-1.0)
    assert qs[s, mdp.action_to(11, 12)] == pytest.approx(-1.0 - 0.5)


def test_dead_ends_are_minus_infinity():
    mdp = HalfFieldMDP(occupied=frozenset({2, 3}))
    qs = value_iteration(mdp)
    assert np.all(np.isneginf(qs[mdp.index(9, 5)]))


def test_percent_optimal_is_100_for_q_star_and_drops_for_a_bad_table(setup):
    mdp, qs = setup
    assert percent_optimal(qs, qs, mdp.tables) == 100.0
    bad = qs.copy()
    s = mdp.index(1, 12)
    bad[s, mdp.action_to(1, 5)] = 10.0
    expected = 100.0 * (mdp.tables.starts.size - 1) / mdp.tables.starts.size
    assert percent_optimal(bad, qs, mdp.tables) == pytest.approx(expected)


def test_gamma_must_be_in_range():
    with pytest.raises(ValueError, match="gamma must be a number in"):
        value_iteration(HalfFieldMDP(), 0.0)


def test_compiled_scorer_agrees_with_numpy(setup):
    from etkb.learner.algorithm.values import Scorer

    mdp, qs = setup
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = np.round(rng.normal(-3, 2, size=qs.shape))  # whole numbers: plenty of ties
        assert Scorer(qs, mdp.tables)(q) == Scorer(qs, mdp.tables, compiled=True)(q)

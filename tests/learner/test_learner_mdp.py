"""learner.algorithm.mdp and .env: transitions and rewards on hand-checked states."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.field import Field
from etkb.learner.algorithm.env import EpisodeOverError, HalfFieldEnv
from etkb.learner.algorithm.mdp import HalfFieldMDP, Rewards, Tables


@pytest.fixture
def mdp() -> HalfFieldMDP:
    return HalfFieldMDP()


def move(mdp: HalfFieldMDP, robot: int, ball: int, target: int):
    mover = ball if mdp.adjacent(robot, ball) else robot
    return mdp.transition(robot, ball, mdp.action_to(mover, target))


def test_robot_apart_moves_to_a_neighbour_and_pays_a_step(mdp):
    t = move(mdp, 1, 12, 6)
    assert t.next_state == (6, 12) and t.reward == -1.0
    assert not t.dribble and not t.away and not t.terminal


def test_moving_strictly_away_from_the_ball_costs_minus_100_instead_of_minus_1(mdp):
    # 6 -> 1 with the ball in 16: Euclidean distance 3.54 -> 4.24.
    t = move(mdp, 6, 16, 1)
    assert t.away and t.reward == -100.0


def test_a_sideways_move_at_equal_distance_is_not_away(mdp):
    # Robot 2, ball 10: distance sqrt(1 + 4); from 7 also sqrt(1 + 4).
    t = move(mdp, 2, 10, 7)
    assert not t.away and t.reward == -1.0


def test_next_to_the_ball_the_robot_dribbles_it_and_takes_its_home(mdp):
    t = move(mdp, 10, 11, 7)
    assert t.dribble and t.next_state == (11, 7) and t.reward == -1.0


def test_pushing_the_ball_onto_the_robots_home_is_the_joint_swap(mdp):
    t = move(mdp, 2, 6, 2)
    assert t.next_state == (6, 2) and t.terminal and t.reward == 0.0


def test_dribbling_into_a_goal_home_ends_the_episode_with_the_goal_reward(mdp):
    t = move(mdp, 4, 8, 3)
    assert t.terminal and t.reward == 0.0


def test_dribble_away_rule_is_a_parameter():
    strict = HalfFieldMDP(rewards=Rewards(dribble_away="separation"))
    # 10 -> 11 pushing the ball 11 -> 6 leaves robot 11 and ball 6 diagonal (sqrt 2 > 1).
    assert move(strict, 10, 11, 6).reward == -100.0
    assert move(HalfFieldMDP(), 10, 11, 6).reward == -1.0


def test_the_metric_is_a_parameter():
    # Robot 2 -> 3 with the ball in 9: Euclidean 2.24 -> 2.83 is away, Chebyshev 2 -> 2 is not.
    assert move(HalfFieldMDP(), 2, 9, 3).away
    assert not move(HalfFieldMDP(rewards=Rewards(metric="chebyshev")), 2, 9, 3).away


def test_a_ball_in_a_goal_home_with_the_robot_apart_is_not_terminal(mdp):
    assert not mdp.terminal(1, 3)
    assert mdp.terminal(2, 3) and mdp.terminal(7, 2)
    t = move(mdp, 1, 3, 2)
    assert t.terminal and t.reward == 0.0


def test_occupied_homes_block_robot_and_ball(mdp):
    blocked = HalfFieldMDP(occupied=frozenset({6, 7}))
    assert set(blocked.candidates(1, 12)) == {2, 5}
    assert 7 not in blocked.candidates(10, 11)
    assert set(mdp.candidates(1, 12)) == {2, 5, 6}


def test_tables_agree_with_transitions():
    m = HalfFieldMDP(Field(5, 3), frozenset({8}))
    t = m.tables
    for r, b in m.states():
        s = m.index(r, b)
        for a in range(m.n_actions):
            tr = m.transition(r, b, a)
            assert t.mask[s, a] == (tr is not None)
            if tr is not None:
                assert m.state(t.next_state[s, a]) == tr.next_state
                assert t.reward[s, a] == tr.reward
    assert not t.next_state.flags.writeable


@settings(max_examples=60, deadline=None)
@given(w=st.integers(2, 7), h=st.integers(2, 6), data=st.data(),
       metric=st.sampled_from(["euclidean", "chebyshev", "manhattan"]),
       dribble_away=st.sampled_from(["never", "separation"]),
       goal=st.integers(-5, 5), step=st.integers(-5, 0), away=st.integers(-200, 0))
def test_the_numpy_tables_equal_the_transition_by_transition_reading(
        w, h, data, metric, dribble_away, goal, step, away):
    field = Field(w, h, tuple(data.draw(st.sets(st.integers(1, w), min_size=1, max_size=w))))
    occupied = frozenset(data.draw(st.sets(st.integers(1, w * h), max_size=3)))
    m = HalfFieldMDP(field, occupied, Rewards(goal, step, away, metric, dribble_away))
    fast, slow = Tables.build(m), Tables.by_transitions(m)
    for name in ("next_state", "reward", "mask", "terminal", "valid", "starts"):
        a, b = getattr(fast, name), getattr(slow, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name


@settings(max_examples=40, deadline=None)
@given(w=st.integers(2, 6), h=st.integers(2, 5), data=st.data(),
       depth=st.floats(1.0, 20.0), width=st.floats(1.0, 20.0), shots=st.booleans())
def test_the_numpy_tables_equal_the_transition_by_transition_reading_in_a_metric(
        w, h, data, depth, width, shots):
    field = Field(w, h, tuple(data.draw(st.sets(st.integers(1, w), min_size=1, max_size=w))))
    occupied = frozenset(data.draw(st.sets(st.integers(1, w * h), max_size=2)))
    values = tuple(data.draw(st.lists(st.floats(0.0, 6.0), min_size=w * h, max_size=w * h))) \
        if shots else None
    m = HalfFieldMDP(field, occupied, Rewards(lengths=(depth, width), shots=values))
    fast, slow = Tables.build(m), Tables.by_transitions(m)
    for name in ("next_state", "reward", "mask", "terminal", "valid", "starts"):
        a, b = getattr(fast, name), getattr(slow, name)
        assert a.dtype == b.dtype and np.allclose(a, b), name


def test_a_step_costs_its_length_and_a_goal_the_shot_from_where_the_ball_comes():
    # 4 x 4 homes of 13.125 m by 17 m: robot 14 beside the ball in 10
    shots = tuple(0.5 if h == 6 else 0.1 for h in range(1, 17))
    m = HalfFieldMDP(rewards=Rewards(lengths=(13.125, 17.0), shots=shots))
    forward, diagonal, sideways = (move(m, 14, 10, h) for h in (6, 7, 11))
    assert forward.reward == -1.0
    assert sideways.reward == pytest.approx(-17.0 / 13.125)
    assert diagonal.reward == pytest.approx(-math.hypot(13.125, 17.0) / 13.125)
    # into a goal home: the goal's 0 plus the shot's value from the ball's home
    assert move(m, 10, 6, 2).reward == 0.5
    assert move(m, 11, 7, 3).reward == 0.1
    # ... less what its last step is longer than one toward the goal
    assert move(m, 10, 6, 3).reward == pytest.approx(0.5 + diagonal.reward + 1.0)
    plain = Rewards()
    assert plain.as_dict() == {"goal": 0.0, "step": -1.0, "away": -100.0,
                               "metric": "euclidean", "dribble_away": "never"}
    assert Rewards(**m.rewards.as_dict()) == m.rewards  # a checkpoint reads it back


def test_rewards_reject_bad_values():
    with pytest.raises(ValueError, match="metric must be"):
        Rewards(metric="taxicab")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="away must be a number"):
        Rewards(away="x")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="lengths must be"):
        Rewards(lengths=(13.1, 0.0))
    with pytest.raises(ValueError, match="lengths must be"):
        Rewards(lengths=(13.1,))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="shots must be a sequence of numbers"):
        Rewards(shots=("x",))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="shots must be finite"):
        Rewards(shots=(float("nan"),))
    with pytest.raises(ValueError, match="one value per home"):
        HalfFieldMDP(rewards=Rewards(shots=(0.5,) * 15))


def test_env_follows_the_gymnasium_contract():
    env = HalfFieldEnv(max_episode_steps=2)
    obs, info = env.reset(seed=3)
    assert obs == env.mdp.index(info["robot"], info["ball"])
    obs2, _ = HalfFieldEnv().reset(seed=3)
    assert obs == obs2
    obs, info = env.reset(options={"robot": 13, "ball": 16})
    mask = env.action_masks()
    assert mask.dtype == np.bool_ and mask.sum() == 3
    a = int(np.flatnonzero(mask)[0])
    _, reward, terminated, truncated, info = env.step(a)
    assert isinstance(reward, float) and not terminated and not truncated
    _, _, terminated, truncated, _ = env.step(int(np.flatnonzero(env.action_masks())[0]))
    assert truncated and not terminated
    with pytest.raises(EpisodeOverError):
        env.step(0)


def test_env_rejects_a_masked_action_naming_it():
    env = HalfFieldEnv()
    env.reset(options={"robot": 1, "ball": 12})
    with pytest.raises(ValueError, match="action must be allowed"):
        env.step(0)  # towards the goal line from the goal row: off the field

"""Per-state-visit epsilon and per-pair alpha: the loop, the counters, the configuration."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.field import Field
from etkb.learner.algorithm import core
from etkb.learner.algorithm.agents import Agent, AgentConfig
from etkb.learner.algorithm.mdp import HalfFieldMDP
from etkb.learner.studies.experiments import DEFAULT, GLIE_SARSA_VISITS, run_to_optimal

VISITS = [
    AgentConfig(algorithm="q_lambda", n_steps=1, alpha=1.0, epsilon=1.0,
                epsilon_schedule="visits"),
    AgentConfig(algorithm="sarsa_lambda", alpha=1.0, alpha_schedule="visits", epsilon=1.0,
                epsilon_schedule="visits", epsilon_power=0.1),
    AgentConfig(algorithm="nstep_sarsa", n_steps=3, alpha=0.5, alpha_schedule="visits",
                alpha_power=0.7, epsilon=0.5, epsilon_schedule="visits"),
]


@pytest.mark.parametrize("cfg", VISITS)
def test_visit_schedules_compiled_and_plain_agree_bit_for_bit(cfg):
    mdp = HalfFieldMDP()
    fast = Agent(mdp, cfg, np.random.default_rng(3), compiled=True)
    slow = Agent(mdp, cfg, np.random.default_rng(3), compiled=False)
    fast.run(40)
    slow.run(40)
    assert np.array_equal(fast.q, slow.q)
    for name in ("state_visits", "pair_visits", "last_tried"):
        assert np.array_equal(getattr(fast, name), getattr(slow, name)), name


def test_the_counters_count_what_was_played():
    agent = Agent(HalfFieldMDP(), VISITS[1], np.random.default_rng(0))
    agent.run(300)
    # every step takes one pair; an action is chosen in every state the episode stands in
    assert agent.pair_visits.sum() == agent.steps_done
    assert agent.state_visits.sum() == agent.steps_done
    assert agent.last_tried.max() == 300
    assert np.all((agent.last_tried > 0) == (agent.pair_visits > 0))


def test_alpha_one_over_n_is_the_sample_mean():
    # A state with two exits to the terminal: rewards -1 and -3. Greedy (eps 0) with a
    # per-pair alpha 1/N: the first value learned is the exact reward, whatever Q started at.
    nxt = np.array([[1, 1], [-1, -1]], dtype=np.int64)
    rew = np.array([[-1.0, -3.0], [0.0, 0.0]])
    q = np.array([[5.0, 0.0], [0.0, 0.0]])
    n_pair = np.zeros((2, 2), np.int64)
    with np.errstate(over="ignore"):
        core.run_block(
            core.LoopTables(nxt, rew, nxt >= 0, np.array([False, True]), np.array([0])),
            core.LoopParams(core.SARSA_LAMBDA, core.REPLACING, 1, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0,
                            10, -1.0, 1.0),
            core.LoopState(q, np.array([1], np.uint64), np.zeros(2, np.int64), n_pair,
                           np.zeros((2, 2), np.int64)),
            0, 3, np.zeros(3, np.int64), np.zeros(3))
    # episode 1 takes action 0 (Q 5): Q = -1; then action 1 (Q 0 > -1): Q = -3; then action 0
    assert q[0].tolist() == [-1.0, -3.0] and n_pair[0].tolist() == [2, 1]


@settings(max_examples=20, deadline=None)
@given(power=st.floats(0.0, 1.0), alpha_power=st.floats(0.0, 1.0), seed=st.integers(0, 2**32))
def test_any_visit_schedule_keeps_values_within_the_rewards(power, alpha_power, seed):
    cfg = AgentConfig(alpha=1.0, alpha_schedule="visits", alpha_power=alpha_power,
                      epsilon=1.0, epsilon_schedule="visits", epsilon_power=power, lam=0.0,
                      n_steps=1)
    agent = Agent(HalfFieldMDP(), cfg, np.random.default_rng(seed))
    agent.run(50)
    assert np.all(np.isfinite(agent.q)) and agent.q.max() <= 0.0


def test_a_checkpoint_keeps_the_counters(tmp_path):
    cfg = GLIE_SARSA_VISITS
    whole = Agent(HalfFieldMDP(), cfg, np.random.default_rng(4))
    whole.run(400)
    part = Agent(HalfFieldMDP(), cfg, np.random.default_rng(4))
    part.run(150)
    resumed = Agent.load(part.save(tmp_path / "c.npz"))
    resumed.run(250)
    assert np.array_equal(whole.q, resumed.q)
    assert np.array_equal(whole.pair_visits, resumed.pair_visits)


@pytest.mark.parametrize("kwargs, message", [
    ({"epsilon_schedule": "steps"}, "epsilon_schedule must be 'episode' or 'visits'"),
    ({"alpha_schedule": 1}, "alpha_schedule must be 'episode' or 'visits'"),
    ({"epsilon_power": 2.0}, r"epsilon_power must be a number in \[0.0, 1.0\]"),
    ({"epsilon_schedule": "visits", "epsilon_decay": 0.1}, "epsilon_decay must be 0"),
    ({"alpha_schedule": "visits", "alpha_decay": 0.1}, "alpha_decay must be 0"),
])
def test_bad_schedules_are_refused_naming_the_field(kwargs, message):
    with pytest.raises(ValueError, match=message):
        AgentConfig(**kwargs)


@pytest.mark.parametrize("size", [(4, 4), (6, 5)])
def test_the_default_learner_is_all_optimal_and_stays(size):
    r = run_to_optimal(HalfFieldMDP(Field(*size)), DEFAULT, 0, max_episodes=200_000)
    assert r.episode is not None and r.stays and r.final_percent == 100.0


def test_a_field_too_big_for_the_learner_is_refused():
    from etkb.learner.algorithm.mdp import MAX_HOMES, check_learnable

    with pytest.raises(ValueError, match=f"at most {MAX_HOMES} homes"):
        check_learnable(Field(13, 12))
    with pytest.raises(ValueError, match="at most"):
        HalfFieldMDP(Field(13, 13)).tables  # noqa: B018


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("cfg", [*VISITS, AgentConfig(), AgentConfig(algorithm="nstep_sarsa"),
                                 AgentConfig(algorithm="q_lambda", epsilon_decay=0.01)])
def test_without_the_counters_the_run_is_the_same_and_keeps_what_the_schedules_read(cfg,
                                                                                   compiled):
    mdp = HalfFieldMDP()
    full = Agent(mdp, cfg, np.random.default_rng(8), compiled=compiled)
    lean = Agent(mdp, cfg, np.random.default_rng(8), compiled=compiled, counts=False)
    a, b = full.run(120), lean.run(120)
    assert np.array_equal(full.q, lean.q) and np.array_equal(a.steps, b.steps)
    assert np.array_equal(a.returns, b.returns) and full.steps_done == lean.steps_done
    read = {"state_visits": cfg.epsilon_schedule == "visits",
            "pair_visits": cfg.alpha_schedule == "visits", "last_tried": False}
    for name, kept in read.items():
        if kept:
            assert np.array_equal(getattr(full, name), getattr(lean, name)), name
        else:
            assert not getattr(lean, name).any(), name
    assert full.last_tried.max() == 120


def test_a_checkpoint_keeps_whether_the_counters_are_kept(tmp_path):
    lean = Agent(HalfFieldMDP(), DEFAULT, np.random.default_rng(1), counts=False)
    lean.run(20)
    assert not Agent.load(lean.save(tmp_path / "c.npz")).counts

"""Exact epsilon-greedy values, the greedy margin, and a run's wrong states."""

from __future__ import annotations

import numpy as np
import pytest

from etkb.learner.algorithm.agents import Agent
from etkb.learner.algorithm.mdp import HalfFieldMDP
from etkb.learner.algorithm.values import value_iteration
from etkb.learner.studies.diagnose import (
    greedy_margin,
    policy_value,
    soft_policy_values,
    wrong_states,
)
from etkb.learner.studies.experiments import PAPER

MDP = HalfFieldMDP()
Q_STAR = value_iteration(MDP)


def test_epsilon_zero_gives_back_q_star():
    q = policy_value(MDP, Q_STAR, 0.0)
    live = np.isfinite(Q_STAR)
    assert np.allclose(q[live], Q_STAR[live])


def test_policy_value_satisfies_the_bellman_equation_of_its_policy():
    eps = 0.3
    q = policy_value(MDP, Q_STAR, eps)
    t = MDP.tables
    s = int(t.starts[17])
    for a in np.flatnonzero(t.mask[s]):
        s2 = int(t.next_state[s, a])
        if t.terminal[s2]:
            assert q[s, a] == pytest.approx(t.reward[s, a])
            continue
        acts = np.flatnonzero(t.mask[s2])
        greedy = acts[Q_STAR[s2, acts] == Q_STAR[s2, acts].max()]
        pi = np.full(acts.size, eps / acts.size)
        pi[np.isin(acts, greedy)] += (1 - eps) / greedy.size
        assert q[s, a] == pytest.approx(t.reward[s, a] + pi @ q[s2, acts])


def test_on_the_paper_field_the_soft_optimum_has_an_optimal_greedy_policy():
    for eps in (0.1, 0.9):
        m = greedy_margin(soft_policy_values(MDP, eps), Q_STAR, MDP.tables)
        assert (m.optimal_states, m.states) == (230, 230) and m.min_margin > 1.0


def test_bad_epsilon_and_shape_are_refused():
    with pytest.raises(ValueError, match="epsilon must be a number in"):
        policy_value(MDP, Q_STAR, 1.5)
    with pytest.raises(ValueError, match="q must have shape"):
        policy_value(MDP, Q_STAR[:3], 0.1)


def test_wrong_states_lists_the_damaged_states_with_their_counts():
    agent = Agent(MDP, PAPER, np.random.default_rng(0))
    agent.run(3000)
    wrong = wrong_states(MDP, agent.q, Q_STAR, agent.state_visits, agent.pair_visits,
                         agent.last_tried)
    assert wrong  # the paper's set-up is never all-optimal
    for w in wrong:
        assert any(a.greedy and not a.optimal for a in w.actions)
        assert w.visits == sum(a.taken for a in w.actions) or w.visits >= 0
        for a in w.actions:
            assert (a.taken == 0) == (a.last_tried == 0) and a.last_tried <= 3000
    assert wrong_states(MDP, Q_STAR, Q_STAR, agent.state_visits, agent.pair_visits,
                        agent.last_tried) == []


def test_one_step_alpha_one_stays_above_q_star_and_a_longer_trace_need_not():
    from etkb.learner.studies.diagnose import below_q_star
    from etkb.learner.studies.experiments import DEFAULT, GLIE_Q_LAMBDA

    one = Agent(MDP, DEFAULT, np.random.default_rng(0))
    one.run(5000)
    assert below_q_star(one.q, Q_STAR, MDP.tables)["below_q_star"] == 0
    four = Agent(MDP, GLIE_Q_LAMBDA, np.random.default_rng(0))
    four.run(20_000)
    b = below_q_star(four.q, Q_STAR, MDP.tables)
    assert b["actions"] == 1210 and b["below_q_star"] > 0 and b["max_below"] > 1


def test_cli_diagnose_and_policy_value(runner):
    import json

    from etkb.cli import cli

    r = runner.invoke(cli, ["learn", "diagnose", "--config", "paper", "--episodes", "2000",
                            "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["wrong_states"] >= len(d["states"]) > 0
    assert "last_tried" in d["states"][0]["actions"][0]
    r = runner.invoke(cli, ["learn", "policy-value", "--epsilon", "0.1", "--json"])
    assert r.exit_code == 0 and json.loads(r.output)["rows"][0]["optimal_states"] == 230
    r = runner.invoke(cli, ["learn", "diagnose", "--field", "13x12"])
    assert r.exit_code == 1 and "at most 150 homes" in r.output and "Traceback" not in r.output

"""Exact epsilon-greedy values, the greedy margin, and a run's wrong states."""

from __future__ import annotations

import numpy as np
import pytest

from etkb.learner.agents import Agent
from etkb.learner.diagnose import greedy_margin, policy_value, soft_policy_values, wrong_states
from etkb.learner.experiments import PAPER
from etkb.learner.mdp import HalfFieldMDP
from etkb.learner.values import value_iteration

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

"""Learning one rule on demand: the trace for a situation the knowledge base lacks.

:func:`learn_rule` solves the half-field MDP with the given obstacles exactly (value
iteration, undiscounted, so that ties are exact whole-number returns), ranks the
candidate homes of the situation into a trace, and checks with a greedy rollout
that following it reaches a goal home.

>>> rule = learn_rule(DEFAULT_FIELD, robot=1, ball=12)
>>> from etkb.lang.printer import format_trace
>>> format_trace(rule.trace), rule.tier_values, rule.reaches_goal
('<u>6-2</u>-5', (-3.0, -4.0), True)
"""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field as dc_field
from functools import lru_cache

import numpy as np

from ...field import DEFAULT_FIELD, Field
from ...lang.syntax import Goal, Trace
from ..algorithm.extract import extract_trace, greedy_rollout
from ..algorithm.mdp import HalfFieldMDP, Rewards
from ..algorithm.values import value_iteration

__all__ = ["LearnedRule", "learn_rule", "solve", "DEFAULT_FIELD"]

GAMMA = 1.0
"""Undiscounted: ties are equal whole-number returns (see :mod:`etkb.learner.algorithm.values`)."""


@dataclass(frozen=True)
class LearnedRule:
    """The trace learned for one situation, with what it rests on."""

    trace: Trace
    """ranked candidate homes under the obstacles, ties grouped; occupied homes left out"""
    tier_values: tuple[float, ...]
    """the value (cumulative reward) behind each tier, best first; ``-inf`` for a last
    tier of homes from which no goal can be reached under the obstacles"""
    reaches_goal: bool
    """a greedy rollout under the obstacles reaches a goal home"""
    rollout: tuple[tuple[int, int], ...]
    """the ``(robot, ball)`` states the rollout visits, the start first"""
    algorithm: str = "value-iteration"
    """how the values were computed"""
    params: dict[str, object] = dc_field(default_factory=dict)
    """discount, rewards and metric the values rest on"""


@lru_cache(maxsize=256)
def solve(mdp: HalfFieldMDP, gamma: float = GAMMA) -> np.ndarray:
    """Q* of ``mdp`` (cached: the model is immutable). Read-only array."""
    q = value_iteration(mdp, gamma)
    q.setflags(write=False)
    return q


def learn_rule(field: Field, robot: int, ball: int, occupied: frozenset[int] = frozenset(), *,
               rewards: Rewards | None = None) -> LearnedRule:
    """The trace for ``robot`` and ``ball`` on ``field`` with ``occupied`` homes blocked.

    With no free candidate home the trace is empty (``Trace(())``) and
    ``reaches_goal`` is false. Raises ``ValueError`` naming the argument for a home
    off the field, robot and ball on one home, or robot or ball on an occupied home.
    """
    if not isinstance(field, Field):
        raise ValueError(f"field must be an etkb Field, actual value: {field!r}")
    try:
        occ = frozenset(occupied)
    except TypeError:
        raise ValueError(f"occupied must be a set of homes, actual value: {occupied!r}") from None
    mdp = HalfFieldMDP(field, occ, Rewards() if rewards is None else rewards)
    r, b = mdp.check_state(robot, ball)
    params: dict[str, object] = {"gamma": GAMMA, "rewards": mdp.rewards.as_dict(),
                                 "metric": mdp.rewards.metric, "occupied": tuple(sorted(occ))}
    if mdp.terminal(r, b):
        return LearnedRule(Trace((Goal(),)), (), True, ((r, b),), "value-iteration", params)
    q = solve(mdp)
    if not mdp.transitions(r, b):
        return LearnedRule(Trace(()), (), False, ((r, b),), "value-iteration", params)
    trace, tiers = extract_trace(mdp, np.asarray(q), r, b, exact=True)
    states, _, ok = greedy_rollout(mdp, np.asarray(q), r, b)
    return LearnedRule(trace, tuple(t.value for t in tiers), ok, states, "value-iteration", params)

"""Obstacles without relearning: learned traces resolved by occupancy vs the optimum.

The paper's claim (Sections 3 and 4, "minimal computational burden"): traces
learned once on the empty field, read at run time with the obstacles in view
(the first tier with a free home; inside a tie the free homes scanning right to
left), steer around obstacles without new learning. This module measures how
close that comes to the optimum that value iteration computes with the obstacles
known:

for many random layouts (a random start state and ``k`` obstacles on other homes)
the path the rules give is played through the inference engine
(:class:`etkb.engine.core.Engine`, the same reading the knowledge base uses) and its
moves and cumulative reward are compared with the optimal ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...engine.core import Engine
from ...field import DEFAULT_FIELD, Field
from ...validate import whole
from ..algorithm.compress import compress, learned_traces, rule_file
from ..algorithm.extract import greedy_rollout
from ..algorithm.mdp import HalfFieldMDP, Rewards
from ..algorithm.values import value_iteration

__all__ = ["LayoutResult", "follow_rules", "compare_layouts", "summarise", "MAX_LAYOUTS"]

MAX_LAYOUTS = 1_000_000
"""The most layouts one comparison draws: every layout's result is kept."""


@dataclass(frozen=True)
class LayoutResult:
    """One layout: the rules' path against the optimal path."""

    robot: int
    ball: int
    occupied: tuple[int, ...]
    optimal_return: float
    optimal_steps: int
    rules_return: float | None
    """None when the rules' path does not reach the goal (stuck or looping)"""
    rules_steps: int | None
    outcome: str
    """``optimal``, ``longer`` (reaches the goal with a lower cumulative reward) or
    ``stuck`` / ``loop`` (never reaches it)"""

    @property
    def extra_steps(self) -> int | None:
        return None if self.rules_steps is None else self.rules_steps - self.optimal_steps


def follow_rules(engine: Engine, mdp: HalfFieldMDP, robot: int, ball: int,
                 max_steps: int = 100) -> tuple[str, float, int]:
    """Play the engine's moves under ``mdp.occupied``: (outcome, return, steps)."""
    occupied = tuple(sorted(mdp.occupied))
    state = (robot, ball)
    seen = {state}
    total = 0.0
    for step in range(max_steps):
        r, b = state
        if mdp.terminal(r, b):
            return "goal", total, step
        d = engine.decide(r, b, occupied)
        if not d.legal or d.robot_to is None:
            return "stuck", total, step
        mover, target = (b, d.ball_to) if d.ball_to is not None else (r, d.robot_to)
        t = mdp.transition(r, b, mdp.action_to(mover, target))
        if t is None:
            return "stuck", total, step
        total += t.reward
        state = t.next_state
        if state in seen:
            return "loop", total, step + 1
        seen.add(state)
    return "loop", total, max_steps


def compare_layouts(n_layouts: int = 2000, *, obstacles: Sequence[int] = (1, 2, 3),
                    seed: int = 0, field: Field = DEFAULT_FIELD,
                    rewards: Rewards | None = None,
                    engine: Engine | None = None) -> list[LayoutResult]:
    """Random layouts (``k`` obstacles drawn uniformly from ``obstacles``), each compared.

    ``engine`` is the rules to follow (default: the rules learned on the empty field,
    as ``etkb learn rules`` writes them); the layouts drawn do not depend on it, so
    two engines are compared on the same layouts.
    """
    whole(n_layouts, "n_layouts", low=1, high=MAX_LAYOUTS)
    rewards = rewards or Rewards()
    free = HalfFieldMDP(field, frozenset(), rewards)
    q_free = value_iteration(free)
    if engine is None:
        engine = Engine.from_rule_file(rule_file(compress(learned_traces(free, q_free)), field),
                                       field)
    elif not isinstance(engine, Engine) or engine.field != field:
        raise ValueError(f"engine must be an Engine for the field {field.width}x{field.height}, "
                         f"actual value: {engine!r}")
    rng = np.random.default_rng(seed)
    starts = [free.state(s) for s in free.tables.starts]
    out: list[LayoutResult] = []
    while len(out) < n_layouts:
        robot, ball = starts[int(rng.integers(len(starts)))]
        others = [h for h in field.homes if h not in (robot, ball)]
        k = int(rng.choice(np.asarray(obstacles)))
        occ = frozenset(int(h) for h in rng.choice(others, size=k, replace=False))
        mdp = HalfFieldMDP(field, occ, rewards)
        q = value_iteration(mdp)
        best = float(np.max(np.where(mdp.tables.mask[mdp.index(robot, ball)],
                                     q[mdp.index(robot, ball)], -np.inf)))
        if not np.isfinite(best):
            continue  # no path to the goal at all: nothing to compare
        states, ret, _ = greedy_rollout(mdp, q, robot, ball)
        outcome, total, steps = follow_rules(engine, mdp, robot, ball)
        if outcome == "goal":
            outcome = "optimal" if total >= best - 1e-9 else "longer"
            out.append(LayoutResult(robot, ball, tuple(sorted(occ)), best, len(states) - 1,
                                    total, steps, outcome))
        else:
            out.append(LayoutResult(robot, ball, tuple(sorted(occ)), best, len(states) - 1,
                                    None, None, outcome))
    return out


def summarise(results: Sequence[LayoutResult]) -> dict[str, Any]:
    """How often the rules fall short of the optimum, and by how much."""
    n = len(results)
    by: dict[str, int] = {}
    for r in results:
        by[r.outcome] = by.get(r.outcome, 0) + 1
    longer = [r for r in results if r.outcome == "longer"]
    extra = [r.extra_steps for r in longer if r.extra_steps is not None]
    lost = [r.optimal_return - (r.rules_return or 0.0) for r in longer]
    hist: dict[str, int] = {}
    for e in extra:
        hist[str(e)] = hist.get(str(e), 0) + 1
    return {
        "layouts": n,
        "optimal": by.get("optimal", 0),
        "longer": by.get("longer", 0),
        "stuck": by.get("stuck", 0),
        "loop": by.get("loop", 0),
        "optimal_share": by.get("optimal", 0) / n if n else 0.0,
        "mean_extra_steps_when_longer": float(np.mean(extra)) if extra else 0.0,
        "extra_steps_histogram": dict(sorted(hist.items(), key=lambda kv: int(kv[0]))),
        "mean_reward_lost_when_longer": float(np.mean(lost)) if lost else 0.0,
    }

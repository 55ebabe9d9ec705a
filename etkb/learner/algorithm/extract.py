"""From action values to eligibility traces: ranked candidate homes with tie groups.

For a condition ``(robot, ball)`` the candidates are the homes the allowed actions
name: the robot's free neighbours when it is apart from the ball, the ball's free
neighbours when it is next to it (the robot's own home among them: the joint swap
``robot<>ball``). Candidates are ranked by value and grouped into **tiers** of equal
value. Ties are never decided on raw floats:

* with the exact reference (Q* by value iteration, undiscounted), values are whole
  numbers and equality is exact (a tolerance of ``1e-9`` absorbs float noise);
* with a learned table, each candidate is valued by the **undiscounted return of
  the greedy rollout** after taking it (:func:`rollout_values`) — also a whole
  number — so that two homes tie exactly when the learned policy reaches the goal
  from them with the same cumulative reward.

Printed in the paper's conventions (Tables 2-17): each tier of several homes is a
tie group (underlined in paper markup); when the robot is next to the ball the best
tier comes first and the rest follows as one parenthesised block descending left
to right (row 19, ``2<>6-(3-7-11-10-5-9)``); a terminal condition is ``Goal``.
Inside a tie the order carries no value information; homes are listed nearest the
ball first (nearest the goal, when dribbling), which is the order the paper's ties
mostly follow (row 13: ``<u>5-6</u>-<u>1-7-3</u>``, ball in 9).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...lang.syntax import Block, Goal, Home, Item, Joint, Step, Tie, Trace
from ...validate import number
from .mdp import HalfFieldMDP

__all__ = ["Tier", "candidate_values", "rollout_values", "rank", "trace_from_tiers",
           "extract_trace", "greedy_rollout", "paper_notation", "EXACT_TOL"]

EXACT_TOL = 1e-9
"""Values closer than this (relative to max(1, |value|)) are one tier."""


@dataclass(frozen=True)
class Tier:
    """Candidate homes of equal value, in printing order."""

    value: float
    targets: tuple[int, ...]


def candidate_values(mdp: HalfFieldMDP, q: np.ndarray, robot: int, ball: int) -> dict[int, float]:
    """``{target home: Q(s, a)}`` for every allowed action of ``(robot, ball)``."""
    s = mdp.index(robot, ball)
    return {t.target: float(q[s, t.action]) for t in mdp.transitions(robot, ball)}


def greedy_rollout(mdp: HalfFieldMDP, q: np.ndarray, robot: int, ball: int,
                   max_steps: int | None = None) -> tuple[tuple[tuple[int, int], ...], float, bool]:
    """Follow the greedy policy of ``q`` (lowest action on ties) from ``(robot, ball)``.

    Returns ``(states visited, undiscounted return, reached a terminal state)``;
    a rollout that revisits a state or has no allowed action stops unfinished.
    """
    t = mdp.tables
    limit = mdp.n_states if max_steps is None else max_steps
    s = mdp.index(robot, ball)
    states = [(robot, ball)]
    seen = {s}
    total = 0.0
    for _ in range(limit):
        if t.terminal[s]:
            return tuple(states), total, True
        row = np.where(t.mask[s], q[s], -np.inf)
        if not t.mask[s].any() or not np.isfinite(row.max()):
            break
        a = int(np.argmax(row))
        total += float(t.reward[s, a])
        s = int(t.next_state[s, a])
        states.append(mdp.state(s))
        if s in seen:
            break
        seen.add(s)
    return tuple(states), total, bool(t.terminal[s])


def rollout_values(mdp: HalfFieldMDP, q: np.ndarray, robot: int, ball: int) -> dict[int, float]:
    """``{target: r + undiscounted greedy return after it}``; ``-inf`` if the rollout fails."""
    out: dict[int, float] = {}
    for tr in mdp.transitions(robot, ball):
        if tr.terminal:
            out[tr.target] = tr.reward
            continue
        _, ret, ok = greedy_rollout(mdp, q, *tr.next_state)
        out[tr.target] = tr.reward + ret if ok else -math.inf
    return out


def _order_key(mdp: HalfFieldMDP, robot: int, ball: int, target: int) -> tuple[float, int]:
    f, metric = mdp.field, mdp.rewards.metric
    if mdp.adjacent(robot, ball):
        # Dribbling: the ball goes to ``target``; nearest a goal home first.
        return (min(f.distance(target, g, metric) for g in f.goals), target)
    return (f.distance(target, ball, metric), target)


def rank(mdp: HalfFieldMDP, values: dict[int, float], robot: int, ball: int,
         tol: float = EXACT_TOL) -> tuple[Tier, ...]:
    """Group ``values`` into tiers of equal value, best first."""
    number(tol, "tol", low=0)
    ordered = sorted(values.items(), key=lambda kv: -kv[1] if math.isfinite(kv[1]) else math.inf)
    tiers: list[list[tuple[int, float]]] = []
    for target, v in ordered:
        if tiers:
            head = tiers[-1][0][1]
            same = (head == v) or (math.isfinite(head) and math.isfinite(v)
                                   and abs(head - v) <= tol * max(1.0, abs(head)))
            if same:
                tiers[-1].append((target, v))
                continue
        tiers.append([(target, v)])
    return tuple(
        Tier(tier[0][1], tuple(sorted((t for t, _ in tier),
                                      key=lambda h: _order_key(mdp, robot, ball, h))))
        for tier in tiers
    )


def _step(robot: int, ball: int, target: int, dribble: bool) -> Step:
    if dribble and target == robot:
        return Joint(robot, ball)
    return Home(target)


def trace_from_tiers(tiers: Sequence[Tier], robot: int, ball: int, dribble: bool,
                     terminal: bool = False) -> Trace:
    """The paper's notation for ranked tiers (see the module docstring)."""
    if terminal:
        return Trace((Goal(),))
    if not tiers:
        raise ValueError(f"tiers must name at least one candidate home for robot {robot}, "
                         f"ball {ball}; actual value: no allowed move")
    parts: list[Step | Tie] = []
    for tier in tiers:
        steps = tuple(_step(robot, ball, h, dribble) for h in tier.targets)
        parts.append(steps[0] if len(steps) == 1 else Tie(steps))
    if dribble and len(parts) > 1:
        return Trace((parts[0], Block(tuple(parts[1:]))))
    return Trace(tuple(parts))


def extract_trace(mdp: HalfFieldMDP, q: np.ndarray, robot: int, ball: int, *,
                  exact: bool = True, tol: float = EXACT_TOL) -> tuple[Trace, tuple[Tier, ...]]:
    """The trace of one condition and its tiers.

    ``exact=True``: ``q`` holds exact values (Q*, undiscounted) and ties are decided
    on them. ``exact=False``: ``q`` is a learned table; candidates are valued by the
    greedy rollout's undiscounted return (:func:`rollout_values`).
    """
    r, b = mdp.check_state(robot, ball)
    if mdp.terminal(r, b):
        return Trace((Goal(),)), ()
    values = (candidate_values if exact else rollout_values)(mdp, q, r, b)
    tiers = rank(mdp, values, r, b, tol)
    return trace_from_tiers(tiers, r, b, mdp.adjacent(r, b)), tiers


def paper_notation(trace: Trace) -> Trace:
    """``trace`` as Tables 2-17 print a dribbling row: no underlines, the order kept.

    The paper marks ties only where the robot is apart from the ball; a trace with a
    block (a dribbling condition) loses its tie groups, which become left-to-right
    order (``[2-3]-([1<>6-7-5]-[10-11-9])`` -> ``2-3-(1<>6-7-5-10-11-9)``). Other
    traces are returned unchanged. The run-time tie information is lost, so the
    learned rule files keep the exact notation by default.
    """
    if not any(isinstance(i, Block) for i in trace.items):
        return trace

    def flat(items: tuple[Item, ...] | tuple[Step | Tie, ...]) -> list[Step]:
        out: list[Step] = []
        for i in items:
            out.extend(i.members if isinstance(i, Tie) else (i,))  # type: ignore[arg-type]
        return out

    head = [i for i in trace.items if not isinstance(i, Block)]
    block = next(i for i in trace.items if isinstance(i, Block))
    return Trace((*flat(tuple(head)), Block(tuple(flat(block.items)))))

"""Rules for two situations of the continuous world: the contested ball and the robot on it.

The half-field MDP (:mod:`etkb.learner.algorithm.mdp`) has the robot and the ball on
different homes and no rival at the ball. The continuous world has both: a rival
in the ball's home or next to it (the ball is *contested*), and our robot on the
ball's own home. The trace language names them (``robot 14 ball 7 contested ->
...``, ``robot 7 ball 7 -> ...``, ``docs/language.md``); this module learns their
rules from the MDP's exact values, with a model for each that is stated here and
in ``docs/navigation.md``.

**The contested ball, our robot next to it: the first dribble out of reach.** A
rival stands in a home next to the ball (the condition names it occupied, and
names free every other neighbour of the ball: one rival, where it is). The
rival's home is counted as occupied, as in the plain model, and the ball's first
move is constrained: a dribble to a home next to the rival's (or onto it) is a
ball the rival reaches, so the trace ranks first the homes out of its reach, by
their plain values with the rival's home blocked, and after them the others. A
rule is written only where the base's reading (the engine's decision with the
rival's home occupied) dribbles into the rival's reach although a home out of it
is free, or takes a home out of reach that is not the best of them. A rival in
the ball's own home is not in the occupancy (no obstacle stands there); there the
contest names no side to leave by and no rule is written.

**The contested ball, our robot apart from it: the race model.** A rival stands at
the ball. Each step goes:

1. our robot walks one home (as in the plain model, with the plain model's reward:
   ``step``, or ``away`` when it moves away from the ball's home);
2. if it is now beside the ball it has won the race: the plain model's value of
   that state follows;
3. otherwise the rival carries the ball one home toward the halfway line (the
   rival attacks the other way); from the last row it carries the ball out of the
   half field and the attack is lost, reward ``lost`` (by default the plain
   model's ``away``, -100); if our robot is beside the ball's new home it has met
   it, and the plain model's value follows; else the race goes on.

Every step moves the ball a row back or ends the race, so the values are exact
after one sweep from the last row to the first (no iteration, no discount). A
contested rule ranks the robot's neighbours by these values, in the plain rules'
tiers and print order (:func:`etkb.learner.algorithm.extract.rank`), and is written only
where the base rules' reading (the engine's decision on the empty field) is not a
best move of the race model: elsewhere the base decides as well, so the contested
rule would add nothing. In words: the robot runs at where the ball will be, not at
where it is.

**The robot on the ball's home.** The robot stands on the ball's home with the
ball; it dribbles the ball to a neighbour home and stays where it is, now next to
the ball: the move from ``(b, b)`` to ``h`` leads to the plain state ``(b, h)``
with the plain reward of a dribble (``goal`` when ``h`` is a goal home, else
``step``). So the trace ranks the ball's neighbours by ``reward + V(b, h)``,
printed as the dribbling traces are (the best tier, then a block); on a goal home
the trace is ``Goal``.

>>> from etkb.field import Field
>>> rf = situation_rules(Field(4, 4))
>>> sum(r.condition.contested for r in rf.rules) > 0, sum(r.condition.on_ball for r in rf.rules)
(True, 16)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from ...engine.core import Engine
from ...field import Field
from ...lang.counting import canonical_count
from ...lang.syntax import Condition, Goal, Rule, RuleFile, Trace
from ..algorithm.compress import compress, learned_traces, rule_file
from ..algorithm.extract import EXACT_TOL, Tier, rank, trace_from_tiers
from ..algorithm.mdp import HalfFieldMDP, Rewards, check_learnable
from ..algorithm.values import value_iteration

__all__ = ["plain_values", "race_values", "contested_traces", "contested_dribbles",
           "rival_reach", "on_ball_traces", "situation_rules", "SITUATIONS_MARK"]

SITUATIONS_MARK = "# Rules for the contested ball and the robot on the ball's home"
"""The first line of every file :func:`situation_rules` writes."""


def plain_values(mdp: HalfFieldMDP) -> tuple[np.ndarray, np.ndarray]:
    """``(Q*, V*)`` of the plain model: V* is 0 on terminal states, -inf where no goal
    can be reached."""
    q = value_iteration(mdp, 1.0)
    v = np.where(mdp.tables.terminal, 0.0, q.max(axis=1))
    return q, v


def race_values(mdp: HalfFieldMDP, *, lost: float | None = None
                ) -> dict[tuple[int, int], dict[int, float]]:
    """``{(robot, ball): {home walked to: value}}`` of the race model, robot apart from
    the ball (see the module doc). ``lost`` defaults to ``mdp.rewards.away``."""
    f = mdp.field
    lost_reward = mdp.rewards.away if lost is None else float(lost)
    if isinstance(lost_reward, bool) or not math.isfinite(lost_reward):
        raise ValueError(f"lost must be a finite number, actual value: {lost!r}")
    _, v = plain_values(mdp)

    def plain(robot: int, ball: int) -> float:
        return float(v[mdp.index(robot, ball)])

    w: dict[tuple[int, int], float] = {}
    out: dict[tuple[int, int], dict[int, float]] = {}
    # The ball's row only grows during a race: from the last row to the first.
    for row in reversed(range(f.height)):
        for col in range(f.width):
            ball = f.home(row, col)
            behind = f.home(row + 1, col) if row + 1 < f.height else None
            for robot in f.homes:
                if robot == ball or f.adjacent(robot, ball) or not mdp.valid(robot, ball):
                    continue
                values: dict[int, float] = {}
                for t in mdp.transitions(robot, ball):
                    h = t.next_state[0]
                    if f.adjacent(h, ball):
                        values[h] = t.reward + plain(h, ball)  # the race is won
                    elif behind is None:
                        values[h] = t.reward + lost_reward  # carried out of the half field
                    elif f.adjacent(h, behind):
                        values[h] = t.reward + plain(h, behind)  # it meets the ball
                    else:
                        values[h] = t.reward + w.get((h, behind), -math.inf)
                if values:
                    out[(robot, ball)] = values
                    w[(robot, ball)] = max(values.values())
    return out


def _best(values: Mapping[int, float]) -> set[int]:
    top = max(values.values())
    return {h for h, x in values.items()
            if x == top or math.isfinite(top) and abs(x - top) <= EXACT_TOL * max(1.0, abs(top))}


def contested_traces(mdp: HalfFieldMDP, base: Engine | None = None, *,
                     lost: float | None = None) -> dict[tuple[int, int], Trace]:
    """The race model's trace of every condition where the base's reading is not a best
    move of it (every apart condition when ``base`` is None)."""
    out: dict[tuple[int, int], Trace] = {}
    for (robot, ball), values in race_values(mdp, lost=lost).items():
        if not math.isfinite(max(values.values())):
            continue  # no race can be won from here: the plain rule stands
        if base is not None:
            d = base.decide(robot, ball)
            if d.legal and d.robot_to in _best(values):
                continue
        tiers = rank(mdp, values, robot, ball)
        out[(robot, ball)] = trace_from_tiers(tiers, robot, ball, False)
    return out


def rival_reach(field: Field, rival: int) -> frozenset[int]:
    """The homes a rival in ``rival`` reaches: its own and its neighbours."""
    return frozenset(field.neighbours(rival)) | {rival}


def contested_dribbles(mdp: HalfFieldMDP, base: Engine | None = None
                       ) -> dict[tuple[int, int, int], Trace]:
    """``{(robot, ball, rival): trace}``: the robot next to the ball, one rival in a home
    next to it, the first dribble out of the rival's reach (module doc), where the
    base's reading does not already make a best such dribble."""
    from .solve import solve

    f = mdp.field
    out: dict[tuple[int, int, int], Trace] = {}
    for robot in f.homes:
        for ball in sorted(f.neighbours(robot)):
            if mdp.terminal(robot, ball):
                continue
            for rival in sorted(f.neighbours(ball) - {robot}):
                blocked = HalfFieldMDP(f, frozenset({rival}), mdp.rewards)
                q = np.asarray(solve(blocked))
                s = blocked.index(robot, ball)
                values = {t.target: float(q[s, t.action])
                          for t in blocked.transitions(robot, ball)}
                reach = rival_reach(f, rival)
                safe = {h: x for h, x in values.items() if h not in reach and math.isfinite(x)}
                if not safe:
                    continue  # nothing is out of reach: the plain reading stands
                if base is not None:
                    d = base.decide(robot, ball, (rival,))
                    if d.legal and d.ball_to in _best(safe):
                        continue
                rest = {h: x for h, x in values.items() if h not in safe}
                tiers = rank(blocked, safe, robot, ball) + rank(blocked, rest, robot, ball)
                out[(robot, ball, rival)] = trace_from_tiers(tiers, robot, ball, True)
    return out


def on_ball_traces(mdp: HalfFieldMDP) -> dict[tuple[int, int], Trace]:
    """``{(b, b): trace}``: the robot on the ball's home, every home ``b`` (module doc)."""
    f, rw = mdp.field, mdp.rewards
    _, v = plain_values(mdp)
    out: dict[tuple[int, int], Trace] = {}
    for b in f.homes:
        if b in f.goals:
            out[(b, b)] = Trace((Goal(),))
            continue
        values = {}
        for h in sorted(f.neighbours(b)):
            if mdp.terminal(b, h):
                values[h] = rw.goal
            else:
                values[h] = rw.step + float(v[mdp.index(b, h)])
        # Printed as a dribble is: nearest a goal home first inside a tier.
        tiers = tuple(
            Tier(t.value, tuple(sorted(t.targets, key=lambda h: (
                min(f.distance(h, g, rw.metric) for g in f.goals), h))))
            for t in rank(mdp, values, b, b))
        out[(b, b)] = trace_from_tiers(tiers, b, b, True)
    return out


def situation_rules(field: Field, base: Engine | None = None, *,
                    rewards: Rewards | None = None, lost: float | None = None,
                    base_name: str | None = None) -> RuleFile:
    """The contested rules (where ``base``'s reading loses the race; ``base`` defaults to
    the rules learned on the empty field) and the rules of the robot on the ball's home,
    as one rule file in the learner's layout."""
    mdp = HalfFieldMDP(check_learnable(field), frozenset(), rewards or Rewards())
    if base is None:
        base = Engine.from_rule_file(rule_file(compress(learned_traces(
            mdp, value_iteration(mdp, 1.0))), field), field)
    contested = [dataclasses.replace(r, condition=dataclasses.replace(r.condition, contested=True))
                 for r in compress(contested_traces(mdp, base, lost=lost))]
    for (robot, ball, rival), trace in contested_dribbles(mdp, base).items():
        others = tuple(sorted(field.neighbours(ball) - {robot, rival}))
        contested.append(Rule(Condition(robot, (ball,), (rival,), others, contested=True), trace,
                              None, canonical_count(trace, 1)))
    # Compressed apart: an on-ball row never merges with a contested one.
    rows = sorted((dataclasses.replace(r, id=None) for r in
                   (*contested, *compress(on_ball_traces(mdp)))),
                  key=lambda r: (r.condition.robot, r.condition.on_ball, r.condition.balls))
    n_contested = sum(r.condition.contested for r in rows)
    n_dribbles = sum(r.condition.contested and bool(r.condition.occupied) for r in rows)
    where = base_name or "the rules learned on the empty field (etkb learn rules)"
    header = (
        SITUATIONS_MARK[2:],
        f"on the {field.width}x{field.height} half field, from the MDP's exact values "
        "(docs/navigation.md, etkb.learner.synthesis.situations).",
        "contested, robot apart: the race model (a rival at the ball carries it a row",
        "toward the halfway line each step our robot is not beside it); robot next to the",
        "ball, one rival next to it: the first dribble out of the rival's reach. A rule",
        f"only where the reading of {where} is not a best move of them.",
        "robot B ball B: the robot on the ball's home dribbles it to a neighbour and stays.",
        f"{n_contested} contested rules ({n_dribbles} of them first dribbles), "
        f"{len(rows) - n_contested} on the ball's home.",
        "Regenerate: etkb learn situations",
        "etkb: noqa: W405 (the uncontested rules are the base's)",
    )
    return rule_file(tuple(rows), field, header)

"""Rules with a pass step: the half-field MDP with a teammate, and passing as an action.

The plain MDP (:mod:`etkb.learner.algorithm.mdp`) has one robot of ours and the ball.
A scenario with teammates gives the robot holding the ball one more action: the
**pass** ``b>t``, the ball kicked from its home ``b`` to the teammate on ``t``. This
module learns the rules that use it (``robot R ball B teammates T -> B>T-...``,
``docs/language.md``, "Passing to a teammate") from exact values of a model stated
here and in ``docs/navigation.md``, the simplest that is honest about what a pass
costs and gives:

* **Who holds the ball.** The robot next to the ball or on its home (the two cases
  where a trace lists where the ball goes); the teammate on ``t`` is an obstacle to
  every dribble, as in the plain model with ``t`` occupied.
* **When a pass goes through.** When no obstacle stands on the lane, the homes the
  line from ``b`` to ``t`` crosses (:meth:`etkb.field.Field.lane`). On the empty
  field of a general rule every lane is open; at run time the engine skips a pass
  whose lane an obstacle holds, and the rule's dribbles decide.
* **What a pass is worth.** Its own reward, ``pass_reward`` (default -0.5: half a
  dribble's step, since the ball rolls faster than a robot dribbles it; in the own
  match a 30 m pass takes some 18 ticks, a dribble across one 13-17 m home 17 to 23),
  then the teammate holds the ball on ``t`` and carries it on as the robot on the
  ball's home does (its best dribble, the plain model's value after it), with the
  passer's home now an obstacle; a teammate on a goal home scores (the robot on a goal
  home with the ball, ``Goal``). The receiver does not pass again in this model (one
  pass looked ahead). With ``pass_reward`` equal to the step's, a pass pays only where
  it saves a whole step.

A rule names a set of teammates' homes (one, two, up to ``teammates``) and is written
where a pass to one of them is worth more than the best dribble: its trace is the
passes worth more, best first, then the dribbling trace of the model with the
teammates' homes occupied (so a blocked lane falls back on the next pass, then on
the best dribble). Where a dribble is as good, no rule: the rules naming fewer
teammates, or none, decide. A rule naming two teammates beats the rules naming one
of them, so where both stand the engine reads the rule that knows both: the rules
for each alone do not clash there. With more teammates on the field than a rule
names, several rules hold with equal precedence (lint W407); for each robot and ball
the rules are written best pass first, and the engine takes the first that holds.

>>> from etkb.field import Field
>>> rules = pass_rules(Field(4, 4)).rules
>>> len(rules) > 0, all(r.trace.passes() for r in rules)
(True, True)
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ...field import Field
from ...lang.counting import canonical_count
from ...lang.syntax import Block, Condition, Item, Pass, Rule, RuleFile, Tie, Trace
from ...validate import number as number_of
from ...validate import whole
from ..algorithm.compress import rule_file
from ..algorithm.extract import EXACT_TOL, Tier, rank, trace_from_tiers
from ..algorithm.mdp import HalfFieldMDP, Rewards, check_learnable
from .solve import solve

__all__ = ["PassValue", "pass_values", "pass_rules", "PASSES_MARK", "MAX_TEAMMATES",
           "PASS_REWARD"]

PASSES_MARK = "# Rules with a pass step: the robot holding the ball and its teammates"
"""The first line of every file :func:`pass_rules` writes."""


@dataclass(frozen=True)
class PassValue:
    """One situation where passing beats dribbling, and the values behind it."""

    robot: int
    ball: int
    teammates: tuple[int, ...]
    """the teammates' homes the rule names"""
    passes: tuple[tuple[int, float], ...]
    """each teammate worth passing to, with the pass's value (a step, then the teammate
    carrying the ball on), best first"""
    dribble: float
    """the best dribble's value with the teammates' homes occupied (-inf: none)"""
    trace: Trace
    """the passes, then the dribbling trace with the teammates' homes occupied"""


def _values(mdp: HalfFieldMDP) -> np.ndarray:
    """V* of ``mdp``: 0 on terminal states, -inf where no goal can be reached."""
    q = np.asarray(solve(mdp))
    return np.where(mdp.tables.terminal, 0.0, q.max(axis=1))


def _carry_on(f: Field, rw: Rewards, v: np.ndarray, mdp: HalfFieldMDP, b: int,
              blocked: frozenset[int]) -> dict[int, float]:
    """``{home: value}`` of each dribble of the robot on the ball's home ``b``, homes of
    ``blocked`` left out: a goal home scores, else a step and the value after it."""
    out: dict[int, float] = {}
    for h in sorted(f.neighbours(b) - blocked):
        out[h] = rw.goal if mdp.terminal(b, h) else rw.step + float(v[mdp.index(b, h)])
    return out


def _receiver_value(f: Field, rw: Rewards, to: int, blocked: frozenset[int]) -> float:
    """What the ball is worth on the teammate's home ``to``, the homes of ``blocked``
    (the passer's, the other teammates') occupied."""
    if to in f.goals:
        return rw.goal  # the teammate on a goal home with the ball: Goal
    mdp = HalfFieldMDP(f, blocked, rw)
    values = _carry_on(f, rw, _values(mdp), mdp, to, blocked)
    return max(values.values(), default=-math.inf)


def _dribbles(f: Field, rw: Rewards, robot: int, ball: int, mates: frozenset[int]
              ) -> tuple[dict[int, float], HalfFieldMDP]:
    """The dribbles of the robot holding the ball, the teammates' homes occupied."""
    mdp = HalfFieldMDP(f, mates, rw)
    if robot == ball:
        return _carry_on(f, rw, _values(mdp), mdp, ball, mates), mdp
    q = np.asarray(solve(mdp))
    s = mdp.index(robot, ball)
    return {t.target: float(q[s, t.action]) for t in mdp.transitions(robot, ball)}, mdp


def _trace(mdp: HalfFieldMDP, robot: int, ball: int, passes: tuple[tuple[int, float], ...],
           dribbles: dict[int, float]) -> Trace:
    """The passes first (equal values a tie), then the dribbles as the learner prints
    them (the robot on the ball's home: nearest a goal home first inside a tier, as its
    plain rules are), the dribbles a descending block."""
    f, rw = mdp.field, mdp.rewards
    head: list[Item] = []
    for tier in rank(mdp, dict(passes), robot, ball):
        steps = tuple(Pass(ball, t) for t in tier.targets)
        head.append(steps[0] if len(steps) == 1 else Tie(steps))
    tiers = rank(mdp, dribbles, robot, ball)
    if robot == ball:
        tiers = tuple(Tier(t.value, tuple(sorted(t.targets, key=lambda h: (
            min(f.distance(h, g, rw.metric) for g in f.goals), h)))) for t in tiers)
    if not tiers:
        return Trace(tuple(head))
    tail: list[Item] = []
    for item in trace_from_tiers(tiers, robot, ball, True).items:
        tail.extend(item.items if isinstance(item, Block) else (item,))
    return Trace((*head, Block(tuple(tail))))  # type: ignore[arg-type]


MAX_TEAMMATES = 3
"""The most teammates :func:`pass_values` names in one rule (the rules grow as the
number of such sets of homes: 14 + 91 + 364 on 4 x 4)."""


PASS_REWARD = -0.5
"""The reward of a pass in the pass model: half a dribble's step (see the module doc)."""


def pass_values(field: Field, rewards: Rewards | None = None, *, teammates: int = 2,
                pass_reward: float = PASS_REWARD) -> list[PassValue]:
    """Every situation (the robot holding the ball, up to ``teammates`` teammates) where
    a pass beats the best dribble (see the module doc), robot-major."""
    f = check_learnable(field)
    number = whole(teammates, "teammates", low=1, high=MAX_TEAMMATES)
    cost = number_of(pass_reward, "pass_reward", high=0.0, finite=True)
    rw = rewards or Rewards()
    plain = HalfFieldMDP(f, frozenset(), rw)
    receivers: dict[tuple[int, frozenset[int]], float] = {}
    out: list[PassValue] = []
    for robot in f.homes:
        for ball in (robot, *sorted(f.neighbours(robot))):
            if ball in f.goals and (ball == robot or plain.terminal(robot, ball)):
                continue  # the robot scores: no pass is worth more than Goal
            others = [h for h in f.homes if h not in (robot, ball)]
            for k in range(1, number + 1):
                for team in itertools.combinations(others, k):
                    mates = frozenset(team)
                    dribbles, mdp = _dribbles(f, rw, robot, ball, mates)
                    best = max(dribbles.values(), default=-math.inf)
                    passes = []
                    for to in team:
                        if mates.intersection(f.lane(ball, to)):
                            continue  # another teammate stands on the lane
                        blocked = (mates - {to}) | {robot}
                        key = (to, blocked)
                        if key not in receivers:
                            receivers[key] = cost + _receiver_value(f, rw, to, blocked)
                        value = receivers[key]
                        if math.isfinite(value) and (not math.isfinite(best) or value > best
                                                     + EXACT_TOL * max(1.0, abs(best))):
                            passes.append((to, value))
                    if not passes:
                        continue  # a dribble is as good: the rules naming fewer decide
                    passes.sort(key=lambda p: (-p[1], p[0]))
                    out.append(PassValue(robot, ball, team, tuple(passes), best,
                                         _trace(mdp, robot, ball, tuple(passes), dribbles)))
    return out


def pass_rules(field: Field, *, rewards: Rewards | None = None, teammates: int = 2,
               pass_reward: float = PASS_REWARD) -> RuleFile:
    """The rules with a pass step (:func:`pass_values`), as one rule file in the
    learner's layout: one rule a situation."""
    found = pass_values(field, rewards, teammates=teammates, pass_reward=pass_reward)
    # For one robot and ball, the best pass first: where more teammates stand than a
    # rule names, the first of the rules that hold decides (lint W407).
    found.sort(key=lambda p: (p.robot, p.ball != p.robot, p.ball, -p.passes[0][1],
                              p.teammates))
    rules = tuple(Rule(Condition(p.robot, (p.ball,), teammates=p.teammates), p.trace, None,
                       canonical_count(p.trace, 1)) for p in found)
    on_ball = sum(p.robot == p.ball for p in found)
    header = (
        PASSES_MARK[2:],
        f"on the {field.width}x{field.height} half field, from the exact values of the "
        "pass model",
        "(docs/navigation.md, etkb.learner.synthesis.passes): the robot holding the ball",
        f"(next to it or on its home) passes to a teammate when the pass (reward "
        f"{pass_reward:g}) and then",
        "the teammate carrying the ball on is worth more than its best dribble; the",
        "dribbles follow, for a lane an obstacle holds. A rule for each set of up to",
        f"{teammates} teammates' homes where a pass pays: {len(rules)} rules, {on_ball} of "
        "them",
        "for the robot on the ball's home.",
        f"Regenerate: etkb learn passes --teammates {teammates} --pass-reward {pass_reward:g}",
        f"etkb: noqa: W407 (more than {teammates} teammates on the field: the first rule "
        "that holds decides)",
    )
    return rule_file(rules, field, header)

"""The navigation mode in the game: the levers that change how a decision is carried out.

The ``paper`` mode carries the knowledge base's decisions out as the paper's homes
say. The ``navigation`` mode keeps the rules and turns on levers (:data:`LEVERS`),
each measured alone and together in ``docs/football.md``:

``reading``
    the reading of the robot on the ball's home is kept while it stays there
    (:class:`etkb.control.StickyReading`);
``shoot``
    with the ball within :attr:`Levers.shot_range` of the goal centre and no field
    player of theirs within :attr:`Levers.clearance` of the line to the shot's aim,
    the robot shoots (the rules' ``Goal`` waits for a goal home, 13.6 m deep here);
``race``
    off the ball, with a rival within :attr:`Levers.contest_radius` of the ball, a
    walk toward a home becomes a run straight at the ball: walking home by home
    loses the race for it;
``evade``
    a dribble with a rival within :attr:`Levers.evade_radius` of the ball is carried
    around it (:func:`etkb.control.evasive_point`), the rival assumed to run at the
    ball;
``smooth``
    a dribble of the knowledge base is carried out as a smoothed path: the rules'
    trace from here is followed on (:func:`ball_way`: the ball's homes the engine's
    next decisions take it through, to the goal), and the ball is carried straight
    at the farthest of them it can reach on a line that crosses no occupied home and
    passes no field player of theirs within :attr:`Levers.clearance` (the shot's
    aim when the trace ends in a goal), instead of home by home.

The levers are those of the policy's registry (:mod:`etkb.policy.levers`) that the
``football`` world plays; the modes are the registry's. Every decider but
``scripted`` and ``builtin`` plays with the same levers (the heuristic "with the
same levers" of the navigation issue).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from ..control import cell_of, evasive_point, line_clear, onto, shot_aim
from ..mapping.geometry import HalfField
from ..policy import Choice
from ..policy.levers import MODES as POLICY_MODES
from ..policy.levers import check_levers, lever_names, mode_levers
from .adapter import Situation

__all__ = ["LEVERS", "MODES", "Levers", "navigate", "ball_way"]

LEVERS: tuple[str, ...] = lever_names("football")


@dataclass(frozen=True)
class Levers:
    """Which levers are on, and their parameters (see the module doc)."""

    on: frozenset[str] = frozenset()
    shot_range: float = 22.0
    """metres from the goal centre within which the robot shoots on a clear line"""
    clearance: float = 1.5
    """no field player of theirs this near the shot's line, metres"""
    contest_radius: float = 6.0
    """a rival this near a ball no one of ours has makes it a race, metres"""
    evade_radius: float = 6.0
    """a dribble evades the rivals this near the ball, metres"""
    evade_safe: float = 2.0
    evade_horizon: int = 8
    dribble_speed: float = 0.7
    """metres a step the carrier runs (sprinting, about 7 m/s)"""
    rival_speed: float = 0.7

    def __post_init__(self) -> None:
        object.__setattr__(self, "on", frozenset(self.on))
        check_levers(self.on, "football")

    @classmethod
    def of(cls, names: tuple[str, ...] | list[str]) -> Levers:
        return cls(frozenset(names))

    @property
    def reading(self) -> bool:
        return "reading" in self.on

    @property
    def mode(self) -> str:
        for name, levers in MODES.items():
            if levers.on == self.on:
                return name
        return "custom"


MODES: dict[str, Levers] = {name: Levers(mode_levers(name, "football")) for name in POLICY_MODES}


def ball_way(engine: Any, robot: int, ball: int, occupied: tuple[int, ...],
             limit: int = 12) -> tuple[int | None, ...]:
    """The ball's homes along the rules' trace from ``robot``, ``ball``: each next
    decision of ``engine`` with the robot where the dribble leaves it, ``None`` last for
    the trace's ``Goal``; it stops at a move without the ball, no legal move, a home met
    again or ``limit`` homes.

    >>> from etkb import Engine, paper_rules_path
    >>> ball_way(Engine.from_rule_file(paper_rules_path()), 14, 15, (3,))
    (11, 7, 2, None)
    """
    way: list[int | None] = []
    r, b = robot, ball
    for _ in range(limit):
        d = engine.decide(r, b, occupied)
        if not d.legal:
            break
        if d.goal:
            way.append(None)
            break
        if d.ball_to is None or d.ball_to in way or d.ball_to == ball:
            break
        way.append(d.ball_to)
        r, b = b, d.ball_to
    return tuple(way)


def _crosses(pitch: HalfField, a: tuple[float, float], b: tuple[float, float],
             blocked: frozenset[int]) -> bool:
    n = max(2, int(math.hypot(b[0] - a[0], b[1] - a[1]) / 2.0))
    for k in range(1, n + 1):
        t = k / n
        x, y = onto(pitch, a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
        if cell_of(pitch, x, y) in blocked:
            return True
    return False


def _smoothed(choice: Choice, s: Situation, pitch: HalfField, levers: Levers, engine: Any,
              aim: tuple[float, float]) -> Choice:
    v = s.view
    if choice.ball_to is None:
        return choice
    way = (choice.ball_to, *ball_way(engine, v.ball, choice.ball_to, v.occupied))
    ball = v.ball_position
    blocked = frozenset(v.occupied) - {v.ball}
    for home in reversed(way):
        target = aim if home is None else pitch.centre(home)
        # a rival at the ball's back is the race's business, not the way's
        d = math.hypot(target[0] - ball[0], target[1] - ball[1])
        start = ball if d <= 2.0 else (ball[0] + 2.0 * (target[0] - ball[0]) / d,
                                       ball[1] + 2.0 * (target[1] - ball[1]) / d)
        if line_clear(start, target, v.rivals, levers.clearance) and not _crosses(
                pitch, ball, target, blocked):
            if home == choice.ball_to:
                return choice
            return replace(choice, point=target,
                           note=f"the rules' way {'-'.join(str(h or 'goal') for h in way)}, "
                                f"carried straight at {home or 'the goal'}")
    return choice


def navigate(choice: Choice, s: Situation, pitch: HalfField, levers: Levers,
             engine: Any = None) -> Choice:
    """The choice to carry out this step, with ``levers`` (``engine``: the rules the
    decider asks, for ``smooth``)."""
    if not levers.on:
        return choice
    v = s.view
    bx, by = v.ball_position
    if not v.has_ball:
        if "race" in levers.on and choice.kind == "move" and any(
                math.hypot(r[0] - bx, r[1] - by) <= levers.contest_radius for r in v.rivals):
            return Choice("chase", rule="navigation: contested ball", kb=choice.kb,
                          note="a rival is near the ball: run straight at it")
        return choice
    aim = shot_aim(pitch, v.keeper[1] if v.keeper is not None else None)
    if "shoot" in levers.on and choice.kind != "shoot" \
            and math.hypot(aim[0] - bx, aim[1] - by) <= levers.shot_range \
            and line_clear((bx, by), aim, v.rivals, levers.clearance):
        return Choice("shoot", point=aim, rule="navigation: shoot", kb=choice.kb,
                      note=f"a clear line within {levers.shot_range:g} m of the goal: shoot")
    if "smooth" in levers.on and choice.kind == "dribble" and engine is not None \
            and choice.decision is not None:
        choice = _smoothed(choice, s, pitch, levers, engine, aim)
    if "evade" in levers.on and choice.kind == "dribble":
        near = [r for r in v.rivals if math.hypot(r[0] - bx, r[1] - by) <= levers.evade_radius]
        if near:
            target = choice.point if choice.point is not None else (
                pitch.centre(choice.ball_to) if choice.ball_to is not None
                else pitch.goal_centre)
            point = evasive_point((bx, by), target, near, speed=levers.dribble_speed,
                                  rival_speed=levers.rival_speed, safe=levers.evade_safe,
                                  horizon=levers.evade_horizon, length=pitch.length,
                                  half_width=pitch.width / 2)
            return replace(choice, point=point, ball_to=None,
                           note=f"carries the ball around a rival (toward home "
                                f"{choice.ball_to})")
    return choice

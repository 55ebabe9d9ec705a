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
``contested``
    off the ball, with a rival within :attr:`Levers.contest_radius` of the ball, a
    walk toward a home becomes a run straight at the ball: walking home by home
    loses the race for it;
``evade``
    a dribble with a rival within :attr:`Levers.evade_radius` of the ball is carried
    around it (:func:`etkb.control.evasive_point`), the rival assumed to run at the
    ball.

Every decider but ``scripted`` and ``builtin`` plays with the same levers (the
heuristic "with the same levers" of the navigation issue).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..control import evasive_point, line_clear, shot_aim
from ..mapping.geometry import HalfField
from ..policy import Choice
from .adapter import Situation

__all__ = ["LEVERS", "MODES", "Levers", "navigate"]

LEVERS: tuple[str, ...] = ("reading", "shoot", "contested", "evade")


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
        unknown = sorted(set(self.on) - set(LEVERS))
        if unknown:
            raise ValueError(f"levers must be among {', '.join(LEVERS)}, "
                             f"actual value: {', '.join(unknown)}")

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


MODES: dict[str, Levers] = {
    "paper": Levers(),
    "navigation": Levers(frozenset(LEVERS)),
}


def navigate(choice: Choice, s: Situation, pitch: HalfField, levers: Levers) -> Choice:
    """The choice to carry out this step, with ``levers``."""
    if not levers.on:
        return choice
    v = s.view
    bx, by = v.ball_position
    if not v.has_ball:
        if "contested" in levers.on and choice.kind == "move" and any(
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

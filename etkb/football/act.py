"""A choice carried out with the game's actions: a direction, sprint, dribble, a kick.

The continuous-world rules of the other worlds (:mod:`etkb.control`), in the game's
terms (:mod:`etkb.football.actions`):

- ``move``: run toward the chosen home's centre (or the choice's point), stepping
  around occupied homes (:func:`etkb.control.steer`) for a decider that reasons in
  homes; sprinting;
- ``chase``: run at where the ball will be a few steps on, sprinting;
- ``dribble``: with the ball, run toward the target home's centre (or point), around
  occupied homes; sprinting when no rival is within :data:`CLOSE` of the ball, else
  keeping it close (the game's ``dribble``); without it, run at the ball first;
- ``shoot``: with the ball, face the shot's aim (the choice's point, else inside the
  far post from the keeper, :func:`etkb.control.shot_aim`) and shoot; without it,
  run at the ball first;
- ``pass``: with the ball, face the teammate at the choice's point (a rule's pass
  step: the teammate on the choice's ``ball_to`` home, the nearest its centre) and
  pass (a short pass within :data:`SHORT` of it, a long one beyond); without it, run
  at the ball first;
- ``hold``: stand.

:func:`command_for` returns the :class:`~etkb.football.actions.Command` and a few
words of what the player does (the replay page's heading).
"""

from __future__ import annotations

import math

from ..control import cell_of, onto, shot_aim, steer, target_point
from ..mapping.geometry import HalfField
from ..policy import Choice
from .actions import Command, direction_of
from .adapter import Situation

__all__ = ["command_for", "mate_on", "CLOSE", "LEAD", "STEP", "SHORT"]

CLOSE = 4.0
"""a rival this near the ball makes the carrier keep it close (no sprint), metres"""
LEAD = 3
"""steps of the ball's own motion a chase runs ahead of it"""
STEP = 1.0
"""the length of the step the steering checks against occupied homes, metres"""
SHORT = 25.0
"""a pass to a teammate this near is a short pass, metres"""


def _toward(s: Situation, tx: float, ty: float, pitch: HalfField, avoid: bool) -> str | None:
    x, y = s.frame.me
    if math.hypot(tx - x, ty - y) < 0.5:
        return None
    if avoid:
        # The straight step first, as in every world: steered only when it would enter a
        # home another player stands in (steer tries turned headings only).
        here = s.robot_home
        blocked = s.taken - {here, s.view.ball}
        x0 = max(x, 0.0)
        d = math.hypot(tx - x0, ty - y)
        ahead = cell_of(pitch, *onto(pitch, x0 + STEP * (tx - x0) / d, y + STEP * (ty - y) / d)
                        ) if d > 1e-9 else here
        if ahead != here and ahead in blocked:
            nx, ny = steer(pitch, x0, y, tx, ty, STEP, here, blocked)
            if (nx, ny) != (x0, y):
                return direction_of(nx - x, ny - y)
    return direction_of(tx - x, ty - y)


def mate_on(s: Situation, pitch: HalfField, centres: list[tuple[float, float]], home: int
            ) -> tuple[float, float] | None:
    """Where our teammate on ``home`` stands (the nearest its centre), or None."""
    cx, cy = centres[home - 1]
    on = [p for p in s.frame.teammates
          if p[0] >= 0.0 and cell_of(pitch, *onto(pitch, *p)) == home]
    return min(on, key=lambda p: math.hypot(p[0] - cx, p[1] - cy), default=None)


def command_for(choice: Choice, s: Situation, pitch: HalfField, centres: list[tuple[float,
                float]], *, avoids_occupied: bool = True, taker: bool = False
                ) -> tuple[Command, str]:
    """The command that carries ``choice`` out in situation ``s``, and what it does
    (``taker``: our player takes a set piece, its ball at its feet although the game gives
    it no one)."""
    f, v = s.frame, s.view
    bx, by = f.ball_xy
    holds = v.has_ball or taker
    if choice.kind in ("dribble", "shoot", "pass") and not holds or choice.kind == "chase":
        lx, ly = bx + LEAD * f.ball_direction[0], by + LEAD * f.ball_direction[1]
        if choice.point is not None and choice.kind == "chase":
            lx, ly = choice.point
        d = direction_of(lx - f.me[0], ly - f.me[1]) if (lx, ly) != f.me else None
        return Command(d, sprint=True), "runs at the ball"
    if choice.kind == "shoot":
        gx, gy = choice.point if choice.point is not None else shot_aim(
            pitch, v.keeper[1] if v.keeper is not None else None)
        return Command(direction_of(gx - f.me[0], gy - f.me[1]), kick="shot"), "shoots"
    point = choice.point
    if choice.kind == "pass" and point is None and choice.ball_to is not None:
        point = mate_on(s, pitch, centres, choice.ball_to)
    if choice.kind == "pass" and point is not None:
        px, py = point
        far = math.hypot(px - bx, py - by) > SHORT
        return Command(direction_of(px - f.me[0], py - f.me[1]) if (px, py) != f.me else None,
                       kick="long_pass" if far else "short_pass"), "passes"
    if choice.kind == "hold":
        return Command(None), "stands"
    if choice.kind == "move":
        tx, ty = target_point(centres, choice.robot_to, choice.point)
        d = _toward(s, tx, ty, pitch, avoids_occupied)
        return Command(d, sprint=d is not None), (f"runs toward home {choice.robot_to}"
                                                  if choice.robot_to else "runs to a point")
    # a dribble with the ball
    tx, ty = target_point(centres, choice.ball_to, choice.point) \
        if choice.ball_to is not None or choice.point is not None else pitch.goal_centre
    d = _toward(s, tx, ty, pitch, avoids_occupied)
    close = any(math.hypot(r[0] - bx, r[1] - by) <= CLOSE for r in v.rivals) or (
        v.keeper is not None and math.hypot(v.keeper[0] - bx, v.keeper[1] - by) <= CLOSE)
    return Command(d, sprint=not close and d is not None, dribble=close), (
        f"carries the ball toward home {choice.ball_to}" if choice.ball_to
        else "carries the ball")

"""Ball and player kinematics of the match: simple, documented, in metres per tick.

The numbers default to the RoboCup 2D simulator's orders of magnitude (a tick is
one 100 ms cycle; ``player_speed_max`` 1.05 m/cycle, ``ball_speed_max`` 3 m/cycle,
``ball_decay`` 0.94) so that distances on the 52.5 m x 68 m half field feel right.
Nothing here is the simulator's physics: no stamina, no turning, no kick power
model. A player moves in a straight line toward a target at most ``speed`` per
tick; a free ball rolls and slows by ``ball_decay`` each tick; a carried ball
stays just in front of its carrier (a dribble); a shot is a kick toward the goal
with an angular error.

>>> step_toward(0.0, 0.0, 0.0, 4.0, 1.0)
(0.0, 1.0)
>>> step_toward(0.0, 0.0, 0.3, 0.4, 1.0)
(0.3, 0.4)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ..mapping.geometry import HalfField

__all__ = ["Physics", "Ball", "BallOutcome", "step_toward", "segment_distance", "crossing", "roll"]

BallOutcome = Literal["goal", "wide", "out", "back", "rolling"]
"""What a rolling ball did this tick: scored, crossed the goal line outside the
posts, crossed a touchline, crossed back over the halfway line, or still in play."""


@dataclass(frozen=True)
class Physics:
    """The kinematic constants of a match, per tick of play."""

    robot_speed: float = 1.0
    """our robots' top speed without the ball, m/tick"""
    dribble_speed: float = 0.75
    """our ball carrier's speed: slower than running free, as in the simulator"""
    control_radius: float = 1.0
    """a robot this close to a slow ball takes it under control, m"""
    control_max_ball_speed: float = 1.2
    """a ball faster than this cannot be trapped (a shot flies past), m/tick"""
    carry_offset: float = 0.7
    """a carried ball sits this far in front of its carrier, m"""
    shot_speed: float = 2.7
    """initial speed of a shot, m/tick (below the simulator's 3.0 maximum)"""
    shot_error: float = 0.06
    """standard deviation of a shot's direction error, radians"""
    pass_arrival: float = 1.0
    """the speed a pass is kicked to arrive with at its teammate, m/tick (under
    ``control_max_ball_speed``, so that the teammate traps it)"""
    ball_decay: float = 0.94
    """a free ball keeps this fraction of its speed each tick"""
    ball_stop: float = 0.05
    """a free ball slower than this stops, m/tick"""
    keeper_speed: float = 0.8
    """the goalkeeper's top speed along its line, m/tick"""
    defender_speed: float = 0.6
    """a defender's top speed, m/tick (slower than our robot, so it can be beaten)"""
    tackle_radius: float = 1.2
    """a rival this close to the ball may win it, m"""
    tackle_probability: float = 0.25
    """chance per tick that a rival within ``tackle_radius`` wins the ball"""
    catch_radius: float = 1.5
    """the goalkeeper reaches a ball passing this close, m"""
    catch_probability: float = 0.6
    """chance that the goalkeeper holds a ball it reaches"""

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if not isinstance(value, int | float) or isinstance(value, bool) or value < 0:
                raise ValueError(f"{name} must be a number >= 0, actual value: {value!r}")
        for name in ("tackle_probability", "catch_probability"):
            if getattr(self, name) > 1:
                raise ValueError(f"{name} must be a probability 0..1, "
                                 f"actual value: {getattr(self, name)!r}")
        if not 0 < self.ball_decay < 1:
            raise ValueError(f"ball_decay must lie strictly between 0 and 1, "
                             f"actual value: {self.ball_decay!r}")


@dataclass(slots=True)
class Ball:
    """The ball: position, velocity and who carries it (an agent index, or ``None``)."""

    x: float
    y: float
    vx: float = 0.0
    vy: float = 0.0
    owner: int | None = None

    @property
    def speed(self) -> float:
        return math.hypot(self.vx, self.vy)


def step_toward(x: float, y: float, tx: float, ty: float, speed: float) -> tuple[float, float]:
    """One tick's straight move from ``(x, y)`` toward ``(tx, ty)``, at most ``speed`` long."""
    dx, dy = tx - x, ty - y
    d = math.hypot(dx, dy)
    if d <= speed:
        return (tx, ty)
    k = speed / d
    return (x + dx * k, y + dy * k)


def segment_distance(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """Distance from point ``p`` to the segment ``a``-``b`` (a ball's path in one tick).

    >>> segment_distance(1.0, 1.0, 0.0, 0.0, 2.0, 0.0)
    1.0
    """
    dx, dy = bx - ax, by - ay
    dd = dx * dx + dy * dy
    t = 0.0 if dd == 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / dd))
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


def crossing(x0: float, y0: float, x1: float, y1: float, pitch: HalfField) -> BallOutcome:
    """Which line, if any, the ball's path from ``(x0, y0)`` to ``(x1, y1)`` crossed.

    The goal line is checked on the segment, so a fast shot cannot jump over it
    between two ticks: the ``y`` where the path meets ``x = length`` decides goal
    (strictly between the posts) or wide.

    >>> from etkb.mapping.geometry import RCSS
    >>> crossing(50.0, 0.0, 53.0, 1.0, RCSS), crossing(50.0, 10.0, 53.0, 10.0, RCSS)
    ('goal', 'wide')
    >>> crossing(10.0, 33.5, 10.5, 34.5, RCSS), crossing(0.5, 0.0, -0.1, 0.0, RCSS)
    ('out', 'back')
    """
    half = pitch.width / 2
    if x1 >= pitch.length and x1 > x0:
        y_cross = y0 + (pitch.length - x0) / (x1 - x0) * (y1 - y0)
        if abs(y_cross) > half:
            return "out"
        return "goal" if abs(y_cross) < pitch.goal_width / 2 else "wide"
    if abs(y1) > half:
        return "out"
    if x1 < 0:
        return "back"
    if x1 > pitch.length:  # moving back out over the goal line from beyond it: not play
        return "wide"
    return "rolling"


def roll(ball: Ball, pitch: HalfField, physics: Physics) -> BallOutcome:
    """Move a free ball one tick and slow it down; return which line it crossed, if any."""
    x0, y0 = ball.x, ball.y
    ball.x, ball.y = x0 + ball.vx, y0 + ball.vy
    ball.vx *= physics.ball_decay
    ball.vy *= physics.ball_decay
    if ball.vx * ball.vx + ball.vy * ball.vy < physics.ball_stop * physics.ball_stop:
        ball.vx = ball.vy = 0.0
    return crossing(x0, y0, ball.x, ball.y, pitch)

"""The rivals' behaviours: simple, deterministic targets, one function each.

Each behaviour looks at the positions of the tick (the ball, our robots, which of
them carries the ball, the field, and the rival's own kick-off station) and
returns the point its rival runs toward this tick; the match moves the rival
there at its top speed and lets it challenge for the ball when it is close
(:class:`~etkb.match.physics.Physics` ``tackle_radius`` / ``catch_radius``).

- ``keeper`` holds the goal line: it stands one metre in front of the line and
  follows the ball's ``y``, never leaving the goal mouth (posts minus half a metre).
- ``chaser`` chases the ball: it runs straight at it.
- ``zone`` holds a zone: it stays at its kick-off station and steps out toward the
  ball only while the ball is within ``ZONE_REACH`` metres of the station, the way a
  static obstacle of the paper's second stage would, with a tackle;
- ``marker`` marks: it stands goal-side of the nearest of our robots that does not
  carry the ball (two metres from him, toward the goal centre); when every robot
  of ours is on the ball (one attacker alone) it covers the shot instead, standing
  on the line from the ball to the goal centre a third of the way from the ball.

>>> from etkb.mapping.geometry import RCSS
>>> keeper((30.0, 20.0), (), None, RCSS)
(51.5, 6.51)
>>> chaser((30.0, 20.0), (), None, RCSS)
(30.0, 20.0)
>>> marker((22.5, 0.0), ((10.0, 0.0),), 0, RCSS)
(32.5, 0.0)
>>> zone((30.0, 20.0), (), None, RCSS, (40.0, 0.0)), zone((38.0, 3.0), (), None, RCSS, (40.0, 0.0))
((40.0, 0.0), (38.0, 3.0))
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Literal

from ..mapping.geometry import HalfField

__all__ = ["Role", "BEHAVIOURS", "ZONE_REACH", "keeper", "chaser", "marker", "zone"]

Role = Literal["keeper", "chaser", "marker", "zone"]
Point = tuple[float, float]
Behaviour = Callable[[Point, Sequence[Point], "int | None", HalfField, Point], Point]

ZONE_REACH = 6.0
"""a zone defender leaves its station only for a ball this close to it, metres"""


def keeper(ball: Point, ours: Sequence[Point], carrier: int | None, pitch: HalfField,
           station: Point = (0.0, 0.0)) -> Point:
    """Hold the goal line: one metre out, following the ball's ``y`` inside the posts."""
    # max(goal_width / 2 - 0.5, 0) and min(max(y, -reach), reach), written out (as max
    # and min choose: the first argument unless the other is strictly beyond it)
    reach = pitch.goal_width / 2 - 0.5
    if 0.0 > reach:
        reach = 0.0
    y = ball[1]
    if -reach > y:
        y = -reach
    if reach < y:
        y = reach
    return (pitch.length - 1.0, round(y, 6))


def chaser(ball: Point, ours: Sequence[Point], carrier: int | None, pitch: HalfField,
           station: Point = (0.0, 0.0)) -> Point:
    """Chase the ball: run straight at it."""
    return ball


def marker(ball: Point, ours: Sequence[Point], carrier: int | None, pitch: HalfField,
           station: Point = (0.0, 0.0)) -> Point:
    """Mark the nearest robot of ours off the ball, goal-side; alone, cover the shot."""
    gx, gy = pitch.goal_centre
    free = [p for i, p in enumerate(ours) if i != carrier]
    if free:
        # The nearest free robot to the ball is the likeliest receiver of a pass.
        px, py = min(free, key=lambda p: math.hypot(p[0] - ball[0], p[1] - ball[1]))
        dx, dy = gx - px, gy - py
        d = math.hypot(dx, dy) or 1.0
        return (px + 2.0 * dx / d, py + 2.0 * dy / d)
    return (ball[0] + (gx - ball[0]) / 3.0, ball[1] + (gy - ball[1]) / 3.0)


def zone(ball: Point, ours: Sequence[Point], carrier: int | None, pitch: HalfField,
         station: Point = (0.0, 0.0)) -> Point:
    """Hold the station; step out at a ball within ``ZONE_REACH`` of it."""
    if math.hypot(ball[0] - station[0], ball[1] - station[1]) <= ZONE_REACH:
        return ball
    return station


BEHAVIOURS: dict[str, Behaviour] = {"keeper": keeper, "chaser": chaser, "marker": marker,
                                    "zone": zone}
"""Every rival role by name."""

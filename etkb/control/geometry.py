"""Occupancy and clear lines from positions, not from cell membership alone.

The discrete model knows a rival only by the home it stands in: on the 4 x 4 grid
one rival closes a whole 13 m x 17 m home, and a rival a metre across the border
of the next home closes nothing. The navigation mode of the own match and of the
simulator client reads occupancy from the positions as well (a documented rule of
the continuous world, not of the paper):

- :func:`geometric_blocked`: a candidate home counts as blocked when a rival stands
  within ``centre_radius`` of its centre, or within ``path_radius`` of the straight
  line from where the move starts (the robot for a walk, the ball for a dribble) to
  that centre, beyond the first metres of the line (a rival beside the ball is the
  contested ball's business, not a blocked home);
- :func:`line_clear`: nothing stands within ``clearance`` of a segment (the shot's
  path to the goal);
- :func:`contested`: a rival stands within ``radius`` of the ball.

>>> line_clear((40.0, 0.0), (52.5, 6.0), [(46.0, 3.0)], 1.5)
False
>>> line_clear((40.0, 0.0), (52.5, 6.0), [(46.0, -3.0)], 1.5)
True
>>> contested((30.0, 0.0), [(31.0, 1.0)], 2.0), contested((30.0, 0.0), [(35.0, 0.0)], 2.0)
(True, False)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

__all__ = ["point_segment_distance", "line_clear", "contested", "geometric_blocked",
           "evasive_point", "EVASION_TURNS"]

Point = tuple[float, float]


def point_segment_distance(p: Point, a: Point, b: Point) -> float:
    """Distance from ``p`` to the segment ``a``-``b``.

    >>> point_segment_distance((1.0, 1.0), (0.0, 0.0), (2.0, 0.0))
    1.0
    """
    dx, dy = b[0] - a[0], b[1] - a[1]
    dd = dx * dx + dy * dy
    t = 0.0 if dd == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / dd))
    return math.hypot(p[0] - (a[0] + t * dx), p[1] - (a[1] + t * dy))


def line_clear(a: Point, b: Point, points: Iterable[Point], clearance: float) -> bool:
    """Whether no point of ``points`` lies within ``clearance`` of the segment ``a``-``b``
    (:func:`point_segment_distance` written out, the segment's numbers taken once: the
    levers ask it of every rival on most steps with the ball)."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    dd = dx * dx + dy * dy
    hypot = math.hypot
    for p in points:
        px, py = p[0], p[1]
        if dd == 0:
            t = 0.0
        else:
            t = ((px - ax) * dx + (py - ay) * dy) / dd
            t = t if t < 1.0 else 1.0
            t = t if t > 0.0 else 0.0
        if hypot(px - (ax + t * dx), py - (ay + t * dy)) <= clearance:
            return False
    return True


def contested(ball: Point, rivals: Iterable[Point], radius: float) -> bool:
    """Whether a rival stands within ``radius`` of the ball."""
    return any(math.hypot(p[0] - ball[0], p[1] - ball[1]) <= radius for p in rivals)


def geometric_blocked(centres: Sequence[Point], candidates: Iterable[int], start: Point,
                      rivals: Sequence[Point], *, centre_radius: float, path_radius: float,
                      skip: float = 3.0) -> frozenset[int]:
    """The candidate homes a rival blocks by position (see the module doc).

    ``centres[h - 1]`` is the centre of home ``h``; ``start`` is where the move
    begins. The first ``skip`` metres of the line are not checked: a rival there is
    next to the robot or the ball whatever home it goes to.
    """
    out: set[int] = set()
    for h in candidates:
        c = centres[h - 1]
        dx, dy = c[0] - start[0], c[1] - start[1]
        d = math.hypot(dx, dy)
        a = start if d <= skip else (start[0] + skip * dx / d, start[1] + skip * dy / d)
        for p in rivals:
            if math.hypot(p[0] - c[0], p[1] - c[1]) <= centre_radius \
                    or (d > skip and point_segment_distance(p, a, c) <= path_radius):
                out.add(h)
                break
    return frozenset(out)


EVASION_TURNS = tuple(math.radians(a) * s for a in range(0, 181, 15) for s in (1, -1))[1:]
"""Headings tried by :func:`evasive_point`, off the straight one: 0, +-15 ... +-180 degrees."""


def evasive_point(ball: Point, target: Point, rivals: Sequence[Point], *, speed: float,
                  rival_speed: float, safe: float, horizon: int, length: float,
                  half_width: float, reach: float = 5.0, ahead: Point | None = None) -> Point:
    """Where to carry the ball so that no rival running at it comes within ``safe``.

    Each heading of :data:`EVASION_TURNS` off the line to ``target`` is played
    ``horizon`` ticks ahead: the ball goes ``speed`` a tick along it and every rival
    runs ``rival_speed`` a tick straight at the ball (as a chaser does). The heading
    kept is the one nearest the target's whose closest approach stays above
    ``safe`` and which stays on the field (a metre inside the touchlines and the
    halfway line); when none does, the one with the largest closest approach.
    Returns the point ``reach`` metres along it. With ``ahead`` (the goal), a heading
    that goes away from it (more than 90 degrees off the line from the ball to it) is
    tried only after every other.

    >>> evasive_point((20.0, 0.0), (40.0, 0.0), [(30.0, 0.0)], speed=0.75, rival_speed=0.6,
    ...               safe=2.0, horizon=10, length=52.5, half_width=34.0)[1] != 0.0
    True
    """
    base = math.atan2(target[1] - ball[1], target[0] - ball[0])
    headings = [base + turn for turn in EVASION_TURNS]
    if ahead is not None:
        # Off the goal's line by the angle itself, not by a dot product's sign: a
        # heading square to it (90 degrees off, which a carry at the goal tries) is
        # toward it or across, whatever the rounding.
        goal = math.atan2(ahead[1] - ball[1], ahead[0] - ball[0])
        on = [a for a in headings
              if abs(math.remainder(a - goal, math.tau)) <= math.pi / 2 + 1e-9]
        headings = on + [a for a in headings if a not in on]
    best: tuple[float, float] | None = None  # (closest approach, heading) of the fallback
    for a in headings:
        ux, uy = math.cos(a), math.sin(a)
        # A heading whose approach falls to the fallback's is neither kept nor returned
        # (the fallback's is below ``safe``): stop playing it there.
        floor = -math.inf if best is None else best[0]
        closest = _approach(ball, speed * ux, speed * uy, rivals, rival_speed, horizon,
                            length, half_width - 1.0, floor)
        if closest is None:
            continue
        if closest >= safe:
            return (ball[0] + reach * ux, ball[1] + reach * uy)
        if closest > floor:
            best = (closest, a)
    a = base if best is None else best[1]
    return (ball[0] + reach * math.cos(a), ball[1] + reach * math.sin(a))


def _approach(ball: Point, sx: float, sy: float, rivals: Sequence[Point], rival_speed: float,
              horizon: int, length: float, side: float, floor: float) -> float | None:
    """The closest any rival running ``rival_speed`` a tick straight at the ball comes to it
    while the ball goes ``(sx, sy)`` a tick for ``horizon`` ticks; None when the ball
    leaves the field (``x`` below 1 or beyond ``length``, ``|y|`` beyond ``side``). Once
    the approach is at or below ``floor`` the heading is lost either way, so that much is
    returned then (or None, no matter which: the caller keeps neither). The rivals run
    independently of one another, so each is played out alone."""
    if not rivals:
        return _chase(ball, sx, sy, (math.inf, math.inf), rival_speed, horizon, length, side,
                      floor)
    closest = math.inf
    for rival in rivals:
        c = _chase(ball, sx, sy, rival, rival_speed, horizon, length, side, floor)
        if c is None or c <= floor:
            return c
        closest = c if c < closest else closest
    return closest


def _chase(ball: Point, sx: float, sy: float, rival: Point, rival_speed: float, horizon: int,
           length: float, side: float, floor: float) -> float | None:
    """:func:`_approach` of one rival (one at infinity: the ball's way alone). The innermost
    loop of the evasive carry, written without calls but ``hypot``."""
    bx, by = ball
    rx, ry = rival[0], rival[1]
    hypot = math.hypot
    closest = math.inf
    for _ in range(horizon):
        nx = bx + sx
        ny = by + sy
        if nx < 1.0 or ny > side or -ny > side or nx > length:
            return None
        dx = bx - rx
        dy = by - ry
        d = hypot(dx, dy)
        if d > 1e-9:
            step = rival_speed if rival_speed < d else d
            rx += step * dx / d
            ry += step * dy / d
        c = hypot(nx - rx, ny - ry)
        if c < closest:
            closest = c
            if closest <= floor:
                return closest
        bx = nx
        by = ny
    return closest

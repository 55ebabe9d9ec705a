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
    """Whether no point of ``points`` lies within ``clearance`` of the segment ``a``-``b``."""
    return all(point_segment_distance(p, a, b) > clearance for p in points)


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
                  half_width: float, reach: float = 5.0) -> Point:
    """Where to carry the ball so that no rival running at it comes within ``safe``.

    Each heading of :data:`EVASION_TURNS` off the line to ``target`` is played
    ``horizon`` ticks ahead: the ball goes ``speed`` a tick along it and every rival
    runs ``rival_speed`` a tick straight at the ball (as a chaser does). The heading
    kept is the one nearest the target's whose closest approach stays above
    ``safe`` and which stays on the field (a metre inside the touchlines and the
    halfway line); when none does, the one with the largest closest approach.
    Returns the point ``reach`` metres along it.

    >>> evasive_point((20.0, 0.0), (40.0, 0.0), [(30.0, 0.0)], speed=0.75, rival_speed=0.6,
    ...               safe=2.0, horizon=10, length=52.5, half_width=34.0)[1] != 0.0
    True
    """
    base = math.atan2(target[1] - ball[1], target[0] - ball[0])
    best: tuple[float, float] | None = None  # (closest approach, heading) of the fallback
    for turn in EVASION_TURNS:
        a = base + turn
        ux, uy = math.cos(a), math.sin(a)
        track = _carried(ball, speed * ux, speed * uy, horizon, length, half_width)
        if track is None:
            continue
        # A heading whose approach falls to the fallback's is neither kept nor returned
        # (the fallback's is below ``safe``): stop playing it there.
        floor = -math.inf if best is None else best[0]
        closest = _closest(track, rivals, rival_speed, floor)
        if closest >= safe:
            return (ball[0] + reach * ux, ball[1] + reach * uy)
        if closest > floor:
            best = (closest, a)
    a = base if best is None else best[1]
    return (ball[0] + reach * math.cos(a), ball[1] + reach * math.sin(a))


def _carried(ball: Point, sx: float, sy: float, horizon: int, length: float,
             half_width: float) -> list[tuple[float, float, float, float]] | None:
    """The ball's ``horizon`` ticks of ``(sx, sy)`` a tick, each as (from x, from y, to x,
    to y), or None when it leaves the field (the rivals run independently of one another
    toward it, so the ball's way comes first)."""
    bx, by = ball
    track = []
    for _ in range(horizon):
        nx, ny = bx + sx, by + sy
        if nx < 1.0 or abs(ny) > half_width - 1.0 or nx > length:
            return None
        track.append((bx, by, nx, ny))
        bx, by = nx, ny
    return track


def _closest(track: list[tuple[float, float, float, float]], rivals: Sequence[Point],
             rival_speed: float, floor: float) -> float:
    """The closest any rival running ``rival_speed`` a tick at the ball comes to it along
    ``track``; once at or below ``floor``, that much (the caller has no use for less)."""
    closest = math.inf
    for rx, ry in rivals:
        for bx, by, nx, ny in track:
            dx, dy = bx - rx, by - ry
            d = math.hypot(dx, dy)
            step = min(rival_speed, d)
            if d > 1e-9:
                rx += step * dx / d
                ry += step * dy / d
            c = math.hypot(nx - rx, ny - ry)
            if c < closest:
                closest = c
                if closest <= floor:
                    return closest
    return closest

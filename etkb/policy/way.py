"""The rules' way from a situation, and the geometry of carrying it out straight.

A trace of the knowledge base is a walk home by home (the paper's fourth stage).
Carried out home by home in a continuous world, it goes from one home's centre to the
next. The ``smooth`` lever (:mod:`etkb.policy.levers`) follows the rules' trace on from
here (:func:`ball_way`: the ball's homes the engine's next decisions take it through)
and carries the ball straight at the farthest point of that way a straight line
reaches without passing through an occupied home (:func:`hits_box`): a home's centre,
or a point of the edge between two homes of the way (:func:`gate`). The trace decides
which homes the ball goes through; the line only cuts the corners between them.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["ball_way", "hits_box", "gate", "Box"]

Point = tuple[float, float]
Box = tuple[float, float, float, float]
"""``(x_min, x_max, y_min, y_max)``: a home's cell"""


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


def hits_box(a: Point, b: Point, box: Box) -> bool:
    """Whether the segment from ``a`` to ``b`` passes through the inside of ``box``
    (Liang-Barsky clipping; touching its border is not passing through).

    >>> hits_box((0.0, 0.0), (4.0, 4.0), (1.0, 2.0, 1.0, 2.0))
    True
    >>> hits_box((0.0, 0.0), (4.0, 0.0), (1.0, 2.0, 1.0, 2.0))
    False
    """
    x0, x1, y0, y1 = box
    t0, t1 = 0.0, 1.0
    dx, dy = b[0] - a[0], b[1] - a[1]
    for p, q in ((-dx, a[0] - x0), (dx, x1 - a[0]), (-dy, a[1] - y0), (dy, y1 - a[1])):
        if p == 0.0:
            if q <= 0.0:
                return False
            continue
        t = q / p
        if p < 0.0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
        if t0 >= t1:
            return False
    return True


def gate(a: Box, b: Box, *, margin: float = 1.5, depth: float = 1.0,
         step: float = 2.0) -> list[Point]:
    """Points to aim at to go from cell ``a`` into the neighbour cell ``b``: along the
    edge they share, ``margin`` from its ends and ``depth`` inside ``b`` (the shared
    corner, ``depth`` inside ``b`` diagonally, for cells that meet at a corner only).

    >>> gate((0.0, 10.0, 0.0, 10.0), (10.0, 20.0, 0.0, 10.0), margin=2.0, step=3.0)
    [(11.0, 2.0), (11.0, 5.0), (11.0, 8.0)]
    """
    ax0, ax1, ay0, ay1 = a
    bx0, bx1, by0, by1 = b
    lo_x, hi_x = max(ax0, bx0), min(ax1, bx1)
    lo_y, hi_y = max(ay0, by0), min(ay1, by1)
    sx = 1.0 if bx0 >= ax1 else -1.0 if bx1 <= ax0 else 0.0
    sy = 1.0 if by0 >= ay1 else -1.0 if by1 <= ay0 else 0.0
    if sx and sy:  # a corner only
        k = depth / math.sqrt(2.0)
        return [(lo_x + sx * k, lo_y + sy * k)]
    if sx:  # the shared edge runs along y at x = lo_x
        ys = _samples(lo_y + margin, hi_y - margin, step)
        return [(lo_x + sx * depth, y) for y in ys]
    xs = _samples(lo_x + margin, hi_x - margin, step)
    return [(x, lo_y + sy * depth) for x in xs]


def _samples(lo: float, hi: float, step: float) -> list[float]:
    if hi <= lo:
        return [(lo + hi) / 2]
    n = max(1, round((hi - lo) / step))
    return [lo + (hi - lo) * k / n for k in range(n + 1)]

"""The rules' way from a situation, and the farthest home of it a straight carry reaches.

A trace of the knowledge base is a walk home by home (the paper's fourth stage).
Carried out home by home in a continuous world, it zig-zags between the homes'
centres. The ``smooth`` lever (:mod:`etkb.policy.levers`) follows the rules' trace
on from here (:func:`ball_way`: the ball's homes the engine's next decisions take it
through) and carries the ball straight at the farthest of them that a straight line
reaches without entering an occupied home (:func:`farthest_reachable`). The trace
decides where the ball goes; the line only skips the homes the robot can see past.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["ball_way", "crosses", "farthest_reachable"]

Point = tuple[float, float]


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


def crosses(home_of: Callable[[float, float], int], a: Point, b: Point,
            blocked: frozenset[int] | set[int], step: float = 0.5) -> bool:
    """Whether the straight way from ``a`` to ``b`` enters one of the ``blocked`` homes
    (``home_of(x, y)``: the home of a point), looked at every ``step`` metres."""
    if not blocked:
        return False
    n = max(1, int(math.dist(a, b) / step))
    for k in range(1, n + 1):
        t = k / n
        if home_of(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])) in blocked:
            return True
    return False


def farthest_reachable(start: Point, targets: Sequence[Point],
                       clear: Callable[[Point, Point], bool]) -> int | None:
    """The index of the last of ``targets`` (a way's points, in order) that the straight
    line from ``start`` reaches with ``clear(start, target)``, or ``None``.

    >>> farthest_reachable((0.0, 0.0), [(1.0, 0.0), (2.0, 0.0), (3.0, 1.0)],
    ...                    lambda a, b: b[1] == 0.0)
    1
    """
    for k in range(len(targets) - 1, -1, -1):
        if clear(start, targets[k]):
            return k
    return None

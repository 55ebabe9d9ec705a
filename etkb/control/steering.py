"""Walking toward a point around occupied place homes, on a half field in metres.

A robot that reasons in homes must not cut through the homes beside its way (a
straight run from one home's centre to a diagonal neighbour's clips two others).
:func:`steer` turns a step's heading by growing angles, either way, until the step
stays out of the occupied homes; if no heading does, the robot waits.

>>> from etkb.mapping.geometry import RCSS
>>> cell_of(RCSS, 50.0, -1.0), cell_of(RCSS, 1.0, 33.0)
(2, 16)
"""

from __future__ import annotations

import math
from collections.abc import Set

from ..mapping.geometry import HalfField

__all__ = ["TURNS", "cell_of", "onto", "steer"]

TURNS = tuple(s * math.radians(a) for a in (20, 40, 60, 80, 100) for s in (1, -1))
"""Headings tried, in order, when the straight step would enter an occupied home."""


def cell_of(pitch: HalfField, x: float, y: float) -> int:
    """The grid home of a position on the field (the grid mapper's rule, in floats)."""
    length, cell_length, half, cell_width, width, height = pitch.cell_numbers
    row = int((length - x) / cell_length)
    if row > height - 1:  # on the halfway line (a comparison: min() costs a call)
        row = height - 1
    col = int((y + half) / cell_width)
    if col > width - 1:  # on the far touchline
        col = width - 1
    return row * width + col + 1


def onto(pitch: HalfField, x: float, y: float) -> tuple[float, float]:
    """The point clipped onto the half field."""
    half = pitch.width / 2
    return (min(max(x, 0.0), pitch.length), min(max(y, -half), half))


def steer(pitch: HalfField, x: float, y: float, tx: float, ty: float, speed: float,
          here: int, blocked: Set[int]) -> tuple[float, float]:
    """A step of ``speed`` from ``(x, y)`` toward ``(tx, ty)`` that enters no ``blocked`` home.

    The straight heading is turned by 20, 40 ... 100 degrees either way (:data:`TURNS`);
    the first step that stays in ``here`` or enters a free home is taken. When none
    does, the robot stays where it is.
    """
    heading = math.atan2(ty - y, tx - x)
    for turn in TURNS:
        a = heading + turn
        nx, ny = onto(pitch, x + speed * math.cos(a), y + speed * math.sin(a))
        cell = cell_of(pitch, nx, ny)
        if cell == here or cell not in blocked:
            return (nx, ny)
    return (x, y)

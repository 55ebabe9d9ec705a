"""The points a decision goes for: a home's centre, the carried ball, the shot's aim.

>>> from etkb.mapping.geometry import RCSS
>>> shot_aim(RCSS, keeper_y=None)
(52.5, 0.0)
>>> shot_aim(RCSS, keeper_y=1.0)
(52.5, -6.01)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..mapping.geometry import HalfField

__all__ = ["target_point", "carry_position", "shot_aim"]


def target_point(centres: Sequence[tuple[float, float]], home: int | None,
                 point: tuple[float, float] | None = None) -> tuple[float, float]:
    """Where a move goes: ``point`` if given, else the centre of ``home``."""
    if point is not None:
        return point
    if home is None:
        raise ValueError("home must be a place home when no point is given, actual value: None")
    return centres[home - 1]


def carry_position(x: float, y: float, tx: float, ty: float, offset: float
                   ) -> tuple[float, float] | None:
    """The carried ball's place: ``offset`` in front of its carrier, toward the target.

    ``None`` when the carrier stands on the target (the ball stays where it is).
    """
    dx, dy = tx - x, ty - y
    d = math.hypot(dx, dy)
    if d > 1e-9:
        return (x + offset * dx / d, y + offset * dy / d)
    return None


def shot_aim(pitch: HalfField, keeper_y: float | None) -> tuple[float, float]:
    """The shot's aim: the goal centre, or inside the far post from a keeper at ``keeper_y``."""
    gx, gy = pitch.goal_centre
    if keeper_y is not None:
        aim = max(pitch.goal_width / 2 - 1.0, 0.0)
        gy += -aim if keeper_y >= 0 else aim
    return (gx, gy)

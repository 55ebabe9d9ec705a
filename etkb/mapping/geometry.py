"""Continuous coordinates of the half field and the place-home grid laid over it.

The default frame is the RoboCup 2D simulator's right half, seen by the team that
attacks it (the simulator's left team, which attacks +x):

- ``x`` runs from 0 at the halfway line to ``length`` (52.5 m) at the goal line;
- ``y`` runs from ``-width / 2`` to ``+width / 2`` (-34 m to 34 m);
- the goal centre is ``(length, 0)`` and the posts are at ``y = +-goal_width / 2``
  (+-7.01 m).

Which side is "left": the simulator's ``y`` points down the screen, so for a player
facing the goal (+x) negative ``y`` is on the player's left. Home 1 (goal row, first
column) is therefore the cell at the goal line with the most negative ``y``; columns
run towards +y and rows run from the goal line (row 0) to the halfway line. On the
paper's 4 x 4 field::

       y = -34        y = 0         y = +34
    x = 52.5  | 1 | 2 || 3 | 4 |   <- goal line, goal mouth y in [-7.01, 7.01]
              | 5 | 6 |  7 | 8 |
              | 9 |10 | 11 |12 |
    x = 0     |13 |14 | 15 |16 |   <- halfway line

so the goal homes 2 and 3 (``y`` in [-17, 0] and [0, 17]) cover the goal mouth. The
grid is a regular lattice, so a position's cell is also its nearest home centre: the
fixed grid and nearest-centre mapping agree (see :mod:`etkb.mapping.grid`).

>>> g = HalfField()
>>> g.home_of(52.0, -6.0), g.home_of(52.0, 6.0), g.home_of(1.0, 33.0)
(2, 3, 16)
>>> g.centre(1)
(45.9375, -25.5)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..field import DEFAULT_FIELD, Field

__all__ = ["HalfField", "RCSS", "SSL_DIV_A", "SSL_DIV_B", "Outside"]

Outside = Literal["raise", "clip"]
"""What to do with a position beyond ``margin`` outside the half field."""


@dataclass(frozen=True)
class HalfField:
    """A half field in metres with a :class:`~etkb.field.Field` grid of place homes on it."""

    length: float = 52.5
    """distance from the halfway line (x = 0) to the goal line (x = length), metres"""
    width: float = 68.0
    """touchline to touchline (y from -width/2 to width/2), metres"""
    goal_width: float = 14.02
    """distance between the goal posts, centred on y = 0, metres"""
    grid: Field = field(default=DEFAULT_FIELD)
    """the place homes laid over the half field (the paper's 4 x 4 by default)"""
    margin: float = 5.0
    """positions at most this far outside the lines are clipped onto the field
    (a ball that just crossed the goal line, a player by the touchline); further out
    is an error unless the caller asks to clip everything"""

    def __post_init__(self) -> None:
        for name in ("length", "width", "goal_width"):
            value = getattr(self, name)
            if not _finite_number(value) or value <= 0:
                raise ValueError(f"{name} must be a positive number of metres, "
                                 f"actual value: {value!r}")
        if not _finite_number(self.margin) or self.margin < 0:
            raise ValueError(f"margin must be a number of metres >= 0, "
                             f"actual value: {self.margin!r}")
        if self.goal_width > self.width:
            raise ValueError(f"goal_width must not exceed width {self.width}, "
                             f"actual value: {self.goal_width!r}")
        if not isinstance(self.grid, Field):
            raise ValueError(f"grid must be an etkb.field.Field, actual value: {self.grid!r}")
        # The engine scores when the ball enters a goal home, so the goal homes must
        # cover the whole goal mouth and be one contiguous run of the goal row.
        cols = sorted(self.grid.cell(g)[1] for g in self.grid.goals)
        if cols != list(range(cols[0], cols[-1] + 1)):
            raise ValueError(f"grid goal homes must be adjacent cells, "
                             f"actual value: {self.grid.goals}")
        low = -self.width / 2 + cols[0] * self.cell_width
        high = -self.width / 2 + (cols[-1] + 1) * self.cell_width
        half = self.goal_width / 2
        if low > -half + 1e-9 or high < half - 1e-9:
            raise ValueError(
                f"goal_width {self.goal_width:g} is too wide for this grid: the goal homes "
                f"{self.grid.goals} cover y in [{low:g}, {high:g}], which does not contain "
                f"the goal mouth [{-half:g}, {half:g}]"
            )

    # -- the grid ----------------------------------------------------------------

    @property
    def n_homes(self) -> int:
        """The number of place homes."""
        return self.grid.size

    @property
    def cell_length(self) -> float:
        """Extent of one home along x (towards the goal), metres."""
        return self.length / self.grid.height

    @property
    def cell_width(self) -> float:
        """Extent of one home along y (across the field), metres."""
        return self.width / self.grid.width

    @cached_property
    def cell_numbers(self) -> tuple[float, float, float, float, int, int]:
        """``(length, cell_length, width / 2, cell_width, grid width, grid height)``: what
        finding a position's cell reads, kept (a world asks it several times a tick)."""
        return (self.length, self.cell_length, self.width / 2, self.cell_width,
                self.grid.width, self.grid.height)

    @property
    def goal_centre(self) -> tuple[float, float]:
        """The centre of the goal mouth."""
        return (self.length, 0.0)

    @property
    def posts(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The goal posts, left (negative y) first."""
        return ((self.length, -self.goal_width / 2), (self.length, self.goal_width / 2))

    def centre(self, home: int) -> tuple[float, float]:
        """The centre ``(x, y)`` of a home, metres."""
        row, col = self.grid.cell(home)
        return (float(self.length - (row + 0.5) * self.cell_length),
                float(-self.width / 2 + (col + 0.5) * self.cell_width))

    @cached_property
    def centres(self) -> NDArray[np.float64]:
        """All home centres as an ``(n_homes, 2)`` array; row ``h - 1`` is home ``h``."""
        out = np.array([self.centre(h) for h in self.grid.homes], dtype=np.float64)
        out.setflags(write=False)
        return out

    def log_dict(self) -> dict[str, object]:
        """The pitch as a match log's header writes it (every world's, read by the replay
        page): its size, goal mouth, grid and goal homes."""
        return {"length": self.length, "width": self.width, "goal_width": self.goal_width,
                "grid": [self.grid.width, self.grid.height], "goals": list(self.grid.goals)}

    def bounds(self, home: int) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` of a home's cell, metres."""
        row, col = self.grid.cell(home)
        x_max = self.length - row * self.cell_length
        y_min = -self.width / 2 + col * self.cell_width
        return (x_max - self.cell_length, x_max, y_min, y_min + self.cell_width)

    # -- positions -> homes ------------------------------------------------------

    def contains(self, x: float, y: float) -> bool:
        """True when ``(x, y)`` lies on the half field, lines included."""
        return 0.0 <= x <= self.length and -self.width / 2 <= y <= self.width / 2

    def clip(self, points: ArrayLike, *, outside: Outside = "raise",
             name: str = "points") -> NDArray[np.float64]:
        """Return ``points`` as an ``(n, 2)`` float array moved onto the field.

        Points within :attr:`margin` outside the lines are clipped to the nearest
        point of the field; points further out raise ``ValueError`` naming ``name``,
        or are clipped too when ``outside="clip"`` (e.g. players in the other half).
        Non-finite coordinates always raise.
        """
        xy = as_points(points, name=name)
        if outside not in ("raise", "clip"):
            raise ValueError(f"outside must be 'raise' or 'clip', actual value: {outside!r}")
        lo = np.array([0.0, -self.width / 2])
        hi = np.array([self.length, self.width / 2])
        clipped = np.clip(xy, lo, hi)
        if outside == "raise" and xy.size:
            far = np.abs(xy - clipped).max(axis=1) > self.margin
            if far.any():
                i = int(np.argmax(far))
                raise ValueError(
                    f"{name} must lie on the half field x in [0, {self.length:g}], "
                    f"y in [{-self.width / 2:g}, {self.width / 2:g}] (or within {self.margin:g} m "
                    f"of it), actual value at index {i}: ({xy[i, 0]:g}, {xy[i, 1]:g})"
                )
        return clipped

    def onto(self, points: ArrayLike) -> NDArray[np.float64]:
        """``points`` as an ``(n, 2)`` float array, each beyond a line (our own half too)
        moved onto the nearest point of the field: a world's own positions every cycle,
        with none of :meth:`clip`'s checks."""
        xy = np.array(points, dtype=np.float64)
        half = self.width / 2
        np.clip(xy[:, 0], 0.0, self.length, out=xy[:, 0])
        np.clip(xy[:, 1], -half, half, out=xy[:, 1])
        return xy

    def homes_of(self, points: ArrayLike, *, outside: Outside = "raise") -> NDArray[np.int64]:
        """The home of every point of an ``(n, 2)`` array (vectorised :meth:`home_of`).

        A point on a border between two rows goes to the row nearer the halfway line
        and, on a border between two columns, to the column with the larger ``y``
        (``floor`` of the cell coordinate); the goal line, halfway line and touchlines
        belong to the homes along them.
        """
        xy = self.clip(points, outside=outside)
        return self._cells(xy)

    def _cells(self, xy: NDArray[np.float64]) -> NDArray[np.int64]:
        # Already on the field: floor, then pull the far lines back into the last cell.
        g = self.grid
        row = np.minimum(((self.length - xy[:, 0]) / self.cell_length).astype(np.int64),
                         g.height - 1)
        col = np.minimum(((xy[:, 1] + self.width / 2) / self.cell_width).astype(np.int64),
                         g.width - 1)
        return row * g.width + col + 1  # type: ignore[no-any-return]

    def home_of(self, x: float, y: float, *, outside: Outside = "raise") -> int:
        """The home containing the position ``(x, y)`` (see :meth:`homes_of` for borders)."""
        for name, value in (("x", x), ("y", y)):
            if not _finite_number(value):
                raise ValueError(f"{name} must be a finite number of metres, "
                                 f"actual value: {value!r}")
        # Plain floats: one position does not need numpy's per-call overhead.
        half = self.width / 2
        cx, cy = min(max(float(x), 0.0), self.length), min(max(float(y), -half), half)
        if outside == "raise" and max(abs(cx - x), abs(cy - y)) > self.margin:
            self.clip([[x, y]], outside="raise")  # raises with the standard message
        if outside not in ("raise", "clip"):
            raise ValueError(f"outside must be 'raise' or 'clip', actual value: {outside!r}")
        g = self.grid
        row = min(int((self.length - cx) / self.cell_length), g.height - 1)
        col = min(int((cy + half) / self.cell_width), g.width - 1)
        return row * g.width + col + 1

    # -- other frames --------------------------------------------------------------

    def from_rcss(self, points: ArrayLike, *, side: Literal["l", "r"] = "l") -> NDArray[np.float64]:
        """Simulator global coordinates (centre origin, left team's frame) to this frame.

        The simulator's global frame has x from -52.5 to 52.5 and the left team attacks
        +x, so for ``side="l"`` the attacked half is already this frame; for the right
        team (attacking -x) the frame is turned by 180 degrees. Positions in the team's
        own half come out with x < 0: clip them or mirror them as the caller needs.
        """
        xy = as_points(points)
        if side == "l":
            return xy.copy()
        if side == "r":
            return -xy
        raise ValueError(f"side must be 'l' or 'r', actual value: {side!r}")


def as_points(points: ArrayLike, *, name: str = "points") -> NDArray[np.float64]:
    """``points`` as a finite ``(n, 2)`` float64 array, else ``ValueError`` naming ``name``."""
    try:
        xy = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an (n, 2) array of numbers, "
                         f"actual value: {_short(points)}") from None
    if xy.ndim == 1 and xy.shape == (2,):
        xy = xy[None, :]
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise ValueError(f"{name} must be an (n, 2) array of (x, y) positions, "
                         f"actual shape: {xy.shape}")
    if not np.isfinite(xy).all():
        i = int(np.argmin(np.isfinite(xy).all(axis=1)))
        raise ValueError(f"{name} must be finite, actual value at index {i}: {tuple(xy[i])}")
    return xy


def _finite_number(value: object) -> bool:
    return (isinstance(value, int | float) and not isinstance(value, bool)
            and math.isfinite(float(value)))


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


RCSS = HalfField()
"""The RoboCup 2D simulator's half field (105 m x 68 m pitch, 14.02 m goal)."""

SSL_DIV_A = HalfField(length=6.0, width=9.0, goal_width=1.8, margin=0.3)
"""The Small Size League division A half field (12 m x 9 m pitch, 1.8 m goal)."""

SSL_DIV_B = HalfField(length=4.5, width=6.0, goal_width=1.0, margin=0.3)
"""The Small Size League division B half field (9 m x 6 m pitch, 1.0 m goal)."""

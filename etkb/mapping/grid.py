"""Positions to place homes, with membership degrees (paper: Section 4, fourth stage).

Every mapper answers the same two calls (:class:`Mapper`):

- ``fit(points)`` learns whatever the mapper learns from a set of positions
  (nothing, for the fixed grid) and returns the mapper;
- ``map(points)`` returns ``(homes, memberships)``: the home number 1..n of each
  point and an ``(n, n_homes)`` array of membership degrees whose rows sum to 1,
  column ``h - 1`` being home ``h``.

:class:`GridMapper` is the run-time default: the home is the grid cell, and the
memberships are the fuzzy c-means membership formula applied to the distances to the
known home centres, so a point near a border belongs partly to the homes on both
sides (the paper's "allocating a set of membership degrees to each object").
:class:`ClusterMapper` (in :mod:`etkb.mapping.clustering`) wraps a clustering method.

>>> homes, u = GridMapper().map([[50.0, -1.0], [30.0, 0.0]])
>>> homes.tolist()
[2, 7]
>>> u.sum(axis=1).round(12).tolist()
[1.0, 1.0]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .geometry import RCSS, HalfField, Outside, as_points

__all__ = ["Mapper", "GridMapper", "mapped_homes", "fcm_memberships", "check_fuzzifier"]


@runtime_checkable
class Mapper(Protocol):
    """Maps ``(n, 2)`` positions to place homes with membership degrees."""

    @property
    def n_homes(self) -> int:
        """The number of place homes (columns of the memberships)."""
        ...

    def fit(self, points: ArrayLike) -> Mapper:
        """Learn from ``points`` and return the mapper itself."""
        ...

    def map(self, points: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """``(homes, memberships)`` of ``points``; memberships rows sum to 1."""
        ...


def check_fuzzifier(m: object) -> float:
    """Return the fuzzifier ``m`` if it is a number > 1, else raise ``ValueError``."""
    if isinstance(m, bool) or not isinstance(m, int | float) or not (1.0 < float(m) < np.inf):
        raise ValueError(f"m (the fuzzifier) must be a number > 1, actual value: {m!r}")
    return float(m)


def fcm_memberships(d2: NDArray[np.float64], m: float = 2.0) -> NDArray[np.float64]:
    """The fuzzy c-means memberships from squared distances ``d2`` (n, c).

    ``u_ic = 1 / sum_k (d2_ic / d2_ik) ** (1 / (m - 1))`` (Bezdek 1981). A point
    that sits on a centre belongs to it fully; rows sum to 1.
    """
    # Distances of exactly 0 would divide by zero. A floor far below any real squared
    # distance, chosen so that its power stays finite, gives that centre all the
    # membership, as the limit does.
    if m == 2.0:
        inv = np.maximum(d2, 1e-300)
        np.reciprocal(inv, out=inv)
    else:
        floor = 10.0 ** -min(300.0, 300.0 * (m - 1.0))
        inv = np.maximum(d2, floor) ** (-1.0 / (m - 1.0))
    inv /= inv.sum(axis=1, keepdims=True)
    return inv


@dataclass(frozen=True)
class GridMapper:
    """The fixed grid: the cell a point lies in, with FCM memberships on the home centres.

    The grid is a regular rectangular lattice, so the cell of a point is also its
    nearest home centre and the home with the largest membership (ties only on
    borders, where the cell rule of :meth:`HalfField.homes_of` decides).
    """

    geometry: HalfField = field(default=RCSS)
    """the half field and its place-home grid"""
    m: float = 2.0
    """the fuzzifier of the membership formula: near 1 is crisp, larger is softer"""
    outside: Outside = "raise"
    """positions beyond the geometry's margin: ``"raise"`` or ``"clip"``"""

    # Precomputed in __post_init__: the per-call work is a few numpy operations.
    _cx: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    _cy: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    _lo: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    _hi: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    _origin: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    _scale: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    _last: NDArray[np.int64] = field(init=False, repr=False, compare=False)
    _stride: NDArray[np.int64] = field(init=False, repr=False, compare=False)
    _plain: tuple[float, float, float, float, float, float, float, int, int, int] = field(
        init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.geometry, HalfField):
            raise ValueError(f"geometry must be a HalfField, actual value: {self.geometry!r}")
        object.__setattr__(self, "m", check_fuzzifier(self.m))
        if self.outside not in ("raise", "clip"):
            raise ValueError(f"outside must be 'raise' or 'clip', actual value: {self.outside!r}")
        g = self.geometry
        object.__setattr__(self, "_cx", np.ascontiguousarray(g.centres[:, 0]))
        object.__setattr__(self, "_cy", np.ascontiguousarray(g.centres[:, 1]))
        object.__setattr__(self, "_lo", np.array([0.0, -g.width / 2]))
        object.__setattr__(self, "_hi", np.array([g.length, g.width / 2]))
        object.__setattr__(self, "_origin", np.array([g.length, -g.width / 2]))
        # Divided, not multiplied by a reciprocal: the same rounding as HalfField.homes_of,
        # so both agree on points exactly on a border.
        object.__setattr__(self, "_scale", np.array([-g.cell_length, g.cell_width]))
        object.__setattr__(self, "_last", np.array([g.grid.height - 1, g.grid.width - 1]))
        object.__setattr__(self, "_stride", np.array([g.grid.width, 1]))
        # The same numbers as Python floats, for a tick's few points (:meth:`home_list`).
        object.__setattr__(self, "_plain", (
            *map(float, self._origin), *map(float, self._scale), float(self._lo[1]),
            float(self._hi[0]), float(self._hi[1]), g.grid.height - 1, g.grid.width - 1,
            g.grid.width))

    @property
    def n_homes(self) -> int:
        return self.geometry.n_homes

    def fit(self, points: ArrayLike) -> GridMapper:
        """Nothing to learn: the grid is fixed. Checks ``points`` and returns ``self``."""
        as_points(points)
        return self

    def _onto_field(self, points: ArrayLike) -> NDArray[np.float64]:
        xy = np.asarray(points, dtype=np.float64) if not _is_f64(points) else points
        assert isinstance(xy, np.ndarray)
        if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] == 0:
            return self.geometry.clip(points, outside=self.outside)
        # The common case (all on the field) costs two reductions; min/max propagate
        # NaN, and a NaN fails every comparison, so it takes the checking path.
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        if lo[0] >= 0.0 and lo[1] >= self._lo[1] and hi[0] <= self._hi[0] and hi[1] <= self._hi[1]:
            return xy
        return self.geometry.clip(xy, outside=self.outside)

    def homes(self, points: ArrayLike) -> NDArray[np.int64]:
        """Only the homes of ``points`` (the cell index), without memberships."""
        xy = self._onto_field(points)
        rc = np.minimum(((xy - self._origin) / self._scale).astype(np.int64), self._last)
        return rc @ self._stride + 1

    def home_list(self, points: Sequence[Sequence[float]]) -> list[int] | None:
        """:meth:`homes` of a few points on the field, in plain Python: the same
        arithmetic (each coordinate minus the origin, divided by the cell, truncated,
        capped at the last row and column), without numpy's per-call cost, which is most
        of a tick's few points. ``None`` when a point is not a pair of numbers on the
        field (off it, or not finite): :meth:`homes` then clips or refuses it."""
        ox, oy, sx, sy, y_lo, x_hi, y_hi, last_row, last_col, width = self._plain
        out = []
        try:
            for px, py in points:
                x, y = float(px), float(py)  # as numpy reads them: float64
                if not (x >= 0.0 and y >= y_lo and x <= x_hi and y <= y_hi):
                    return None
                row, col = int((x - ox) / sx), int((y - oy) / sy)
                if row > last_row:  # on the halfway line (min() costs a call)
                    row = last_row
                if col > last_col:  # on the far touchline
                    col = last_col
                out.append(row * width + col + 1)
        except (TypeError, ValueError):
            return None
        return out

    def map(self, points: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        xy = self._onto_field(points)
        rc = np.minimum(((xy - self._origin) / self._scale).astype(np.int64), self._last)
        dx = xy[:, 0:1] - self._cx
        dy = xy[:, 1:2] - self._cy
        dx *= dx
        dy *= dy
        dx += dy
        return rc @ self._stride + 1, fcm_memberships(dx, self.m)


def _is_f64(points: object) -> bool:
    return isinstance(points, np.ndarray) and points.dtype == np.float64


_PLAIN_POINTS = 64
"""Up to this many points in a list, the grid's homes are worked out in plain Python
(:meth:`GridMapper.home_list`), which is cheaper for them than numpy's calls."""


def mapped_homes(mapper: Mapper, points: ArrayLike) -> list[int]:
    """The place home of each of ``points``: the grid's own look-up (no memberships),
    any other mapper's :meth:`~Mapper.map`."""
    if isinstance(mapper, GridMapper):
        if isinstance(points, list) and len(points) <= _PLAIN_POINTS:
            plain = mapper.home_list(points)
            if plain is not None:
                return plain
        homes: list[int] = mapper.homes(points).tolist()
        return homes
    return mapper.map(np.asarray(points, dtype=np.float64))[0].tolist()  # type: ignore[no-any-return]

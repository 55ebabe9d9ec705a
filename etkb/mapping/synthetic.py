"""Synthetic field data whose truth is known, and an uncalibrated camera frame.

:func:`field_sample` draws positions of objects that each *belong* to a place home
(a player holding a position, a ball in a home): most are the home centre plus
Gaussian position noise, some sit near a border of their home's cell, a few are
outliers anywhere on the field (a bad detection), and the homes are not equally
crowded. The truth label is the home the object belongs to, so noise that carries a
point across a border makes even the fixed grid wrong there: the grid's score is the
ceiling a position-only method can reach on this data, not 1.

:class:`Camera` is a plane homography from the field to image pixels (a camera behind
the halfway line looking at the goal, with its own tilt, roll and lens position). In
that frame the fixed grid, which assumes calibrated field coordinates, no longer
applies, while clusters of points still do.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..validate import whole
from .geometry import RCSS, HalfField

__all__ = ["FieldSample", "field_sample", "Camera", "random_camera", "homography"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class FieldSample:
    """Positions with their true homes."""

    points: Array = field(repr=False)
    """(n, 2) positions in the field frame, metres, on the field"""
    truth: NDArray[np.int64] = field(repr=False)
    """(n,) the home (1..n_homes) each object belongs to"""
    kind: NDArray[np.int8] = field(repr=False)
    """(n,) 0 = around the centre, 1 = near a border, 2 = outlier"""


def field_sample(
    n: int,
    *,
    seed: int,
    geometry: HalfField = RCSS,
    noise: float = 0.16,
    border: float = 0.15,
    outliers: float = 0.03,
    density_spread: float = 0.6,
) -> FieldSample:
    """Draw ``n`` positions around the home centres of ``geometry``.

    ``noise`` is the standard deviation of the position noise as a fraction of the
    cell size along each axis; ``border`` the fraction of points placed near an edge
    of their own cell (inside it by a small half-normal distance, then noise);
    ``outliers`` the fraction drawn uniformly over the field; ``density_spread`` the
    log-normal spread of the homes' weights (0 = equally crowded homes).
    """
    whole(n, "n", low=1)
    for name, value, hi in (("noise", noise, 10.0), ("border", border, 1.0),
                            ("outliers", outliers, 1.0), ("density_spread", density_spread, 10.0)):
        if not (isinstance(value, int | float) and 0 <= value <= hi):
            raise ValueError(f"{name} must be a number in [0, {hi:g}], actual value: {value!r}")
    if border + outliers > 1:
        raise ValueError(f"border + outliers must be at most 1, "
                         f"actual value: {border + outliers!r}")
    rng = np.random.default_rng(seed)
    k = geometry.n_homes
    weights = rng.lognormal(0.0, density_spread, size=k) if density_spread else np.ones(k)
    truth = rng.choice(k, size=n, p=weights / weights.sum()) + 1
    kind = rng.choice(3, size=n, p=[1 - border - outliers, border, outliers]).astype(np.int8)
    cell = np.array([geometry.cell_length, geometry.cell_width])
    centres = geometry.centres[truth - 1]
    pts = centres + rng.normal(0.0, 1.0, size=(n, 2)) * noise * cell
    # Near a border: one coordinate pushed out to just inside a random edge of the cell.
    b = np.flatnonzero(kind == 1)
    axis = rng.integers(0, 2, size=len(b))
    side = rng.choice([-1.0, 1.0], size=len(b))
    inset = np.abs(rng.normal(0.0, 0.05, size=len(b)))
    pts[b, axis] = centres[b, axis] + side * (0.5 - inset) * cell[axis] \
        + rng.normal(0.0, 0.5 * noise, size=len(b)) * cell[axis]
    o = np.flatnonzero(kind == 2)
    pts[o] = rng.uniform([0.0, -geometry.width / 2], [geometry.length, geometry.width / 2],
                         size=(len(o), 2))
    pts = geometry.clip(pts, outside="clip")
    return FieldSample(points=pts, truth=truth.astype(np.int64), kind=kind)


def homography(src: Array, dst: Array) -> Array:
    """The 3 x 3 projective map taking ``src`` (n >= 4, 2) onto ``dst`` (least-squares DLT)."""
    src = np.asarray(src, dtype=np.float64)
    dst = np.asarray(dst, dtype=np.float64)
    if src.shape != dst.shape or src.ndim != 2 or src.shape[1] != 2 or len(src) < 4:
        raise ValueError(f"src and dst must be matching (n >= 4, 2) arrays, "
                         f"actual shapes: {src.shape}, {dst.shape}")
    # Normalise both sets (Hartley) so the least-squares system is well conditioned.
    ts, td = _hartley(src), _hartley(dst)
    s = _apply(ts, src)
    d = _apply(td, dst)
    rows = []
    for (x, y), (u, v) in zip(s, d, strict=True):
        rows.append([-x, -y, -1, 0, 0, 0, u * x, u * y, u])
        rows.append([0, 0, 0, -x, -y, -1, v * x, v * y, v])
    _, _, vt = np.linalg.svd(np.array(rows))
    H = vt[-1].reshape(3, 3)
    H = np.linalg.inv(td) @ H @ ts
    return H / H[2, 2]  # type: ignore[no-any-return]


def _hartley(p: Array) -> Array:
    c = p.mean(0)
    r = np.sqrt(((p - c) ** 2).sum(1)).mean()
    s = np.sqrt(2.0) / r if r > 0 else 1.0
    return np.array([[s, 0, -s * c[0]], [0, s, -s * c[1]], [0, 0, 1.0]])


def _apply(H: Array, p: Array) -> Array:
    q = np.c_[p, np.ones(len(p))] @ H.T
    return q[:, :2] / q[:, 2:3]  # type: ignore[no-any-return]


@dataclass(frozen=True)
class Camera:
    """A field-to-image homography; image ``u`` to the right, ``v`` down, in pixels."""

    H: Array = field(repr=False)
    """the 3 x 3 matrix taking field (x, y, 1) to image (u, v, 1) up to scale"""

    def to_image(self, points: Array) -> Array:
        return _apply(self.H, np.asarray(points, dtype=np.float64))

    def to_field(self, pixels: Array) -> Array:
        inverse = np.asarray(np.linalg.inv(self.H), dtype=np.float64)
        return _apply(inverse, np.asarray(pixels, dtype=np.float64))


def random_camera(seed: int, geometry: HalfField = RCSS, *, perspective: float = 0.45,
                  jitter: float = 0.06, image: tuple[int, int] = (1280, 720)) -> Camera:
    """A camera behind the halfway line facing the goal, with seeded pose errors.

    The goal line appears ``1 - perspective`` times as wide as the halfway line (the
    far side of the field looks smaller), the goal is at the top of the image and the
    field's ``-y`` side on the image's left; each image corner of the half field is then
    moved at random by up to ``jitter`` of the image size (unknown tilt, roll, offset).
    """
    if not (isinstance(perspective, int | float) and 0 <= perspective < 1):
        raise ValueError(f"perspective must be a number in [0, 1), actual value: {perspective!r}")
    rng = np.random.default_rng(seed)
    w, h = image
    near, far = 0.9 * w, 0.9 * w * (1 - perspective)
    L, half = geometry.length, geometry.width / 2
    field_corners = np.array([[0, -half], [0, half], [L, half], [L, -half]])
    img = np.array([[w / 2 - near / 2, 0.92 * h], [w / 2 + near / 2, 0.92 * h],
                    [w / 2 + far / 2, 0.1 * h], [w / 2 - far / 2, 0.1 * h]])
    img = img + rng.uniform(-jitter, jitter, size=(4, 2)) * np.array([w, h])
    return Camera(H=homography(field_corners, img))

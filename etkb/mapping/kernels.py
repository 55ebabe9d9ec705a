"""Kernels for multiple-kernel fuzzy c-means (Huang, Chuang & Chen 2012).

A kernel is a frozen dataclass with ``matrix(X, Y)`` (the Gram block between the rows
of ``X`` and ``Y``) and ``diag(X)`` (``k(x, x)`` per row, which out-of-sample mapping
needs without forming a full matrix).

:func:`default_kernels` gives the set MKFC uses when none is named: three Gaussians
whose widths are fixed fractions of the data's RMS radius, so the same defaults work
on a 105 m pitch, a 9 m Small Size League pitch or a camera image in pixels, plus the
linear kernel (with which MKFC contains plain fuzzy c-means).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..validate import whole

__all__ = ["Kernel", "Gaussian", "Linear", "Polynomial", "default_kernels", "rms_radius"]

Array = NDArray[np.float64]


class Kernel(Protocol):
    """A positive semi-definite kernel on row vectors."""

    def matrix(self, X: Array, Y: Array) -> Array:
        """``K[i, j] = k(X[i], Y[j])``."""
        ...

    def diag(self, X: Array) -> Array:
        """``k(X[i], X[i])`` for each row."""
        ...


def _sq_dists(X: Array, Y: Array) -> Array:
    d2 = (X * X).sum(1)[:, None] - 2.0 * (X @ Y.T) + (Y * Y).sum(1)[None, :]
    return np.maximum(d2, 0.0)  # rounding can make it a hair negative


@dataclass(frozen=True)
class Gaussian:
    """``k(x, y) = exp(-|x - y|^2 / (2 sigma^2))``."""

    sigma: float
    """the width, in the units of the data"""

    def __post_init__(self) -> None:
        if not (isinstance(self.sigma, int | float) and not isinstance(self.sigma, bool)
                and 0 < self.sigma < np.inf):
            raise ValueError(f"sigma must be a positive number, actual value: {self.sigma!r}")

    def matrix(self, X: Array, Y: Array) -> Array:
        return np.exp(_sq_dists(X, Y) * (-0.5 / self.sigma**2))

    def diag(self, X: Array) -> Array:
        return np.ones(len(X))


@dataclass(frozen=True)
class Linear:
    """``k(x, y) = x . y``: MKFC with only this kernel is fuzzy c-means."""

    def matrix(self, X: Array, Y: Array) -> Array:
        return X @ Y.T  # type: ignore[no-any-return]

    def diag(self, X: Array) -> Array:
        return (X * X).sum(1)  # type: ignore[no-any-return]


@dataclass(frozen=True)
class Polynomial:
    """``k(x, y) = (x . y / scale^2 + offset) ** degree``."""

    degree: int = 2
    """the power, a whole number >= 1"""
    scale: float = 1.0
    """the unit of the data the inner product is measured in"""
    offset: float = 1.0
    """the constant added before the power, >= 0 (keeps the kernel PSD)"""

    def __post_init__(self) -> None:
        whole(self.degree, "degree", low=1)
        if not (isinstance(self.scale, int | float) and 0 < self.scale < np.inf):
            raise ValueError(f"scale must be a positive number, actual value: {self.scale!r}")
        if not (isinstance(self.offset, int | float) and 0 <= self.offset < np.inf):
            raise ValueError(f"offset must be a number >= 0, actual value: {self.offset!r}")

    def matrix(self, X: Array, Y: Array) -> Array:
        return (X @ Y.T / self.scale**2 + self.offset) ** self.degree  # type: ignore[no-any-return]

    def diag(self, X: Array) -> Array:
        return ((X * X).sum(1) / self.scale**2 + self.offset) ** self.degree  # type: ignore[no-any-return]


def rms_radius(X: Array) -> float:
    """The root mean squared distance of the rows of ``X`` from their mean (> 0)."""
    r = float(np.sqrt(((X - X.mean(0)) ** 2).sum(1).mean()))
    return r if r > 0 else 1.0


def default_kernels(X: Array, widths: tuple[float, ...] = (0.15, 0.3, 0.6),
                    linear: bool = True) -> tuple[Kernel, ...]:
    """Gaussians of widths ``widths`` x the RMS radius of ``X``, and the linear kernel.

    On the simulator's half field the RMS radius is about 25 m, so the widths are
    about 3.7, 7.5 and 15 m against home cells of 13.1 m x 17 m.
    """
    r = rms_radius(X)
    kernels: list[Kernel] = [Gaussian(w * r) for w in widths]
    if linear:
        kernels.append(Linear())
    return tuple(kernels)

"""Clustering methods behind one interface, and the match from clusters to place homes.

A clustering of positions gives arbitrary labels 0..k-1; the engine needs place homes.
:func:`match_homes` pairs cluster centres with home centres by nearest home or one
to one by the Hungarian method (minimum total squared distance,
:func:`scipy.optimize.linear_sum_assignment`). When
the positions are in another frame (an uncalibrated camera image) it alternates the
Hungarian pairing with a least-squares fit of an affine or projective map from that
frame to the field, starting from the frames' bounding boxes and a rough orientation,
until the pairing no longer changes: the fitted map is then an estimate of the
camera's calibration.

:class:`ClusterMapper` makes any of the methods a :class:`~etkb.mapping.grid.Mapper`:
``fit`` clusters and matches, ``map`` gives each point the home of its cluster and
memberships over homes (the method's own fuzzy memberships for FCM and MKFC, the FCM
formula on the method's distances for the crisp ones).

>>> from etkb.mapping.synthetic import field_sample
>>> data = field_sample(400, seed=0)
>>> mapper = ClusterMapper(method("kmeans", seed=0)).fit(data.points)
>>> homes, u = mapper.map(data.points)
>>> bool((homes == data.truth).mean() > 0.8)
True
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linear_sum_assignment
from threadpoolctl import threadpool_limits

from .fuzzy import FuzzyCMeans, MultipleKernelFCM, _sq_dist
from .geometry import RCSS, HalfField
from .grid import fcm_memberships
from .mpck import Constraints, MPCKMeans
from .synthetic import _apply, homography

__all__ = ["Clusterer", "KMeans", "Ward", "ClusterMapper", "match_homes", "method",
           "METHODS", "Transform"]

Array = NDArray[np.float64]
Transform = Literal["none", "affine", "projective"]
Pairing = Literal["nearest", "hungarian"]


class Clusterer(Protocol):
    """What :class:`ClusterMapper` needs of a clustering method."""

    n_clusters: int
    labels_: NDArray[np.int64]
    centres_: Array

    def fit(self, X: ArrayLike) -> Any: ...

    def memberships(self, X: ArrayLike) -> Array:
        """``(n, n_clusters)`` memberships of (new) points; rows sum to 1."""
        ...


@dataclass
class KMeans:
    """scikit-learn's k-means (k-means++ seeding, ``n_init`` restarts)."""

    n_clusters: int = 16
    n_init: int = 10
    """restarts; scikit-learn keeps the lowest inertia"""
    seed: int = 0
    labels_: NDArray[np.int64] = field(init=False, repr=False)
    centres_: Array = field(init=False, repr=False)

    def fit(self, X: ArrayLike) -> KMeans:
        from sklearn.cluster import KMeans as SkKMeans

        # One thread: on small data, OpenMP threads competing with other work on a
        # loaded machine made k-means 20x slower, and they gain little when idle.
        with threadpool_limits(1):
            km = SkKMeans(self.n_clusters, n_init=self.n_init, random_state=self.seed).fit(X)
        self.labels_, self.centres_ = km.labels_.astype(np.int64), km.cluster_centers_
        return self

    def memberships(self, X: ArrayLike) -> Array:
        return fcm_memberships(_sq_dist(np.asarray(X, dtype=np.float64), self.centres_))


@dataclass
class Ward:
    """scikit-learn's agglomerative clustering with Ward linkage (hierarchical, HC).

    New points go to the nearest cluster centroid (the tree itself has no out-of-sample
    rule). Memory and time grow with n^2: use it on thousands of points, not millions.
    """

    n_clusters: int = 16
    labels_: NDArray[np.int64] = field(init=False, repr=False)
    centres_: Array = field(init=False, repr=False)

    def fit(self, X: ArrayLike) -> Ward:
        from sklearn.cluster import AgglomerativeClustering

        data = np.asarray(X, dtype=np.float64)
        with threadpool_limits(1):
            lab = AgglomerativeClustering(self.n_clusters, linkage="ward").fit(data).labels_
        self.labels_ = lab.astype(np.int64)
        self.centres_ = np.array([data[lab == c].mean(0) for c in range(self.n_clusters)])
        return self

    def memberships(self, X: ArrayLike) -> Array:
        return fcm_memberships(_sq_dist(np.asarray(X, dtype=np.float64), self.centres_))


@dataclass
class MPCK:
    """:class:`~etkb.mapping.mpck.MPCKMeans` with fixed constraints, as a Clusterer."""

    constraints: Constraints = field(default_factory=Constraints)
    n_clusters: int = 16
    seed: int = 0
    labels_: NDArray[np.int64] = field(init=False, repr=False)
    centres_: Array = field(init=False, repr=False)

    def fit(self, X: ArrayLike) -> MPCK:
        self._model = MPCKMeans(self.n_clusters, seed=self.seed).fit(X, self.constraints)
        self.labels_, self.centres_ = self._model.labels_, self._model.centres_
        return self

    def memberships(self, X: ArrayLike) -> Array:
        return fcm_memberships(self._model.distances(X))


METHODS = ("fcm", "mkfc", "kmeans", "ward", "mpck")
"""The names :func:`method` knows."""


def method(name: str, *, seed: int = 0, n_clusters: int = 16, **options: Any) -> Clusterer:
    """A clustering method by name: one of :data:`METHODS`, with its options."""
    if name == "fcm":
        return FuzzyCMeans(n_clusters, seed=seed, **options)
    if name == "mkfc":
        return MultipleKernelFCM(n_clusters, seed=seed, **options)
    if name == "kmeans":
        return KMeans(n_clusters, seed=seed, **options)
    if name == "ward":
        return Ward(n_clusters, **options)
    if name == "mpck":
        return MPCK(n_clusters=n_clusters, seed=seed, **options)
    raise ValueError(f"name must be one of {', '.join(METHODS)}, actual value: {name!r}")


# -- clusters -> homes ---------------------------------------------------------------

def _hungarian(a: Array, b: Array) -> NDArray[np.int64]:
    """``perm[c]`` = the row of ``b`` paired with row ``c`` of ``a`` (min total sq. distance)."""
    rows, cols = linear_sum_assignment(_sq_dist(a, b))
    perm = np.empty(len(a), dtype=np.int64)
    perm[rows] = cols
    return perm


def _fit_map(src: Array, dst: Array, transform: str) -> Array:
    if transform == "projective" and len(src) >= 4:
        return homography(src, dst)
    A, *_ = np.linalg.lstsq(np.c_[src, np.ones(len(src))], dst, rcond=None)
    return np.vstack([A.T, [0.0, 0.0, 1.0]])


def match_homes(centres: ArrayLike, geometry: HalfField = RCSS, *, transform: Transform = "none",
                pairing: Pairing = "nearest", orientation: ArrayLike | None = None,
                max_iter: int = 50) -> tuple[NDArray[np.int64], Array]:
    """Pair cluster centres with place homes; return ``(homes, frame_to_field)``.

    ``homes[c]`` is the home (1..n) of cluster ``c``. With ``transform="none"`` the
    centres are taken to be field coordinates and ``frame_to_field`` is the identity.
    Otherwise the 3 x 3 ``frame_to_field`` is fitted (affine or projective) by
    alternating pairing and fitting. ``orientation`` is the 2 x 2 matrix that turns the
    frame's axes roughly onto the field's (x towards the goal, y to the attacker's
    right); the default suits an image with the goal at the top and ``u`` to the right:
    field x ~ -v, field y ~ u. A clustering alone cannot tell a field from its mirror
    image, so this rough orientation is the one thing the caller must know.
    """
    c = np.asarray(centres, dtype=np.float64)
    k = geometry.n_homes
    if c.ndim != 2 or c.shape[1] != 2 or len(c) != k:
        raise ValueError(f"centres must be ({k}, 2), one per place home, actual shape: {c.shape}")
    if transform not in ("none", "affine", "projective"):
        raise ValueError(f"transform must be 'none', 'affine' or 'projective', "
                         f"actual value: {transform!r}")
    if pairing not in ("nearest", "hungarian"):
        raise ValueError(f"pairing must be 'nearest' or 'hungarian', actual value: {pairing!r}")
    homes_xy = np.asarray(geometry.centres)
    pair = _nearest if pairing == "nearest" else _hungarian
    if transform == "none":
        return pair(c, homes_xy) + 1, np.eye(3)
    R = np.array([[0.0, -1.0], [1.0, 0.0]]) if orientation is None else np.asarray(
        orientation, dtype=np.float64)
    if R.shape != (2, 2) or abs(np.linalg.det(R)) < 1e-12:
        raise ValueError(f"orientation must be an invertible 2 x 2 matrix, actual value: {R!r}")
    turned = c @ R.T
    best: tuple[float, NDArray[np.int64], Array] | None = None
    for start in (_rank_pairing(turned, geometry), _hungarian(_box(turned, homes_xy), homes_xy)):
        # Refine each start: fit the map on the pairs it fits best (a clustering can put
        # two clusters in one home and none in another, and those pairs would drag the
        # fit), re-pair every centre with its nearest home, until the pairs settle.
        pairs = start
        for _ in range(max_iter):
            M = _trimmed_fit(c, homes_xy[pairs], transform)
            new = _nearest(_apply(M, c), homes_xy)
            if np.array_equal(new, pairs):
                break
            pairs = new
        residual = float(np.sort(((_apply(M, c) - homes_xy[pairs]) ** 2).sum(1))[: _keep(k)].sum())
        if best is None or residual < best[0]:
            best = (residual, pairs, M)
    assert best is not None
    return pair(_apply(best[2], c), homes_xy) + 1, best[2]


def _keep(k: int) -> int:
    return max(4, int(round(0.75 * k)))


def _nearest(a: Array, b: Array) -> NDArray[np.int64]:
    return np.argmin(_sq_dist(a, b), axis=1)  # type: ignore[no-any-return]


def _trimmed_fit(src: Array, dst: Array, transform: str) -> Array:
    """Least-squares map, refitted on the 75 % of pairs with the smallest residuals."""
    M = _fit_map(src, dst, transform)
    r = ((_apply(M, src) - dst) ** 2).sum(1)
    keep = np.argsort(r)[: _keep(len(src))]
    return _fit_map(src[keep], dst[keep], transform)


def _rank_pairing(turned: Array, geometry: HalfField) -> NDArray[np.int64]:
    """Pair by rank: the grid's rows by x (goal row first), each row's homes by y.

    Under a perspective view the rows of centres stay rows, so ranks survive where a
    nearest-centre pairing of a squeezed far row would not.
    """
    g = geometry.grid
    perm = np.empty(len(turned), dtype=np.int64)
    by_x = np.argsort(-turned[:, 0], kind="stable")
    for r in range(g.height):
        row = by_x[r * g.width:(r + 1) * g.width]
        for col, idx in enumerate(row[np.argsort(turned[row, 1], kind="stable")]):
            perm[idx] = r * g.width + col
    return perm


def _box(turned: Array, target: Array) -> Array:
    """Stretch the bounding box of ``turned`` onto the bounding box of ``target``."""
    lo, hi = turned.min(0), turned.max(0)
    tlo, thi = target.min(0), target.max(0)
    return tlo + (turned - lo) * (thi - tlo) / np.where(hi > lo, hi - lo, 1.0)  # type: ignore[no-any-return]


@dataclass
class ClusterMapper:
    """A clustering method as a :class:`~etkb.mapping.grid.Mapper` (see the module text)."""

    clusterer: Clusterer
    """a method from :func:`method` or anything with the :class:`Clusterer` interface"""
    geometry: HalfField = field(default=RCSS)
    """the half field whose homes the clusters are matched to"""
    transform: Transform = "none"
    """``"none"`` for field coordinates; ``"affine"``/``"projective"`` for another frame"""
    orientation: Array | None = None
    """rough frame-to-field axes for another frame (see :func:`match_homes`)"""
    pairing: Pairing = "nearest"
    """clusters to homes: nearest home of each centre, or one to one (Hungarian)"""

    homes_: NDArray[np.int64] = field(init=False, repr=False)
    frame_to_field_: Array = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.clusterer.n_clusters != self.geometry.n_homes:
            raise ValueError(f"clusterer must have n_clusters == {self.geometry.n_homes} homes, "
                             f"actual value: {self.clusterer.n_clusters}")

    @property
    def n_homes(self) -> int:
        return self.geometry.n_homes

    def fit(self, points: ArrayLike) -> ClusterMapper:
        xy = np.asarray(points, dtype=np.float64)
        if xy.ndim != 2 or xy.shape[1] != 2 or not np.isfinite(xy).all():
            raise ValueError(f"points must be a finite (n, 2) array, actual shape: {xy.shape}")
        self.clusterer.fit(xy)
        self.homes_, self.frame_to_field_ = match_homes(
            self.clusterer.centres_, self.geometry, transform=self.transform,
            pairing=self.pairing, orientation=self.orientation)
        return self

    def map(self, points: ArrayLike) -> tuple[NDArray[np.int64], Array]:
        u_clusters = self.clusterer.memberships(points)
        # Column c's membership goes to its home; clusters sharing a home add up.
        u = np.zeros((len(u_clusters), self.n_homes))
        np.add.at(u.T, self.homes_ - 1, u_clusters.T)
        return u.argmax(1).astype(np.int64) + 1, u

    def fitted_homes(self) -> NDArray[np.int64]:
        """The home of each point the mapper was fitted on, from the method's own labels."""
        return self.homes_[self.clusterer.labels_]

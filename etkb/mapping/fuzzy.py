"""Fuzzy c-means and multiple-kernel fuzzy c-means, in numpy.

:class:`FuzzyCMeans` is Bezdek's FCM: minimise ``J = sum_i sum_c u_ic^m |x_i - v_c|^2``
over memberships ``u`` (rows on the simplex) and centres ``v`` by alternating the two
closed-form updates.

:class:`MultipleKernelFCM` is MKFC (Huang, Chuang & Chen, "Multiple Kernel Fuzzy
Clustering", IEEE TFS 2012), the clustering the paper's Section 4 (fourth stage)
maps positions with. Each point is sent into the feature space of a combined kernel
``k = sum_l w_l^2 k_l`` with weights ``w`` on the simplex; with the feature-space
centres eliminated, the objective is

    J(u, w) = sum_i sum_c u_ic^m sum_l w_l^2 D_icl,
    D_icl   = k_l(x_i, x_i) - 2 sum_j a_jc k_l(x_i, x_j) + sum_jk a_jc a_kc k_l(x_j, x_k),
    a_jc    = u_jc^m / sum_j u_jc^m,

i.e. ``D_icl`` is the squared distance, in kernel ``l``'s feature space, from point
``i`` to the centre of cluster ``c`` (the ``u^m``-weighted mean of the mapped points).
Each iteration makes three exact block minimisations, so ``J`` never increases:

1. centres: ``a`` from the current ``u`` (the optimal centres for fixed ``u``);
2. weights: ``w_l = (1 / beta_l) / sum_k (1 / beta_k)`` with
   ``beta_l = sum_ic u_ic^m D_icl`` (minimises ``sum_l w_l^2 beta_l`` on the simplex);
3. memberships: the FCM formula on ``D_ic = sum_l w_l^2 D_icl``.

Each kernel is scaled so that its feature-space scatter (the trace of the centred Gram
matrix over n) is 1; otherwise a kernel with large values (the linear kernel in metres)
would get a tiny weight for its units, not for its fit. Training keeps ``n x n`` Gram
matrices, so at most ``max_train`` points (a seeded subsample) are used to fit; every
point is then mapped out of sample against the fitted centres.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from threadpoolctl import threadpool_limits

from ..validate import number, whole
from .grid import check_fuzzifier, fcm_memberships
from .kernels import Gaussian, Kernel, Linear, default_kernels
from .kernels import _sq_dists as _gram_sq_dists

__all__ = ["FuzzyCMeans", "MultipleKernelFCM", "kmeanspp"]

Array = NDArray[np.float64]


def _as_data(X: ArrayLike, n_clusters: int) -> Array:
    data = np.asarray(X, dtype=np.float64)
    if data.ndim != 2 or not np.isfinite(data).all():
        raise ValueError(f"X must be a finite (n, d) array, actual shape: {data.shape}")
    if len(data) < n_clusters:
        raise ValueError(f"X must have at least n_clusters={n_clusters} rows, "
                         f"actual value: {len(data)}")
    return data


def _check_common(n_clusters: int, m: float, max_iter: int, tol: float, n_init: int) -> float:
    whole(n_clusters, "n_clusters", low=1)
    whole(max_iter, "max_iter", low=1)
    number(tol, "tol", low=0)
    whole(n_init, "n_init", low=1)
    return check_fuzzifier(m)


def kmeanspp(X: Array, k: int, rng: np.random.Generator) -> Array:
    """k-means++ seeding (Arthur & Vassilvitskii 2007): ``k`` rows of ``X`` as centres."""
    centres = [X[rng.integers(len(X))]]
    d2 = ((X - centres[0]) ** 2).sum(1)
    for _ in range(1, k):
        total = d2.sum()
        i = rng.choice(len(X), p=d2 / total) if total > 0 else rng.integers(len(X))
        centres.append(X[i])
        d2 = np.minimum(d2, ((X - X[i]) ** 2).sum(1))
    return np.array(centres)


def _sq_dist(X: Array, V: Array) -> Array:
    d2 = (X * X).sum(1)[:, None] - 2.0 * (X @ V.T) + (V * V).sum(1)[None, :]
    return np.maximum(d2, 0.0)


def _initial_centres(X: Array, k: int, rng: np.random.Generator,
                     init: Array | None) -> Array:
    if init is None:
        return kmeanspp(X, k, rng)
    centres = np.asarray(init, dtype=np.float64)
    if centres.shape[1:] != X.shape[1:] or len(centres) > k:
        raise ValueError(f"init_centres must be at most {k} rows of dimension {X.shape[1]}, "
                         f"actual shape: {centres.shape}")
    if len(centres) == k:
        return centres
    # Fewer seeds than clusters (e.g. E&C found only some neighbourhoods): the rest by
    # k-means++ from the seeds already placed.
    out = list(centres)
    d2 = _sq_dist(X, centres).min(1)
    while len(out) < k:
        total = d2.sum()
        i = rng.choice(len(X), p=d2 / total) if total > 0 else rng.integers(len(X))
        out.append(X[i])
        d2 = np.minimum(d2, ((X - X[i]) ** 2).sum(1))
    return np.array(out)


@dataclass
class FuzzyCMeans:
    """Fuzzy c-means (Bezdek 1981) with k-means++ seeding and restarts."""

    n_clusters: int = 16
    """the number of clusters (the paper's 16 place homes)"""
    m: float = 2.0
    """the fuzzifier, > 1"""
    max_iter: int = 300
    """the most alternating updates per restart"""
    tol: float = 1e-6
    """stop when no membership changes by more than this"""
    n_init: int = 1
    """restarts; the one with the lowest objective is kept"""
    seed: int = 0
    """seeds the k-means++ initialisation"""
    init_centres: Array | None = field(default=None, repr=False)
    """optional starting centres (e.g. from E&C neighbourhoods); fills up with k-means++"""

    centres_: Array = field(init=False, repr=False)
    memberships_: Array = field(init=False, repr=False)
    labels_: NDArray[np.int64] = field(init=False, repr=False)
    objective_: list[float] = field(init=False, repr=False)

    def fit(self, X: ArrayLike) -> FuzzyCMeans:
        m = _check_common(self.n_clusters, self.m, self.max_iter, self.tol, self.n_init)
        data = _as_data(X, self.n_clusters)
        rng = np.random.default_rng(self.seed)
        best: tuple[float, Array, Array, list[float]] | None = None
        for _ in range(self.n_init):
            v = _initial_centres(data, self.n_clusters, rng, self.init_centres)
            u = fcm_memberships(_sq_dist(data, v), m)
            history: list[float] = []
            for _ in range(self.max_iter):
                um = u**m
                v = (um.T @ data) / um.sum(0)[:, None]
                d2 = _sq_dist(data, v)
                u_new = fcm_memberships(d2, m)
                history.append(float((u_new**m * d2).sum()))
                done = np.abs(u_new - u).max() <= self.tol
                u = u_new
                if done:
                    break
            if best is None or history[-1] < best[0]:
                best = (history[-1], v, u, history)
        assert best is not None
        _, self.centres_, self.memberships_, self.objective_ = best
        self.labels_ = self.memberships_.argmax(1)
        return self

    def memberships(self, X: ArrayLike) -> Array:
        """FCM memberships of (new) points against the fitted centres."""
        return fcm_memberships(_sq_dist(np.asarray(X, dtype=np.float64), self.centres_),
                               check_fuzzifier(self.m))


@dataclass(frozen=True)
class _Grams:
    """The scaled Gram matrices of MKFC's kernels on the training points: those kept
    whole (``full``: their kernels' positions) and the linear ones (position, scale);
    each kernel's diagonal and scale; and, when they are shared (:func:`shared_grams`),
    the Gaussians' matrices before scaling, which are the kernel values the fitted
    model maps the training points themselves with."""

    full_matrices: Array
    full: list[int]
    linear: list[tuple[int, float]]
    train: Array
    diags: Array
    scales: list[float]
    plain: dict[int, Array] = field(default_factory=dict)

    def times(self, a: Array) -> Array:
        """``K_l a`` for every kernel ``l``: ``(L, n, c)``."""
        if not self.linear:
            return self.full_matrices @ a  # type: ignore[no-any-return]
        out = np.empty((len(self.full) + len(self.linear), *a.shape))
        if self.full:
            out[self.full] = self.full_matrices @ a  # one batched product
        for l_, s in self.linear:
            out[l_] = (self.train @ (self.train.T @ a)) * s
        return out


def _build_grams(train: Array, kernels: tuple[Kernel, ...], keep_plain: bool) -> _Grams:
    """The scaled Gram matrices of ``kernels`` on ``train`` (see :class:`_Grams`)."""
    # The scaled Gram matrices are written straight into one (L, n, n) array: no
    # list of copies stacked afterwards (the same numbers, half the memory traffic).
    # A linear kernel's matrix is X X^T, whose product with the centres' coefficients
    # is X (X^T a): two thin products instead of a pass over an n x n matrix, so its
    # matrix is made only for its scale and is not kept.
    full = [l_ for l_, kern in enumerate(kernels) if type(kern) is not Linear]
    G = np.empty((len(full), len(train), len(train)))
    Gd = np.empty((len(kernels), len(train)))
    scales = []
    plain: dict[int, Array] = {}
    d2: Array | None = None  # the Gaussians share one matrix of squared distances
    for l_, kern in enumerate(kernels):
        if type(kern) is Gaussian:
            if d2 is None:
                d2 = _gram_sq_dists(train, train)
            K = np.exp(d2 * (-0.5 / kern.sigma**2))  # what Gaussian.matrix computes
            if keep_plain:
                plain[l_] = K
        else:
            K = kern.matrix(train, train)
        # Feature-space scatter: trace of the centred Gram matrix over n.
        scatter = float(np.trace(K) / len(K) - K.mean())
        s = 1.0 / scatter if scatter > 1e-12 else 1.0
        if l_ in full:
            np.multiply(K, s, out=G[full.index(l_)])
        np.multiply(np.diag(K), s, out=Gd[l_])
        scales.append(s)
        del K
    return _Grams(G, full, [(l_, scales[l_]) for l_ in range(len(kernels)) if l_ not in full],
                  train, Gd, scales, plain)


_SHARED: ContextVar[dict[Any, _Grams] | None] = ContextVar("etkb_shared_grams", default=None)


@contextmanager
def shared_grams() -> Iterator[None]:
    """Inside this block, MKFC fits on the same training points with the same kernels
    build their Gram matrices once, and map those points with the kernel values already
    computed: the same numbers as fits made apart, without building the matrices again.

    Figure 6 fits MKFC on each sample once without queries and once per query budget,
    from different starting centres (:mod:`etkb.mapping.figure6`). The matrices of the
    last training points are kept until the block ends (about ``L n^2`` numbers twice:
    48 MB for 1,000 points and three Gaussians).
    """
    token = _SHARED.set({})
    try:
        yield
    finally:
        _SHARED.reset(token)


def _grams_for(train: Array, kernels: tuple[Kernel, ...]) -> _Grams:
    """:func:`_build_grams`, or the matrices built already inside :func:`shared_grams`."""
    shared = _SHARED.get()
    if shared is None:
        return _build_grams(train, kernels, keep_plain=False)
    try:
        key = (train.shape, train.tobytes(), kernels)
        hash(key)
    except TypeError:  # a kernel of the caller's that does not hash: nothing to share by
        return _build_grams(train, kernels, keep_plain=False)
    grams = shared.get(key)
    if grams is None:
        shared.clear()  # one training set at a time: the memory stays bounded
        grams = shared[key] = _build_grams(train, kernels, keep_plain=True)
    return grams


@dataclass
class MultipleKernelFCM:
    """Multiple-kernel fuzzy c-means (Huang, Chuang & Chen 2012); see the module text."""

    n_clusters: int = 16
    """the number of clusters (the paper's 16 place homes)"""
    kernels: Sequence[Kernel] | None = None
    """the base kernels ``k_l``; ``None`` gives :func:`default_kernels` of the data"""
    m: float = 2.0
    """the fuzzifier, > 1"""
    max_iter: int = 150
    """the most iterations per restart"""
    tol: float = 1e-4
    """stop when no membership changes by more than this"""
    n_init: int = 1
    """restarts; the one with the lowest objective is kept"""
    max_train: int = 1000
    """fit on at most this many points (a seeded subsample): the Gram matrices are n x n"""
    seed: int = 0
    """seeds the subsample and the k-means++ initialisation"""
    init_centres: Array | None = field(default=None, repr=False)
    """optional starting centres in input space; fills up with k-means++"""

    weights_: Array = field(init=False, repr=False)
    memberships_: Array = field(init=False, repr=False)
    labels_: NDArray[np.int64] = field(init=False, repr=False)
    centres_: Array = field(init=False, repr=False)
    objective_: list[float] = field(init=False, repr=False)
    kernels_: tuple[Kernel, ...] = field(init=False, repr=False)

    def fit(self, X: ArrayLike) -> MultipleKernelFCM:
        # The products are small (n x n by n x 16); BLAS threads only contend.
        with threadpool_limits(1):
            return self._fit(X)

    def _fit(self, X: ArrayLike) -> MultipleKernelFCM:
        m = _check_common(self.n_clusters, self.m, self.max_iter, self.tol, self.n_init)
        data = _as_data(X, self.n_clusters)
        if not isinstance(self.max_train, int) or self.max_train < self.n_clusters:
            raise ValueError(f"max_train must be a whole number >= n_clusters, "
                             f"actual value: {self.max_train!r}")
        rng = np.random.default_rng(self.seed)
        train = data
        if len(data) > self.max_train:
            train = data[np.sort(rng.choice(len(data), self.max_train, replace=False))]
        kernels = tuple(self.kernels) if self.kernels is not None else default_kernels(train)
        if not kernels:
            raise ValueError("kernels must name at least one kernel, actual value: ()")
        grams = _grams_for(train, kernels)
        Gd, scales = grams.diags, grams.scales
        best: tuple[float, Array, Array, list[float]] | None = None
        for _ in range(self.n_init):
            v0 = _initial_centres(train, self.n_clusters, rng, self.init_centres)
            u = fcm_memberships(_sq_dist(train, v0), m)
            w = np.full(len(kernels), 1.0 / len(kernels))
            history: list[float] = []
            for _ in range(self.max_iter):
                D = self._distances(u, m, grams, Gd)        # step 1: centres
                beta = np.einsum("ic,lic->l", u**m, D)
                w = self._weights(beta)                              # step 2: weights
                Dw = np.einsum("l,lic->ic", w**2, D)
                u_new = fcm_memberships(Dw, m)                       # step 3: memberships
                history.append(float((u_new**m * Dw).sum()))
                done = np.abs(u_new - u).max() <= self.tol
                u = u_new
                if done:
                    break
            if best is None or history[-1] < best[0]:
                best = (history[-1], w, u, history)
        assert best is not None
        _, self.weights_, u_train, self.objective_ = best
        # Keep what out-of-sample mapping needs: training points, coefficients a_jc and
        # each kernel's centre-norm term a_c^T K_l a_c.
        self.kernels_ = kernels
        self._train, self._scales = train, np.array(scales)
        self._train_sq = (train * train).sum(1)
        um = u_train**m
        self._a = um / um.sum(0)
        self._cnorm = (self._a[None] * grams.times(self._a)).sum(1)
        self._m = m
        self.centres_ = self._a.T @ train  # input-space view of the centres, for matching
        # The training points themselves (all the data, up to max_train points) with the
        # kernel values of the fit when they were kept: the numbers distances() computes.
        known = grams.plain if data is train else {}
        self.memberships_ = fcm_memberships(self._distances_of(data, known), m)
        self.labels_ = self.memberships_.argmax(1)
        return self

    @staticmethod
    def _distances(u: Array, m: float, grams: _Grams, diags: Array) -> Array:
        """``D[l, i, c]``: squared feature-space distance of point i to centre c in kernel l."""
        um = u**m
        a = um / um.sum(0)
        Ka = grams.times(a)                 # (L, n, c)
        out = diags[:, :, None] - 2.0 * Ka + (a[None] * Ka).sum(1)[:, None, :]
        return np.maximum(out, 0.0)  # type: ignore[no-any-return]

    @staticmethod
    def _weights(beta: Array) -> Array:
        # A kernel in which every point sits on its centre (beta = 0) takes all weight.
        if (beta <= 1e-300).any():
            w = (beta <= 1e-300).astype(np.float64)
            return w / w.sum()  # type: ignore[no-any-return]
        inv = 1.0 / beta
        return inv / inv.sum()  # type: ignore[no-any-return]

    def distances(self, X: ArrayLike) -> Array:
        """Combined kernel-space squared distances ``(n, n_clusters)`` of (new) points."""
        return self._distances_of(np.asarray(X, dtype=np.float64), {})

    def _distances_of(self, data: Array, known: dict[int, Array]) -> Array:
        """:meth:`distances`, with ``known[l]`` the Gaussian kernel ``l``'s values of
        ``data`` against the training points when they are known already."""
        out = np.zeros((len(data), self.n_clusters))
        d2: Array | None = None
        for l_, kern in enumerate(self.kernels_):
            s = self._scales[l_]
            if l_ in known:
                Kx = known[l_]
            elif isinstance(kern, Gaussian):
                # Every Gaussian shares one matrix of squared distances to the training
                # points (with their norms kept from the fit): most of a tick's cost.
                if d2 is None:
                    d2 = np.maximum((data * data).sum(1)[:, None] - 2.0 * (data @ self._train.T)
                                    + self._train_sq[None, :], 0.0)
                Kx = np.exp(d2 * (-0.5 / kern.sigma**2))
            else:
                Kx = kern.matrix(data, self._train)
            d = (kern.diag(data)[:, None] - 2.0 * (Kx @ self._a)) * s + self._cnorm[l_][None, :]
            out += self.weights_[l_] ** 2 * np.maximum(d, 0.0)
        return out

    def memberships(self, X: ArrayLike) -> Array:
        """MKFC memberships of (new) points: the FCM formula on kernel-space distances."""
        return fcm_memberships(self.distances(X), self._m)

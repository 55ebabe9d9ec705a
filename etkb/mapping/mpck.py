"""MPCK-means and Explore & Consolidate pairwise queries.

:class:`MPCKMeans` is metric pairwise constrained k-means (Bilenko, Basu & Mooney,
"Integrating Constraints and Metric Learning in Semi-Supervised Clustering", ICML 2004).
It minimises

    J = sum_i ( |x_i - mu_{l_i}|^2_{A_{l_i}} - log det A_{l_i} )
      + sum_{(i,j) in ML, l_i != l_j} w * (|x_i - x_j|^2_{A_{l_i}} + |x_i - x_j|^2_{A_{l_j}}) / 2
      + sum_{(i,j) in CL, l_i == l_j} w_bar * (|x'_h - x''_h|^2_{A_h} - |x_i - x_j|^2_{A_h}),
        h = l_i

with one full 2 x 2 metric ``A_h`` per cluster (or one shared metric), where
``(x', x'')`` is the most distant pair of points under ``A_h``. Initialisation comes
from the must-link neighbourhoods (transitive closure, their centroids as seeds),
the assignment step is greedy (ICM) over the constrained points in a random order
after a vectorised step for the unconstrained ones, and the centres and metrics then
take their closed forms.

:func:`explore_consolidate` chooses the pairwise queries (Basu, Banerjee & Mooney,
"Active Semi-Supervision for Pairwise Constrained Clustering", SDM 2004): *Explore*
walks farthest-first, querying each new point against one member of every known
neighbourhood until a must-link, to find as many disjoint neighbourhoods as there are
clusters; *Consolidate* then queries random points against the neighbourhoods in the
order of their centroids' distance until a must-link. :func:`random_queries` asks
random pairs instead, the baseline that shows the choice of queries matters.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull, QhullError

from ..validate import whole
from .fuzzy import _initial_centres

__all__ = ["Constraints", "MPCKMeans", "Oracle", "explore_consolidate", "random_queries",
           "truth_oracle"]

Array = NDArray[np.float64]
Oracle = Callable[[int, int], bool]
"""Answers a query: True when points i and j belong together (must-link)."""


@dataclass(frozen=True)
class Constraints:
    """Pairwise constraints on point indices, and the E&C neighbourhoods if any."""

    must_link: tuple[tuple[int, int], ...] = ()
    cannot_link: tuple[tuple[int, int], ...] = ()
    neighbourhoods: tuple[tuple[int, ...], ...] = ()
    """disjoint groups known to lie in different clusters (E&C's output)"""
    queries: int = 0
    """how many oracle questions produced these constraints"""

    def check(self, n: int) -> None:
        """Raise ``ValueError`` if a constraint names a point outside ``0..n-1`` or itself."""
        for name, pairs in (("must_link", self.must_link), ("cannot_link", self.cannot_link)):
            for i, j in pairs:
                if not (0 <= i < n and 0 <= j < n) or i == j:
                    raise ValueError(f"{name} pairs must be two different indices 0..{n - 1}, "
                                     f"actual value: {(i, j)!r}")


def truth_oracle(labels: ArrayLike) -> Oracle:
    """An oracle that answers from known labels (the synthetic data's truth)."""
    lab = np.asarray(labels)
    return lambda i, j: bool(lab[i] == lab[j])


def explore_consolidate(X: ArrayLike, k: int, budget: int, oracle: Oracle, *,
                        seed: int = 0) -> Constraints:
    """Choose at most ``budget`` queries by Explore & Consolidate (see the module text)."""
    data = np.asarray(X, dtype=np.float64)
    n = len(data)
    whole(budget, "budget", low=0)
    whole(k, "k", low=1)
    rng = np.random.default_rng(seed)
    ml: list[tuple[int, int]] = []
    cl: list[tuple[int, int]] = []
    hoods: list[list[int]] = []
    queries = 0
    if budget == 0 or n == 0:
        return Constraints()
    first = int(rng.integers(n))
    hoods.append([first])
    in_hood = np.zeros(n, dtype=bool)
    in_hood[first] = True
    # Explore: farthest-first traversal from everything placed so far.
    mind = ((data - data[first]) ** 2).sum(1)
    while len(hoods) < k and queries < budget:
        x = int(np.argmax(np.where(in_hood, -1.0, mind)))
        if in_hood[x]:
            break  # every point is placed
        mind = np.minimum(mind, ((data - data[x]) ** 2).sum(1))
        joined, asked_all = False, True
        for hood in hoods:
            if queries >= budget:
                asked_all = False
                break
            queries += 1
            if oracle(x, hood[0]):
                ml.append((hood[0], x))
                hood.append(x)
                joined = True
                break
            cl.append((hood[0], x))
        if joined or asked_all:
            if not joined:
                hoods.append([x])  # cannot-linked to every neighbourhood: a new one
            in_hood[x] = True
    # Consolidate: random points, nearest neighbourhood centroid first.
    order = rng.permutation(np.flatnonzero(~in_hood))
    for x in order:
        if queries >= budget:
            break
        x = int(x)
        cents = np.array([data[h].mean(0) for h in hoods])
        for p in np.argsort(((cents - data[x]) ** 2).sum(1)):
            if queries >= budget:
                break
            hood = hoods[int(p)]
            queries += 1
            if oracle(x, hood[0]):
                ml.append((hood[0], x))
                hood.append(x)
                break
            cl.append((hood[0], x))
    return Constraints(must_link=tuple(ml), cannot_link=tuple(cl),
                       neighbourhoods=tuple(tuple(h) for h in hoods), queries=queries)


def random_queries(n: int, budget: int, oracle: Oracle, *, seed: int = 0) -> Constraints:
    """``budget`` queries on uniformly random pairs of distinct points."""
    whole(budget, "budget", low=0)
    rng = np.random.default_rng(seed)
    ml: list[tuple[int, int]] = []
    cl: list[tuple[int, int]] = []
    for _ in range(budget):
        i, j = (int(v) for v in rng.choice(n, size=2, replace=False))
        (ml if oracle(i, j) else cl).append((i, j))
    return Constraints(must_link=tuple(ml), cannot_link=tuple(cl), queries=budget)


def _components(n: int, must_link: tuple[tuple[int, int], ...]) -> list[list[int]]:
    """The must-link closure's groups of two or more points (union-find)."""
    parent = list(range(n))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for i, j in must_link:
        parent[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i, j in must_link:
        for v in (i, j):
            groups.setdefault(find(v), [])
    for v in range(n):
        r = find(v)
        if r in groups:
            groups[r].append(v)
    return [g for g in groups.values() if len(g) > 1]


@dataclass
class MPCKMeans:
    """Metric pairwise constrained k-means (Bilenko, Basu & Mooney 2004)."""

    n_clusters: int = 16
    """the number of clusters"""
    max_iter: int = 50
    """the most assignment / update rounds"""
    w: float = 1.0
    """the weight of a violated must-link"""
    w_bar: float = 1.0
    """the weight of a violated cannot-link"""
    per_cluster_metric: bool = True
    """one metric A_h per cluster (True) or one shared metric (False)"""
    seed: int = 0
    """seeds the initialisation and the order of the greedy assignment"""

    centres_: Array = field(init=False, repr=False)
    metrics_: Array = field(init=False, repr=False)
    labels_: NDArray[np.int64] = field(init=False, repr=False)
    objective_: list[float] = field(init=False, repr=False)
    _extremes: dict[tuple[int, bytes], tuple[float, tuple[int, int]]] = field(
        init=False, repr=False, compare=False, default_factory=dict)
    """per metric of this fit, the farthest pair of points: each metric's hull once"""

    def fit(self, X: ArrayLike, constraints: Constraints | None = None) -> MPCKMeans:
        data = np.asarray(X, dtype=np.float64)
        k = self.n_clusters
        if data.ndim != 2 or not np.isfinite(data).all() or len(data) < k:
            raise ValueError(f"X must be a finite (n >= {k}, d) array, actual shape: {data.shape}")
        cons = constraints or Constraints()
        n, d = data.shape
        cons.check(n)
        rng = np.random.default_rng(self.seed)
        ml = np.array(cons.must_link, dtype=np.int64).reshape(-1, 2)
        cl = np.array(cons.cannot_link, dtype=np.int64).reshape(-1, 2)
        # Each point's partners: (partner, must-link?, the row of their difference, point
        # minus partner, in ``diffs``: the same every iteration, taken once).
        partners: dict[int, list[tuple[int, bool, int]]] = {}
        ends: list[tuple[int, int]] = []
        for (i, j), is_ml in [(p, True) for p in ml.tolist()] + [(p, False) for p in cl.tolist()]:
            for a, b in ((i, j), (j, i)):
                partners.setdefault(a, []).append((b, is_ml, len(ends)))
                ends.append((a, b))
        pair_ends = np.array(ends, dtype=np.int64).reshape(-1, 2)
        diffs = data[pair_ends[:, 0]] - data[pair_ends[:, 1]]
        constrained = np.array(sorted(partners), dtype=np.int64)

        # Initialise: neighbourhood centroids (largest first), then k-means++ for the rest.
        groups = [list(h) for h in cons.neighbourhoods if h] or _components(n, cons.must_link)
        groups.sort(key=len, reverse=True)
        seeds = [data[g].mean(0) for g in groups[:k]]
        centres = _initial_centres(data, k, rng, np.array(seeds) if seeds else None)
        # Each metric starts as the identity scaled to the data (isotropic k-means).
        scale = data.var(0).mean() or 1.0
        metrics = np.repeat((np.eye(d) / scale)[None], k, axis=0)
        free = np.ones(n, dtype=bool)
        free[constrained] = False
        labels = np.full(n, -1, dtype=np.int64)  # nothing assigned yet
        self.objective_ = []
        self._extremes = {}
        for _ in range(self.max_iter):
            # Assignment: the unconstrained points depend only on centres and metrics
            # (one vectorised step); the constrained ones greedily, one at a time.
            new = labels.copy()
            new[free] = self._assign_free(data[free], centres, metrics)
            far = self._far(data, metrics)
            base = self._point_costs(data[constrained], centres, metrics)
            # Every (point, partner) distance under every metric at once: row p is what
            # einsum("a,hab,b->h", diffs[p], metrics, diffs[p]) gives, the same numbers.
            dists = np.einsum("pa,hab,pb->ph", diffs, metrics, diffs)
            for row in rng.permutation(len(constrained)):
                i = int(constrained[row])
                cost = base[row].copy()
                for j, is_ml, p in partners[i]:
                    dist_h = dists[p]
                    if is_ml:
                        # Violated when i goes anywhere but j's current cluster.
                        pen = 0.5 * (dist_h + dist_h[new[j]])
                        pen[new[j]] = 0.0
                        cost += self.w * pen
                    else:
                        cost[new[j]] += self.w_bar * max(far[new[j]] - dist_h[new[j]], 0.0)
                new[i] = int(np.argmin(cost))
            changed = not np.array_equal(new, labels)
            labels = new
            # Update: centres and metrics in closed form.
            centres, metrics = self._update(data, labels, centres, metrics, ml, cl)
            self.objective_.append(self._objective(data, labels, centres, metrics, ml, cl))
            if not changed:
                break
        self.centres_, self.metrics_, self.labels_ = centres, metrics, labels
        return self

    def _point_costs(self, X: Array, centres: Array, metrics: Array) -> Array:
        diff = X[:, None, :] - centres[None]
        _, logdet = np.linalg.slogdet(metrics)
        return np.einsum("nha,hab,nhb->nh", diff, metrics, diff) - logdet[None]  # type: ignore[no-any-return]

    def _assign_free(self, X: Array, centres: Array, metrics: Array) -> NDArray[np.int64]:
        return np.argmin(self._point_costs(X, centres, metrics), axis=1)

    def predict(self, X: ArrayLike) -> NDArray[np.int64]:
        """The cluster of (new) points: the lowest metric distance minus log det."""
        return self._assign_free(np.asarray(X, dtype=np.float64), self.centres_, self.metrics_)

    def distances(self, X: ArrayLike) -> Array:
        """The per-cluster cost ``|x - mu_h|^2_{A_h} - log det A_h``, shifted to be >= 0."""
        c = self._point_costs(np.asarray(X, dtype=np.float64), self.centres_, self.metrics_)
        return c - c.min(1, keepdims=True) + 1e-12  # type: ignore[no-any-return]

    def _far(self, X: Array, metrics: Array) -> Array:
        """:meth:`_farthest`, each metric's hull computed once per fit."""
        return np.array([self._extreme(X, A)[0] for A in metrics])

    def _extreme(self, X: Array, A: Array) -> tuple[float, tuple[int, int]]:
        """Under metric ``A``: the squared distance of the most distant pair of points
        and the pair, as :meth:`_farthest` and :meth:`_farthest_pairs` compute them.

        An iteration asks for the same metrics three times (assignment, update and
        objective); the hull and the pairwise distances are computed once.
        """
        key = (id(X), A.tobytes())
        hit = self._extremes.get(key)
        if hit is not None:
            return hit
        L = np.linalg.cholesky(A + 1e-12 * np.eye(len(A)))
        Y = X @ L
        try:
            idx = ConvexHull(Y).vertices
        except (QhullError, ValueError):
            idx = np.arange(min(len(Y), 2000))
        if len(idx) > 2000:  # the two cut the hull differently: each its own way
            hit = (float(self._farthest(X, A[None])[0]), self._farthest_pairs(X, A[None])[0])
        else:
            Z = Y[idx]
            d2 = ((Z[:, None, :] - Z[None]) ** 2).sum(-1)
            a, b = np.unravel_index(int(np.argmax(d2)), d2.shape)
            hit = (float(d2.max()), (int(idx[a]), int(idx[b])))
        self._extremes[key] = hit
        return hit

    @staticmethod
    def _farthest(X: Array, metrics: Array) -> Array:
        """Per metric, the squared distance of the most distant pair of points."""
        out = np.empty(len(metrics))
        for h, A in enumerate(metrics):
            L = np.linalg.cholesky(A + 1e-12 * np.eye(len(A)))
            Y = X @ L
            try:
                Y = Y[ConvexHull(Y).vertices]  # the farthest pair lies on the hull
            except (QhullError, ValueError):
                pass
            if len(Y) > 2000:
                Y = Y[:2000]
            d2 = ((Y[:, None, :] - Y[None]) ** 2).sum(-1)
            out[h] = d2.max()
        return out

    def _update(self, X: Array, labels: NDArray[np.int64], centres: Array, metrics: Array,
                ml: NDArray[np.int64], cl: NDArray[np.int64]) -> tuple[Array, Array]:
        k, d = self.n_clusters, X.shape[1]
        centres = centres.copy()
        for h in range(k):
            members = labels == h
            if members.any():
                centres[h] = X[members].mean(0)
        # Scatter matrices per cluster, with the violated constraints' terms.
        S = np.zeros((k, d, d))
        counts = np.bincount(labels, minlength=k).astype(np.float64)
        diff = X - centres[labels]
        np.add.at(S, labels, diff[:, :, None] * diff[:, None, :])
        for i, j in ml:
            if labels[i] != labels[j]:
                e = X[i] - X[j]
                outer = 0.5 * self.w * np.outer(e, e)
                S[labels[i]] += outer
                S[labels[j]] += outer
        pairs = [self._extreme(X, A)[1] for A in metrics]
        for i, j in cl:
            h = labels[i]
            if h == labels[j]:
                e = X[i] - X[j]
                a, b = pairs[h]
                f = X[a] - X[b]
                S[h] += self.w_bar * (np.outer(f, f) - np.outer(e, e))
        ridge = 1e-6 * (X.var(0).mean() or 1.0) * np.eye(d)
        if not self.per_cluster_metric:
            A = _metric(S.sum(0), counts.sum(), ridge)
            return centres, np.repeat(A[None], k, axis=0)
        new = metrics.copy()
        for h in range(k):
            if counts[h] >= 2:
                new[h] = _metric(S[h], counts[h], ridge)
        return centres, new

    @staticmethod
    def _farthest_pairs(X: Array, metrics: Array) -> list[tuple[int, int]]:
        out = []
        for A in metrics:
            L = np.linalg.cholesky(A + 1e-12 * np.eye(len(A)))
            Y = X @ L
            try:
                idx = ConvexHull(Y).vertices
            except (QhullError, ValueError):
                idx = np.arange(min(len(Y), 2000))
            d2 = ((Y[idx][:, None, :] - Y[idx][None]) ** 2).sum(-1)
            a, b = np.unravel_index(int(np.argmax(d2)), d2.shape)
            out.append((int(idx[a]), int(idx[b])))
        return out

    def _objective(self, X: Array, labels: NDArray[np.int64], centres: Array, metrics: Array,
                   ml: NDArray[np.int64], cl: NDArray[np.int64]) -> float:
        costs = self._point_costs(X, centres, metrics)
        total = float(costs[np.arange(len(X)), labels].sum())
        far = self._far(X, metrics)
        for i, j in ml:
            if labels[i] != labels[j]:
                e = X[i] - X[j]
                total += self.w * 0.5 * float(e @ metrics[labels[i]] @ e
                                              + e @ metrics[labels[j]] @ e)
        for i, j in cl:
            if labels[i] == labels[j]:
                e = X[i] - X[j]
                total += self.w_bar * float(far[labels[i]] - e @ metrics[labels[i]] @ e)
        return total

    def violations(self, constraints: Constraints) -> tuple[int, int]:
        """``(violated must-links, violated cannot-links)`` of the fitted labels."""
        lab = self.labels_
        return (sum(lab[i] != lab[j] for i, j in constraints.must_link),
                sum(lab[i] == lab[j] for i, j in constraints.cannot_link))


def _metric(S: Array, count: float, ridge: Array) -> Array:
    """``A = count * S^-1``, with S projected onto the positive definite cone first."""
    vals, vecs = np.linalg.eigh(0.5 * (S + S.T))
    vals = np.maximum(vals, ridge[0, 0])
    return count * (vecs / vals) @ vecs.T  # type: ignore[no-any-return]

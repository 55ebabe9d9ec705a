"""The paper's Figure 6 on data whose truth is known, and the camera-frame case.

:func:`ari_vs_queries` scores every mapping method by the adjusted Rand index
(scikit-learn's ``adjusted_rand_score``) against the true homes of a synthetic field
sample (:func:`etkb.mapping.synthetic.field_sample`), over seeds, for a range of
pairwise-query budgets. Methods that ask no queries score the same at every budget.
The query-using methods are MPCK-means with Explore & Consolidate queries, MPCK-means
with random pairs, and MKFC started from the E&C neighbourhoods' centroids (a variant
of ours: the paper does not say how its method uses queries).

:func:`camera_frame` scores the methods on the same kind of sample seen through an
uncalibrated camera (:func:`etkb.mapping.synthetic.random_camera`): there the fixed grid
needs a calibration it does not have, and clustering plus the projective matching of
:func:`etkb.mapping.clustering.match_homes` recovers the homes.

:func:`reproduce_stage` writes both as CSV and PNG files and returns the headline
numbers computed in the run.
"""

from __future__ import annotations

import csv
import multiprocessing as mp
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.metrics import adjusted_rand_score

from ..files import atomic_figure, atomic_open
from ..progress import SILENT, Reporter
from ..validate import whole
from .clustering import MPCK, ClusterMapper, method
from .fuzzy import MultipleKernelFCM, shared_grams
from .geometry import RCSS, HalfField
from .grid import GridMapper
from .mpck import Constraints, explore_consolidate, random_queries, truth_oracle
from .synthetic import field_sample, random_camera

__all__ = ["Score", "ari_vs_queries", "camera_frame", "summarise", "FIXED_METHODS", "QUERY_METHODS"]

FIXED_METHODS = ("grid", "kmeans", "ward", "fcm", "mkfc")
"""Methods that use no queries (k-means with 10 restarts)."""
QUERY_METHODS = ("mpck_ec", "mpck_random", "mkfc_ec")
"""Methods whose result depends on the query budget."""

LABELS = {
    "grid": "fixed grid (ceiling)", "kmeans": "k-means x10", "ward": "hierarchical (ward)",
    "fcm": "fuzzy c-means", "mkfc": "MKFC (the paper's method)",
    "mpck_ec": "MPCK-means, E&C queries", "mpck_random": "MPCK-means, random queries",
    "mkfc_ec": "MKFC seeded by E&C",
}


@dataclass(frozen=True)
class Score:
    """One method's score on one sample."""

    method: str
    queries: int
    seed: int
    ari: float
    accuracy: float
    """fraction of points mapped to their true home (after matching clusters to homes)"""


def _score(name: str, queries: int, seed: int, truth: NDArray[np.int64],
           labels: NDArray[np.int64], homes: NDArray[np.int64]) -> Score:
    return Score(name, queries, seed, float(adjusted_rand_score(truth, labels)),
                 float((homes == truth).mean()))


def _fixed(name: str, X: NDArray[np.float64], seed: int,
           geometry: HalfField) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    if name == "grid":
        homes = GridMapper(geometry).map(X)[0]
        return homes, homes
    mapper = ClusterMapper(method(name, seed=seed), geometry).fit(X)
    return mapper.clusterer.labels_, mapper.fitted_homes()


def ari_vs_queries(*, n: int = 1000, seeds: Sequence[int] = (0, 1, 2, 3, 4),
                   queries: Sequence[int] = (0, 25, 50, 100, 150, 200, 300),
                   geometry: HalfField = RCSS, methods: Sequence[str] = FIXED_METHODS
                   + QUERY_METHODS, progress: Reporter = SILENT,
                   workers: int = 1) -> list[Score]:
    """Score ``methods`` on ``field_sample(n, seed=s)`` for each seed and query budget.

    The work splits into one task per seed and method that asks no queries, one per
    seed and query budget for MPCK-means, and one per seed for MKFC (with and without
    queries: its fits share the sample's Gram matrices); ``workers`` > 1 runs them in
    that many processes. The scores are the same, in the same order, for any number of
    workers.
    """
    unknown = set(methods) - set(FIXED_METHODS) - set(QUERY_METHODS)
    if unknown:
        raise ValueError(f"methods must be among {FIXED_METHODS + QUERY_METHODS}, "
                         f"actual value: {sorted(unknown)}")
    if any(not isinstance(q, int) or q < 0 for q in queries):
        raise ValueError(f"queries must be whole numbers >= 0, actual value: {list(queries)}")
    fixed = [m for m in methods if m in FIXED_METHODS]
    asking = [m for m in methods if m in QUERY_METHODS]
    # MKFC's fits of a sample, without queries and seeded by E&C at every budget, go in
    # one task: they share the sample's Gram matrices, and the fit without queries is
    # the fit seeded by E&C at a budget of 0 (no neighbourhoods to seed from).
    mkfc = [m for m in ("mkfc", "mkfc_ec") if m in fixed + asking]
    mpck = tuple(m for m in asking if m not in mkfc)
    tasks: list[tuple[Any, ...]] = []
    for seed in seeds:
        if mkfc:
            tasks.append((_mkfc_scores, seed, n, tuple(queries), tuple(mkfc), geometry))
        tasks += [(_fixed_scores, seed, n, name, tuple(queries), geometry)
                  for name in fixed if name not in mkfc]
        if mpck:
            tasks += [(_query_scores, seed, n, q, mpck, geometry) for q in queries]
    found: dict[tuple[int, str, int], Score] = {}
    with progress.bar(len(tasks), "figure 6") as advance:  # a bar, not a line per part
        for part in run_tasks(tasks, workers):
            found.update(((s.seed, s.method, s.queries), s) for s in part)
            advance(1)
    # In the order of the scores of one task per method or budget: per seed, the fixed
    # methods at every budget, then every budget's query-using methods.
    scores: list[Score] = []
    for seed in seeds:
        scores += [found[seed, name, q] for name in fixed for q in queries]
        scores += [found[seed, name, q] for q in queries for name in asking]
    return scores


def _fixed_scores(seed: int, n: int, name: str, queries: tuple[int, ...],
                  geometry: HalfField) -> list[Score]:
    """One method that asks no queries, on one seed's sample (the same at every budget)."""
    data = field_sample(n, seed=seed, geometry=geometry)
    labels, homes = _fixed(name, data.points, seed, geometry)
    return _every_budget(_score(name, 0, seed, data.truth, labels, homes), queries)


def _every_budget(score: Score, queries: tuple[int, ...]) -> list[Score]:
    """A method's score that asks no queries, at each budget (scored once)."""
    return [replace(score, queries=q) for q in queries]


def _query_scores(seed: int, n: int, q: int, methods: tuple[str, ...],
                  geometry: HalfField) -> list[Score]:
    """MPCK-means with E&C and with random queries, on one seed's sample with a budget of
    ``q`` queries (the same constraints, as at a budget of 0, fit once)."""
    data = field_sample(n, seed=seed, geometry=geometry)
    X, truth = data.points, data.truth
    oracle = truth_oracle(truth)
    ec = explore_consolidate(X, geometry.n_homes, q, oracle, seed=seed)
    out: list[Score] = []
    fits: dict[Constraints, Score] = {}
    for name in methods:
        cons = ec if name == "mpck_ec" else random_queries(len(X), q, oracle, seed=seed)
        done = fits.get(cons)
        if done is None:
            mapper = ClusterMapper(MPCK(cons, geometry.n_homes, seed=seed), geometry)
            mapper.fit(X)
            done = fits[cons] = _score(name, q, seed, truth, mapper.clusterer.labels_,
                                       mapper.fitted_homes())
        out.append(replace(done, method=name))
    return out


def _mkfc_scores(seed: int, n: int, queries: tuple[int, ...], methods: tuple[str, ...],
                 geometry: HalfField) -> list[Score]:
    """MKFC on one seed's sample: ``mkfc`` (no queries: the same at every budget) and
    ``mkfc_ec`` (started from the E&C neighbourhoods' centroids) at each budget, every
    fit over the sample's one set of Gram matrices, each start fitted once."""
    data = field_sample(n, seed=seed, geometry=geometry)
    X, truth = data.points, data.truth
    oracle = truth_oracle(truth)
    fits: dict[tuple[int, bytes | None], tuple[NDArray[np.int64], NDArray[np.int64]]] = {}

    def fit(n_clusters: int, start: NDArray[np.float64] | None) -> tuple[
            NDArray[np.int64], NDArray[np.int64]]:
        key = (n_clusters, None if start is None else start.tobytes())
        if key not in fits:
            mk = MultipleKernelFCM(n_clusters, seed=seed, init_centres=start)
            mapper = ClusterMapper(mk, geometry).fit(X)
            fits[key] = (mk.labels_, mapper.fitted_homes())
        return fits[key]

    out: list[Score] = []
    with shared_grams():
        if "mkfc" in methods:
            clusterer = method("mkfc", seed=seed)  # what _fixed fits
            labels, homes = fit(clusterer.n_clusters, None)
            out += _every_budget(_score("mkfc", 0, seed, truth, labels, homes), queries)
        if "mkfc_ec" in methods:
            for q in queries:
                ec = explore_consolidate(X, geometry.n_homes, q, oracle, seed=seed)
                start = np.array([X[list(h)].mean(0) for h in ec.neighbourhoods]) \
                    if ec.neighbourhoods else None
                out.append(_score("mkfc_ec", q, seed, truth, *fit(geometry.n_homes, start)))
    return out


def run_tasks(tasks: Sequence[tuple[Any, ...]], workers: int) -> Iterator[list[Score]]:
    """Each task's result, in task order: ``(function, *args)`` run here or in ``workers``
    processes (forked where the platform allows, so nothing is imported again)."""
    whole(workers, "workers", low=1)
    if workers == 1 or len(tasks) <= 1:
        for fn, *args in tasks:
            yield fn(*args)
        return
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=ctx) as pool:
        futures = [pool.submit(fn, *args) for fn, *args in tasks]
        for f in futures:
            yield f.result()


def summarise(scores: Sequence[Score],
              field: str = "ari") -> dict[str, dict[int, tuple[float, float]]]:
    """``{method: {queries: (mean, std over seeds)}}`` of ``field`` (``ari`` or ``accuracy``)."""
    groups: dict[str, dict[int, list[float]]] = {}
    for s in scores:
        groups.setdefault(s.method, {}).setdefault(s.queries, []).append(getattr(s, field))
    return {m: {q: (float(np.mean(v)), float(np.std(v))) for q, v in sorted(by_q.items())}
            for m, by_q in groups.items()}


def camera_frame(*, n: int = 1000, seeds: Sequence[int] = (0, 1, 2, 3, 4),
                 geometry: HalfField = RCSS,
                 methods: Sequence[str] = ("kmeans", "ward", "fcm", "mkfc"),
                 progress: Reporter = SILENT, workers: int = 1) -> list[Score]:
    """Score the grid and clustering methods on positions seen through a random camera.

    ``grid_calibrated`` is the grid given the true calibration (not available in
    practice: the reference), ``grid_bbox`` the grid after stretching the image's
    bounding box of the points onto the field (a naive calibration), and each
    clustering method clusters the pixels and matches clusters to homes with a
    projective fit (:func:`etkb.mapping.clustering.match_homes`). One task per seed;
    ``workers`` > 1 runs them in that many processes, with the same scores.
    """
    out: list[Score] = []
    tasks = [(_camera_scores, seed, n, tuple(methods), geometry) for seed in seeds]
    with progress.bar(len(tasks), "camera frames") as advance:
        for part in run_tasks(tasks, workers):
            out += part
            advance(1)
    return out


def _camera_scores(seed: int, n: int, methods: tuple[str, ...],
                   geometry: HalfField) -> list[Score]:
    """:func:`camera_frame` for one seed."""
    out: list[Score] = []
    rot = np.array([[0.0, -1.0], [1.0, 0.0]])
    data = field_sample(n, seed=seed, geometry=geometry)
    cam = random_camera(seed, geometry)
    px = cam.to_image(data.points)
    grid = GridMapper(geometry, outside="clip")
    h = grid.map(cam.to_field(px))[0]
    out.append(_score("grid_calibrated", 0, seed, data.truth, h, h))
    turned = px @ rot.T
    lo, hi = turned.min(0), turned.max(0)
    box = (turned - lo) / (hi - lo) * [geometry.length, geometry.width] \
        + [0.0, -geometry.width / 2]
    h = grid.map(box)[0]
    out.append(_score("grid_bbox", 0, seed, data.truth, h, h))
    for name in methods:
        mapper = ClusterMapper(method(name, seed=seed), geometry,
                               transform="projective").fit(px)
        homes = mapper.fitted_homes()
        # ARI of the homes, not the raw clusters: the matching is part of the method.
        out.append(_score(name, 0, seed, data.truth, homes, homes))
    return out


def write_scores(path: Path, scores: Sequence[Score]) -> None:
    with atomic_open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "queries", "seed", "ari", "accuracy"])
        for s in scores:
            w.writerow([s.method, s.queries, s.seed, f"{s.ari:.6f}", f"{s.accuracy:.6f}"])


def write_summary(path: Path, scores: Sequence[Score]) -> None:
    ari, acc = summarise(scores, "ari"), summarise(scores, "accuracy")
    with atomic_open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "queries", "ari_mean", "ari_std", "accuracy_mean", "accuracy_std"])
        for m, by_q in ari.items():
            for q, (mean, std) in by_q.items():
                am, asd = acc[m][q]
                w.writerow([m, q, f"{mean:.4f}", f"{std:.4f}", f"{am:.4f}", f"{asd:.4f}"])


def plot_figure6(scores: Sequence[Score], path: Path, *, title: str) -> None:
    """ARI against number of queries: mean line and a band of one standard deviation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    summary = summarise(scores)
    fig, ax = plt.subplots(figsize=(9.5, 4.8), dpi=120)
    styles = {"grid": ("k", "--"), "kmeans": ("tab:blue", "-"), "ward": ("tab:green", "-"),
              "fcm": ("tab:purple", "-"), "mkfc": ("tab:red", "-"),
              "mpck_ec": ("tab:orange", "-"), "mpck_random": ("tab:orange", ":"),
              "mkfc_ec": ("tab:red", ":")}
    for m, by_q in summary.items():
        q = np.array(list(by_q))
        mean = np.array([v[0] for v in by_q.values()])
        std = np.array([v[1] for v in by_q.values()])
        colour, ls = styles.get(m, ("grey", "-"))
        ax.plot(q, mean, ls, color=colour, marker="o" if m in QUERY_METHODS else None,
                ms=3, label=LABELS.get(m, m))
        # The fixed methods' bands span the whole plot: keep them faint.
        ax.fill_between(q, mean - std, mean + std, color=colour,
                        alpha=0.15 if m in QUERY_METHODS else 0.05)
    ax.set_xlabel("number of pairwise queries")
    ax.set_ylabel("adjusted Rand index (mean ± std over seeds)")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    atomic_figure(fig, path)
    plt.close(fig)


def plot_camera(scores: Sequence[Score], path: Path) -> None:
    """Bar chart: fraction of points in their true home, field frame vs camera frame."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    acc = summarise(scores, "accuracy")
    names = list(acc)
    means = [acc[m][0][0] for m in names]
    stds = [acc[m][0][1] for m in names]
    fig, ax = plt.subplots(figsize=(7.5, 3.6), dpi=120)
    ax.bar(range(len(names)), means, yerr=stds, color="tab:blue", alpha=0.8, capsize=3)
    ax.set_xticks(range(len(names)), [n.replace("_", "\n") for n in names], fontsize=8)
    ax.set_ylabel("points in their true home")
    ax.set_ylim(0, 1)
    ax.set_title("Uncalibrated camera frame: positions in pixels", fontsize=10)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    atomic_figure(fig, path)
    plt.close(fig)

"""The Figure 6 stage: scores per method and query budget, files written, reproducible."""

import csv

import pytest

from etkb.mapping.figure6 import ari_vs_queries, camera_frame, summarise
from etkb.stages.mapping import reproduce_stage


def test_fixed_methods_score_the_same_at_every_budget_and_mpck_changes_with_queries():
    scores = ari_vs_queries(n=250, seeds=(0,), queries=(0, 150),
                            methods=("grid", "kmeans", "mpck_ec"))
    s = summarise(scores)
    assert s["grid"][0] == s["grid"][150] and s["kmeans"][0] == s["kmeans"][150]
    assert s["mpck_ec"][0] != s["mpck_ec"][150]
    assert all(-0.5 <= x.ari <= 1.0 and 0.0 <= x.accuracy <= 1.0 for x in scores)


def test_unknown_methods_and_budgets_are_refused():
    with pytest.raises(ValueError, match="methods must be among"):
        ari_vs_queries(n=50, seeds=(0,), methods=("dbscan",))
    with pytest.raises(ValueError, match="queries must be whole numbers >= 0"):
        ari_vs_queries(n=50, seeds=(0,), queries=(-1,), methods=("grid",))


def test_camera_frame_grid_needs_calibration_and_clustering_does_not():
    acc = summarise(camera_frame(n=400, seeds=(0,), methods=("kmeans",)), "accuracy")
    assert acc["grid_calibrated"][0][0] > 0.85
    assert acc["kmeans"][0][0] > acc["grid_bbox"][0][0]


def test_scores_repeat_exactly_for_a_seed():
    def run():
        return ari_vs_queries(n=200, seeds=(3,), queries=(0, 60),
                              methods=("fcm", "mkfc", "mpck_ec", "mkfc_ec"))
    assert run() == run()


def test_quick_stage_writes_its_artefacts(tmp_path):
    a = reproduce_stage(tmp_path, seed=0, quick=True)
    for name in a["artefacts"]:
        assert (tmp_path / name).stat().st_size > 0
    with (tmp_path / "figure6.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert {r["method"] for r in rows} >= {"grid", "mkfc", "mpck_ec", "kmeans", "ward", "fcm"}
    assert set(a["ari"]) == {r["method"] for r in rows}
    assert a["camera_accuracy"]["grid_calibrated"] > a["camera_accuracy"]["grid_bbox"]


def test_scores_are_those_of_each_method_fitted_on_its_own():
    # The MKFC fits of a sample share their Gram matrices, and the fits that are the
    # same (MKFC seeded by E&C at 0 queries and MKFC; both MPCK-means at 0) are made
    # once: every score is still the one of its method fitted alone.
    import numpy as np

    from etkb.mapping.clustering import MPCK, ClusterMapper, method
    from etkb.mapping.figure6 import _score
    from etkb.mapping.fuzzy import MultipleKernelFCM
    from etkb.mapping.geometry import RCSS
    from etkb.mapping.mpck import explore_consolidate, random_queries, truth_oracle
    from etkb.mapping.synthetic import field_sample

    methods = ("mkfc_ec", "mpck_random", "grid", "mkfc", "mpck_ec")
    got = ari_vs_queries(n=200, seeds=(3,), queries=(0, 40), methods=methods)
    data = field_sample(200, seed=3)
    X, truth, oracle = data.points, data.truth, truth_oracle(data.truth)

    def alone(name, q):
        if name == "grid":
            from etkb.mapping.grid import GridMapper
            homes = GridMapper(RCSS).map(X)[0]
            return _score(name, q, 3, truth, homes, homes)
        ec = explore_consolidate(X, 16, q, oracle, seed=3)
        if name == "mkfc":
            mapper = ClusterMapper(method("mkfc", seed=3)).fit(X)
        elif name == "mkfc_ec":
            start = np.array([X[list(h)].mean(0) for h in ec.neighbourhoods]) \
                if ec.neighbourhoods else None
            mapper = ClusterMapper(MultipleKernelFCM(16, seed=3, init_centres=start)).fit(X)
        else:
            cons = ec if name == "mpck_ec" else random_queries(200, q, oracle, seed=3)
            mapper = ClusterMapper(MPCK(cons, 16, seed=3)).fit(X)
        return _score(name, q, 3, truth, mapper.clusterer.labels_, mapper.fitted_homes())

    want = [alone(m, q) for m in ("grid", "mkfc") for q in (0, 40)]
    want += [alone(m, q) for q in (0, 40) for m in ("mkfc_ec", "mpck_random", "mpck_ec")]
    assert got == want

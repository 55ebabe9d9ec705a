"""FCM, MKFC, MPCK-means, E&C queries and the cluster-to-home matching."""

import numpy as np
import pytest
from sklearn.metrics import adjusted_rand_score

from etkb.mapping.clustering import ClusterMapper, match_homes, method
from etkb.mapping.fuzzy import FuzzyCMeans, MultipleKernelFCM
from etkb.mapping.geometry import RCSS
from etkb.mapping.grid import GridMapper, Mapper
from etkb.mapping.kernels import Gaussian, Linear, Polynomial
from etkb.mapping.mpck import (
    Constraints,
    MPCKMeans,
    explore_consolidate,
    random_queries,
    truth_oracle,
)
from etkb.mapping.synthetic import field_sample, random_camera


@pytest.fixture(scope="module")
def data():
    return field_sample(400, seed=1)


@pytest.mark.parametrize("kernels", [None, (Gaussian(5.0),), (Gaussian(4.0), Linear()),
                                     (Polynomial(2, scale=30.0), Gaussian(10.0))])
@pytest.mark.parametrize("m", [1.5, 2.0, 2.5])
def test_mkfc_objective_never_increases(data, kernels, m):
    model = MultipleKernelFCM(kernels=kernels, m=m, max_iter=60, seed=0).fit(data.points)
    J = np.array(model.objective_)
    assert len(J) >= 2
    assert (np.diff(J) <= 1e-10 * J[:-1]).all()


def test_mkfc_memberships_sum_to_one_and_weights_lie_on_the_simplex(data):
    model = MultipleKernelFCM(seed=0).fit(data.points)
    assert np.allclose(model.memberships_.sum(1), 1.0) and (model.memberships_ >= 0).all()
    assert model.weights_.sum() == pytest.approx(1.0) and (model.weights_ >= 0).all()
    new = model.memberships(RCSS.centres)
    assert new.shape == (16, 16) and np.allclose(new.sum(1), 1.0)


def test_mkfc_with_only_the_linear_kernel_is_fuzzy_c_means(data):
    # MKFC reports the memberships against the centres of its last memberships, one
    # FCM update further on.
    f = FuzzyCMeans(seed=4, max_iter=11, tol=0.0).fit(data.points)
    k = MultipleKernelFCM(kernels=(Linear(),), seed=4, max_iter=10, tol=0.0).fit(data.points)
    # Same seeding, same updates: same memberships (the kernel scaling cancels in u),
    # up to the rounding of computing distances through the Gram matrix.
    assert np.allclose(f.memberships_, k.memberships_, atol=1e-6)


def test_mkfc_fits_a_subsample_and_maps_every_point(data):
    model = MultipleKernelFCM(max_train=100, seed=0).fit(data.points)
    assert model.memberships_.shape == (400, 16) and len(model._train) == 100


def test_fcm_objective_never_increases_and_clusters_the_field(data):
    f = FuzzyCMeans(seed=0, n_init=2).fit(data.points)
    J = np.array(f.objective_)
    assert (np.diff(J) <= 1e-10 * J[:-1]).all()
    assert adjusted_rand_score(data.truth, f.labels_) > 0.5


@pytest.mark.parametrize("call,match", [
    (lambda X: FuzzyCMeans(m=1.0).fit(X), "m \\(the fuzzifier\\) must be a number > 1"),
    (lambda X: FuzzyCMeans(n_clusters=0).fit(X), "n_clusters must be a whole number >= 1"),
    (lambda X: FuzzyCMeans().fit(X[:5]), "X must have at least n_clusters=16 rows"),
    (lambda X: MultipleKernelFCM(kernels=()).fit(X), "kernels must name at least one"),
    (lambda X: MultipleKernelFCM(max_train=3).fit(X), "max_train must be a whole number"),
    (lambda X: Gaussian(0.0), "sigma must be a positive number"),
    (lambda X: Polynomial(0), "degree must be a whole number >= 1"),
    (lambda X: MPCKMeans().fit(X, Constraints(must_link=((0, 0),))), "must_link pairs must"),
    (lambda X: explore_consolidate(X, 16, -1, lambda i, j: True), "budget must be a whole"),
    (lambda X: method("dbscan"), "name must be one of fcm, mkfc, kmeans, ward, mpck"),
    (lambda X: match_homes(X[:3]), "centres must be \\(16, 2\\)"),
    (lambda X: match_homes(X[:16], transform="rigid"), "transform must be 'none'"),
    (lambda X: ClusterMapper(method("kmeans", n_clusters=4)), "n_clusters == 16 homes"),
])
def test_bad_clustering_arguments_are_named(data, call, match):
    with pytest.raises(ValueError, match=match):
        call(data.points)


def test_explore_finds_one_neighbourhood_per_home_with_enough_queries(data):
    asked = []

    def oracle(i, j):
        asked.append((i, j))
        return bool(data.truth[i] == data.truth[j])

    cons = explore_consolidate(data.points, 16, 300, oracle, seed=0)
    assert cons.queries == len(asked) <= 300
    hoods = cons.neighbourhoods
    # Neighbourhoods are pure and pairwise distinct homes.
    labels = [set(data.truth[list(h)].tolist()) for h in hoods]
    assert all(len(s) == 1 for s in labels)
    assert len({next(iter(s)) for s in labels}) == len(hoods)
    assert len(hoods) >= 12
    # Every answer is recorded as the constraint it is.
    for i, j in cons.must_link:
        assert data.truth[i] == data.truth[j]
    for i, j in cons.cannot_link:
        assert data.truth[i] != data.truth[j]
    assert len(cons.must_link) + len(cons.cannot_link) == cons.queries


def test_explore_starts_farthest_first(data):
    cons = explore_consolidate(data.points, 16, 1, truth_oracle(data.truth), seed=0)
    (a, b), = cons.must_link + cons.cannot_link
    first = cons.neighbourhoods[0][0]
    d = ((data.points - data.points[first]) ** 2).sum(1)
    assert {a, b} == {first, int(np.argmax(d))}


def test_consolidate_asks_the_nearest_neighbourhood_first():
    # Three tight, far-apart blobs: exploration needs 1 + 2 = 3 queries; after that each
    # consolidation query goes first to the nearest neighbourhood, which is the right
    # one, so every consolidation answer is a must-link and no query is wasted.
    rng = np.random.default_rng(0)
    centres = np.array([[0.0, 0.0], [100.0, 0.0], [0.0, 100.0]])
    X = np.vstack([c + rng.normal(0, 1.0, size=(30, 2)) for c in centres])
    truth = np.repeat([0, 1, 2], 30)
    asked = []

    def oracle(i, j):
        asked.append((i, j))
        return bool(truth[i] == truth[j])

    cons = explore_consolidate(X, 3, 3 + 20, oracle, seed=1)
    assert len(cons.neighbourhoods) == 3 and cons.queries == 23 == len(asked)
    consolidation = asked[3:]
    assert all(truth[i] == truth[j] for i, j in consolidation)
    assert sum(len(h) for h in cons.neighbourhoods) == 3 + 20


def test_random_queries_ask_exactly_the_budget(data):
    cons = random_queries(400, 37, truth_oracle(data.truth), seed=2)
    assert cons.queries == 37 == len(cons.must_link) + len(cons.cannot_link)


def test_mpck_respects_constraints_on_a_small_clean_set():
    rng = np.random.default_rng(0)
    centres = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    X = np.vstack([c + rng.normal(0, 1.0, size=(20, 2)) for c in centres])
    truth = np.repeat([0, 1, 2], 20)
    # Constraints that go against the geometry: a point of blob 0 must join blob 1,
    # and two points of blob 2 must be apart.
    cons = Constraints(must_link=((0, 25), (0, 26)), cannot_link=((45, 46),))
    model = MPCKMeans(n_clusters=3, seed=0).fit(X, cons)
    assert model.violations(cons) == (0, 0)
    assert model.labels_[0] == model.labels_[25] and model.labels_[45] != model.labels_[46]
    plain = MPCKMeans(n_clusters=3, seed=0).fit(X)
    assert adjusted_rand_score(truth, plain.labels_) == pytest.approx(1.0)


def test_mpck_with_ec_queries_beats_no_queries_on_field_data():
    data = field_sample(600, seed=2)
    oracle = truth_oracle(data.truth)
    scores = []
    for q in (0, 300):
        cons = explore_consolidate(data.points, 16, q, oracle, seed=2)
        scores.append(adjusted_rand_score(
            data.truth, MPCKMeans(seed=2).fit(data.points, cons).labels_))
    assert scores[1] > scores[0]


@pytest.mark.parametrize("name", ["fcm", "mkfc", "kmeans", "ward", "mpck"])
def test_every_method_is_a_mapper_onto_place_homes(data, name):
    mapper = ClusterMapper(method(name, seed=0)).fit(data.points)
    assert isinstance(mapper, Mapper)
    homes, u = mapper.map(data.points)
    assert np.allclose(u.sum(1), 1.0) and set(homes.tolist()) <= set(range(1, 17))
    assert (homes == data.truth).mean() > 0.6


def test_matching_pairs_home_centres_with_themselves():
    perm = np.random.default_rng(0).permutation(16)
    homes, M = match_homes(RCSS.centres[perm], pairing="hungarian")
    assert (homes == perm + 1).all() and np.allclose(M, np.eye(3))


def test_projective_matching_recovers_homes_in_a_camera_frame():
    cam = random_camera(5)
    pixels = cam.to_image(RCSS.centres)
    homes, M = match_homes(pixels, transform="projective")
    assert homes.tolist() == list(range(1, 17))
    # The fitted map is the camera's inverse calibration (up to scale).
    H = np.linalg.inv(cam.H)
    assert np.allclose(M / M[2, 2], H / H[2, 2], atol=1e-6)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_clustering_recovers_homes_where_the_fixed_grid_cannot(seed):
    data = field_sample(800, seed=seed)
    pixels = random_camera(seed).to_image(data.points)
    mapper = ClusterMapper(method("kmeans", seed=0), transform="projective").fit(pixels)
    assert (mapper.fitted_homes() == data.truth).mean() > 0.85
    grid = GridMapper(outside="clip").map(pixels)[0]
    assert (grid == data.truth).mean() < 0.2


def test_nearest_pairing_lets_a_split_home_keep_both_clusters():
    # Two clusters inside home 6 and none in home 16: nearest pairing gives both to 6;
    # one to one, the Hungarian method must send one of them to a wrong home.
    centres = np.array(RCSS.centres)
    centres[15] = centres[5] + [2.0, 2.0]
    nearest = match_homes(centres)[0]
    assert nearest[15] == 6 and nearest[5] == 6
    hungarian = match_homes(centres, pairing="hungarian")[0]
    assert sorted(hungarian.tolist()) == list(range(1, 17))
    with pytest.raises(ValueError, match="pairing must be 'nearest' or 'hungarian'"):
        match_homes(centres, pairing="greedy")


def test_the_farthest_pairs_remembered_per_fit_are_those_computed_afresh():
    from etkb.mapping.mpck import MPCKMeans

    rng = np.random.default_rng(4)
    X = rng.normal(size=(400, 2))
    B = rng.normal(size=(6, 2, 2))
    metrics = B @ B.transpose(0, 2, 1) + 0.1 * np.eye(2)
    m = MPCKMeans(6)
    for _ in range(2):  # asked again: from the memo
        assert np.array_equal(m._far(X, metrics), MPCKMeans._farthest(X, metrics))
        assert [m._extreme(X, A)[1] for A in metrics] == MPCKMeans._farthest_pairs(X, metrics)
    line = np.column_stack([np.arange(10.0), np.zeros(10)])  # no hull: the first points
    assert m._extreme(line, np.eye(2))[0] == MPCKMeans._farthest(line, np.eye(2)[None])[0]


def test_mkfc_fits_with_shared_distances_as_with_each_kernel_on_its_own():
    from dataclasses import dataclass

    from etkb.mapping.fuzzy import MultipleKernelFCM
    from etkb.mapping.kernels import Gaussian, default_kernels
    from etkb.mapping.synthetic import field_sample

    @dataclass(frozen=True)
    class OwnGaussian(Gaussian):  # not a Gaussian by type: builds its own matrix
        pass

    X = field_sample(400, seed=5).points
    kernels = default_kernels(X)
    own = tuple(OwnGaussian(k.sigma) if isinstance(k, Gaussian) else k for k in kernels)
    a = MultipleKernelFCM(16, kernels=kernels, seed=5).fit(X)
    b = MultipleKernelFCM(16, kernels=own, seed=5).fit(X)
    assert np.array_equal(a.memberships_, b.memberships_) and a.objective_ == b.objective_


def test_mkfc_fits_sharing_their_gram_matrices_are_the_fits_made_apart():
    from threadpoolctl import threadpool_limits

    from etkb.mapping.fuzzy import MultipleKernelFCM, shared_grams
    from etkb.mapping.synthetic import field_sample

    X = field_sample(300, seed=2).points
    starts = [None, X[:5].copy(), X[10:26].copy()]
    apart = [MultipleKernelFCM(16, seed=2, init_centres=s).fit(X) for s in starts]
    with shared_grams():
        together = [MultipleKernelFCM(16, seed=2, init_centres=s).fit(X) for s in starts]
        other = MultipleKernelFCM(16, seed=3).fit(X[:250])  # other points: built afresh
    for a, b in zip(apart, together, strict=True):
        assert a.objective_ == b.objective_
        assert np.array_equal(a.memberships_, b.memberships_)
        assert np.array_equal(a.weights_, b.weights_) and np.array_equal(a.labels_, b.labels_)
        # the training points mapped with the kept kernel values, as mapped afresh (with
        # the fit's one BLAS thread: more threads round the products another way)
        with threadpool_limits(1):
            assert np.array_equal(b.memberships_, b.memberships(X.copy()))
    assert np.array_equal(other.memberships_, MultipleKernelFCM(16, seed=3).fit(X[:250])
                          .memberships_)


def test_every_pair_distance_at_once_is_each_pair_distance_on_its_own():
    # MPCK-means' greedy assignment reads each (point, partner) distance under every
    # metric from one einsum per iteration: the numbers of one einsum a pair.
    rng = np.random.default_rng(7)
    for n_pairs, k in ((1, 1), (40, 16), (600, 16)):
        diffs = rng.normal(scale=20.0, size=(n_pairs, 2))
        B = rng.normal(size=(k, 2, 2))
        metrics = B @ B.transpose(0, 2, 1) / rng.uniform(1, 400, (k, 1, 1))
        together = np.einsum("pa,hab,pb->ph", diffs, metrics, diffs)
        for p in range(n_pairs):
            alone = np.einsum("a,hab,b->h", diffs[p], metrics, diffs[p])
            assert np.array_equal(together[p], alone)

"""The fixed grid mapper: homes, FCM memberships, recorded simulator positions, ARI figures."""

import csv

import numpy as np
import pytest
from sklearn.metrics import adjusted_rand_score

from etkb.field import Field
from etkb.mapping.geometry import RCSS, HalfField
from etkb.mapping.grid import GridMapper, Mapper, fcm_memberships
from etkb.mapping.synthetic import field_sample
from tests.support import DATA

SEE_GLOBAL = DATA / "rcss_see_global.csv"


def _recorded():
    with SEE_GLOBAL.open() as f:
        rows = [r for r in csv.DictReader(line for line in f if not line.startswith("#"))]
    return rows


def test_grid_mapper_is_a_mapper_and_fit_returns_itself():
    g = GridMapper()
    assert isinstance(g, Mapper)
    assert g.fit([[1.0, 2.0]]) is g and g.n_homes == 16


def test_memberships_rows_sum_to_one_and_peak_at_the_cell():
    pts = np.random.default_rng(0).uniform([0, -34], [52.5, 34], size=(300, 2))
    homes, u = GridMapper().map(pts)
    assert u.shape == (300, 16)
    assert np.allclose(u.sum(1), 1.0) and (u >= 0).all()
    assert (u.argmax(1) + 1 == homes).all()
    assert homes.tolist() == RCSS.homes_of(pts).tolist()


def test_a_point_on_a_centre_belongs_to_it_fully_and_a_border_point_is_shared():
    homes, u = GridMapper().map([RCSS.centre(6), (52.5 - RCSS.cell_length, -8.5)])
    assert u[0, 5] == pytest.approx(1.0)
    # On the border of homes 2 and 6: equal membership of both, the rest much less.
    assert u[1, 1] == pytest.approx(u[1, 5]) and u[1, 1] > 0.25
    assert homes.tolist() == [6, 6]


def test_grid_mapper_and_geometry_agree_on_every_border_and_corner():
    g = RCSS
    xs = np.arange(g.grid.height + 1) * g.cell_length
    ys = -g.width / 2 + np.arange(g.grid.width + 1) * g.cell_width
    pts = np.array([(x, y) for x in xs for y in ys])
    mapper = GridMapper()
    assert mapper.homes(pts).tolist() == g.homes_of(pts).tolist()
    assert mapper.map(pts)[0].tolist() == [g.home_of(x, y) for x, y in pts]


def test_a_larger_fuzzifier_spreads_the_memberships():
    p = [[40.0, -12.0]]
    crisp = GridMapper(m=1.5).map(p)[1].max()
    soft = GridMapper(m=3.0).map(p)[1].max()
    assert crisp > soft


def test_fcm_formula_matches_its_definition():
    d2 = np.array([[1.0, 4.0, 9.0]])
    for m in (1.5, 2.0, 3.0):
        expected = 1.0 / ((d2[0][:, None] / d2[0][None, :]) ** (1 / (m - 1))).sum(1)
        assert np.allclose(fcm_memberships(d2.copy(), m)[0], expected)


def test_other_grids_and_sizes_work():
    g = HalfField(length=6.0, width=9.0, goal_width=1.8, grid=Field(6, 3))
    homes, u = GridMapper(g).map(g.centres)
    assert homes.tolist() == list(range(1, 19)) and u.shape == (18, 18)


def test_bad_mapper_arguments_are_named():
    with pytest.raises(ValueError, match="m \\(the fuzzifier\\) must be a number > 1"):
        GridMapper(m=1)
    with pytest.raises(ValueError, match="outside must be 'raise' or 'clip'"):
        GridMapper(outside="drop")
    with pytest.raises(ValueError, match="points must lie on the half field"):
        GridMapper().map([[0.0, 0.0], [-20.0, 0.0]])
    with pytest.raises(ValueError, match="points must be finite"):
        GridMapper().map([[np.nan, 0.0]])
    with pytest.raises(ValueError, match="points must be an \\(n, 2\\) array"):
        GridMapper().map([1.0, 2.0, 3.0])


def test_recorded_simulator_ball_enters_a_goal_home_when_the_referee_gives_the_goal():
    rows = [r for r in _recorded() if r["episode"] == "nonoise" and r["object"] == "b"]
    goal_cycle = [r for r in rows if int(r["cycle"]) == 70][0]
    x, y = float(goal_cycle["x"]), float(goal_cycle["y"])
    assert x > RCSS.length  # past the line: the clipping margin keeps it on the field
    assert RCSS.home_of(x, y) in RCSS.grid.goals


@pytest.mark.parametrize("episode", ["nonoise", "noise"])
def test_recorded_ball_and_player_paths_move_home_by_king_moves(episode):
    # A simulator cycle moves the ball at most 3 m (ball_speed_max), well under a cell,
    # so consecutive homes are the same home or neighbours on the field graph. Longer
    # jumps are the trainer's and the referee's resets, left out.
    rows = [r for r in _recorded() if r["episode"] == episode]
    steps, visited = 0, set()
    for obj in ("b", "p1"):
        path = np.array([(float(r["x"]), float(r["y"])) for r in rows if r["object"] == obj])
        pairs = [(a, b) for a, b in zip(path, path[1:], strict=False)
                 if a[0] >= 0 and b[0] >= 0 and np.hypot(*(a - b)) <= 3.0]
        homes = GridMapper().map(np.array([p for pair in pairs for p in pair]))[0]
        for a, b in homes.reshape(-1, 2).tolist():
            assert a == b or RCSS.grid.adjacent(a, b)
        steps += len(pairs)
        visited |= set(homes.tolist())
    assert steps > 40 and len(visited) >= 3


def test_grid_ari_on_a_seeded_synthetic_set():
    # The grid's ARI is the ceiling of position-only methods on this data: noise and
    # outliers carry points across borders. Pinned for the seed, with a small tolerance.
    data = field_sample(2000, seed=0)
    homes, _ = GridMapper().map(data.points)
    ari = adjusted_rand_score(data.truth, homes)
    assert 0.85 < ari < 0.92
    typical = data.kind == 0
    assert adjusted_rand_score(data.truth[typical], homes[typical]) > ari


def test_a_ticks_homes_in_plain_python_are_numpys_on_borders_corners_and_odd_fields():
    from etkb.mapping.grid import mapped_homes

    for geometry in (RCSS, HalfField(length=6.0, width=9.0, goal_width=1.8, grid=Field(6, 3))):
        g = GridMapper(geometry)
        rng = np.random.default_rng(1)
        xs = geometry.length - np.arange(geometry.grid.height + 1) * geometry.cell_length
        ys = -geometry.width / 2 + np.arange(geometry.grid.width + 1) * geometry.cell_width
        lines = [(float(x), float(y)) for x in xs for y in ys]  # every corner of every cell
        random = rng.uniform([0, -geometry.width / 2], [geometry.length, geometry.width / 2],
                             size=(500, 2))
        points = lines + [tuple(p) for p in random.tolist()] + [(0, 0), (np.float32(3.3), 1)]
        for chunk in range(0, len(points), 7):
            part = points[chunk:chunk + 7]
            want = g.homes(np.asarray(part, dtype=np.float64)).tolist()
            assert g.home_list(part) == want
            assert mapped_homes(g, part) == want
    # off the field, not finite or not a pair: numpy's path clips or refuses, as before
    g = GridMapper()
    assert g.home_list([(10.0, 0.0), (-0.5, 0.0)]) is None
    clipped = g.homes([(10.0, 0.0), (0.0, 0.0)]).tolist()
    assert mapped_homes(g, [(10.0, 0.0), (-0.5, 0.0)]) == clipped
    for bad in ([(float("nan"), 0.0)], [(1.0, 2.0, 3.0)], [("a", 1.0)], [(99.0, 0.0)]):
        assert g.home_list(bad) is None
        with pytest.raises(ValueError):
            mapped_homes(g, bad)

"""Continuous half-field coordinates and the place-home grid laid over them."""

import numpy as np
import pytest

from etkb.field import Field
from etkb.mapping.geometry import RCSS, SSL_DIV_A, SSL_DIV_B, HalfField


def test_home_1_is_the_goal_row_cell_on_the_attackers_left():
    g = RCSS
    assert g.home_of(52.0, -33.0) == 1
    assert g.home_of(52.0, 33.0) == 4
    assert g.home_of(1.0, -33.0) == 13
    assert g.home_of(1.0, 33.0) == 16


def test_corners_of_the_half_field_map_to_the_corner_homes():
    g = RCSS
    corners = [(52.5, -34.0), (52.5, 34.0), (0.0, -34.0), (0.0, 34.0)]
    assert [g.home_of(x, y) for x, y in corners] == [1, 4, 13, 16]


def test_goal_homes_cover_the_goal_mouth_and_posts():
    g = RCSS
    (px, py_left), (_, py_right) = g.posts
    assert (py_left, py_right) == (-7.01, 7.01)
    ys = np.linspace(py_left, py_right, 101)
    homes = g.homes_of(np.c_[np.full_like(ys, px), ys])
    assert set(homes.tolist()) == set(g.grid.goals) == {2, 3}
    assert g.goal_centre == (52.5, 0.0)


def test_borders_go_to_the_row_nearer_halfway_and_the_column_with_larger_y():
    g = RCSS
    row_border = 52.5 - g.cell_length          # between rows 0 and 1
    assert g.home_of(row_border, -30.0) == 5
    assert g.home_of(row_border + 1e-9, -30.0) == 1
    assert g.home_of(50.0, 0.0) == 3           # y = 0 splits the goal homes
    assert g.home_of(50.0, -1e-9) == 2
    assert g.home_of(50.0, -17.0) == 2 and g.home_of(50.0, 17.0) == 4


def test_every_centre_maps_to_its_own_home_and_lies_inside_its_bounds():
    for g in (RCSS, SSL_DIV_A, SSL_DIV_B, HalfField(grid=Field(6, 5))):
        for h in g.grid.homes:
            x, y = g.centre(h)
            assert g.home_of(x, y) == h
            x0, x1, y0, y1 = g.bounds(h)
            assert x0 < x < x1 and y0 < y < y1
        assert g.homes_of(g.centres).tolist() == list(g.grid.homes)


def test_vectorised_and_scalar_mapping_agree_on_random_positions():
    rng = np.random.default_rng(3)
    pts = rng.uniform([0, -34], [52.5, 34], size=(500, 2))
    assert RCSS.homes_of(pts).tolist() == [RCSS.home_of(x, y) for x, y in pts]


def test_positions_just_outside_are_clipped_onto_the_nearest_home():
    # The recorded goal: the ball centre at x = 52.78, past the goal line.
    assert RCSS.home_of(52.78, 0.5) == 3
    assert RCSS.home_of(20.0, 35.5) == 12
    assert RCSS.home_of(-0.5, -34.4) == 13


def test_positions_far_outside_raise_unless_asked_to_clip():
    with pytest.raises(ValueError, match=r"points must lie on the half field.*index 1"):
        RCSS.homes_of([[10.0, 0.0], [-30.0, 0.0]])
    assert RCSS.homes_of([[10.0, 0.0], [-30.0, 0.0]], outside="clip").tolist() == [15, 15]


@pytest.mark.parametrize("kwargs,match", [
    ({"length": 0}, "length must be a positive number"),
    ({"width": -1.0}, "width must be a positive number"),
    ({"goal_width": float("nan")}, "goal_width must be a positive number"),
    ({"margin": -1}, "margin must be a number of metres >= 0"),
    ({"goal_width": 40.0}, "goal_width 40 is too wide for this grid"),
    ({"grid": "4x4"}, "grid must be an etkb.field.Field"),
])
def test_bad_geometry_arguments_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        HalfField(**kwargs)


@pytest.mark.parametrize("call,match", [
    (lambda: RCSS.home_of(float("nan"), 0.0), "x must be a finite number"),
    (lambda: RCSS.home_of(1.0, "a"), "y must be a finite number"),
    (lambda: RCSS.homes_of(np.zeros((3, 3))), r"points must be an \(n, 2\) array"),
    (lambda: RCSS.homes_of([[1.0, np.inf]]), "points must be finite"),
    (lambda: RCSS.homes_of([[1.0, 0.0]], outside="wrap"), "outside must be 'raise' or 'clip'"),
    (lambda: RCSS.centre(17), "home must be a home 1..16"),
])
def test_bad_position_arguments_are_named(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_ssl_fields_scale_the_same_grid():
    g = SSL_DIV_A
    assert (g.length, g.width, g.goal_width) == (6.0, 9.0, 1.8)
    assert g.home_of(5.9, -0.1) == 2 and g.home_of(5.9, 0.1) == 3
    assert np.allclose(g.centres / [6.0, 9.0], RCSS.centres / [52.5, 68.0])


def test_right_team_frame_is_turned_half_a_turn():
    pts = np.array([[-52.5, 7.01], [10.0, -3.0]])
    assert RCSS.from_rcss(pts, side="l").tolist() == pts.tolist()
    assert RCSS.from_rcss(pts, side="r").tolist() == [[52.5, -7.01], [-10.0, 3.0]]

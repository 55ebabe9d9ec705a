"""The field graph: numbering, king-move neighbours, goal homes and symmetry."""

import pytest

from etkb.field import Field


def test_paper_field_neighbour_counts_are_corner_3_edge_5_interior_8():
    f = Field()
    counts = {h: len(f.neighbours(h)) for h in f.homes}
    assert [counts[h] for h in (1, 4, 13, 16)] == [3, 3, 3, 3]
    assert [counts[h] for h in (2, 3, 5, 8, 9, 12, 14, 15)] == [5] * 8
    assert [counts[h] for h in (6, 7, 10, 11)] == [8] * 4
    assert f.graph.number_of_edges() == sum(counts.values()) // 2


def test_numbering_is_row_major_from_the_goal_line():
    f = Field()
    assert f.cell(1) == (0, 0) and f.cell(4) == (0, 3) and f.cell(5) == (1, 0)
    assert sorted(f.neighbours(6)) == [1, 2, 3, 5, 7, 9, 10, 11]
    assert f.goals == (2, 3)


@pytest.mark.parametrize("width,height", [(4, 4), (4, 6), (6, 5), (5, 3)])
def test_mirror_is_an_involution_that_maps_goals_to_goals(width, height):
    f = Field(width, height)
    for h in f.homes:
        assert f.mirror(f.mirror(h)) == h
        assert f.neighbours(f.mirror(h)) == frozenset(f.mirror_all(f.neighbours(h)))
    assert set(f.mirror_all(f.goals)) == set(f.goals)


@pytest.mark.parametrize("width,height", [(4, 4), (4, 6), (6, 5)])
def test_reflection_into_the_whole_field_round_trips(width, height):
    f = Field(width, height)
    images = [f.reflect(h) for h in f.homes]
    assert len(set(images)) == f.size
    assert all(f.size < i <= 2 * f.size for i in images)
    for h in f.homes:
        assert f.to_half(f.reflect(h)) == (h, True)
        assert f.to_half(h) == (h, False)


def test_goal_homes_generalise_to_other_widths():
    assert Field(6, 5).goals == (3, 4)
    assert Field(5, 3).goals == (3,)
    assert Field(4, 6).size == 24


def test_distance_metrics():
    f = Field()
    assert f.distance(1, 6) == pytest.approx(2 ** 0.5)
    assert f.distance(1, 6, "chebyshev") == 1
    assert f.distance(1, 6, "manhattan") == 2


@pytest.mark.parametrize("bad", [0, 17, -1, "3", 2.0, None, True])
def test_off_field_home_is_a_value_error_naming_the_argument(bad):
    with pytest.raises(ValueError, match="home must be a home 1..16"):
        Field().neighbours(bad)


def test_bad_field_size_is_a_value_error_naming_the_argument():
    with pytest.raises(ValueError, match="width must be"):
        Field(1, 4)
    with pytest.raises(ValueError, match="goal_homes must be homes of the goal row"):
        Field(4, 4, goal_homes=(5,))


def test_default_goal_homes_compare_equal_to_the_same_homes_given():
    assert Field(4, 4) == Field(4, 4, (3, 2))
    assert hash(Field(6, 5)) == hash(Field(6, 5, (3, 4)))


def test_neighbour_list_is_the_neighbours_in_order_and_refuses_a_bad_home():
    import pytest

    from etkb.field import Field

    for f in (Field(4, 4), Field(10, 7), Field(2, 2)):
        for h in f.homes:
            assert f.neighbour_list(h) == tuple(sorted(f.neighbours(h)))
        with pytest.raises(ValueError, match="home must be a home"):
            f.neighbour_list(f.size + 1)


def test_the_reading_beside_the_ball_is_the_first_nearest_neighbour():
    import numpy as np

    from etkb.control import read_robot_home
    from etkb.mapping.geometry import RCSS

    centres = [RCSS.centre(h) for h in RCSS.grid.homes]
    rng = np.random.default_rng(0)
    points = [(float(x), float(y)) for x, y in rng.uniform([0, -34], [52.5, 34], (300, 2))]
    points += [(39.375, 0.0), (26.25, -17.0)]  # ties: equally near two or more centres
    for x, y in points:
        for ball in (1, 6, 11, 16):
            want = min(sorted(RCSS.grid.neighbours(ball)),
                       key=lambda h: (centres[h - 1][0] - x) ** 2 + (centres[h - 1][1] - y) ** 2)
            assert read_robot_home(RCSS.grid, centres, ball, x=x, y=y, carrier=False,
                                   ball_from=None) == want
            assert read_robot_home(RCSS.grid, centres, ball, x=x, y=y, carrier=True,
                                   ball_from=want) == want

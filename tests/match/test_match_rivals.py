"""The rivals' behaviours, alone and in a match."""

import math

import pytest

from etkb.mapping.geometry import RCSS
from etkb.match.deciders import StraightDecider
from etkb.match.rivals import ZONE_REACH, chaser, keeper, marker, zone
from etkb.match.sim import Match, MatchConfig

POST = RCSS.goal_width / 2


@pytest.mark.parametrize("ball_y", [-30.0, -7.0, 0.0, 3.0, 25.0])
def test_the_keeper_holds_its_line_inside_the_goal_mouth(ball_y):
    x, y = keeper((20.0, ball_y), (), None, RCSS)
    assert x == RCSS.length - 1.0
    assert abs(y) <= POST - 0.5 + 1e-9
    if abs(ball_y) < POST - 0.5:
        assert y == ball_y  # inside the mouth it follows the ball's y


def test_the_chaser_runs_at_the_ball():
    assert chaser((12.0, -3.0), ((1.0, 1.0),), 0, RCSS) == (12.0, -3.0)


def test_the_marker_stands_goal_side_of_the_free_robot_nearest_the_ball():
    ball, carrier, far, near = (20.0, 0.0), (19.5, 0.0), (5.0, 25.0), (30.0, -10.0)
    x, y = marker(ball, (carrier, far, near), 0, RCSS)
    # Two metres from `near`, toward the goal centre.
    assert math.hypot(x - near[0], y - near[1]) == pytest.approx(2.0)
    assert math.hypot(RCSS.length - x, -y) < math.hypot(RCSS.length - near[0], -near[1])


def test_the_marker_covers_the_shot_when_every_robot_is_on_the_ball():
    x, y = marker((22.5, 9.0), ((22.0, 9.0),), 0, RCSS)
    assert (x, y) == pytest.approx((22.5 + 30.0 / 3, 9.0 - 9.0 / 3))


def test_a_zone_defender_keeps_its_station_until_the_ball_comes_near():
    station = (40.0, 10.0)
    assert zone((10.0, 0.0), (), None, RCSS, station) == station
    close = (40.0 + ZONE_REACH * 0.9, 10.0)
    assert zone(close, (), None, RCSS, station) == close


def test_in_a_match_the_keeper_never_leaves_its_line():
    m = Match([StraightDecider(RCSS.grid, RCSS.goal_centre)], seed=3,
              config=MatchConfig(ticks=300, rivals=("keeper", "chaser")))
    keeper_index = 1
    m.play()
    for tick in m.log:
        x, y = tick["positions"][keeper_index]
        assert x == pytest.approx(RCSS.length - 1.0)
        assert abs(y) <= POST - 0.5 + 1e-6


def test_in_a_match_the_chaser_closes_on_the_ball():
    m = Match([StraightDecider(RCSS.grid, RCSS.goal_centre)], seed=5,
              config=MatchConfig(ticks=40, rivals=("chaser",)))
    m.play()
    first, later = m.log[0], m.log[10]
    assert "kickoff" not in later["events"]

    def gap(t):
        (cx, cy), (bx, by) = t["positions"][1], t["positions"][-1]
        return math.hypot(cx - bx, cy - by)

    assert gap(later) < gap(first)


def test_the_keeper_follows_the_ball_inside_its_reach_as_min_and_max_would():
    from etkb.mapping.geometry import HalfField
    from etkb.match.rivals import keeper

    for pitch in (HalfField(), HalfField(goal_width=0.6)):  # a reach of 6.51 m, of 0
        reach = max(pitch.goal_width / 2 - 0.5, 0.0)
        for y in (-40.0, -6.51, -3.0, -0.0, 0.0, 2.5, 6.51, 6.52, 40.0):
            want = (pitch.length - 1.0, round(min(max(y, -reach), reach), 6))
            assert keeper((30.0, y), (), None, pitch) == want

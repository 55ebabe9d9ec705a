"""Item 6: a shot decided by whether the ball beats the keeper to the line.

The keeper is a rival the server marks ``goalie`` in ``see_global``
(``((p "Team" 1 goalie) x y ...)``, upstream's coach serializer); its speed, its
catchable area and the ball's decay come from ``server_param`` / ``player_type``.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.control.keeper import ShotPhysics, best_shot, shot_margin
from etkb.mapping.geometry import RCSS
from etkb.policy import Choice
from etkb.rcss import protocol as P
from etkb.rcss.adapter import Adapter
from etkb.rcss.navigation import navigate

DRIBBLE = Choice("dribble", robot_to=6, ball_to=2, rule="r")


def _situation(me, ball, keeper=None, rivals=()):
    text = (f'(see_global 7 ((b) {ball[0]} {ball[1]} 0 0) ((p "A" 1) {me[0]} {me[1]} 0 0 0 0)'
            + (f' ((p "HELIOS" 1 goalie) {keeper[0]} {keeper[1]} 0 0 180 0)' if keeper else "")
            + "".join(f' ((p "HELIOS" {i + 2}) {x} {y} 0 0 0 0)'
                      for i, (x, y) in enumerate(rivals)) + ")")
    return Adapter("A", 1).read(P.parse(text))


def test_from_22_m_against_a_keeper_on_its_line_the_navigation_mode_does_not_shoot():
    # the old rule (within 25 m, a line 2 m clear of everyone) shot here: two in three caught
    s = _situation((29.5, 0.0), (30.0, 0.0), keeper=(51.5, 0.0))
    assert s.view.has_ball
    c = navigate(DRIBBLE, s, RCSS)
    assert c.kind != "shoot"
    # ... and the rules' own shot is carried on instead of kicked at the keeper
    own = navigate(Choice("shoot", rule="tables.etr:94"), s, RCSS)
    assert own.kind == "dribble" and "keeper" in own.explanation


def test_close_in_the_shot_goes_where_the_keeper_cannot_reach_in_time():
    s = _situation((44.5, -5.0), (45.0, -5.0), keeper=(51.5, 3.0))
    c = navigate(DRIBBLE, s, RCSS)
    assert c.kind == "shoot" and c.point is not None and c.point[1] < -3.0
    assert shot_margin((45.0, -5.0), c.point, (51.5, 3.0), ShotPhysics()).beats_keeper


def test_without_a_keeper_the_shot_is_decided_as_before():
    # no goalie on the field (etkb's own rivals): range and clearance, unchanged
    s = _situation((29.5, 0.0), (30.0, 0.0), rivals=[(51.5, 0.0)])
    assert navigate(DRIBBLE, s, RCSS).kind == "shoot"


def test_a_slower_ball_or_a_faster_keeper_from_the_server_turns_a_shot_down():
    ball, aim, keeper = (44.0, -4.0), (52.5, -6.0), (51.0, 2.0)
    assert shot_margin(ball, aim, keeper, ShotPhysics()).beats_keeper
    fast = ShotPhysics.from_server({"catchable_area_l": 1.2, "catchable_area_w": 1.0},
                                   {"player_speed_max": 3.0, "dash_power_rate": 0.03,
                                    "player_decay": 0.4})
    assert fast.keeper_speed == pytest.approx(3.0)
    assert not shot_margin(ball, aim, keeper, fast).beats_keeper
    slow = ShotPhysics.from_server({"ball_decay": 0.5})
    assert not shot_margin(ball, aim, keeper, slow).reaches  # 2.7 / 0.5 = 5.4 m of roll
    assert ShotPhysics.from_server({}) == ShotPhysics(ball_speed=2.7)


@pytest.mark.parametrize("bad", [{"ball_speed": -1.0}, {"ball_decay": 1.0},
                                 {"keeper_speed": math.nan}, {"reaction": 1.5}])
def test_bad_physics_are_value_errors_naming_the_field(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        ShotPhysics(**bad)


@settings(max_examples=200, deadline=None)
@given(st.floats(0, 52.0), st.floats(-30, 30), st.floats(-7, 7), st.floats(30, 52.5),
       st.floats(-10, 10), st.floats(0.5, 3.0), st.floats(0.5, 0.99), st.floats(0, 2),
       st.floats(0, 2))
def test_a_faster_or_longer_armed_keeper_never_raises_the_margin(bx, by, ay, kx, ky, v, decay,
                                                                  faster, longer):
    slow = ShotPhysics(ball_speed=v, ball_decay=decay)
    quick = ShotPhysics(ball_speed=v, ball_decay=decay, keeper_speed=1.0 + faster,
                        catch_reach=slow.catch_reach + longer)
    a = shot_margin((bx, by), (52.5, ay), (kx, ky), slow)
    b = shot_margin((bx, by), (52.5, ay), (kx, ky), quick)
    assert a.reaches == b.reaches and a.cycles == b.cycles
    assert b.margin <= a.margin + 1e-9
    if a.reaches:  # the roll: it crosses the line within the bound, after at least a step
        assert 1 <= a.cycles <= 200 or math.hypot(52.5 - bx, ay - by) < 1e-9


def test_best_shot_is_none_without_aims():
    assert best_shot((40.0, 0.0), [], [(51.0, 0.0)], ShotPhysics()) is None

"""The navigation mode's guard: no command coasts the robot into an occupied home."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.control import cell_of, onto
from etkb.mapping.geometry import RCSS
from etkb.rcss import protocol as P
from etkb.rcss.adapter import Adapter, Situation
from etkb.rcss.guard import (
    PLAYER_DECAY,
    PLAYER_SPEED_MAX,
    coasting_way,
    dash_push,
    guard,
    intrusion,
)


def situation(x: float, y: float, body: float, vx: float, vy: float,
              ball: tuple[float, float] = (10.0, -30.0)) -> Situation:
    text = (f'(see_global 7 ((b) {ball[0]} {ball[1]} 0 0) ((p "A" 1) {x} {y} {vx} {vy} '
            f'{body} 0))')
    m = P.parse(text.encode() + b"\0")
    assert isinstance(m, P.SeeGlobal)
    return Adapter("A", 1).read(m)


def step(s: Situation, command: str) -> tuple[float, float, float, float]:
    """rcssserver's step with noise off: the robot's next position and velocity."""
    kind, *args = command.strip("()").split()
    push = (0.0, 0.0)
    if kind == "dash":
        push = dash_push(float(args[0]), float(args[1]) if len(args) > 1 else 0.0, s.me.body)
    ux, uy = s.me.vx + push[0], s.me.vy + push[1]
    speed = math.hypot(ux, uy)
    if speed > PLAYER_SPEED_MAX:
        ux, uy = ux * PLAYER_SPEED_MAX / speed, uy * PLAYER_SPEED_MAX / speed
    return s.me.x + ux, s.me.y + uy, ux * PLAYER_DECAY, uy * PLAYER_DECAY


def turned(s: Situation, command: str) -> float:
    """The body's direction after ``command``."""
    kind, *args = command.strip("()").split()
    if kind != "turn":
        return s.me.body
    a = s.me.body + float(args[0]) / (1.0 + 5.0 * math.hypot(s.me.vx, s.me.vy))
    return (a + 180.0) % 360.0 - 180.0


def home(x: float, y: float) -> int:
    return cell_of(RCSS, *onto(RCSS, x, y))


def test_a_turn_at_the_border_that_would_drift_over_it_becomes_a_brake():
    # Home 7 runs from x = 26.25 to 39.375; the robot runs at 0.4 m/cycle toward home
    # 11 below it (a rival's), 0.3 m from the border, and turns: the drift of 0.67 m
    # would carry it over.
    s = situation(26.55, 0.0 + 8.0, 180.0, -0.4, 0.0)
    assert home(26.55, 8.0) == 7 and home(25.0, 8.0) == 11
    assert intrusion(RCSS, *coasting_way(s), 7, {11}) > 0.0
    command, replaced = guard("(turn 90.0)", s, RCSS, {11})
    assert replaced and command.startswith("(dash")
    x, y, vx, vy = step(s, command)
    assert home(x, y) == 7
    assert intrusion(RCSS, (x, y), (x + vx / (1 - PLAYER_DECAY), y + vy / (1 - PLAYER_DECAY)),
                     7, {11}) == 0.0


def test_a_clear_command_is_left_alone():
    s = situation(30.0, 8.0, 0.0, 0.4, 0.0)
    assert guard("(dash 100)", s, RCSS, {11}) == ("(dash 100)", False)
    assert guard("(kick 50 0)", s, RCSS, set()) == ("(kick 50 0)", False)
    assert guard("(catch 0)", s, RCSS, {7}) == ("(catch 0)", False)  # not a move


def test_a_dash_into_an_occupied_home_goes_along_it_instead():
    # Running down the field at home 11's border, the robot keeps running, along it.
    s = situation(26.8, 8.0, 180.0, -0.3, 0.0)
    command, replaced = guard("(dash 100)", s, RCSS, {11})
    assert replaced
    x, y, _, _ = step(s, command)
    assert home(x, y) == 7


@settings(max_examples=300, deadline=None)
@given(x=st.floats(1.0, 51.5), y=st.floats(-33.0, 33.0), body=st.floats(-180.0, 180.0),
       speed=st.floats(0.0, 0.42), heading=st.floats(-math.pi, math.pi),
       blocked=st.frozensets(st.integers(1, 16), max_size=6),
       command=st.sampled_from(["(dash 100)", "(dash 60)", "(dash 100 45)", "(turn 90.0)",
                                "(turn -170.0)", "(turn 0)", "(kick 40 0)", "(dash 100 180)"]))
def test_a_robot_whose_coast_is_clear_never_enters_an_occupied_home(
        x, y, body, speed, heading, blocked, command):
    """The guard's promise, over ten cycles of any one command asked again and again."""
    s = situation(x, y, body, speed * math.cos(heading), speed * math.sin(heading))
    here = home(x, y)
    blocked = blocked - {here}
    if intrusion(RCSS, *coasting_way(s), here, blocked) > 0.0:
        return  # the precondition: the robot is not already on its way in
    for _ in range(10):
        guarded, _ = guard(command, s, RCSS, blocked)
        nx, ny, vx, vy = step(s, guarded)
        there = home(nx, ny)
        assert there == here or there not in blocked
        if not (0.0 <= nx <= RCSS.length and abs(ny) <= RCSS.width / 2):
            return  # the step model has no field's edge
        s = situation(nx, ny, turned(s, guarded), vx, vy)
        here = there
        blocked = blocked - {here}


def test_with_the_servers_noise_the_guard_keeps_a_margin_of_its_reach():
    # Coasting 0.67 m toward home 11's border and stopping 0.05 m short of it: clear
    # with noise off, not with player_rand 0.1 (the stop may land 0.067 m farther).
    s = situation(26.25 + 0.05 + 0.4 / (1 - PLAYER_DECAY), 8.0, 180.0, -0.4, 0.0)
    assert guard("(turn 0)", s, RCSS, {11}) == ("(turn 0)", False)
    command, replaced = guard("(turn 0)", s, RCSS, {11}, noise=0.1)
    assert replaced and command.startswith("(dash")


@pytest.mark.parametrize("bad", [-0.1, 1.0, True, "0.1", float("nan")])
def test_a_bad_noise_is_a_value_error(bad):
    with pytest.raises(ValueError, match="noise must be a number in"):
        guard("(dash 100)", situation(30.0, 8.0, 0.0, 0.0, 0.0), RCSS, {11}, noise=bad)


def test_the_client_reads_the_servers_movement_noise_for_the_guard():
    from etkb.rcss.runner import _player_rand

    assert _player_rand({"player_rand": 0}) == 0.0  # etkb's server with noise off
    assert _player_rand({"player_rand": 0.1}) == 0.1
    assert _player_rand({}) == 0.1  # not said: rcssserver's default
    assert _player_rand({"player_rand": "lots"}) == 0.1
    assert _player_rand({"player_rand": 7.0}) == 0.5

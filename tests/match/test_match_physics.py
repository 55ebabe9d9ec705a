"""Ball physics and goal detection of the match."""

import math

import pytest

from etkb.mapping.geometry import RCSS, SSL_DIV_B
from etkb.match.physics import Ball, Physics, crossing, roll, segment_distance, step_toward


def test_a_ball_crossing_the_line_between_the_posts_is_a_goal():
    assert crossing(50.0, 0.0, 53.0, 6.9, RCSS) == "goal"
    assert crossing(50.0, 0.0, 53.0, -6.9, RCSS) == "goal"


def test_a_ball_crossing_the_line_outside_the_posts_is_wide():
    assert crossing(50.0, 7.5, 53.0, 7.5, RCSS) == "wide"
    assert crossing(50.0, -20.0, 53.0, -20.0, RCSS) == "wide"


def test_the_crossing_point_decides_not_the_end_point():
    # The path meets x = 52.5 at y = 5 (a goal) although it ends far outside the posts.
    assert crossing(50.0, 0.0, 55.0, 10.0, RCSS) == "goal"
    # ... and the other way round: it crosses wide and ends behind the goal centre.
    assert crossing(47.5, 25.0, 57.5, 5.0, RCSS) == "wide"


def test_touchlines_and_the_halfway_line_end_play():
    assert crossing(10.0, 33.0, 10.5, 34.5, RCSS) == "out"
    assert crossing(10.0, -33.0, 10.5, -34.5, RCSS) == "out"
    assert crossing(0.5, 0.0, -0.1, 0.0, RCSS) == "back"
    assert crossing(20.0, 0.0, 21.0, 1.0, RCSS) == "rolling"


def test_goal_detection_follows_the_field_size():
    half_goal = SSL_DIV_B.goal_width / 2
    assert crossing(4.0, 0.0, 4.6, half_goal * 0.9, SSL_DIV_B) == "goal"
    assert crossing(4.0, 0.0, 4.6, half_goal * 2.5, SSL_DIV_B) == "wide"


def test_a_fast_shot_cannot_jump_over_the_goal_line():
    ball = Ball(51.0, 0.0, vx=3.0, vy=0.0)
    assert roll(ball, RCSS, Physics()) == "goal"


def test_a_rolling_ball_slows_by_the_decay_and_stops():
    p = Physics()
    ball = Ball(10.0, 0.0, vx=1.0, vy=0.0)
    assert roll(ball, RCSS, p) == "rolling"
    assert ball.x == pytest.approx(11.0)
    assert ball.vx == pytest.approx(p.ball_decay)
    for _ in range(200):
        roll(ball, RCSS, p)
    assert ball.vx == ball.vy == 0.0
    # It stopped where the geometric series of its speeds says, short of the limit.
    assert ball.x < 10.0 + 1.0 / (1.0 - p.ball_decay)


def test_step_toward_moves_at_most_speed_and_stops_on_the_target():
    x, y = step_toward(0.0, 0.0, 30.0, 40.0, 1.0)
    assert math.hypot(x, y) == pytest.approx(1.0)
    assert step_toward(0.0, 0.0, 0.3, 0.4, 1.0) == (0.3, 0.4)


def test_segment_distance_is_the_distance_to_the_nearest_point_of_the_path():
    assert segment_distance(1.0, 1.0, 0.0, 0.0, 2.0, 0.0) == pytest.approx(1.0)
    assert segment_distance(5.0, 0.0, 0.0, 0.0, 2.0, 0.0) == pytest.approx(3.0)
    assert segment_distance(1.0, 1.0, 0.0, 0.0, 0.0, 0.0) == pytest.approx(math.sqrt(2))


@pytest.mark.parametrize("name, value, message", [
    ("robot_speed", -1.0, "robot_speed must be a number >= 0, actual value: -1.0"),
    ("tackle_probability", 1.5, "tackle_probability must be a probability 0..1, actual value: 1.5"),
    ("ball_decay", 1.0, "ball_decay must lie strictly between 0 and 1, actual value: 1.0"),
])
def test_bad_physics_is_refused_naming_the_field(name, value, message):
    with pytest.raises(ValueError) as err:
        Physics(**{name: value})
    assert str(err.value) == message

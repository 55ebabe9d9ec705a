"""The engine's reading of a pass step: a rule naming teammates, its lane, its decision."""

from __future__ import annotations

import pytest

from etkb.engine.core import Engine
from etkb.field import Field
from etkb.lang.parser import parse_rule_file

RULES = (
    "rule: robot 7 ball 7 -> 2-3-4-6-8-10-11-12\n"
    "rule: robot 7 ball 7 teammates 9 -> 7>9-2-3-4-6-8-10-11-12\n"
    "rule: robot 7 ball 7 teammates 14 -> 7>14-3-2-4-6-8-10-11-12\n"
    "rule: robot 6 ball 7 teammates 16 -> <u>7>16-8</u>-2-3-4-10-11-12-6<>7\n"
)


@pytest.fixture
def engine():
    return Engine.from_rule_file(parse_rule_file(RULES))


def test_the_lane_is_the_homes_the_line_between_the_centres_crosses():
    f = Field()
    assert f.lane(7, 9) == (6, 10)
    assert f.lane(1, 16) == (6, 11)
    assert f.lane(6, 7) == () and f.lane(1, 6) == ()  # neighbours: nothing between
    assert f.lane(1, 4) == (2, 3)
    with pytest.raises(ValueError, match="b"):
        f.lane(1, 17)


def test_a_pass_to_the_teammate_is_the_decision_where_the_lane_is_free(engine):
    d = engine.decide(7, 7, teammates=[9])
    assert (d.move, d.pass_to, d.ball_to, d.robot_to, d.legal) == ("pass", 9, 9, 7, True)
    assert d.rule is not None and d.rule.condition.teammates == (9,)
    assert "pass 7>9" in d.explanation and "teammate on 9" in d.explanation
    assert d.as_dict()["move"] == "pass" and d.as_dict()["ball_to"] == 9


def test_a_blocked_lane_passes_the_step_over(engine):
    for blocker in (6, 10):  # the lane from 7 to 9
        d = engine.decide(7, 7, [blocker], teammates=[9])
        assert (d.move, d.ball_to, d.pass_to) == ("dribble", 2, None)
    assert engine.decide(7, 7, [11], teammates=[9]).move == "pass"  # off the lane


def test_without_the_teammate_the_rule_does_not_hold(engine):
    assert engine.decide(7, 7).move == "dribble"
    assert engine.decide(7, 7, teammates=[5]).rule == engine.decide(7, 7).rule
    d = engine.decide(7, 7, teammates=[14])
    assert (d.move, d.pass_to) == ("pass", 14)  # the other teammate's rule


def test_a_teammate_is_an_obstacle_to_every_other_step(engine):
    # Robot 7 on the ball, the general rule: a teammate on 2 is passed over like a rival.
    assert engine.decide(7, 7, teammates=[2]).ball_to == 3


def test_inside_a_tie_the_scan_goes_right_to_left_over_passes_too(engine):
    assert engine.decide(6, 7, teammates=[16]).ball_to == 8  # 8 first, the right of the tie
    d = engine.decide(6, 7, [8], teammates=[16])
    assert (d.move, d.pass_to) == ("pass", 16)
    assert engine.decide(6, 7, [8, 12], teammates=[16]).ball_to == 2  # lane 7-16 crosses 12


def test_an_extended_engine_keeps_and_adds_teammate_rules(engine):
    more = parse_rule_file("rule: robot 7 ball 7 teammates 9 14 -> 7>14-7>9-2-3\n")
    from etkb.engine.core import EngineRule

    bigger = engine.extended([EngineRule(r) for r in more.rules])
    assert bigger.decide(7, 7, teammates=[9, 14]).pass_to == 14
    assert engine.decide(7, 7, teammates=[9, 14]).pass_to == 9  # the old engine as it was
    assert bigger.decide(7, 7, teammates=[9]).pass_to == 9


def test_bad_teammates_are_a_value_error_naming_them(engine):
    for bad in ([17], [0], "9", [1.5]):
        with pytest.raises(ValueError, match="teammates"):
            engine.decide(7, 7, teammates=bad)


def test_the_batch_answers_as_decide_does_with_no_teammates(engine):
    import numpy as np

    out = engine.decide_batch(np.array([7]), np.array([7]))
    assert int(out.ball_to[0]) == engine.decide(7, 7).ball_to

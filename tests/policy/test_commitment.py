"""One commitment rule for every world, with each world's parameters."""

from __future__ import annotations

import pytest

from etkb.policy import COMMITMENTS, Choice, Commitment, CommitmentRules

MATCH, RCSS = COMMITMENTS["match"], COMMITMENTS["rcss"]


def _over(c: Commitment, rules: CommitmentRules, now: int = 1, **kw: object) -> str | None:
    where: dict[str, object] = {"robot": 13, "robot_home": 13, "ball": 7, "has_ball": False,
                                "taken": (), "ball_dist": 5.0}
    where.update(kw)
    return c.over(now, rules, **where)  # type: ignore[arg-type]


def test_a_walk_is_kept_until_its_home_is_reached_or_taken_in_every_world():
    walk = Commitment(Choice("move", robot_to=10), 0, 13, 7)
    for rules in (MATCH, RCSS):
        assert _over(walk, rules) is None
        assert _over(walk, rules, robot_home=10) == "reached"
        assert _over(walk, rules, ball=11) == "the ball moved"
        assert _over(walk, rules, taken=(10,)) == "target taken"
        assert _over(walk, rules, now=rules.max_age) == "too old"
    assert (MATCH.max_age, RCSS.max_age) == (40, 60)


def test_a_dribble_ends_on_possession_in_the_match_and_at_four_metres_in_the_simulator():
    dribble = Commitment(Choice("dribble", robot_to=7, ball_to=3), 0, 11, 7, has_ball=True)
    assert _over(dribble, MATCH, has_ball=True, ball_dist=5.0) is None
    assert _over(dribble, MATCH, has_ball=False, ball_dist=0.5) == "possession changed"
    assert _over(dribble, RCSS, has_ball=False, ball_dist=3.0) is None
    assert _over(dribble, RCSS, has_ball=False, ball_dist=4.5) == "lost the ball"
    assert _over(dribble, MATCH, has_ball=True, ball=3) == "reached"
    to_point = Commitment(Choice("dribble", point=(50.0, 0.0)), 0, 11, 7, has_ball=True)
    assert _over(to_point, MATCH, has_ball=True) == "no home"
    assert _over(to_point, RCSS, has_ball=True, ball_dist=1.0) is None


def test_a_shot_ends_once_kicked_and_away_a_chase_is_re_aimed():
    shot = Commitment(Choice("shoot"), 0, 11, 7)
    assert _over(shot, RCSS, ball_dist=3.0) is None
    shot.kicked = True
    assert _over(shot, RCSS, ball_dist=3.0) == "kicked"
    assert _over(Commitment(Choice("chase"), 0, 11, 7), RCSS) == "re-aim"


def test_bad_rules_are_refused_naming_the_argument():
    with pytest.raises(ValueError, match="max_age"):
        CommitmentRules(max_age=0)
    with pytest.raises(ValueError, match="lost_at"):
        CommitmentRules(max_age=5, lost_at=-1.0)

"""The passed lever of the own match: a kept dribble ends once a smoothed line has cut past
its home, and the rules decide again from where the ball is."""

from __future__ import annotations

from etkb import Engine, paper_rules_path
from etkb.mapping.geometry import RCSS
from etkb.match.navigation import MODES, Navigation, NavigationDecider, ShotModel
from etkb.match.physics import Physics
from etkb.policy import EngineDecider, View
from etkb.policy.way import ball_way

ENGINE = Engine.from_rule_file(paper_rules_path())


def _decider(levers: set[str]) -> NavigationDecider:
    return NavigationDecider(EngineDecider(ENGINE), RCSS, Navigation(frozenset(levers)),
                             ShotModel(RCSS, Physics(), samples=20))


def _carrier(robot: int, ball: int, occupied: tuple[int, ...]) -> View:
    """Our carrier on the ball in the middle of home ``ball``, on the side of ``robot``,
    a zone defender in the middle of each occupied home (far from a shot: no keeper)."""
    bx, by = RCSS.centre(ball)
    rx, ry = RCSS.centre(robot)
    rivals = tuple(RCSS.centre(h) for h in occupied)
    return View(robot, ball, occupied, (bx + (rx - bx) * 0.1, by + (ry - by) * 0.1), (bx, by),
                True, rivals, rivals, None)


def _second(levers: set[str], robot: int, ball: int) -> tuple[NavigationDecider, object]:
    """The decider's choice with the ball in ``ball`` after it committed to the rules'
    dribble from robot 14, ball 15 (home 3 occupied: the dribble to 11, the way 7-2-goal)."""
    decider = _decider(levers)
    first = decider.choose(_carrier(14, 15, (3,)))
    assert (first.kind, first.ball_to) == ("dribble", 11)
    return decider, decider.choose(_carrier(robot, ball, (3,)))


def test_a_kept_dribble_ends_when_the_ball_is_in_a_later_home_of_the_rules_way():
    assert ball_way(ENGINE, 15, 11, (3,)) == (7, 2, None)
    # The smoothed line went past 11 into 7: kept, the dribble would go back to 11's centre.
    kept, choice = _second({"commit", "smooth"}, 11, 7)
    assert kept.kept == 1 and choice.ball_to == 11
    passed, choice = _second({"commit", "smooth", "passed"}, 11, 7)
    fresh = ENGINE.decide(11, 7, (3,))
    assert passed.kept == 0 and choice.kind == "dribble" and choice.ball_to == fresh.ball_to
    assert choice.ball_to != 11


def test_a_home_off_the_rules_way_still_keeps_the_dribble():
    # The ball clipped home 14, which is not on the way: the commitment holds (the loop
    # it is there to prevent).
    assert 14 not in ball_way(ENGINE, 15, 11, (3,))
    decider, choice = _second({"commit", "smooth", "passed"}, 15, 14)
    assert decider.kept == 1 and choice.ball_to == 11


def test_passed_is_a_lever_of_the_navigation_mode_only():
    assert "passed" in MODES["navigation"]
    assert all("passed" not in levers for mode, levers in MODES.items() if mode != "navigation")

"""The foresight and ahead levers of the own match: a chaser read where it will be when the
robot gets there (its last step continued), not where it stands; the evasive carry kept
from going back while a way on is safe."""

from __future__ import annotations

import random

from etkb import Engine, paper_rules_path
from etkb.control import evasive_point
from etkb.mapping.geometry import RCSS
from etkb.match.navigation import MODES, Navigation, NavigationDecider, ShotModel
from etkb.match.physics import Physics
from etkb.policy import Choice, DeciderBase, EngineDecider, View
from etkb.policy.levers import LEVERS

ENGINE = Engine.from_rule_file(paper_rules_path())


class _Seen(DeciderBase):
    """An inner decider that keeps the occupied homes of every view it is asked."""

    name = "kb"
    avoids_occupied = True

    def __init__(self) -> None:
        self.occupied: list[tuple[int, ...]] = []

    def choose(self, view: View) -> Choice:
        self.occupied.append(view.occupied)
        return Choice("dribble", robot_to=view.ball, ball_to=11)


def _navigation(levers: set[str], inner: DeciderBase) -> NavigationDecider:
    return NavigationDecider(inner, RCSS, Navigation(frozenset(levers)),
                             ShotModel(RCSS, Physics(), samples=20))


def _carrier(rivals: tuple[tuple[float, float], ...]) -> View:
    """Our carrier in home 15 (x 0-13.1 m, y 0-17 m), 7 m from home 11, the ball in
    front of it; the homes occupied as the match reads them, by where the rivals stand."""
    homes = tuple(sorted({RCSS.home_of(*p) for p in rivals} - {15}))
    return View(14, 15, homes, (5.3, 8.0), (6.0, 8.0), True, rivals, rivals, None)


def _occupied(levers: set[str], first, then) -> tuple[int, ...]:
    """The occupied homes the rules read on the second of two ticks, the rivals at
    ``first`` and then at ``then``."""
    inner = _Seen()
    decider = _navigation(levers, inner)
    decider.choose(_carrier(first))
    decider.choose(_carrier(then))
    return inner.occupied[-1]


def test_a_rival_running_at_the_ball_leaves_its_home_before_the_carrier_gets_there():
    # A rival in home 11, 1.5 m past its border with the ball's home, has stepped 0.6 m
    # at the ball: by the time the carrier reaches 11 (9 ticks at the dribble speed) it
    # is in the ball's home, so 11 is free; standing there, it holds 11.
    assert RCSS.home_of(15.2, 8.0) == 11 and RCSS.home_of(14.6, 8.0) == 11
    assert _occupied(set(), [(15.2, 8.0)], [(14.6, 8.0)]) == (11,)
    assert _occupied({"foresight"}, [(15.2, 8.0)], [(14.6, 8.0)]) == ()
    assert _occupied({"foresight"}, [(14.6, 8.0)], [(14.6, 8.0)]) == (11,)


def test_a_rival_coming_from_farther_holds_the_home_it_will_be_in():
    # A rival in home 7 (two rows ahead) running at the ball: where it stands the
    # carrier gets only after it has come on into 11, which it then holds.
    assert RCSS.home_of(30.0, 8.0) == 7
    assert _occupied(set(), [(30.6, 8.0)], [(30.0, 8.0)]) == (7,)
    assert _occupied({"foresight"}, [(30.6, 8.0)], [(30.0, 8.0)]) == (11,)


def test_on_an_attacks_first_tick_every_rival_is_read_where_it_stands():
    inner = _Seen()
    decider = _navigation({"foresight"}, inner)
    decider.choose(_carrier(((15.2, 8.0),)))
    decider.reset()  # a new attack: the step seen before it is not a step
    decider.choose(_carrier(((14.6, 8.0),)))
    assert inner.occupied == [(11,), (11,)]


def test_the_rules_dribble_through_the_home_a_rival_is_leaving():
    # The same two ticks, the paper's rules deciding: with the rival's home read as it
    # stands they go round it, with foresight straight on into 11.
    around = ENGINE.decide(14, 15, (11,))
    assert around.ball_to != 11
    assert ENGINE.decide(14, 15, ()).ball_to == 11
    for levers, home in ((set(), around.ball_to), ({"foresight"}, 11)):
        decider = _navigation(levers, EngineDecider(ENGINE))
        decider.choose(_carrier(((15.2, 8.0),)))
        choice = decider.choose(_carrier(((14.6, 8.0),)))
        assert (choice.kind, choice.ball_to) == ("dribble", home)


def test_foresight_is_a_lever_of_the_match_in_no_mode():
    assert LEVERS["foresight"].worlds == {"match"} and LEVERS["foresight"].hook == "read"
    assert all("foresight" not in levers for levers in MODES.values())


def test_a_rival_moving_but_not_at_the_ball_is_read_where_it_stands():
    # A rival in 11 stepping back toward the goal (a marker keeping its distance) is no
    # chaser: its home stays occupied, and no home ahead of it is.
    assert _occupied({"foresight"}, [(14.6, 8.0)], [(15.2, 8.0)]) == (11,)


# -- ahead: the evasive carry does not go back while a way on is safe ------------------

EVADE = dict(speed=0.75, rival_speed=0.6, safe=2.0, horizon=10, length=52.5, half_width=34.0)


def test_the_evasive_carry_turns_forward_round_a_rival_not_back():
    # The rules' home is across the field (21, -15), a rival 5 m off that way: the
    # heading nearest the home's that is safe goes back (x from 20 to 16.7); with the
    # goal as ``ahead`` the nearest safe one that does not go away from the goal is taken.
    ball, home, rival = (20.0, 0.0), (21.0, -15.0), [(22.0, -5.0)]
    back = evasive_point(ball, home, rival, **EVADE)
    on = evasive_point(ball, home, rival, ahead=RCSS.goal_centre, **EVADE)
    assert back[0] < ball[0] - 3.0
    assert on[0] > ball[0]


def test_ahead_changes_nothing_for_a_carry_at_the_goal():
    # The heuristic carries at the goal centre: its headings off the goal's come first
    # already, so ``ahead`` leaves its evasive carry as it was, the headings square to
    # the goal's line included (a dot product's sign put one of them last, once in these
    # 3,000 situations).
    rng = random.Random(1)
    for _ in range(3000):
        ball = (rng.uniform(2.0, 50.0), rng.uniform(-30.0, 30.0))
        rivals = [(ball[0] + rng.uniform(-6.0, 6.0), ball[1] + rng.uniform(-6.0, 6.0))
                  for _ in range(rng.randint(1, 2))]
        assert evasive_point(ball, RCSS.goal_centre, rivals, **EVADE) == \
            evasive_point(ball, RCSS.goal_centre, rivals, ahead=RCSS.goal_centre, **EVADE)


def test_ahead_is_a_lever_of_the_match_in_the_navigation_mode():
    assert LEVERS["ahead"].worlds == {"match"} and LEVERS["ahead"].hook == "carry"
    assert "ahead" in MODES["navigation"]
    assert all("ahead" not in levers for mode, levers in MODES.items() if mode != "navigation")

"""The smooth lever of the own match: the rules' way carried straight, corners cut."""

from __future__ import annotations

import pytest

from etkb import Engine, paper_rules_path
from etkb.mapping.geometry import RCSS
from etkb.match.navigation import (
    MODES,
    SMOOTH_MARGIN,
    Navigation,
    NavigationDecider,
    ShotModel,
    navigation_mode,
)
from etkb.match.physics import Physics
from etkb.match.play import SCENARIOS, play_match
from etkb.match.sim import MatchConfig
from etkb.policy import Choice, EngineDecider, View
from etkb.policy.way import ball_way, gate, hits_box

ENGINE = Engine.from_rule_file(paper_rules_path())


def _decider(levers: set[str]) -> NavigationDecider:
    return NavigationDecider(EngineDecider(ENGINE), RCSS, Navigation(frozenset(levers)),
                             ShotModel(RCSS, Physics(), samples=20))


def _carrier(robot: int, ball: int, occupied: tuple[int, ...]) -> View:
    """Our carrier on the ball in the middle of home ``ball``, a zone defender standing
    in the middle of each occupied home."""
    bx, by = RCSS.centre(ball)
    rx, ry = RCSS.centre(robot)
    rivals = tuple(RCSS.centre(h) for h in occupied)
    return View(robot, ball, occupied, (bx + (rx - bx) * 0.1, by + (ry - by) * 0.1), (bx, by),
                True, rivals, rivals, (51.5, 0.0))


def _passes_no_occupied_home(view: View, point: tuple[float, float]) -> bool:
    boxes = [RCSS.bounds(h) for h in view.occupied]
    return not any(hits_box(view.ball_position, point, b) or hits_box(view.position, point, b)
                   for b in boxes)


def test_the_rules_way_is_carried_straight_at_its_end_where_a_line_reaches_it():
    # Robot 14, ball 15, home 3 occupied: the rules walk the ball 11-7-2 and shoot. Home by
    # home it goes from centre to centre; smoothed, straight at home 2 past 11 and 7.
    view = _carrier(14, 15, (3,))
    assert ball_way(ENGINE, 15, 11, (3,)) == (7, 2, None)
    plain = _decider(set()).choose(view)
    smooth = _decider({"smooth"}).choose(view)
    assert (plain.kind, plain.ball_to, plain.point) == ("dribble", 11, None)
    assert (smooth.kind, smooth.ball_to) == ("dribble", 11)  # the rules' decision, kept
    assert smooth.point == RCSS.centre(2)
    assert "the rules' way 11-7-2-goal" in smooth.note
    assert _passes_no_occupied_home(view, smooth.point)


def test_where_an_occupied_home_hides_the_end_the_carry_cuts_the_corner_into_the_last_home():
    # Homes 3 and 7 occupied: the rules go 11-6-2. The straight line at 2's centre runs
    # along 7's corner, so the ball goes for the edge between 6 and 2, a metre inside 2.
    view = _carrier(14, 15, (3, 7))
    smooth = _decider({"smooth"}).choose(view)
    assert smooth.ball_to == 11 and smooth.point is not None
    x0, x1, y0, y1 = RCSS.bounds(2)
    assert smooth.point[0] == pytest.approx(x0 + 1.0) and y0 < smooth.point[1] < y1
    assert smooth.point in gate(RCSS.bounds(6), RCSS.bounds(2))
    x0, x1, y0, y1 = RCSS.bounds(7)
    m = SMOOTH_MARGIN
    assert hits_box(view.ball_position, RCSS.centre(2), (x0 - m, x1 + m, y0 - m, y1 + m))
    assert _passes_no_occupied_home(view, smooth.point)


def test_a_way_back_to_the_balls_home_is_not_followed():
    # From ball 5 the rules dribble to 1 and from there straight back to 5: the way ends
    # at 1, which is the rules' own move (no point of the lever's).
    view = _carrier(9, 5, (2, 6, 7))
    choice = _decider({"smooth"}).choose(view)
    assert choice.kind == "dribble"
    assert choice.point is None or RCSS.home_of(*choice.point) != 5


def test_smooth_and_unstick_are_in_the_navigation_mode_and_the_paper_mode_has_none():
    assert {"smooth", "unstick"} <= MODES["navigation"] and MODES["paper"] == frozenset()
    assert {"smooth", "unstick"} <= navigation_mode("navigation").levers


def test_smoothed_the_knowledge_base_scores_sooner_against_the_press_and_collides_never():
    smooth = Navigation(navigation_mode("navigation").levers - {"unstick"})
    plain = Navigation(smooth.levers - {"smooth"})
    ticks: dict[str, list[int]] = {"smooth": [], "plain": []}
    goals = dict.fromkeys(ticks, 0)
    for name, nav in (("smooth", smooth), ("plain", plain)):
        config = MatchConfig(ticks=200, rivals=SCENARIOS["press"], navigation=nav)
        for seed in range(9000, 9016):
            r = play_match(seed, decider="kb", config=config, record=False).result
            assert r.collisions == 0
            ticks[name] += r.ticks_to_goal
            goals[name] += r.goals
    # 16 seeded matches, each with a knowledge base of its own: 27 goals against 24, in
    # 72.9 ticks each against 75.2
    assert goals["smooth"] > goals["plain"]
    assert sum(ticks["smooth"]) / len(ticks["smooth"]) < sum(ticks["plain"]) / len(
        ticks["plain"])


# -- the unstick lever: a carrier boxed in at a home's border shoots sooner ---------------


class _Dribble:
    """An inner decider that always dribbles to home 2 (as the rules of robot 9 ball 5
    with 1 and 6 occupied do: a diagonal step between two occupied homes)."""

    name = "kb"
    avoids_occupied = True
    offball_loops = offball_waits = learned = 0
    learn_seconds: tuple[float, ...] = ()

    def choose(self, view: View) -> Choice:
        return Choice("dribble", robot_to=view.ball, ball_to=2, rule="rule")

    def reset(self) -> None:
        pass

    def close(self) -> None:
        pass


def _back_and_forth(levers: set[str]) -> list[str]:
    d = NavigationDecider(_Dribble(), RCSS, Navigation(frozenset(levers)),  # type: ignore[arg-type]
                          ShotModel(RCSS, Physics(), samples=200))
    assert 0.3 <= d.shots.chance(33.5, -16.5) < 0.7  # no shot from range by the rule
    kinds = []
    for t in range(14):
        ball = (33.5 + (0.6 if t % 2 else 0.0), -16.5)
        view = View(9, 5, (1, 6), (ball[0] - 0.7, ball[1]), ball, True, (), (), (51.5, -6.5))
        kinds.append(d.choose(view).kind)
    return kinds


def test_a_carrier_going_back_and_forth_at_a_border_shoots_after_ten_ticks_with_unstick():
    assert _back_and_forth({"shoot"}) == ["dribble"] * 14
    kinds = _back_and_forth({"shoot", "unstick"})
    assert kinds[:10] == ["dribble"] * 10 and kinds[10] == "shoot"

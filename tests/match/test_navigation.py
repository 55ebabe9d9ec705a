"""The navigation mode's levers: each mechanism on a named situation, and the paper mode kept."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from etkb.control import (
    StickyReading,
    carried_in,
    cell_of,
    contested,
    evasive_point,
    geometric_blocked,
    line_clear,
    read_robot_home,
)
from etkb.control.geometry import EVASION_TURNS
from etkb.mapping.geometry import RCSS
from etkb.match.navigation import (
    LEVERS,
    MODES,
    Navigation,
    NavigationDecider,
    ShotModel,
    navigation_mode,
)
from etkb.match.physics import Physics
from etkb.match.play import SCENARIOS, play_match
from etkb.match.sim import MatchConfig
from etkb.policy import Choice, DeciderBase, View

CENTRES = [RCSS.centre(h) for h in RCSS.grid.homes]


class _Fixed(DeciderBase):
    """An inner decider that answers the same choice and counts its calls."""

    name = "kb"
    avoids_occupied = True

    def __init__(self, choice: Choice) -> None:
        self.choice = choice
        self.calls = 0

    def choose(self, view: View) -> Choice:
        self.calls += 1
        return self.choice


def _view(robot: int, ball: int, *, me=(20.0, -5.0), at=(21.0, -5.0), has_ball=True,
          occupied=(), obstacles=(), keeper=(51.5, -6.51)) -> View:
    rivals = tuple(obstacles)
    return View(robot, ball, tuple(occupied), me, at, has_ball, rivals, rivals, keeper)


def _decider(levers, choice, **kw) -> tuple[NavigationDecider, _Fixed]:
    inner = _Fixed(choice)
    nav = Navigation(frozenset(levers), **kw)
    return NavigationDecider(inner, RCSS, nav, ShotModel(RCSS, Physics(), samples=200)), inner


# -- the continuous world carries out what was chosen: the sticky reading ------------


def test_the_reading_of_a_carrier_in_the_balls_home_no_longer_flips_seed_174():
    # Seed 174 of docs/match.md: the carrier in home 10 with no previous ball home is
    # read in 14, one step east in 11, and each reading's rule sends the ball back.
    first = read_robot_home(RCSS.grid, CENTRES, 10, x=19.0, y=-5.2, carrier=True,
                            ball_from=None)
    later = read_robot_home(RCSS.grid, CENTRES, 10, x=19.5, y=-4.8, carrier=True,
                            ball_from=None)
    assert (first, later) == (14, 11)
    s = StickyReading()
    assert s.read(RCSS.grid, CENTRES, 10, x=19.0, y=-5.2, carrier=True, ball_from=None) == 14
    assert s.read(RCSS.grid, CENTRES, 10, x=19.5, y=-4.8, carrier=True, ball_from=None) == 14
    # A new ball home or a change of possession reads afresh.
    assert s.read(RCSS.grid, CENTRES, 10, x=19.5, y=-4.8, carrier=False, ball_from=None) == 11
    s.reset()
    assert s.read(RCSS.grid, CENTRES, 10, x=19.5, y=-4.8, carrier=True, ball_from=None) == 11


def test_the_sticky_reading_is_the_reading_lever_of_the_match():
    config = MatchConfig(ticks=200, rivals=SCENARIOS["zones"],
                         navigation=Navigation(frozenset({"reading"})))
    a = play_match(174, decider="kb", config=config, record=False).result
    b = play_match(174, decider="kb", config=MatchConfig(ticks=200, rivals=SCENARIOS["zones"]),
                   record=False).result
    # Played alone, seed 174's attack timed out creeping between two readings; with the
    # reading kept it ends.
    assert b.endings["timeout"] >= 1
    assert a.endings["timeout"] < b.endings["timeout"]


# -- geometric occupancy ----------------------------------------------------------------


def test_a_rival_near_a_homes_centre_or_the_line_to_it_blocks_it():
    start = (19.6875, -8.5)  # the centre of home 10
    # A rival in home 7, a metre from the centre of 6: by cells 6 is free, by position not.
    near_six = (CENTRES[5][0], CENTRES[5][1] + 1.0)
    assert RCSS.home_of(*near_six) == 6
    beside = (CENTRES[5][0], 0.5)  # in 7, 0.5 m across the border with 6
    assert RCSS.home_of(*beside) == 7
    got = geometric_blocked(CENTRES, [6, 9, 11, 14], start, [beside], centre_radius=9.0,
                            path_radius=2.0)
    assert got == {6}
    # On the line from 10 to 11 (x = 19.7), halfway, well away from either centre.
    got = geometric_blocked(CENTRES, [6, 9, 11, 14], start, [(19.7, 0.0)], centre_radius=4.0,
                            path_radius=2.0)
    assert got == {11}
    # A rival right next to the start blocks nothing: that is the contested ball.
    assert geometric_blocked(CENTRES, [6, 9, 11, 14], start, [(20.5, -8.0)],
                             centre_radius=4.0, path_radius=2.0) == frozenset()


def test_the_geometry_lever_hands_the_engine_the_homes_blocked_by_position():
    choice = Choice("dribble", robot_to=10, ball_to=6, rule="r")
    d, inner = _decider({"geometry"}, choice, centre_radius=4.0, path_radius=2.0)
    seen: list[View] = []
    inner.choose = lambda v: (seen.append(v), choice)[1]  # type: ignore[method-assign]
    v = _view(14, 10, me=(6.0, -8.5), at=(19.0, -8.5), obstacles=[(19.7, 0.0)])
    d.choose(v)
    assert 11 in seen[0].occupied and 11 not in v.occupied


# -- the contested ball -----------------------------------------------------------------


def test_a_rival_beside_the_ball_makes_it_contested_and_a_lower_chance_worth_a_shot():
    assert contested((30.0, 0.0), [(31.0, 1.0)], 3.0)
    assert not contested((30.0, 0.0), [(35.0, 0.0)], 3.0)
    dribble = Choice("dribble", robot_to=6, ball_to=2, rule="r")
    model = ShotModel(RCSS, Physics(), samples=200)
    # A place whose chance lies between the two thresholds.
    place = next((x, y) for x in range(26, 40) for y in range(-16, 17, 2)
                 if 0.35 <= model.chance(x, y) < 0.65)
    common = dict(shot_chance=0.65, contest_chance=0.35, contest_radius=3.0)
    away = [(place[0] - 2.0, place[1] + 2.0)]  # beside the ball, not on the shot's line
    d, _ = _decider({"shoot", "contested"}, dribble, **common)
    assert d.choose(_view(10, 6, at=place, obstacles=away)).kind == "shoot"
    d, _ = _decider({"shoot"}, dribble, **common)
    assert d.choose(_view(10, 6, at=place, obstacles=away)).kind == "dribble"


# -- shooting -------------------------------------------------------------------------------


def test_the_shot_model_is_the_matchs_physics_close_and_open_beats_far_and_straight_on():
    m = ShotModel(RCSS, Physics(), samples=300)
    assert m.chance(42.0, 8.0) > 0.5          # 12 m out, off the keeper's line
    assert m.chance(22.0, 8.0) < 0.2          # 30 m out: the shot rolls out of pace
    assert m.chance(0.0, 0.0) == 0.0          # beyond a shot's roll
    assert m.chance(42.0, 8.0) == m.chance(42.3, 7.8)  # one 2 m cell, one estimate


def test_the_carrier_shoots_on_a_clear_line_within_range_and_not_through_a_rival():
    dribble = Choice("dribble", robot_to=6, ball_to=2, rule="r")
    d, inner = _decider({"shoot"}, dribble)
    shot = d.choose(_view(6, 3, at=(42.0, 8.0)))
    assert shot.kind == "shoot" and shot.rule == "navigation: shoot" and inner.calls == 0
    # The aim is inside the far post from the keeper (y = -6.01 with the keeper at +6.51):
    aim = (52.5, -6.01)
    assert line_clear((42.0, 8.0), aim, [(47.0, 1.0)], 1.5) is False
    d, inner = _decider({"shoot"}, dribble)
    v = _view(6, 3, at=(42.0, 8.0), obstacles=[(47.0, 1.0)], keeper=(51.5, 6.51))
    assert d.choose(v).kind == "dribble" and inner.calls == 1
    # Far out there is no shot, clear or not.
    d, _ = _decider({"shoot"}, dribble)
    assert d.choose(_view(10, 6, at=(20.0, 0.0))).kind == "dribble"
    # Off the ball there is none either.
    assert d.choose(_view(6, 3, at=(42.0, 8.0), has_ball=False)).kind == "dribble"


# -- commitment ----------------------------------------------------------------------------


def test_a_dribble_is_kept_until_the_ball_is_in_its_home_or_the_home_fills():
    # Match 42 of docs/match.md: robot 8 ball 7 dribbles to 12 across the corner of 8;
    # the ball clipping 8 reads robot 7 ball 8, whose rule sends the ball back.
    to12 = Choice("dribble", robot_to=7, ball_to=12, rule="r", kb="hit")
    d, inner = _decider({"commit"}, to12)
    assert d.choose(_view(8, 7, me=(27.2, 16.0), at=(26.8, 16.5))) is to12
    kept = d.choose(_view(7, 8, me=(26.6, 16.9), at=(26.3, 17.1)))
    assert (kept.kind, kept.ball_to, kept.kb) == ("dribble", 12, "") and inner.calls == 1
    # carried out: the ball is in 12, the next tick asks again
    d.choose(_view(8, 12, me=(26.0, 17.5), at=(25.9, 18.0)))
    assert inner.calls == 2
    # no longer valid: its target home fills
    d, inner = _decider({"commit"}, to12)
    d.choose(_view(8, 7))
    d.choose(_view(8, 7, occupied=(12,)))
    assert inner.calls == 2
    # or possession changes
    d, inner = _decider({"commit"}, to12)
    d.choose(_view(8, 7))
    d.choose(_view(8, 7, has_ball=False))
    assert inner.calls == 2


def test_a_kept_decision_is_taken_again_after_commit_ticks():
    walk = Choice("move", robot_to=6, rule="r")
    d, inner = _decider({"commit"}, walk, commit_ticks=3)
    for _ in range(7):
        d.choose(_view(11, 1, me=(20.0, 5.0), at=(45.0, -25.0), has_ball=False))
    assert inner.calls == 3  # asked at ticks 1, 4 and 7


# -- the evasive carry ----------------------------------------------------------------------


def test_the_evasive_carry_keeps_a_chaser_out_of_reach_where_the_straight_carry_does_not():
    ball, goal, chaser = (20.0, 0.0), (52.5, 0.0), (27.0, 0.5)
    point = evasive_point(ball, goal, [chaser], speed=0.75, rival_speed=0.6, safe=2.0,
                          horizon=10, length=52.5, half_width=34.0)

    def closest(target):
        a = math.atan2(target[1] - ball[1], target[0] - ball[0])
        bx, by = ball
        rx, ry = chaser
        best = math.inf
        for _ in range(10):
            d = math.hypot(bx - rx, by - ry)
            rx, ry = rx + 0.6 * (bx - rx) / d, ry + 0.6 * (by - ry) / d
            bx, by = bx + 0.75 * math.cos(a), by + 0.75 * math.sin(a)
            best = min(best, math.hypot(bx - rx, by - ry))
        return best

    assert closest(goal) < 1.2 < 2.0 <= closest(point)


def _evasive_played_out(ball, target, rivals, *, speed, rival_speed, safe, horizon, length,
                        half_width, reach=5.0):
    """evasive_point's rule played out whole: every heading, every tick, every rival."""
    base = math.atan2(target[1] - ball[1], target[0] - ball[0])
    best = None
    for turn in EVASION_TURNS:
        a = base + turn
        ux, uy = math.cos(a), math.sin(a)
        bx, by = ball
        rs = [list(r) for r in rivals]
        closest, inside = math.inf, True
        for _ in range(horizon):
            for r in rs:
                dx, dy = bx - r[0], by - r[1]
                d = math.hypot(dx, dy)
                step = min(rival_speed, d)
                if d > 1e-9:
                    r[0] += step * dx / d
                    r[1] += step * dy / d
            bx, by = bx + speed * ux, by + speed * uy
            if bx < 1.0 or abs(by) > half_width - 1.0 or bx > length:
                inside = False
                break
            for r in rs:
                closest = min(closest, math.hypot(bx - r[0], by - r[1]))
        if not inside:
            continue
        if closest >= safe:
            return (ball[0] + reach * ux, ball[1] + reach * uy)
        if best is None or closest > best[0]:
            best = (closest, a)
    a = base if best is None else best[1]
    return (ball[0] + reach * math.cos(a), ball[1] + reach * math.sin(a))


_xy = st.tuples(st.floats(0.0, 52.5), st.floats(-34.0, 34.0))


@given(_xy, _xy, st.lists(st.tuples(st.floats(-8.0, 8.0), st.floats(-8.0, 8.0)), max_size=4),
       st.sampled_from([0.5, 0.75]), st.sampled_from([0.4, 0.6, 0.9]),
       st.sampled_from([1.0, 2.0, 4.0]), st.integers(0, 16))
def test_the_evasive_carry_is_its_rule_played_out_whole(ball, target, offsets, speed, rival,
                                                        safe, horizon):
    # the cut-short search (a heading stops once it is no better than the fallback) picks
    # the very point of the whole one
    rivals = [(ball[0] + dx, ball[1] + dy) for dx, dy in offsets]
    kw = dict(speed=speed, rival_speed=rival, safe=safe, horizon=horizon, length=52.5,
              half_width=34.0)
    assert evasive_point(ball, target, rivals, **kw) == _evasive_played_out(
        ball, target, rivals, **kw)


def test_the_evade_lever_turns_a_dribble_and_keeps_its_target_home():
    to2 = Choice("dribble", robot_to=10, ball_to=6, rule="r")
    d, _ = _decider({"evade"}, to2)
    c = d.choose(_view(10, 6, at=(30.0, -8.0), obstacles=[(34.0, -8.0)]))
    assert c.kind == "dribble" and c.ball_to == 6 and c.point is not None
    assert d.choose(_view(10, 6, at=(30.0, -8.0))).point is None  # no rival near


# -- modes ------------------------------------------------------------------------------------


def test_the_named_modes_and_bad_levers():
    assert MODES["paper"] == frozenset() and MODES["navigation"] <= set(LEVERS)
    assert navigation_mode("paper") == Navigation()
    assert navigation_mode("paper", ("shoot",)).levers == {"shoot"}
    assert navigation_mode("navigation").mode == "navigation"
    with pytest.raises(ValueError, match="levers must be among"):
        Navigation(frozenset({"teleport"}))
    with pytest.raises(ValueError, match="mode must be one of"):
        navigation_mode("fast")
    with pytest.raises(ValueError, match="shot_chance must be a probability"):
        Navigation(shot_chance=1.5)
    with pytest.raises(ValueError, match="commit_ticks must be a whole number"):
        Navigation(commit_ticks=0)
    with pytest.raises(ValueError, match="navigation must be a Navigation"):
        MatchConfig(navigation="navigation")  # type: ignore[arg-type]


def test_the_paper_mode_plays_the_match_of_docs_match_md_number_for_number():
    config = MatchConfig(ticks=300, rivals=SCENARIOS["zones"])
    run = play_match(0, decider="kb", config=config)
    r = run.result
    assert (r.goals, r.attacks, r.hits, r.misses, run.kb_rules_before, run.kb_rules_after) \
        == (2, 5, 299, 1, 211, 212)
    assert "navigation" not in run.log["header"]["config"]


def test_the_navigation_mode_beats_the_straight_line_against_the_press_on_named_seeds():
    nav = MatchConfig(ticks=200, rivals=SCENARIOS["press"], navigation=navigation_mode(
        "navigation"))
    goals = attacks = s_goals = s_attacks = 0
    for seed in range(20):
        k = play_match(seed, decider="kb", config=nav, record=False).result
        s = play_match(seed, decider="straight", config=nav, record=False).result
        goals, attacks = goals + k.goals, attacks + k.attacks
        s_goals, s_attacks = s_goals + s.goals, s_attacks + s.attacks
        assert k.collisions == 0
    assert goals / attacks > 1.1 * s_goals / s_attacks


# -- the contested ball as a fact of the rules (the contested-rules lever) ------------------


class _Source:
    """A decide() source that records whether it was told the ball is contested."""

    def __init__(self) -> None:
        from etkb.engine.core import Engine
        from etkb.lang.parser import parse_rule_file

        self.engine = Engine.from_rule_file(parse_rule_file(
            "rule: robot 6 ball 7 -> 3-2-4-8-12-11-10-6\n"
            "rule: robot 6 ball 7 contested occupied 3 -> 11-10-12-8-4-2-6\n"))
        self.told: list[bool] = []

    def decide(self, robot, ball, occupied=(), *, contested=False):
        self.told.append(contested)
        return self.engine.decide(robot, ball, occupied, contested=contested)


def test_the_contested_rules_lever_tells_the_engine_and_its_contested_rule_decides():
    from etkb.match.deciders import EngineDecider

    source = _Source()
    nav = Navigation(frozenset({"contested-rules"}))
    decider = NavigationDecider(EngineDecider(source), RCSS, nav, ShotModel(RCSS, Physics()))
    rival_near = _view(6, 7, occupied=(3,), obstacles=[(22.0, -5.0)])
    assert decider.choose(rival_near).ball_to == 11 and source.told[-1] is True
    rival_far = _view(6, 7, occupied=(3,), obstacles=[(35.0, 10.0)])
    assert decider.choose(rival_far).ball_to == 2 and source.told[-1] is False
    # Without the lever the ball is never contested for the rules.
    plain = NavigationDecider(EngineDecider(source), RCSS, Navigation(frozenset({"shoot"})),
                              ShotModel(RCSS, Physics()))
    plain.choose(rival_near)
    assert source.told[-1] is False


def test_the_lever_adds_the_situation_rules_to_the_knowledge_base():
    levers = frozenset({"contested-rules"})
    with_rules = play_match(3, config=MatchConfig(ticks=40, navigation=Navigation(levers)),
                            record=False)
    without = play_match(3, config=MatchConfig(ticks=40), record=False)
    assert without.kb_rules_before == 211
    assert with_rules.kb_rules_before > 211


# -- the robot on the ball's home (the on-ball lever) ---------------------------------------


def _on_ball_decider(levers, *, on_ball_rules=True) -> NavigationDecider:
    from etkb.match.deciders import EngineDecider
    from etkb.match.play import match_engine

    engine = match_engine(RCSS.grid, situations=frozenset({"on-ball"}) if on_ball_rules
                          else False)
    return NavigationDecider(EngineDecider(engine), RCSS, Navigation(frozenset(levers)),
                             ShotModel(RCSS, Physics(), samples=50))


def _takes_the_ball_on_6() -> View:
    # The robot has just taken the ball on its home 6 (no home it brought it from),
    # nearer 7's centre than any other neighbour's: read beside the ball, it is in 7.
    # A rival stands in 2.
    (x6, y6), (x7, y7) = CENTRES[5], CENTRES[6]
    x, y = x6 + 0.4 * (x7 - x6), y6 + 0.4 * (y7 - y6)
    assert cell_of(RCSS, x, y) == 6 and not carried_in(RCSS.grid, 6, carrier=True,
                                                         ball_from=None)
    assert read_robot_home(RCSS.grid, CENTRES, 6, x=x, y=y, carrier=True, ball_from=None) == 7
    return View(7, 6, (2,), (x, y), (x + 0.7, y), True, ((CENTRES[1]),), ((CENTRES[1]),),
                (51.5, -6.51), on_ball=(2,))


def test_the_carrier_that_brought_the_ball_from_a_neighbour_is_not_read_on_it():
    # Carried from 7 into 6, the carrier is where the dribble left it, in 7.
    assert carried_in(RCSS.grid, 6, carrier=True, ball_from=7)
    assert not carried_in(RCSS.grid, 6, carrier=False, ball_from=7)  # not the carrier
    assert not carried_in(RCSS.grid, 6, carrier=True, ball_from=16)  # not a neighbour


def test_on_the_balls_home_the_rule_of_the_robot_on_it_decides():
    view = _takes_the_ball_on_6()
    d = _on_ball_decider({"on-ball"})
    on = d.choose(view)
    # robot 6 ball 6 -> [2-3]-...: 2 is occupied, the ball goes into goal home 3.
    assert (on.kind, on.ball_to, on.robot_to) == ("dribble", 3, 6)
    assert on.decision.on_ball and on.decision.rule.condition.on_ball
    assert d.on_ball == 1
    # Read beside the ball (no lever), robot 7 ball 6 with 2 occupied dribbles to 5.
    beside = _on_ball_decider({"commit"}).choose(view)
    assert (beside.kind, beside.ball_to, beside.robot_to) == ("dribble", 5, 6)
    assert not beside.decision.on_ball


def test_without_a_rule_of_the_robot_on_the_balls_home_the_reading_falls_back_beside_it():
    view = _takes_the_ball_on_6()
    d = _on_ball_decider({"on-ball"}, on_ball_rules=False)
    choice = d.choose(view)
    assert (choice.kind, choice.ball_to) == ("dribble", 5) and d.on_ball == 0
    # Every move of the rule blocked: the reading beside the ball decides too.
    boxed = replace(view, on_ball=tuple(sorted(RCSS.grid.neighbours(6))))
    d = _on_ball_decider({"on-ball"})
    assert d.choose(boxed).ball_to == 5 and d.on_ball == 0
    # Not on the ball's home (the match sets no on_ball): the plain reading.
    assert d.choose(replace(view, on_ball=None)).ball_to == 5 and d.on_ball == 0


def test_the_match_reads_a_robot_on_the_balls_home_as_on_it_with_every_other_home_occupied():
    from etkb.match.deciders import EngineDecider
    from etkb.match.play import match_engine
    from etkb.match.sim import Match

    class Recording(DeciderBase):
        name, avoids_occupied = "kb", True

        def __init__(self) -> None:
            self.inner = EngineDecider(match_engine(RCSS.grid, situations=frozenset(
                {"on-ball"})))
            self.views: list[View] = []

        def choose(self, view: View) -> Choice:
            self.views.append(view)
            return self.inner.choose(view)

    config = MatchConfig(ticks=200, rivals=SCENARIOS["press"],
                         navigation=Navigation(frozenset({"on-ball"})))
    rec = Recording()
    nav = NavigationDecider(rec, RCSS, config.navigation, ShotModel(RCSS, Physics(), samples=50))
    Match([nav], seed=3, config=config, record=False).play()
    on = [v for v in rec.views if v.robot == v.ball]
    assert 0 < nav.on_ball <= len(on)
    for v in on:  # the carrier that has just taken the ball, on its home
        assert v.has_ball and cell_of(RCSS, *v.position) == v.ball and v.ball not in v.occupied
    # The beside readings of those ticks were asked of no one: every other view is plain.
    assert all(v.on_ball is None for v in rec.views)


def test_the_on_ball_lever_adds_the_rules_of_the_robot_on_the_balls_home_only():
    from etkb.field import Field
    from etkb.match.play import situation_rules_for

    rf = situation_rules_for(Field(4, 4), kinds=frozenset({"on-ball"}))
    assert len(rf.rules) == 16 and all(r.condition.on_ball for r in rf.rules)
    assert len(situation_rules_for(Field(4, 4)).rules) > 16
    with pytest.raises(ValueError, match="situations must be kinds among"):
        situation_rules_for(Field(4, 4), kinds=frozenset({"offside"}))
    run = play_match(3, config=MatchConfig(ticks=40, navigation=Navigation(
        frozenset({"on-ball"}))), record=False)
    assert run.kb_rules_before == 211 + 16
    assert MatchConfig(navigation=Navigation(frozenset({"contested-rules"}))).situations \
        == {"contested", "on-ball"}


def test_the_move_of_a_rule_of_the_robot_on_the_balls_home_goes_on_the_attacks_history(tmp_path):
    from etkb.decide.learning import AttackHistory, LearningDecider
    from etkb.match.play import open_match_kb

    kb = open_match_kb(tmp_path / "kb.sqlite", situations=frozenset({"on-ball"}))
    try:
        decider, history = LearningDecider(kb), AttackHistory()
        beside = decider.decide(7, 6, (2,), history=history)  # dribbles to 5
        assert (beside.robot_to, beside.ball_to) == (6, 5)
        on = decider.decide(6, 6, (2,), history=history)  # on the ball: into goal home 3
        assert on.on_ball and (on.robot_to, on.ball_to) == (6, 3)
        decider.decide(6, 3, (2,), history=history)
        # Where the rule of the robot on the ball's home led: the chain goes on.
        assert history.chain == ((7, 6), (6, 3))
        assert (decider.hits, decider.misses, decider.learned) == (2, 0, 0)
    finally:
        kb.close()


def test_the_free_run_carries_straight_where_no_obstacles_home_is_on_the_way():
    rule = Choice("dribble", robot_to=10, ball_to=7, rule="rule")
    d, inner = _decider({"free-run"}, rule)
    free = _view(10, 14, me=(20.0, -5.0), at=(21.0, -5.0))
    run = d.choose(free)
    assert (run.kind, run.rule, inner.calls) == ("dribble", "navigation: free run", 0)
    assert run.point is not None and run.point[0] == RCSS.length
    # a zone defender in a home on the straight way: the rules decide, home by home
    blocked = _view(10, 14, me=(20.0, -5.0), at=(21.0, -5.0), obstacles=[RCSS.centre(
        RCSS.home_of(36.0, -5.0))])
    assert d.choose(blocked) is rule and inner.calls == 1
    # off the ball it runs at the ball the same way
    off = d.choose(_view(10, 14, me=(10.0, 0.0), at=(21.0, -5.0), has_ball=False))
    assert (off.kind, off.point) == ("chase", (21.0, -5.0))

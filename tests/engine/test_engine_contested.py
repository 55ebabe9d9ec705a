"""The contested ball and the robot on the ball's home in the engine.

A contested rule holds only when the caller says the ball is contested, and then it
beats every rule without the word; the robot on the ball's home reads its trace as
a dribble from its own home. Both checked against a brute-force reference of the
documented reading (docs/language.md), scalar and batch, and through ``extended``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.engine.core import Engine, EngineRule, occupied_mask
from etkb.field import Field
from etkb.lang.parser import parse_rule_file
from etkb.lang.syntax import Condition, Goal, Home, Joint, Rule, Tie, Trace

F = Field(3, 3, (2,))


def engine(text: str, field: Field | None = None) -> Engine:
    return Engine.from_rule_file(parse_rule_file(text), field)


RULES = """\
rule: robot 14 ball 7 -> 10-9-11-13-15
rule: robot 14 ball 7 contested -> 9-10-11-13-15
rule: robot 14 ball 7 occupied 10 -> 11-9-13-15
rule: robot 14 ball 7 occupied 10 11 -> 13-9-15
rule: robot 7 ball 7 -> [2-3]-([4-6-8]-[10-11-12])
rule: robot 3 ball 3 -> Goal
"""


def test_a_contested_rule_holds_only_when_the_ball_is_contested():
    e = engine(RULES)
    assert e.decide(14, 7).robot_to == 10
    assert e.decide(14, 7, contested=True).robot_to == 9
    d = e.decide(14, 7, contested=True)
    assert d.contested and "contested" in d.explanation
    assert not e.decide(14, 7).contested


def test_a_contested_rule_beats_rules_with_more_occupancy_facts():
    e = engine(RULES)
    assert e.decide(14, 7, [10, 11]).robot_to == 13
    assert e.decide(14, 7, [10, 11], contested=True).robot_to == 9
    # ... and its own trace is read right to left past occupied homes, as any trace.
    assert e.decide(14, 7, [9, 10], contested=True).robot_to == 11


def test_a_condition_with_only_a_contested_rule_has_no_rule_when_uncontested():
    e = engine("rule: robot 14 ball 7 contested -> 9-10\n")
    assert e.decide(14, 7).rule is None and not e.decide(14, 7).legal
    assert e.decide(14, 7, contested=True).robot_to == 9
    assert not e.covers(14, 7)
    assert [r.rule.condition.contested for r in e.rules_for(14, 7, contested=True)] == [True]


def test_the_robot_on_the_balls_home_dribbles_from_its_home_and_stays():
    e = engine(RULES)
    d = e.decide(7, 7)
    assert (d.legal, d.move, d.robot_to, d.ball_to, d.scores) == (True, "dribble", 7, 3, True)
    assert "stands on the ball's home" in d.explanation
    assert e.decide(7, 7, [3]).ball_to == 2
    assert e.decide(7, 7, [2, 3]).ball_to == 8  # right to left inside the tie
    g = e.decide(3, 3)
    assert (g.goal, g.scores, g.move) == (True, True, "goal")


def test_the_robot_on_the_balls_home_without_a_rule_is_still_a_fact():
    d = engine(RULES).decide(8, 8)
    assert d.on_ball and not d.legal and d.rule is None
    assert "stands on the ball's home" in d.explanation


def test_a_joint_has_nothing_to_swap_on_the_balls_home():
    d = engine("rule: robot 7 ball 7 -> 7<>7-3\n").decide(7, 7)
    assert (d.ball_to, d.tier) == (3, 1)


def test_contested_must_be_a_bool():
    with pytest.raises(ValueError, match="contested must be a bool"):
        engine(RULES).decide(14, 7, contested="yes")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="contested must be a bool"):
        engine(RULES).decide_batch(np.array([14]), np.array([7]), 0, np.array([1]))


def test_the_batch_api_reads_the_contested_ball_per_query():
    e = engine(RULES)
    b = e.decide_batch(np.array([14, 14, 14, 7]), np.array([7, 7, 7, 7]),
                       np.array([0, 0, occupied_mask([10, 11]), 0]),
                       np.array([False, True, True, False]))
    assert b.robot_to.tolist() == [10, 9, 9, 7] and b.ball_to.tolist() == [-1, -1, -1, 3]
    one = e.decide_batch(np.array([14, 14]), np.array([7, 7]), 0, True)
    assert one.robot_to.tolist() == [9, 9]


# -- against a brute-force reference -------------------------------------------------------


def reference(rules: list[Rule], f: Field, robot: int, ball: int, occupied: set[int],
              contested: bool) -> tuple[int, int | None] | None:
    """The documented reading, written out: (robot_to, ball_to) or None (no move)."""
    occ = occupied - {robot, ball}
    holding = []
    for rule in rules:
        c = rule.condition
        if c.robot != robot or ball not in c.balls:
            continue
        if robot == ball and len(set(c.balls)) > 1:
            continue
        if not set(c.occupied) <= occ or set(c.free) & occ or c.contested and not contested:
            continue
        holding.append(rule)
    if not holding:
        return None
    top = max(r.condition.precedence for r in holding)
    rule = next(r for r in holding if r.condition.precedence == top)
    beside = robot == ball or f.adjacent(robot, ball)
    if rule.trace.is_goal:
        return (robot, ball) if beside and ball in f.goals else None
    for tier in rule.trace.ranked():
        for step in reversed(tier):
            if isinstance(step, Joint):
                if robot != ball and beside and step.homes == {robot, ball}:
                    return (ball, robot)
                continue
            h = step.number
            if not f.contains(h) or h == ball:
                continue
            if beside:
                if h == robot:
                    return (ball, robot)
                if f.adjacent(ball, h) and h not in occ:
                    return (ball, h)
            elif h != robot and f.adjacent(robot, h) and h not in occ:
                return (h, None)
    return None


homes = st.integers(1, F.size)


@st.composite
def rules(draw: st.DrawFn) -> Rule:
    # A few conditions, so that rules meet: contested against occupancy, merged rows ...
    few = st.sampled_from([1, 2, 5, 9])
    robot = draw(few)
    ball = draw(st.one_of(st.just(robot), few))
    balls = (ball,) if draw(st.booleans()) else (ball, draw(few))
    occupied = tuple(draw(st.lists(homes, max_size=2, unique=True)))
    free = tuple(draw(st.lists(homes, max_size=2, unique=True)))
    step = st.one_of(homes.map(Home), st.tuples(homes, homes).map(lambda p: Joint(*p)))
    item = st.one_of(step, st.lists(step, min_size=2, max_size=3).map(
        lambda s: Tie(tuple(s))))
    trace = draw(st.one_of(st.just(Trace((Goal(),))),
                           st.lists(item, min_size=1, max_size=4).map(
                               lambda i: Trace(tuple(i)))))
    return Rule(Condition(robot, balls, occupied, free, contested=draw(st.booleans())), trace)


@settings(max_examples=150, deadline=None)
@given(st.lists(rules(), min_size=1, max_size=14), st.integers(0, 6), st.data())
def test_the_engine_decides_as_the_reference(rs, cut, data):
    # Half the queries ask a condition some rule names, half anything.
    named = [(r.condition.robot, b) for r in rs for b in r.condition.balls]
    pair = st.one_of(st.sampled_from(named), st.tuples(homes, homes))
    queries = data.draw(st.lists(st.tuples(pair, st.sets(homes, max_size=4), st.booleans())
                                 .map(lambda q: (*q[0], q[1], q[2])), min_size=1, max_size=12))
    # Built whole, and in two steps through extended: the same decisions.
    whole = Engine([EngineRule(r) for r in rs], F)
    cut = min(cut, len(rs))
    grown = Engine([EngineRule(r) for r in rs[:cut]], F).extended(
        EngineRule(r) for r in rs[cut:])
    robots = np.array([q[0] for q in queries])
    balls = np.array([q[1] for q in queries])
    masks = np.array([occupied_mask(q[2]) for q in queries])
    flags = np.array([q[3] for q in queries])
    for e in (whole, grown):
        batch = e.decide_batch(robots, balls, masks, flags)
        for i, (robot, ball, occ, contested) in enumerate(queries):
            want = reference(rs, F, robot, ball, occ, contested)
            d = e.decide(robot, ball, sorted(occ), contested=contested)
            got = (d.robot_to, d.ball_to) if d.legal else None
            assert got == want, (robot, ball, occ, contested)
            b_got = ((int(batch.robot_to[i]), None if batch.ball_to[i] < 0
                      else int(batch.ball_to[i])) if batch.legal[i] else None)
            assert b_got == want
            assert e.outcome(int(batch.outcome[i]), robot, ball) is d

"""The inference engine: tiers, right-to-left ties, specificity, occupancy, bad input."""

import numpy as np
import pytest

from etkb.engine.core import Engine, destination_tiers, occupied_mask
from etkb.field import Field
from etkb.lang.paper import paper_rules_path
from etkb.lang.parser import parse_rule, parse_rule_file


def engine(text: str, field: Field | None = None) -> Engine:
    return Engine.from_rule_file(parse_rule_file(text), field)


@pytest.fixture(scope="module")
def paper() -> Engine:
    return Engine.from_rule_file(paper_rules_path())


# -- the paper's own examples (Section 4, second stage) ---------------------------------


def test_row_3_takes_2_when_both_tied_homes_are_empty(paper):
    d = paper.decide(1, 12)
    assert (d.legal, d.robot_to, d.ball_to, d.rule_id, d.tier) == (True, 2, None, 3, 0)


def test_row_3_takes_6_when_2_is_occupied(paper):
    d = paper.decide(1, 12, occupied=[2])
    assert (d.robot_to, d.tier, d.skipped) == (6, 0, (2,))


def test_row_3_takes_2_when_6_is_occupied(paper):
    assert paper.decide(1, 12, occupied=[6]).robot_to == 2


def test_row_3_falls_to_5_when_6_and_2_are_occupied(paper):
    d = paper.decide(1, 12, occupied=[6, 2])
    assert (d.robot_to, d.tier, d.skipped) == (5, 1, (2, 6))


def test_row_3_has_no_legal_move_when_every_neighbour_is_occupied(paper):
    d = paper.decide(1, 12, occupied=[2, 5, 6])
    assert not d.legal and d.robot_to is None and d.rule_id == 3
    assert "every home of the trace is occupied" in d.explanation


def test_row_19_sends_the_ball_to_the_goal_and_the_robot_to_the_balls_home(paper):
    d = paper.decide(2, 6)
    assert (d.move, d.ball_to, d.robot_to, d.scores, d.rule_id) == ("joint", 2, 6, True, 19)


def test_row_19_joint_cannot_be_blocked_by_occupying_its_tail(paper):
    # The joint's homes are the robot's and the ball's own, so no obstacle can take them.
    d = paper.decide(2, 6, occupied=[3, 7, 11, 10, 5, 9])
    assert (d.move, d.ball_to, d.robot_to, d.skipped) == ("joint", 2, 6, ())


def test_row_19_tail_is_ranked_3_7_11_10_5_9_after_the_joint():
    rule = parse_rule("row 19: robot 2 ball 6 -> 2<>6-(3-7-11-10-5-9) count 1")
    tiers = destination_tiers(Field(), rule, 2, 6)
    assert [t[0].ball_to for t in tiers] == [2, 3, 7, 11, 10, 5, 9]
    assert all(t[0].robot_to == 6 for t in tiers)


def test_the_tail_of_a_descending_block_is_taken_in_order_when_the_head_is_blocked():
    e = engine("rule: robot 2 ball 6 -> (3-7-11-10-5-9)\n")
    assert [e.decide(2, 6, occ).ball_to for occ in ((), [3], [3, 7], [3, 7, 11, 10, 5])] \
        == [3, 7, 11, 9]


# -- ties ---------------------------------------------------------------------------------


@pytest.mark.parametrize("occupied,expected", [
    ((), 9), ((9,), 7), ((9, 7), 5), ((9, 7, 5), 10), ((5,), 9), ((7,), 9),
])
def test_a_tie_is_scanned_right_to_left_for_the_first_empty_home(occupied, expected):
    e = engine("rule: robot 6 ball 16 -> [5-7-9]-10\n")
    assert e.decide(6, 16, occupied).robot_to == expected


def test_the_explanation_says_how_the_tie_was_broken(paper):
    text = paper.decide(1, 12, occupied=[2]).explanation
    assert "row 3" in text and "skipped as occupied: 2" in text
    assert "scanning right to left (2 then 6), 6 is the first empty home" in text


def test_a_tie_after_a_tier_of_one_is_reached_only_when_that_home_is_occupied():
    e = engine("rule: robot 2 ball 12 -> 7-[3-6]-[5-1]\n")
    assert [e.decide(2, 12, occ).robot_to for occ in ((), [7], [7, 6], [7, 6, 3])] \
        == [7, 6, 3, 1]


# -- dribbling and joints ----------------------------------------------------------------


def test_next_to_the_ball_a_tier_home_is_where_the_ball_goes():
    e = engine("row 58: robot 5 ball 1 -> 2-6-5<>1 count 1\n")
    first, second, joint = (e.decide(5, 1, occ) for occ in ((), [2], [2, 6]))
    assert (first.move, first.ball_to, first.robot_to) == ("dribble", 2, 1)
    assert (second.ball_to, second.robot_to, second.skipped) == (6, 1, (2,))
    assert (joint.move, joint.ball_to, joint.robot_to) == ("joint", 5, 1)


def test_goal_trace_scores_in_place(paper):
    d = paper.decide(1, 2)
    assert d.goal and d.scores and d.legal and d.robot_to == 1 and d.ball_to == 2


def test_steps_the_field_cannot_mean_are_never_chosen():
    # 14 is not a neighbour of the ball's home 6: dribbling there would be a jump.
    e = engine("rule: robot 10 ball 6 -> 14-2\n")
    assert e.decide(10, 6).ball_to == 2
    assert not e.decide(10, 6, occupied=[2]).legal


# -- specificity ----------------------------------------------------------------------


SPECIFIC = (
    "row 3: robot 1 ball 12 -> [6-2]-5 count 2x1=2\n"
    "rule: robot 1 ball 12 occupied 6 -> 5-2\n"
    "rule: robot 1 ball 12 occupied 6 free 5 -> 2\n"
)


def test_a_rule_with_an_occupancy_condition_beats_the_general_rule():
    e = engine(SPECIFIC)
    general, specific = e.decide(1, 12), e.decide(1, 12, occupied=[6, 5])
    assert general.rule.condition.specificity == 0 and general.robot_to == 2
    assert specific.rule.condition.occupied == (6,) and specific.robot_to == 2


def test_the_most_specific_matching_rule_decides():
    d = engine(SPECIFIC).decide(1, 12, occupied=[6])
    assert d.rule.condition.free == (5,) and d.robot_to == 2


def test_a_blocked_specific_rule_does_not_fall_back_to_the_general_rule():
    d = engine("row 3: robot 1 ball 12 -> [6-2]-5\nrule: robot 1 ball 12 occupied 6 -> 2\n") \
        .decide(1, 12, occupied=[6, 2])
    assert not d.legal and d.rule.condition.occupied == (6,)


def test_no_rule_is_a_decision_not_an_exception(paper):
    d = paper.decide(1, 16)
    assert not d.legal and d.rule is None and d.robot_to is None
    assert "no rule for robot 1 ball 16" in d.explanation


def test_the_paper_rules_answer_every_condition_of_tables_2_to_17(paper):
    f = paper.field
    rules = parse_rule_file(paper_rules_path().read_text(encoding="utf-8")).rules
    for rule in rules:
        for ball in rule.condition.balls:
            d = paper.decide(rule.condition.robot, ball)
            assert d.legal and d.rule is not None
            assert d.rule.condition.robot == rule.condition.robot and ball in d.rule.condition.balls
    uncovered = [(r, b) for r in f.homes for b in f.homes if r != b and not paper.covers(r, b)]
    assert len(uncovered) == 10


# -- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize("args,message", [
    ((0, 5), "robot must be a home 1..16 of the field, actual value: 0"),
    ((17, 5), "robot must be a home 1..16 of the field, actual value: 17"),
    ((1, 99), "ball must be a home 1..16 of the field, actual value: 99"),
    ((True, 5), "robot must be a home 1..16 of the field, actual value: True"),
    ((1.0, 5), "robot must be a home 1..16 of the field, actual value: 1.0"),
    ((1, 12, [0]), "occupied must be a home 1..16 of the field, actual value: 0"),
    ((1, 12, ["6"]), "occupied must be a home 1..16 of the field, actual value: '6'"),
])
def test_bad_input_is_a_value_error_naming_the_argument(paper, args, message):
    with pytest.raises(ValueError) as err:
        paper.decide(*args)
    assert str(err.value) == message


def test_the_robot_on_the_balls_home_is_a_fact_with_no_move(paper):
    d = paper.decide(3, 3, [7])
    assert d.on_ball and not d.legal and d.rule is None and d.move == "none"
    assert "stands on the ball's home 3" in d.explanation
    assert paper.decide(3, 3) is d
    assert not paper.decide(1, 12).on_ball


def test_an_obstacle_on_the_robots_or_the_balls_home_is_left_out(paper):
    for occ in ([1], [12], [1, 12]):
        assert paper.decide(1, 12, occ) is paper.decide(1, 12)
    assert paper.decide(1, 12, [2, 12]) is paper.decide(1, 12, [2])


def test_numpy_integers_are_accepted_as_homes(paper):
    assert paper.decide(np.int64(1), np.int32(12), [np.int16(2)]).robot_to == 6


# -- the batch API ------------------------------------------------------------------------


def test_batch_decisions_agree_with_single_decisions(paper):
    rng = np.random.default_rng(0)
    rows = []
    while len(rows) < 2000:
        r, b = rng.integers(1, 17, size=2)
        if r == b:
            continue
        occ = [int(h) for h in rng.choice(np.arange(1, 17), size=rng.integers(0, 6))
               if h not in (r, b)]
        rows.append((int(r), int(b), sorted(set(occ))))
    robots = np.array([r for r, _, _ in rows])
    balls = np.array([b for _, b, _ in rows])
    masks = np.array([occupied_mask(o) for _, _, o in rows], dtype=np.uint64)
    out = paper.decide_batch(robots, balls, masks)
    for i, (r, b, occ) in enumerate(rows):
        d = paper.decide(r, b, occ)
        assert out.legal[i] == d.legal
        assert out.robot_to[i] == (-1 if d.robot_to is None else d.robot_to)
        assert out.ball_to[i] == (-1 if d.ball_to is None else d.ball_to)
        assert out.goal[i] == d.goal
        assert out.tier[i] == (-1 if d.tier is None else d.tier)
        assert paper.outcome(int(out.outcome[i]), r, b) is d


@pytest.mark.parametrize("robots,balls,mask,message", [
    ([1, 0], [2, 3], 0, "robots must be homes 1..16 of the field, actual value at index 1: 0"),
    ([1], [12], 1 << 16, "occupied_mask must set only bits 0..15, actual value at index 0: 65536"),
])
def test_batch_bad_input_names_the_argument_and_index(paper, robots, balls, mask, message):
    with pytest.raises(ValueError) as err:
        paper.decide_batch(np.array(robots), np.array(balls), np.array(mask))
    assert str(err.value) == message


def test_batch_takes_the_robot_on_the_balls_home_and_obstacles_there_as_facts(paper):
    out = paper.decide_batch(np.array([2, 1, 1]), np.array([2, 12, 12]),
                             np.array([0, 1, (1 << 11) | (1 << 1)], dtype=np.uint64))
    assert out.outcome[0] == -1 and not out.legal[0]
    assert paper.outcome(int(out.outcome[0]), 2, 2).on_ball
    assert paper.outcome(int(out.outcome[1]), 1, 12) is paper.decide(1, 12)
    assert paper.outcome(int(out.outcome[2]), 1, 12) is paper.decide(1, 12, [2])


def test_other_field_sizes_work():
    e = engine("field 5x3 goal 3\nrule: robot 7 ball 15 -> [8-12]-2\n")
    assert (e.field.size, e.field.goals) == (15, (3,))
    assert e.decide(7, 15).robot_to == 12 and e.decide(7, 15, [12]).robot_to == 8


def test_destination_tiers_agree_with_the_language_tiers_on_the_paper():
    from etkb.lang.tiers import tiers

    f = Field()
    for rule in parse_rule_file(paper_rules_path().read_text(encoding="utf-8")).rules:
        robot = rule.condition.robot
        for ball in rule.condition.balls:
            ours = destination_tiers(f, rule, robot, ball)
            mine = [tuple(t.ball_to if t.move in ("dribble", "joint") else t.robot_to
                          for t in tier) for tier in ours if tier[0].move != "goal"]
            theirs = [tuple(h for h in tier if h in {x for t in mine for x in t})
                      for tier in tiers(rule.trace, robot)]
            assert mine == [t for t in theirs if t]


def test_a_condition_on_a_home_off_the_field_never_holds():
    e = engine("rule: robot 1 ball 12 -> 2\nrule: robot 1 ball 12 occupied 99 -> 5\n")
    assert e.decide(1, 12).robot_to == 2 and e.decide(1, 12, [6]).robot_to == 2

"""Our robots' deciders: the engine's decisions carried out, and the two baselines."""

import numpy as np
import pytest

from etkb.engine.core import Engine
from etkb.field import DEFAULT_FIELD
from etkb.lang.paper import paper_rules_path
from etkb.lang.parser import parse_rule_file
from etkb.mapping.geometry import RCSS
from etkb.match.deciders import EngineDecider, RandomDecider, StraightDecider, View

RULES = parse_rule_file(
    "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n"
    "row 5: robot 1 ball 2 -> Goal count 1\n"
    "row 19: robot 2 ball 6 -> 2<>6-(3-7-11-10-5-9) count 1\n")


def view(robot, ball, occupied=(), has_ball=False):
    return View(robot, ball, tuple(occupied), RCSS.centre(robot), RCSS.centre(ball), has_ball)


def test_the_engine_decider_walks_dribbles_and_shoots_as_the_engine_says():
    d = EngineDecider(Engine.from_rule_file(RULES))
    walk = d.choose(view(1, 12, occupied=[2]))
    assert (walk.kind, walk.robot_to, walk.ball_to) == ("move", 6, None)
    dribble = d.choose(view(2, 6))
    assert (dribble.kind, dribble.robot_to, dribble.ball_to) == ("dribble", 6, 2)
    assert d.choose(view(1, 2)).kind == "shoot"
    assert d.choose(view(1, 12, occupied=[2, 5, 6])).kind == "hold"


def test_the_engine_decider_names_the_rule_and_explains():
    choice = EngineDecider(Engine.from_rule_file(RULES)).choose(view(1, 12))
    assert choice.rule == "row 3"
    assert "right to left" in choice.explanation
    assert choice.kb == ""


def test_a_learning_source_marks_hits_and_misses(tmp_path):
    from etkb.decide.learning import LearningDecider
    from etkb.kb.store import KnowledgeBase

    kb = KnowledgeBase(tmp_path / "kb.sqlite")
    kb.import_file(paper_rules_path())
    d = EngineDecider(LearningDecider(kb), "kb")
    assert d.choose(view(1, 12)).kb == "hit"
    # Robot 10 and ball 14 is one of the conditions Tables 2-17 lack.
    miss = d.choose(view(10, 14))
    assert miss.kb == "miss" and miss.kind != "hold"
    assert d.choose(view(10, 14)).kb == "hit"  # learned: the next time is a hit
    kb.close()


def test_the_engine_decider_refuses_a_source_without_decide():
    with pytest.raises(ValueError, match="source must have a decide"):
        EngineDecider(object())


def test_the_straight_baseline_chases_then_carries_at_the_goal_then_shoots():
    d = StraightDecider(RCSS.grid, RCSS.goal_centre)
    assert d.choose(view(14, 6)).kind == "chase"
    carry = d.choose(view(10, 6, has_ball=True))
    assert (carry.kind, carry.point) == ("dribble", RCSS.goal_centre)
    assert d.choose(view(6, 2, has_ball=True)).kind == "shoot"
    assert not d.avoids_occupied


def test_random_moves_are_legal_and_kept_while_the_situation_lasts():
    d = RandomDecider(DEFAULT_FIELD, np.random.default_rng(0))
    seen = set()
    for occupied in ([], [5], [2, 5]):
        for _ in range(30):
            d._last = None  # a fresh draw each time
            c = d.choose(view(1, 12, occupied))
            assert c.robot_to in DEFAULT_FIELD.neighbours(1)
            assert c.robot_to not in occupied
            seen.add(c.robot_to)
    assert seen == {2, 5, 6}
    first = d.choose(view(7, 11))
    assert all(d.choose(view(7, 11)) == first for _ in range(10))
    dribble = d.choose(view(2, 6, [3, 7]))
    assert dribble.kind in ("dribble", "shoot") and dribble.ball_to not in (3, 7)


def test_random_from_a_goal_home_may_shoot_and_with_no_free_home_holds():
    d = RandomDecider(DEFAULT_FIELD, np.random.default_rng(1))
    kinds = set()
    for _ in range(60):
        d._last = None
        kinds.add(d.choose(view(6, 2)).kind)
    assert kinds == {"dribble", "shoot"}
    d._last = None
    assert d.choose(view(1, 12, occupied=[2, 5, 6])).kind == "hold"

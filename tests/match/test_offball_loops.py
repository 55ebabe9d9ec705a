"""Loops off the ball: found, counted, and (with the ``offball`` lever) broken by waiting."""

import json
import tempfile
from pathlib import Path

import pytest

from etkb.decide.learning import LearningDecider
from etkb.kb.store import KnowledgeBase
from etkb.lang.paper import paper_rules_path
from etkb.match.compare import compare, comparison_table
from etkb.match.deciders import EngineDecider, View
from etkb.match.navigation import MODES, navigation_mode
from etkb.match.play import SCENARIOS, build_deciders, open_match_kb, play_match
from etkb.match.sim import Match, MatchConfig


@pytest.fixture
def kb(tmp_path):
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        kb.import_file(paper_rules_path())
        yield kb


def _off(robot, ball, occupied=()):
    # A robot off the ball (a teammate has it, or a shot is on its way).
    return View(robot, ball, tuple(occupied), (0.0, 0.0), (0.0, 0.0), False)


def test_a_walk_off_the_ball_that_goes_round_is_found_and_is_no_miss(kb):
    # Rows 11 and 50 tie four homes each; read right to left, robot 2 walks to 5 and
    # robot 5 back to 2 while the ball stays in 11.
    source = LearningDecider(kb)
    robot = EngineDecider(source, "kb", loops=True)
    moves = [robot.choose(_off(r, 11)).robot_to for r in (2, 5, 2)]
    assert moves == [5, 2, 5]
    assert robot.offball_found == [((2, 11), (5, 11), (2, 11))]
    assert robot.offball_loops == 1 and robot.offball_waits == 0
    assert source.misses == source.loop_misses == 0 and len(kb) == 211  # nothing learned
    robot.reset()  # a new attack forgets it
    robot.choose(_off(2, 11))
    assert robot.offball_loops == 1


def test_with_the_lever_the_robot_waits_until_its_situation_changes(kb):
    robot = EngineDecider(LearningDecider(kb), "kb", loops=True, offball=True)
    assert [robot.choose(_off(r, 11)).kind for r in (2, 5)] == ["move", "move"]
    closing = robot.choose(_off(2, 11))
    assert closing.kind == "hold" and closing.rule == "off-ball loop"
    assert robot.choose(_off(2, 11)).kind == "hold"  # still the same situation: waits on
    assert robot.offball_waits == 2 and robot.offball_loops == 1
    # The ball moves: the robot decides again, from a fresh chain.
    moved = robot.choose(_off(2, 10))
    assert moved.kind != "hold" and robot.offball_waits == 2


def test_the_carriers_own_loops_are_not_counted_off_the_ball(kb):
    # Rows 7 and 58 under 2 and 6: the carrier's swap is a miss of the knowledge base,
    # never an off-ball loop.
    source = LearningDecider(kb)
    robot = EngineDecider(source, "kb", loops=True)
    on = [View(r, b, (2, 6), (0.0, 0.0), (0.0, 0.0), True) for r, b in ((1, 5), (5, 1), (1, 5))]
    for view in on:
        robot.choose(view)
    assert source.loop_misses == 1 and robot.offball_loops == 0


MATES = MatchConfig(ticks=200, teammates=3, rivals=SCENARIOS["mixed"])


def test_a_seeded_match_with_teammates_counts_its_loops_off_the_ball():
    # Seed 0, three teammates, the mixed line-up (paper mode): mate 1 walks between 9
    # and 14 while the ball is in 7 (the tie of the paper's rows for ball 7), among
    # eleven loops; mate 2 between 11 and 15 with the ball in 5. None is a miss.
    with tempfile.TemporaryDirectory() as tmp:
        kb = open_match_kb(Path(tmp) / "kb.sqlite")
        deciders = build_deciders("kb", config=MATES, seed=0, source=LearningDecider(kb))
        result = Match(deciders, seed=0, config=MATES, record=False).play()
        kb.close()
    found = [d.offball_found for d in deciders]
    assert ((9, 7), (14, 7), (9, 7)) in found[1]
    assert ((11, 5), (15, 5), (11, 5)) in found[2]
    assert [len(f) for f in found] == [0, 11, 2, 0]
    assert result.offball_loops == 13 and result.loops == 0 and result.offball_waits == 0


def test_the_offball_lever_breaks_them_and_the_comparison_counts_both():
    assert "offball" in MODES["navigation"]
    nav = MatchConfig(ticks=200, teammates=1, rivals=SCENARIOS["zones"],
                      navigation=navigation_mode("navigation"))
    run = play_match(6, decider="kb", config=nav)
    waits = [d for t in run.log["ticks"] for d in t["decisions"] if d["rule"] == "off-ball loop"]
    assert run.result.offball_loops >= 1 and len(waits) == run.result.offball_waits > 0
    assert all(d["kind"] == "hold" for d in waits)
    cmp = compare(12, seed=0, config=MatchConfig(ticks=200, teammates=1,
                                                 rivals=SCENARIOS["mixed"]),
                  deciders=("kb", "straight"), workers=1)
    row = json.loads(json.dumps(cmp.as_dict()))["rows"][0]
    assert row["decider"] == "kb" and row["offball_loops"] > 0 and row["offball_waits"] == 0
    table = comparison_table(cmp)
    assert "| loops off the ball |" in table.splitlines()[0]
    assert table.splitlines()[2].endswith(f"| {row['offball_loops']} |")


def test_etkb_match_says_how_many_loops_closed_off_the_ball(tmp_path):
    from click.testing import CliRunner

    from etkb.cli import cli

    result = CliRunner().invoke(cli, ["match", "--seed", "6", "--teammates", "1", "--rivals",
                                      "zones", "--ticks", "200", "--mode", "navigation",
                                      "--out", str(tmp_path / "m")])
    assert result.exit_code == 0, result.output
    line = next(x for x in result.output.splitlines() if x.startswith("loops off the ball"))
    assert line == "loops off the ball: 2 (no misses); decisions that waited to break one: 12"

"""Loops in the match: the knowledge base's traces going round within one attack."""

import pytest

from etkb.match.compare import compare, comparison_table
from etkb.match.play import SCENARIOS, play_match
from etkb.match.sim import MatchConfig

ZONES = MatchConfig(ticks=200, rivals=SCENARIOS["zones"])


@pytest.fixture(scope="module")
def looping():
    # Seed 19 against static zone defenders: rows 7 and 58 swap robot and ball back and
    # forth with homes 2 and 6 occupied (docs/match.md).
    return play_match(19, decider="kb", config=ZONES)


def test_a_loop_of_the_traces_in_a_match_is_learned_and_the_attack_scores(looping):
    r = looping.result
    loops = [e for e in looping.learned if e["reason"] == "loop"]
    assert r.loops == len(loops) == 2 and r.misses >= r.loops
    assert all(e["outcome"] == "learned" and e["occupied"] == [2, 4, 6] for e in loops)
    assert loops[0]["loop"] == [[5, 1], [1, 5], [5, 1]]
    assert r.endings["timeout"] == 0 and r.goals == 1
    marked = [d for t in looping.log["ticks"] for d in t["decisions"] if d["kb"] == "loop"]
    assert len(marked) == r.loops
    assert looping.log["summary"]["loops"] == r.loops


def test_without_learning_on_a_loop_the_same_attack_times_out():
    r = play_match(19, decider="kb", config=ZONES, record=False, loops=False).result
    assert r.loops == 0 and r.endings["timeout"] == 1 and r.goals == 0


def test_a_match_whose_traces_never_loop_plays_the_same_with_or_without_loop_learning():
    config = MatchConfig(ticks=300, rivals=SCENARIOS["mixed"])
    on = play_match(0, decider="kb", config=config)
    off = play_match(0, decider="kb", config=config, loops=False)
    assert on.result.loops == 0
    assert on.log == off.log


def test_a_match_with_loops_is_still_a_function_of_its_seed(looping):
    assert play_match(19, decider="kb", config=ZONES).log == looping.log


def test_the_comparison_counts_the_loops_and_the_rules_learned_on_them():
    cmp = compare(20, seed=0, config=ZONES, deciders=("kb", "engine"), workers=1)
    kb = cmp.row("kb")
    assert 0 < kb.loops <= kb.misses and 0 < kb.loops_learned <= kb.learned
    assert cmp.row("engine").loops == 0
    head, _, row, engine = comparison_table(cmp).splitlines()
    assert "of them loops (rules learned)" in head
    assert f"| {kb.misses} | {kb.loops} ({kb.loops_learned}) |" in row
    assert "| — | — | — |" in engine


def test_compare_no_loops_plays_the_knowledge_base_as_before_loops_were_misses():
    import json

    from click.testing import CliRunner

    from etkb.cli import cli

    args = ["match", "compare", "--matches", "20", "--ticks", "200", "--rivals", "zones",
            "--decider", "kb", "--json"]
    on = json.loads(CliRunner().invoke(cli, args).output)
    off = json.loads(CliRunner().invoke(cli, [*args, "--no-loops"]).output)
    assert off["command"].endswith("--no-loops")
    kb_on, kb_off = on["comparisons"][0]["rows"][0], off["comparisons"][0]["rows"][0]
    assert kb_off["loops"] == kb_off["loops_learned"] == 0 < kb_on["loops"]
    assert kb_off["misses"] < kb_on["misses"]


MATES = MatchConfig(ticks=200, teammates=3, rivals=SCENARIOS["mixed"])


@pytest.fixture(scope="module")
def crowded():
    # Seed 0 with three teammates: before the history was limited to the carrier, its 7
    # loops were all teammates walking to and fro while the striker had the ball.
    return play_match(0, decider="kb", config=MATES)


def test_a_robot_off_the_ball_meets_no_loop(crowded):
    # Off the ball a robot waits while a teammate carries it, or walks while a shot is
    # on its way: its coming and going is not the traces going round.
    marked = [(t["owner"], d["robot"]) for t in crowded.log["ticks"] for d in t["decisions"]
              if d["kb"] == "loop"]
    assert all(owner == robot for owner, robot in marked)
    assert crowded.result.loops == len(marked) == 0


def test_the_carrier_still_learns_on_a_loop_with_teammates_on_the_field():
    config = MatchConfig(ticks=200, teammates=1, rivals=SCENARIOS["zones"])
    run = play_match(19, decider="kb", config=config)
    loops = [e for e in run.learned if e["reason"] == "loop"]
    assert loops and all(e["outcome"] == "learned" for e in loops)
    marked = [(t["owner"], d["robot"]) for t in run.log["ticks"] for d in t["decisions"]
              if d["kb"] == "loop"]
    assert (0, 0) in marked and len(marked) == len(loops)

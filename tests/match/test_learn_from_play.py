"""Learning from play: SARSA(λ) in the own match, compressed into a rule file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from etkb.field import DEFAULT_FIELD
from etkb.lang.lint import lint_text
from etkb.lang.parser import parse_rule_file
from etkb.match.learn import (
    GOAL,
    PlayLearner,
    PlayRewards,
    PlaySettings,
    PlayValues,
    base_rule_file,
    learn_from_play,
    play_rules,
)
from etkb.match.navigation import navigation_mode
from etkb.match.play import SCENARIOS, play_match
from etkb.match.sim import MatchConfig


def _values() -> PlayValues:
    from etkb.engine.core import Engine

    base = base_rule_file(DEFAULT_FIELD)
    return PlayValues(DEFAULT_FIELD, PlayRewards(), Engine.from_rule_file(base, DEFAULT_FIELD))


def test_sarsa_lambda_updates_the_step_and_the_trace_behind_it():
    values = _values()
    settings = PlaySettings(alpha=0.1, lam=0.5, epsilon=0.0)
    learner = PlayLearner(values, settings, np.random.default_rng(0), lambda: True)
    # robot 10 next to the ball in 11: a dribble; then robot 11 ball 7 (goal home 3 next).
    first = learner.decide(10, 11, ())
    s1 = (10, 11, ())
    a1 = first.ball_to
    assert a1 == values.base_pick(s1)  # play starts as the base rules play
    for _ in range(3):
        learner.tick()
    second = learner.decide(11, 7, ())
    s2, a2 = (11, 7, ()), second.ball_to
    # The first update replaces the start (step 1 / tries): three ticks, then Q(s2, a2).
    assert values.q[(s1, a1)] == pytest.approx(3 * -0.01 + values.value(s2, a2))
    q1 = values.q[(s1, a1)]
    before2 = values.value(s2, a2)
    for _ in range(2):
        learner.tick()
    learner.end("goal")
    delta = (1.0 - 0.02) - before2
    assert values.q[(s2, a2)] == pytest.approx(before2 + delta)  # its first update: step 1
    # the pair before it, half eligible (lambda 0.5), its step max(alpha, 1/1) = 1
    assert values.q[(s1, a1)] == pytest.approx(q1 + 0.5 * delta)
    # the same state keeps its action; a new attack starts with no trace
    assert learner._pair is None and not learner._traces


def test_play_starts_as_the_base_rules_play_and_untried_moves_stay_just_below():
    values = _values()
    s = (10, 11, ())
    base = values.base_pick(s)
    assert values.greedy(s) == base
    others = [a for a in values.allowed(s) if a != base]
    assert others and all(values.value(s, a) < values.value(s, base) for a in others)
    values.q[(s, base)] = -0.9  # play learned the base's move is poor here
    assert all(values.value(s, a) <= -0.9 - 0.05 for a in others)
    values.q[(s, others[0])] = -0.2  # and another move better: it is the greedy one now
    assert values.greedy(s) == others[0]


def test_a_lost_attack_and_a_cut_one():
    values = _values()
    learner = PlayLearner(values, PlaySettings(epsilon=0.0), np.random.default_rng(0),
                          lambda: True)
    d = learner.decide(10, 11, ())
    learner.tick()
    learner.end("tackle")
    assert values.q[((10, 11, ()), d.ball_to)] == pytest.approx(-0.01 - 0.1)
    learner.decide(6, 7, ())
    learner.tick()
    learner.cut()  # the match ended: nothing learned from the attack's end
    assert ((6, 7, ()), values.base_pick((6, 7, ()))) not in values.q


def test_goal_condition_is_the_goal_action():
    values = _values()
    learner = PlayLearner(values, PlaySettings(epsilon=1.0), np.random.default_rng(0),
                          lambda: True)
    d = learner.decide(6, 2, ())  # the ball in goal home 2, the robot next to it
    assert d.goal and values.allowed((6, 2, ())) == (GOAL,)


def test_same_seed_same_rules_and_values():
    a = learn_from_play("press", episodes=3, seed=11)
    b = learn_from_play("press", episodes=3, seed=11)
    assert a.text == b.text
    assert a.values.q == b.values.q and a.goals == b.goals
    c = learn_from_play("press", episodes=3, seed=12)
    assert c.values.q != a.values.q


def test_learned_rules_lint_clean_with_coverage():
    learned = learn_from_play("mixed", episodes=6, seed=3,
                              settings=PlaySettings(min_visits=2, confidence=0.0))
    assert learned.stats["learned_conditions"] + learned.stats["learned_occupancy_rules"] > 0
    assert lint_text(learned.text, "play.etr", coverage=True) == []
    assert learned.text.startswith("# Rules learned from play in the own match\n")
    parse_rule_file(learned.text)


def test_nothing_learned_reads_as_the_base_rules():
    """Where play learned nothing, the file's engine makes the base rules' every move."""
    from etkb.engine.core import Engine

    learned = learn_from_play("press", episodes=1, seed=5,
                              settings=PlaySettings(min_visits=1_000_000))
    assert learned.stats["learned_conditions"] == learned.stats["learned_occupancy_rules"] == 0
    assert lint_text(learned.text, "play.etr", coverage=True) == []
    ours = Engine.from_rule_file(parse_rule_file(learned.text), DEFAULT_FIELD)
    base = Engine.from_rule_file(base_rule_file(DEFAULT_FIELD), DEFAULT_FIELD)
    rng = np.random.default_rng(0)
    compared = 0
    for robot in DEFAULT_FIELD.homes:
        for ball in DEFAULT_FIELD.homes:
            if robot == ball:
                continue
            others = [h for h in DEFAULT_FIELD.homes if h not in (robot, ball)]
            for _ in range(8):
                occupied = tuple(sorted(int(h) for h in rng.choice(others, 3, replace=False)))
                theirs = base.decide(robot, ball, occupied)
                if theirs.rule is None or not theirs.legal:
                    continue  # no base rule, or every home it names taken: the file ranks on
                mine = ours.decide(robot, ball, occupied)
                assert (mine.robot_to, mine.ball_to, mine.goal) == \
                    (theirs.robot_to, theirs.ball_to, theirs.goal), (robot, ball, occupied)
                compared += 1
    assert compared > 1500


def test_nothing_learned_plays_the_match_as_the_base_rules():
    learned = learn_from_play("press", episodes=1, seed=5,
                              settings=PlaySettings(min_visits=1_000_000))
    config = MatchConfig(ticks=200, rivals=SCENARIOS["press"],
                         navigation=navigation_mode("navigation", LEARNED_WITH))
    rf = parse_rule_file(learned.text)
    ours = play_match(7000, config=config, rules=rf, record=False).result
    paper = play_match(7000, config=config, record=False).result
    assert (ours.goals, ours.attacks, ours.endings, ours.ticks_to_goal) == \
        (paper.goals, paper.attacks, paper.endings, paper.ticks_to_goal)


PLAY_PRESS = "rules/learned/play-press.etr"
GRID_ROW = "robot 11 ball 15 -> 10-12-11<>15-(14-16) count 1"
"""Tables 2-17's row 146 (robot 11 beside the ball in 15: dribble it to 10, diagonally)"""


def _learned_row() -> str:
    """The row play learned against the press for robot 11 ball 15, as the shipped file
    has it: straight on, the joint swap first (the ball to 11)."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    text = (root / PLAY_PRESS).read_text()
    (line,) = [x for x in text.splitlines() if x.split(": ", 1)[-1].startswith(
        "robot 11 ball 15 ->")]
    return line.split(": ", 1)[1]


# The levers the shipped play rules were learned with (their header says so); the mode
# has gained `passed` since, which changes these seeds' attacks.
LEARNED_WITH = ("background", "commit", "evade", "offball", "reading", "shoot", "smooth",
                "unstick")


def _first_attack(rules, seed):
    """How the first attack of a seeded press match ends, and at which tick, and the
    striker's first decision."""
    from etkb.match.sim import ENDINGS

    config = MatchConfig(ticks=200, rivals=SCENARIOS["press"],
                         navigation=navigation_mode("navigation", LEARNED_WITH))
    run = play_match(seed, config=config, rules=rules, record=True)
    first = run.log["ticks"][0]["decisions"][0]
    for tick in run.log["ticks"]:
        for event in tick["events"]:
            if event in ENDINGS:
                return event, tick["t"] + 1, first
    raise AssertionError("the first attack did not end")


def test_a_rule_learned_from_play_beats_the_grids_on_named_seeds():
    """Robot 11 beside the ball in 15 at the kick-off, against the press: Tables 2-17
    dribble it diagonally to 10; play learned to carry it straight on (the joint swap,
    the ball to 11). Only that row changed, in Tables 2-17, on seed 7040 the grid's row
    ends the attack with a shot wide at tick 62 and the learned one scores at tick 52;
    on seed 7055 both score, the learned row 19 ticks sooner."""
    from etkb import paper_rules_path

    learned = _learned_row()
    assert learned.startswith("robot 11 ball 15 -> 11<>15-")
    from pathlib import Path

    header = (Path(__file__).resolve().parents[2] / PLAY_PRESS).read_text(encoding="utf-8")
    assert f"# the levers {', '.join(LEARNED_WITH)}." in header
    text = paper_rules_path().read_text()
    assert GRID_ROW in text
    swapped = parse_rule_file(text.replace(GRID_ROW, learned), path="tables-learned.etr")
    grid = parse_rule_file(text, path="tables.etr")
    ending, ticks, first = _first_attack(swapped, 7040)
    g_ending, g_ticks, g_first = _first_attack(grid, 7040)
    assert first["view"]["robot"] == g_first["view"]["robot"] == 11
    assert first["view"]["ball"] == g_first["view"]["ball"] == 15
    assert (first["ball_to"], g_first["ball_to"]) == (11, 10)
    assert (g_ending, g_ticks) == ("wide", 62)
    assert (ending, ticks) == ("goal", 52)
    ending, ticks, first = _first_attack(swapped, 7055)
    g_ending, g_ticks, _ = _first_attack(grid, 7055)
    assert first["ball_to"] == 11 and ending == g_ending == "goal"
    assert ticks + 15 <= g_ticks


@pytest.mark.parametrize(("call", "name"), [
    (lambda: learn_from_play("wall", episodes=1), "rivals"),
    (lambda: learn_from_play("press", episodes=0), "episodes"),
    (lambda: learn_from_play("press", episodes=200_000), "episodes"),
    (lambda: learn_from_play("press", episodes=1, seed=-1), "seed"),
    (lambda: learn_from_play("press", episodes=1, settings="fast"), "settings"),
    (lambda: PlaySettings(alpha=0.0), "alpha"),
    (lambda: PlaySettings(lam=1.5), "lam"),
    (lambda: PlaySettings(epsilon=-0.1), "epsilon"),
    (lambda: PlaySettings(min_visits=1), "min_visits"),
    (lambda: PlaySettings(confidence=float("nan")), "confidence"),
    (lambda: PlaySettings(ticks=0), "ticks"),
    (lambda: PlayRewards(goal=-1.0), "goal"),
    (lambda: PlayRewards(tick=float("inf")), "tick"),
    (lambda: play_rules(_values(), base_rule_file(DEFAULT_FIELD), min_visits=0), "min_visits"),
])
def test_bad_arguments_name_themselves(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_command_writes_a_clean_file_and_refuses_a_strangers(tmp_path, monkeypatch):
    from click.testing import CliRunner

    from etkb.cli import cli

    runner = CliRunner()
    monkeypatch.chdir(tmp_path)
    out = runner.invoke(cli, ["learn", "play", "--rivals", "zones", "--episodes", "2",
                              "--seed", "9", "--out", "play.etr", "--json"])
    assert out.exit_code == 0, out.output
    summary = json.loads(out.output)
    assert summary["lint"] == [] and summary["episodes"] == 2 and summary["rivals"] == "zones"
    text = open("play.etr").read()
    assert lint_text(text, "play.etr", coverage=True) == []
    again = runner.invoke(cli, ["learn", "play", "--rivals", "zones", "--episodes", "2",
                                "--seed", "9", "-o", "play.etr"])
    assert again.exit_code == 0 and open("play.etr").read() == text
    open("mine.etr", "w").write("# my rules\n")
    refused = runner.invoke(cli, ["learn", "play", "--episodes", "1", "-o", "mine.etr"])
    assert refused.exit_code == 1 and "was not written by `etkb learn play`" in refused.output
    assert open("mine.etr").read() == "# my rules\n"
    bad = runner.invoke(cli, ["learn", "play", "--episodes", "0"])
    assert bad.exit_code == 2 and "--episodes" in bad.output
    bad = runner.invoke(cli, ["learn", "play", "--rivals", "wall"])
    assert bad.exit_code == 2 and "--rivals" in bad.output
    # The levers the striker learns with are the user's to name, and the header says so.
    named = runner.invoke(cli, ["learn", "play", "--episodes", "1", "--lever", "commit",
                                "--lever", "evade", "-o", "named.etr"])
    assert named.exit_code == 0, named.output
    assert "# the levers commit, evade.\n" in open("named.etr").read()
    bad = runner.invoke(cli, ["learn", "play", "--lever", "race"])  # the simulator's only
    assert bad.exit_code == 2 and "--lever" in bad.output


def test_off_the_papers_field_play_starts_from_the_metric_rules():
    """On 8x6 the striker learns on that field's pitch, from the rules the navigation
    mode plays there (learned in the match's metric): where play learned nothing, the
    file makes their every move, and its header regenerates it on that field."""
    from etkb.engine.core import Engine
    from etkb.field import Field
    from etkb.match.metric import world_rules
    from etkb.policy.rules import match_pitch

    f = Field(8, 6)
    learned = learn_from_play("press", episodes=1, seed=5, field_=f,
                              settings=PlaySettings(min_visits=1_000_000))
    assert learned.stats["learned_conditions"] == learned.stats["learned_occupancy_rules"] == 0
    assert "field 8x6 goal 4 5" in learned.text
    assert "# Regenerate: etkb learn play --field 8x6 --rivals press --episodes 1 --seed 5\n" \
        in learned.text
    ours = Engine.from_rule_file(parse_rule_file(learned.text), f)
    metric = Engine.from_rule_file(world_rules(match_pitch(f)), f)
    paper_grid = Engine.from_rule_file(base_rule_file(f), f)  # learned for 8x6, even steps
    rng = np.random.default_rng(0)
    compared = differ = 0
    for robot in f.homes:
        for ball in f.homes:
            if robot == ball:
                continue
            others = [h for h in f.homes if h not in (robot, ball)]
            occupied = tuple(sorted(int(h) for h in rng.choice(others, 3, replace=False)))
            theirs = metric.decide(robot, ball, occupied)
            if theirs.rule is None or not theirs.legal:
                continue
            mine = ours.decide(robot, ball, occupied)
            assert (mine.robot_to, mine.ball_to, mine.goal) == \
                (theirs.robot_to, theirs.ball_to, theirs.goal), (robot, ball, occupied)
            grid = paper_grid.decide(robot, ball, occupied)
            differ += (grid.robot_to, grid.ball_to) != (theirs.robot_to, theirs.ball_to)
            compared += 1
    assert compared > 2000 and differ > 50  # the metric rules, not the even-step ones


def test_the_field_must_be_a_field():
    with pytest.raises(ValueError, match="field_"):
        learn_from_play("press", episodes=1, field_="8x6")


def test_command_learns_on_another_field_and_refuses_a_base_of_another(tmp_path, monkeypatch):
    from pathlib import Path

    from click.testing import CliRunner

    from etkb import paper_rules_path
    from etkb.cli import cli

    runner = CliRunner()
    monkeypatch.chdir(tmp_path)
    Path("rules/learned").mkdir(parents=True)
    out = runner.invoke(cli, ["learn", "play", "--field", "6x5", "--rivals", "zones",
                              "--episodes", "1", "--json"])
    assert out.exit_code == 0, out.output
    path = json.loads(out.output)["path"]
    assert path == str(Path("rules/learned/play-6x5-zones.etr"))
    assert "field 6x5" in open(path).read()
    bad = runner.invoke(cli, ["learn", "play", "--field", "6x5", "--episodes", "1",
                              "--base", str(paper_rules_path()), "-o", "x.etr"])
    assert bad.exit_code == 2 and "--base" in bad.output and "4x4" in bad.output
    assert not Path("x.etr").exists()

"""Rules for the contested ball (the race model, the first dribble) and the robot on the ball."""

from __future__ import annotations

import json

from click.testing import CliRunner

from etkb.cli import cli
from etkb.engine.core import Engine, EngineRule
from etkb.field import Field
from etkb.lang.lint import lint_text
from etkb.lang.paper import paper_rules_path
from etkb.lang.parser import load_rule_file, parse_rule_file
from etkb.lang.printer import format_rule_file, format_trace
from etkb.learner.algorithm.mdp import HalfFieldMDP
from etkb.learner.synthesis.situations import (
    contested_dribbles,
    contested_traces,
    on_ball_traces,
    race_values,
    rival_reach,
    situation_rules,
)

F = Field(4, 4)


def test_the_race_runs_at_where_the_ball_will_be():
    # Robot 1, ball 12 (row 2, last column): the rival carries the ball to 16, then out.
    # Straight at the ball (6, then 7 or 11) meets it at 16 from 11 in two steps;
    # by 2 or 5 the robot is a step late.
    values = race_values(HalfFieldMDP(F))[(1, 12)]
    assert max(values, key=values.get) == 6
    assert values[6] > values[2] and values[6] > values[5]


def test_a_race_lost_from_the_last_row_costs_the_lost_reward():
    # Robot 1, ball 16 (last row): no move reaches the ball before it is carried out.
    values = race_values(HalfFieldMDP(F), lost=-1000.0)[(1, 16)]
    assert all(v <= -1000.0 for v in values.values())


def test_contested_rules_only_where_the_base_loses_the_race():
    mdp = HalfFieldMDP(F)
    everywhere = contested_traces(mdp)
    paper = contested_traces(mdp, Engine.from_rule_file(paper_rules_path()))
    assert set(paper) < set(everywhere)
    assert format_trace(paper[(1, 12)]) == "6-<u>2-5</u>"
    # Row 3 of Table 2 walks to 2 (robot 1 ball 12, <u>6-2</u>-5): a step late.
    assert Engine.from_rule_file(paper_rules_path()).decide(1, 12).robot_to == 2


def test_the_first_dribble_leaves_the_rivals_reach():
    mdp = HalfFieldMDP(F)
    dribbles = contested_dribbles(mdp)
    for (robot, ball, rival), trace in dribbles.items():
        first = trace.ranked()[0]
        homes = {s.number if hasattr(s, "number") else robot for s in first}
        assert not homes & rival_reach(F, rival), (robot, ball, rival)
    # Robot 5 beside ball 6, a rival in 2: the plain trace goes for goal home 2's side;
    # out of the rival's reach are 10, 11 (and 9, back through the robot's side).
    assert (5, 6, 2) in dribbles


def test_the_robot_on_the_balls_home_dribbles_by_the_plain_values():
    traces = on_ball_traces(HalfFieldMDP(F))
    assert set(traces) == {(b, b) for b in F.homes}
    assert format_trace(traces[(2, 2)]) == "Goal"
    assert format_trace(traces[(6, 6)]).startswith("<u>2-3</u>")
    assert format_trace(traces[(1, 1)]).startswith("2")


def test_the_rule_file_lints_clean_but_for_its_base_and_imports():
    rf = situation_rules(F)
    text = format_rule_file(rf)
    assert [d.code for d in lint_text(text) if d.code != "W405"] == []
    rules = parse_rule_file(text).rules
    assert all(r.condition.contested or r.condition.on_ball for r in rules)
    assert sum(r.condition.on_ball for r in rules) == 16
    base = Engine.from_rule_file(load_rule_file("rules/learned/4x4.etr"))
    e = base.extended(EngineRule(r) for r in rules)
    assert e.decide(7, 7).legal and e.decide(1, 12, contested=True).legal


def test_learn_situations_writes_the_file_and_refuses_others(tmp_path):
    runner = CliRunner()
    out = tmp_path / "s.etr"
    result = runner.invoke(cli, ["learn", "situations", "--base", str(paper_rules_path()),
                                 "-o", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["on_ball_rules"] == 16 and summary["contested_rules"] > 0
    assert out.read_text(encoding="utf-8").startswith("# Rules for the contested ball")
    mine = tmp_path / "mine.etr"
    mine.write_text("# mine\n", encoding="utf-8")
    refused = runner.invoke(cli, ["learn", "situations", "-o", str(mine)])
    assert refused.exit_code != 0 and "was not written by" in refused.output
    assert mine.read_text(encoding="utf-8") == "# mine\n"
    other = runner.invoke(cli, ["learn", "situations", "--field", "8x6", "--base",
                                str(paper_rules_path()), "-o", str(tmp_path / "x.etr")])
    assert other.exit_code != 0 and "8x6" in other.output

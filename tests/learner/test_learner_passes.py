"""Rules with a pass step learned from the pass model (etkb.learner.synthesis.passes)."""

from __future__ import annotations

import json

from click.testing import CliRunner

from etkb.cli import cli
from etkb.engine.core import Engine, EngineRule
from etkb.field import Field
from etkb.lang.lint import lint_text
from etkb.lang.parser import load_rule_file
from etkb.lang.printer import format_rule_file, format_trace
from etkb.learner.synthesis.passes import pass_rules, pass_values

F = Field(4, 4)


def _by_situation(pass_reward=-0.5):
    return {(p.robot, p.ball, p.teammates): p
            for p in pass_values(F, pass_reward=pass_reward)}


def test_a_forward_pass_is_learned_where_it_beats_the_dribble():
    # Robot 14 on the ball's home, a teammate on 6: its best dribble scores in three
    # steps (-2), the pass in half a step and the teammate's dribble into goal home 2.
    found = _by_situation()
    p = found[(14, 14, (6,))]
    assert p.passes == ((6, -0.5),) and p.dribble == -2.0
    assert format_trace(p.trace).startswith("14>6-(")
    # Beside the ball on 10 a dribble to 7 scores in two steps (-1): the pass still pays.
    assert found[(14, 10, (6,))].passes == ((6, -0.5),)
    # A pass worth a whole step pays only where it saves one: not there.
    whole = _by_situation(pass_reward=-1.0)
    assert (14, 10, (6,)) not in whole and whole[(14, 14, (6,))].passes == ((6, -1.0),)


def test_no_pass_where_a_dribble_is_as_good_and_none_backwards():
    found = _by_situation()
    assert (6, 7, (16,)) not in found  # a teammate behind: dribbling is better
    assert all(p.passes[0][1] > p.dribble for p in found.values())


def test_a_teammate_on_the_lane_blocks_the_pass_behind_it():
    p = _by_situation()[(14, 14, (2, 6))]
    assert [to for to, _ in p.passes] == [6]  # the lane 14-2 crosses 10 and 6


def test_the_rule_file_lints_clean_but_for_the_order_of_teammate_rules():
    text = format_rule_file(pass_rules(F, teammates=2))
    codes = {d.code for d in lint_text(text)}
    assert codes <= {"W407"}
    assert not {d.code for d in lint_text(format_rule_file(pass_rules(F, teammates=1)))} \
        - {"W407"}


def test_the_engine_over_the_learned_rules_passes_and_falls_back_on_the_dribble():
    base = Engine.from_rule_file(load_rule_file("rules/learned/4x4.etr"))
    e = base.extended(EngineRule(r) for r in pass_rules(F).rules)
    d = e.decide(14, 14, teammates=[6])
    assert (d.move, d.pass_to) == ("pass", 6)
    assert e.decide(14, 14, [9], teammates=[6]).move == "pass"  # 9 is off the lane
    blocked = e.decide(14, 14, [10], teammates=[6])  # the lane 14-6 crosses 10
    assert blocked.move == "dribble" and blocked.rule.condition.teammates == (6,)
    # A teammate behind the ball: no pass pays, the rules without teammates decide.
    assert e.decide(6, 7, teammates=[16]).rule == base.decide(6, 7, [16]).rule


def test_learn_passes_writes_the_file_it_ships(tmp_path):
    runner = CliRunner()
    out = tmp_path / "p.etr"
    result = runner.invoke(cli, ["learn", "passes", "--teammates", "2", "-o", str(out),
                                 "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["rules"] > 0 and summary["lint"] == []
    assert out.read_text(encoding="utf-8") == \
        open("rules/learned/4x4-passes.etr", encoding="utf-8").read()
    mine = tmp_path / "mine.etr"
    mine.write_text("# mine\n", encoding="utf-8")
    refused = runner.invoke(cli, ["learn", "passes", "-o", str(mine)])
    assert refused.exit_code != 0 and mine.read_text(encoding="utf-8") == "# mine\n"

"""etkb.match.metric: rules learned in the own match's metric, and the straight tie order."""

from __future__ import annotations

from pathlib import Path

import pytest

from etkb.engine.core import Engine
from etkb.field import Field
from etkb.lang.lint import lint_text
from etkb.lang.parser import load_rule_file, parse_rule_file, parse_trace
from etkb.lang.printer import format_rule_file, format_trace
from etkb.learner.algorithm.compress import expand
from etkb.mapping.geometry import RCSS
from etkb.match.metric import (
    METRIC_MARK,
    metric_rules,
    straight_ties,
    world_rewards,
    world_rules,
)
from etkb.match.navigation import navigation_mode
from etkb.policy.rules import match_pitch
from etkb.policy.way import ball_way

ROOT = Path(__file__).resolve().parents[2]


def learned_rules_path(name: str) -> Path:
    return ROOT / "rules" / "learned" / f"{name}.etr"


def test_world_rewards_are_the_pitch_homes_and_the_shot_models_chances():
    plain = world_rewards(RCSS, lengths=False)
    assert plain.lengths is None and plain.shots is None
    rw = world_rewards(RCSS, shots=True, goal_worth=6.0)
    assert rw.lengths == (RCSS.cell_length, RCSS.cell_width)
    assert rw.shots is not None and len(rw.shots) == 16
    # a shot from the far row rolls out before the goal; from the middle homes of the
    # second row it scores more often than from their wide neighbours
    assert rw.shots[12] == rw.shots[15] == 0.0
    assert rw.shots[5] > rw.shots[4] and rw.shots[6] > rw.shots[7]
    with pytest.raises(ValueError, match="goal_worth"):
        world_rewards(RCSS, goal_worth=-1.0)


def test_a_tie_is_ordered_so_that_the_engine_tries_the_straightest_step_first():
    # robot 1 beside the ball in 6: 2 is straight at the goal line, 3 diagonal; the
    # engine scans a tie right to left, so 2 goes last
    assert format_trace(straight_ties(parse_trace("<u>2-3</u>-(1<>6-7)"), RCSS, 1, 6)) == \
        "<u>3-2</u>-(1<>6-7)"
    # a walk: robot 13, ball 6, the ball's way is along the diagonal 13-10-... so 10
    # (at the line's heading) is tried before 9 and 14
    walked = straight_ties(parse_trace("<u>10-9-14</u>"), RCSS, 13, 6)
    assert format_trace(walked).endswith("-10</u>")
    assert straight_ties(parse_trace("Goal"), RCSS, 1, 2) == parse_trace("Goal")


def test_the_metric_rules_lint_clean_say_how_they_were_made_and_cover_every_condition():
    rf = metric_rules(RCSS, command="etkb learn metric -o x.etr")
    text = format_rule_file(rf)
    assert text.startswith(METRIC_MARK)
    assert "Regenerate: etkb learn metric -o x.etr" in text
    assert list(lint_text(text, "x.etr", coverage=True)) == []
    traces = expand(parse_rule_file(text))
    assert len(traces) == 16 * 15  # every robot home with every other ball home


def test_in_the_metric_a_dribble_from_the_side_goes_straight_not_diagonal():
    # robot 12 beside the ball in 11: the paper's Tables 2-17 (row 161) dribble it
    # diagonally to 6 first; the even-step rules tie 6, 7 and 8; with steps costed by
    # their length the straight step to 7 is the only best
    metric = Engine.from_rule_file(metric_rules(RCSS), RCSS.grid)
    assert metric.decide(12, 11).ball_to == 7
    even = metric_rules(RCSS, lengths=False)
    assert expand(even)[(12, 11)].ranked()[0] != (parse_trace("7").items[0],)


def test_learn_metric_writes_the_file_overwrites_its_own_and_refuses_others(tmp_path):
    import json

    from click.testing import CliRunner

    from etkb.cli import cli

    runner = CliRunner()
    out = tmp_path / "m.etr"
    args = ["learn", "metric", "--ties", "straight", "-o", str(out), "--json"]
    result = runner.invoke(cli, args)
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["lint"] == [] and summary["rows"] > 100 and summary["ties"] == "straight"
    text = out.read_text(encoding="utf-8")
    assert text.startswith(METRIC_MARK)
    assert f"Regenerate: etkb learn metric --field 4x4 --steps length --ties straight -o " \
           f"{out.as_posix()}" in text
    again = runner.invoke(cli, args)
    assert again.exit_code == 0 and out.read_text(encoding="utf-8") == text
    mine = tmp_path / "mine.etr"
    mine.write_text("# mine\n", encoding="utf-8")
    refused = runner.invoke(cli, ["learn", "metric", "-o", str(mine)])
    assert refused.exit_code != 0 and "was not written by" in refused.output
    assert mine.read_text(encoding="utf-8") == "# mine\n"
    bad = runner.invoke(cli, ["learn", "metric", "--goal-worth", "-1", "-o", str(out)])
    assert bad.exit_code != 0 and "Traceback" not in bad.output


def test_robot_43_beside_the_ball_in_44_on_8x6_dribbles_straight_at_the_goal_in_the_metric():
    # 8 x 6 homes, the ball in 44 (the last row, the column of goal home 4), the robot
    # beside it in 43: the even-step rules tie 36 (straight on), 37 and 35 (diagonals),
    # and the engine, scanning the tie right to left, takes 35, away from the goal's
    # axis, and its way goes 35-26-18-11-4; in the world's metric 36 is the one best
    # move, and the way runs straight up the column, 36-28-20-12-4
    field = Field(8, 6)
    pitch = match_pitch(field)
    metric = Engine.from_rule_file(world_rules(pitch), field)
    old = Engine.from_rule_file(load_rule_file(learned_rules_path("8x6")), field)
    assert metric.decide(43, 44).ball_to == 36
    assert ball_way(metric, 43, 44, ()) == (36, 28, 20, 12, 4, None)
    assert old.decide(43, 44).ball_to == 35  # the old rules' move, which the above refuses
    assert ball_way(old, 43, 44, ()) == (35, 26, 18, 11, 4, None)


def test_the_metric_rules_lever_plays_them_off_the_paper_field_only():
    from etkb.match.play import config_rules
    from etkb.match.sim import MatchConfig

    lever = navigation_mode("paper", {"metric-rules"})
    on86 = MatchConfig(pitch=match_pitch(Field(8, 6)), navigation=lever)
    assert config_rules(on86) is world_rules(on86.pitch)
    assert config_rules(on86, "mine.etr") == "mine.etr"  # a rule file given wins
    assert config_rules(MatchConfig(navigation=lever)) is None  # 4 x 4: Tables 2-17
    assert config_rules(MatchConfig(pitch=on86.pitch)) is None  # without the lever
    # a match with the lever and without it: only the knowledge base's rules differ
    assert not lever.decides


@pytest.mark.parametrize("size", ["8x6", "4x4"])
def test_the_shipped_metric_files_are_what_the_lever_plays(size):
    # rules/learned/WxH-metric.etr is what `etkb learn metric --field WxH --ties
    # straight` writes (its header's command), byte for byte
    width, height = (int(v) for v in size.split("x"))
    pitch = match_pitch(Field(width, height))
    shipped = learned_rules_path(f"{size}-metric").read_text(encoding="utf-8")
    assert shipped == format_rule_file(world_rules(pitch))

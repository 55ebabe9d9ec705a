"""Smoke runs of the real learner pipeline on tiny budgets, through the library and the CLI."""

from __future__ import annotations

import json

from click.testing import CliRunner

from etkb.cli import cli
from etkb.learner.studies.obstacles import compare_layouts, summarise
from etkb.learner.studies.reproduction import CLASSES, compare
from etkb.stages.learning import reproduce_stage


def test_reproduce_stage_quick_writes_its_artefacts(tmp_path):
    s = reproduce_stage(tmp_path, seed=0, quick=True)
    for rel in s["artefacts"].values():
        assert (tmp_path / rel).is_file()
    assert s["paper_rows"] == 211 and s["rows"] > 0
    assert s["agreement"]["apart_top1"].endswith("/148")
    assert set(s["figure4_paper"]) == {"1", "2", "3", "4", "5"}


def test_comparison_with_the_paper_matches_the_measured_figures():
    h = compare().headline()
    assert h["apart_top1"] == "147/148"
    top = int(h["apart_ties_exact"].split("/")[0])
    assert top >= 79
    assert h["uncovered_conditions"] == 10 and h["duplicate_conditions"] == 1
    classes = h["apart_disagreement_classes"]
    assert set(classes) == set(CLASSES)
    printed = int(h["apart_ties_exact_printed_underlines"].split("/")[0])
    assert sum(classes.values()) == 148 - printed


def test_obstacle_study_classifies_every_layout():
    results = compare_layouts(40, seed=1)
    s = summarise(results)
    assert s["layouts"] == 40
    assert s["optimal"] + s["longer"] + s["stuck"] + s["loop"] == 40
    assert all(r.rules_steps is None or r.rules_steps >= r.optimal_steps for r in results)


def test_cli_figure3_and_figure4_write_csv_and_png(tmp_path):
    runner = CliRunner()
    r = runner.invoke(cli, ["learn", "figure3", "--episodes", "300", "--out", str(tmp_path),
                            "--no-progress", "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["episodes"] == 300
    r = runner.invoke(cli, ["learn", "figure4", "--episodes", "200", "--seeds", "2",
                            "--eval-every", "100", "--config", "glie-q-lambda",
                            "--out", str(tmp_path), "--no-progress"])
    assert r.exit_code == 0, r.output
    for name in ("figure3.csv", "figure3.png", "figure4_glie-q-lambda.csv",
                 "figure4_glie-q-lambda.png", "figure4_glie-q-lambda_optimal.csv"):
        assert (tmp_path / name).is_file()


def test_cli_solve_prints_the_trace_and_refuses_bad_homes():
    runner = CliRunner()
    r = runner.invoke(cli, ["learn", "solve", "--robot", "1", "--ball", "12", "--json"])
    assert r.exit_code == 0 and json.loads(r.output)["trace"] == "<u>6-2</u>-5"
    r = runner.invoke(cli, ["learn", "solve", "--robot", "1", "--ball", "1"])
    assert r.exit_code != 0 and "robot and ball must be on different homes" in r.output
    assert "Traceback" not in r.output


def test_cli_rules_writes_a_lint_clean_file(tmp_path):
    out = tmp_path / "x.etr"
    r = CliRunner().invoke(cli, ["learn", "rules", "--out", str(out), "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["lint"] == [] and out.is_file()



def test_cli_reports_an_unwritable_folder_without_a_traceback():
    r = CliRunner().invoke(cli, ["learn", "figure3", "--episodes", "5", "--no-progress",
                                 "--out", "/proc/no-such-folder"])
    assert r.exit_code == 1 and "Error:" in r.output and "Traceback" not in r.output


def test_cli_rules_on_a_bigger_field_lints_clean_and_its_first_tiers_are_optimal(tmp_path):
    import numpy as np

    from etkb.field import Field
    from etkb.lang.parser import parse_rule_file
    from etkb.lang.syntax import Home
    from etkb.learner.algorithm.compress import expand
    from etkb.learner.algorithm.mdp import HalfFieldMDP
    from etkb.learner.algorithm.values import optimal_actions, value_iteration

    out = tmp_path / "6x5.etr"
    r = CliRunner().invoke(cli, ["learn", "rules", "--field", "6x5", "--out", str(out),
                                 "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["lint"] == []
    mdp = HalfFieldMDP(Field(6, 5))
    q = value_iteration(mdp)
    best = optimal_actions(q, mdp.tables)
    traces = expand(parse_rule_file(out.read_text(), path=str(out)))
    checked = 0
    for (robot, ball), trace in traces.items():
        if mdp.terminal(robot, ball):
            continue
        s = mdp.index(robot, ball)
        want = {t.target for t in mdp.transitions(robot, ball) if best[s, t.action]}
        first = {x.number if isinstance(x, Home) else robot for x in trace.ranked()[0]}
        assert first == want, (robot, ball)
        checked += 1
    assert checked == sum(1 for s in mdp.tables.starts if np.isfinite(q[s].max()))

"""What a newcomer reads: the first queries, hints, "wrote" lines and tables that explain
themselves, and one spelling for each option. Each test reads the output."""

from __future__ import annotations

import json
import os
import re

import pytest
from click.testing import CliRunner

from etkb.cli import cli
from etkb.lang.paper import paper_rules_path


@pytest.fixture
def run(tmp_path):
    """The CLI in an empty folder, as a newcomer first meets it."""
    old = os.getcwd()
    os.chdir(tmp_path)
    runner = CliRunner()
    try:
        yield lambda *args: runner.invoke(cli, list(args), catch_exceptions=False)
    finally:
        os.chdir(old)


def test_the_first_query_in_an_empty_folder_answers_from_the_papers_tables(run, tmp_path):
    out = run("decide", "--robot", "1", "--ball", "12", "--occupied", "6")
    assert out.exit_code == 0, out.output
    first, second = out.output.splitlines()[:2]
    assert first.startswith("note: no knowledge base etkb.sqlite here, so the paper's Tables "
                            "2-17 decide") and "etkb kb init --paper" in first
    assert second == "walk: the robot to 2"
    why = run("explain", "--robot", "1", "--ball", "12")
    assert why.exit_code == 0 and "matched row 3" in why.output
    assert not (tmp_path / "etkb.sqlite").exists()  # a query creates nothing


def test_the_fallback_note_leaves_json_clean(run):
    out = CliRunner().invoke(
        cli, ["decide", "--robot", "1", "--ball", "12", "--json"])
    assert out.exit_code == 0 and json.loads(out.stdout)["row"] == 3
    assert "paper's Tables 2-17" in out.stderr


def test_a_named_knowledge_base_that_is_missing_stays_an_error(run):
    out = run("decide", "--robot", "1", "--ball", "12", "--kb", "typo.sqlite")
    assert out.exit_code == 1 and "typo.sqlite: no such knowledge base" in out.output


def test_learning_needs_a_knowledge_base_and_says_how_to_make_one(run):
    out = run("decide", "--robot", "1", "--ball", "16", "--learn")
    assert out.exit_code == 1 and "etkb kb init --paper" in out.output
    assert "--rules" not in out.output  # --learn does not take it
    miss = run("decide", "--robot", "1", "--ball", "16")
    assert miss.exit_code == 3
    assert "hint: to learn a rule for this situation, create a knowledge base (`etkb kb init " \
           "--paper`)" in miss.output


@pytest.mark.parametrize("command", [["kb", "stats"], ["kb", "list"], ["kb", "export"],
                                     ["kb", "diff", str(paper_rules_path())]])
def test_kb_commands_suggest_only_options_they_take(run, command):
    out = run(*command, "--kb", "missing.sqlite")
    assert out.exit_code == 1
    assert "`etkb kb init --paper --kb missing.sqlite`" in out.output
    assert "--rules" not in out.output


def test_the_cli_names_a_move_as_python_does(run):
    run("kb", "init", "--paper")
    out = run("decide", "--robot", "2", "--ball", "6")  # row 19: the swap 2<>6
    data = json.loads(run("decide", "--robot", "2", "--ball", "6", "--json").output)
    assert data["move"] == "joint" and out.output.startswith("joint: the ball to 2, the robot "
                                                             "to 6")
    assert run("decide", "--robot", "6", "--ball", "7").output.startswith("dribble: ")


def test_ties_print_as_the_rule_files_write_them(run, tmp_path):
    # one default everywhere a person reads a trace: the paper's <u>6-2</u>
    rules = tmp_path / "r.etr"
    rules.write_text("row 3: robot 1 ball 12 -> [6-2]-5\n")
    assert run("fmt", str(rules)).exit_code == 0
    assert "<u>6-2</u>-5" in rules.read_text()
    assert "trace: <u>6-2</u>-5" in run("decide", "--robot", "1", "--ball", "12").output
    assert "trace: <u>6-2</u>-5" in run("explain", "--robot", "1", "--ball", "12").output
    assert "<u>6-2</u>-5" in run("show", str(rules)).output
    # programs read JSON, which keeps the markup-free spelling
    assert json.loads(run("decide", "--robot", "1", "--ball", "12", "--json").stdout)[
        "trace"] == "[6-2]-5"


def test_explain_says_each_learning_setting_once(run):
    run("kb", "init", "--paper")
    assert run("decide", "--robot", "1", "--ball", "16", "--learn").exit_code == 0
    line = next(x for x in run("explain", "--robot", "1", "--ball", "16").output.splitlines()
                if x.startswith("learning run:"))
    assert line.count("metric euclidean") == 1, line


def test_learn_solve_names_each_part(run):
    out = run("learn", "solve", "--robot", "1", "--ball", "12", "--occupied", "2,6")
    assert out.exit_code == 0
    lines = out.output.splitlines()
    assert lines[0] == "robot 1 ball 12, occupied 2, 6"
    assert lines[1] == "trace: 5"
    assert lines[2].startswith("tier  homes  value")
    assert re.fullmatch(r"\s+1\s+5\s+-4", lines[3])
    assert lines[4].startswith("greedy rollout (robot/ball each step): 1/12 5/12")


def test_learn_optimal_lists_every_file_it_wrote(run, tmp_path):
    out = run("learn", "optimal", "--field", "2x2", "--seeds", "1", "--out", "o",
              "--no-progress")
    assert out.exit_code == 0, out.output
    wrote = next(x for x in out.output.splitlines() if x.startswith("wrote "))
    listed = {os.path.basename(p) for p in wrote[len("wrote "):].split(", ")}
    assert listed == {p.name for p in (tmp_path / "o").iterdir() if p.name != "etkb-files.json"}
    assert "optimal.json" in listed


def test_a_rule_file_is_written_with_output_everywhere_and_the_old_out_still_works(run, tmp_path):
    new = run("learn", "rules", "--field", "2x3", "-o", "a.etr")
    old = run("learn", "rules", "--field", "2x3", "--out", "b.etr")
    assert new.exit_code == old.exit_code == 0
    assert (tmp_path / "a.etr").read_text() == (tmp_path / "b.etr").read_text()
    both = run("learn", "rules", "--field", "2x3", "-o", "a.etr", "--out", "b.etr")
    assert both.exit_code == 2 and "--out is its old name" in both.output
    for command in (["learn", "rules"], ["learn", "reproduction"], ["learn", "exact"],
                    ["learn", "situations"], ["mirror"], ["kb", "export"]):
        text = run(*command, "--help").output
        assert "-o, --output FILE" in text, command
        assert "--out " not in text, command  # the old spelling is hidden


def test_out_is_declared_once():
    import pathlib

    import etkb.cli

    root = pathlib.Path(etkb.cli.__file__).parent
    spelled = {p.name: p.read_text().count('"--out"') for p in root.glob("*.py")}
    assert {k: v for k, v in spelled.items() if v} == {"options.py": 2}


def test_rcss_decision_counts_add_up():
    from etkb.rcss.results import decisions_text

    text = decisions_text(116, 112, 0, 0)
    assert text.startswith("116 decisions: 112 answered by the knowledge base, 0 missed, 4 "
                           "not asked of it")
    assert decisions_text(1, 1, 0, 0) == "1 decision: 1 answered by the knowledge base, " \
                                         "0 missed"
    assert "(1 loop)" in decisions_text(3, 1, 2, 1)

"""The command line says what it did, in one dialect: misses and their hint and exit
status, learned rules by id, one tier numbering, paths that open, no Python reprs."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from etkb.cli import cli
from etkb.lang.paper import paper_rules_path

REPR = re.compile(r"\{'|\['|\(\d+, \d+\)|np\.|array\(")


@pytest.fixture()
def run(runner, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no rules/ folder here: shipped files must still open
    return lambda *args, **kw: runner.invoke(cli, list(args), **kw)


def test_a_miss_exits_3_with_a_hint_and_learning_announces_the_rule(run):
    run("kb", "init", "--paper")
    miss = run("decide", "--robot", "1", "--ball", "16", "--json")
    assert miss.exit_code == 3
    data = json.loads(miss.output)
    assert not data["legal"] and "--learn" in data["hint"] and data["learned"] is None
    learned = run("decide", "--robot", "1", "--ball", "16", "--learn", "--json")
    assert learned.exit_code == 0
    got = json.loads(learned.output)
    assert got["learned"]["kb_rule"] == got["kb_rule"] == 212
    assert got["learned"]["rule"].startswith("rule: robot 1 ball 16 -> ")
    assert got["row"] is None and got["tier"] == 1 and got["hint"] is None
    # Asked again, the rule is a hit: nothing learned, no hint.
    again = json.loads(run("decide", "--robot", "1", "--ball", "16", "--learn", "--json").output)
    assert again["learned"] is None and again["kb_rule"] == 212


def test_sources_are_paths_that_open_from_here(run):
    run("kb", "init", "--paper")
    text = run("decide", "--robot", "1", "--ball", "12").output
    (shown,) = re.findall(r"\(([^()]+\.etr):17\)", text)
    assert Path(shown).is_file() and Path(shown).samefile(paper_rules_path())
    data = json.loads(run("decide", "--robot", "1", "--ball", "12", "--json").output)
    assert Path(data["file"]).samefile(paper_rules_path()) and data["line"] == 17


def test_explain_and_solve_speak_words_not_reprs(run):
    run("kb", "init", "--paper")
    run("decide", "--robot", "1", "--ball", "16", "--learn")
    why = run("explain", "--robot", "1", "--ball", "16")
    assert why.exit_code == 0 and "learning run:" in why.output
    assert not REPR.search(why.output), why.output
    solve = run("learn", "solve", "--robot", "1", "--ball", "12", "--occupied", "6,7")
    assert solve.exit_code == 0 and not REPR.search(solve.output), solve.output
    one = run("learn", "solve", "--robot", "1", "--ball", "12", "--occupied", "6,7", "--json")
    two = run("learn", "solve", "--robot", "1", "--ball", "12", "--occupied", "6",
              "--occupied", "7", "--json")
    assert json.loads(one.output) == json.loads(two.output)
    obstacles = run("learn", "obstacles", "--layouts", "20")
    assert obstacles.exit_code == 0 and not REPR.search(obstacles.output), obstacles.output


@pytest.mark.parametrize("command", [["decide"], ["explain"], ["learn", "solve"]])
def test_every_situation_command_takes_the_same_options(runner, command):
    help_text = runner.invoke(cli, [*command, "--help"]).output
    for option in ("--robot", "--ball", "--occupied"):
        assert option in help_text

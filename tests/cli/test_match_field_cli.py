"""A 10 x 7 field end to end through the command line: learn -> rules -> KB -> engine -> match.

And the refusals: rules or a knowledge base of another field, and a field the
learner cannot use.
"""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from etkb.cli import cli
from etkb.lang.paper import paper_rules_path


def run(*args: str) -> object:
    return CliRunner().invoke(cli, list(args))


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    """``etkb learn rules --field 10x7`` and a knowledge base for 10 x 7 filled from it."""
    root = tmp_path_factory.mktemp("field10x7")
    rules = root / "10x7.etr"
    r = run("learn", "rules", "--field", "10x7", "--out", str(rules), "--json")
    assert r.exit_code == 0, r.output  # the rule file lints clean, coverage included
    assert json.loads(r.output)["lint"] == []
    kb = root / "kb.sqlite"
    r = run("kb", "init", "--field", "10x7", "--kb", str(kb))
    assert r.exit_code == 0, r.output
    r = run("kb", "import", str(rules), "--kb", str(kb))
    assert r.exit_code == 0, r.output
    return rules, kb


def test_a_10x7_match_plays_from_the_learned_rules_and_knowledge_base(learned, tmp_path):
    rules, kb = learned
    out = tmp_path / "match"
    r = run("match", "--field", "10x7", "--rules", str(rules), "--kb", str(kb), "--ticks", "400",
            "--out", str(out), "--json")
    assert r.exit_code == 0, r.output
    data = json.loads(r.output)
    s = data["summary"]
    assert data["field"] == "10x7" and data["goals"] == [5, 6]
    assert s["decisions"] == 800 and s["attacks"] > 0 and s["hits"] > 0
    assert s["kb_rules_before"] >= 1000
    log = json.loads((out / "match.json").read_text())
    pitch = log["header"]["config"]["pitch"]
    assert pitch["grid"] == [10, 7] and pitch["goal_width"] == pytest.approx(13.6)
    homes = {h for t in log["ticks"] for h in t["homes"]}
    assert max(homes) > 64  # homes past a 64-bit mask take part
    assert (out / "replay.html").exists() and (out / "figure5.png").exists()


def test_without_rules_a_10x7_match_learns_its_own(tmp_path):
    r = run("match", "--field", "10x7", "--decider", "engine", "--ticks", "100", "--out",
            str(tmp_path))
    assert r.exit_code == 0, r.output
    assert "field 10x7 (goal homes 5 6, goal mouth 13.6 m)" in r.output


def test_match_compare_on_10x7(learned):
    rules, _ = learned
    r = run("match", "compare", "--field", "10x7", "--rules", str(rules), "--matches", "2",
            "--ticks", "80", "--rivals", "zones", "--workers", "1", "--json")
    assert r.exit_code == 0, r.output
    data = json.loads(r.output)
    assert data["command"].endswith("--field 10x7")
    (c,) = data["comparisons"]
    assert c["config"]["pitch"]["grid"] == [10, 7]
    assert {row["decider"] for row in c["rows"]} == {"kb", "engine", "straight", "random"}


def test_rules_and_knowledge_bases_of_another_field_are_refused(learned, tmp_path):
    rules, kb = learned
    r = run("match", "--field", "10x7", "--rules", str(paper_rules_path()), "--ticks", "10",
            "--out", str(tmp_path / "a"))
    assert r.exit_code == 1 and "written for the field 4x4 goal 2 3" in r.output
    assert "Traceback" not in r.output
    r = run("match", "--rules", str(rules), "--decider", "engine", "--ticks", "10",
            "--out", str(tmp_path / "b"))
    assert r.exit_code == 1 and "written for the field 10x7 goal 5 6" in r.output
    r = run("match", "--kb", str(kb), "--ticks", "10", "--out", str(tmp_path / "c"))
    assert r.exit_code == 1 and "written for the field 10x7 goal 5 6, not 4x4" in r.output
    r = run("kb", "import", str(paper_rules_path()), "--kb", str(kb))
    assert r.exit_code == 1 and "nothing imported" in r.output
    r = run("match", "compare", "--field", "6x5", "--rules", str(rules), "--matches", "1",
            "--ticks", "10", "--workers", "1")
    assert r.exit_code == 1 and "written for the field 10x7" in r.output


def test_a_field_the_learner_cannot_use_is_a_clear_error(tmp_path):
    r = run("match", "--field", "16x16", "--ticks", "10", "--out", str(tmp_path / "a"))
    assert r.exit_code == 1 and "at most 150 homes" in r.output and "Traceback" not in r.output
    r = run("match", "--field", "16x16", "--decider", "engine", "--ticks", "10",
            "--out", str(tmp_path / "b"))
    assert r.exit_code == 1 and "give a rule file written for 16x16" in r.output
    # Without learning or rules a big field plays.
    r = run("match", "--field", "16x16", "--decider", "straight", "--ticks", "10",
            "--out", str(tmp_path / "c"))
    assert r.exit_code == 0, r.output
    r = run("match", "--field", "4x4", "--goals", "1,3", "--ticks", "10",
            "--out", str(tmp_path / "d"))
    assert r.exit_code == 1 and "adjacent" in r.output
    r = run("match", "--field", "20x20", "--out", str(tmp_path / "e"))
    assert r.exit_code == 2 and "'--field'" in r.output

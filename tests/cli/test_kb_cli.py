"""``etkb kb``, ``etkb decide`` and ``etkb explain`` through the CLI runner."""

import json

import pytest
from click.testing import CliRunner

from etkb.cli import cli
from etkb.lang.paper import paper_rules_path


@pytest.fixture
def run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()

    def invoke(*args):
        return runner.invoke(cli, list(args), catch_exceptions=False)
    return invoke


def test_init_with_the_paper_then_decide_row_3(run):
    assert run("kb", "init", "--paper").exit_code == 0
    out = run("decide", "--robot", "1", "--ball", "12", "--occupied", "2")
    assert out.exit_code == 0 and out.output.startswith("walk: the robot to 6")
    assert "row 3" in out.output


def test_decide_json_gives_the_move_and_the_rule(run):
    run("kb", "init", "--paper")
    data = json.loads(run("decide", "--robot", "2", "--ball", "6", "--json").output)
    assert (data["ball_to"], data["robot_to"], data["row"], data["move"]) == (2, 6, 19, "joint")
    assert data["tier"] == 1 and "tier 1:" in data["explanation"]  # one numbering
    assert data["learned"] is None and data["hint"] is None


def test_decide_from_a_rule_file_without_a_kb(run):
    out = run("decide", "--robot", "1", "--ball", "12", "--occupied", "2,6",
              "--rules", str(paper_rules_path()))
    assert out.exit_code == 0 and out.output.startswith("walk: the robot to 5")


def test_decide_with_learn_stores_the_rule_and_explain_shows_its_values(run):
    run("kb", "init", "--paper")
    miss = run("decide", "--robot", "1", "--ball", "16")
    assert miss.exit_code == 3 and miss.output.startswith("no legal move")
    assert "hint: `etkb decide --robot 1 --ball 16 --learn` learns a rule" in miss.output
    learned = run("decide", "--robot", "1", "--ball", "16", "--learn")
    assert learned.exit_code == 0
    assert learned.output.startswith("learned knowledge-base rule 212 and stored it in "
                                     "etkb.sqlite: rule: robot 1 ball 16 -> ")
    assert "\nwalk: the robot to " in learned.output
    why = run("explain", "--robot", "1", "--ball", "16").output
    assert "learned by value-iteration" in why and "values behind each tier" in why
    stats = json.loads(run("kb", "stats", "--json").output)
    assert (stats["rules"], stats["learned_rules"], stats["covered"]) == (212, 1, 231)


def test_export_import_and_diff_round_trip(run, tmp_path):
    run("kb", "init", "--paper")
    assert run("kb", "export", "-o", "out.etr").exit_code == 0
    assert run("kb", "init", "--kb", "b.sqlite").exit_code == 0
    assert "211 rules added" in run("kb", "import", "out.etr", "--kb", "b.sqlite").output
    same = run("kb", "diff", "b.sqlite")
    assert same.exit_code == 0 and "no differences" in same.output
    (tmp_path / "one.etr").write_text("rule: robot 1 ball 16 -> 6-[2-5]\n", encoding="utf-8")
    differs = run("kb", "diff", "one.etr")
    assert differs.exit_code == 1 and "+ robot 1 ball 16 -> 6-<u>2-5</u>" in differs.output


def test_list_by_condition(run):
    run("kb", "init", "--paper")
    out = run("kb", "list", "--robot", "16", "--ball", "5", "--json")
    assert [r["rule"].split(":")[0] for r in json.loads(out.output)] == ["row 206", "row 208"]


@pytest.mark.parametrize("args,message", [
    (("decide", "--robot", "1", "--ball", "12", "--kb", "none.sqlite"),
     "none.sqlite: no such knowledge base"),
    (("decide", "--robot", "0", "--ball", "12"), "robot must be a home 1..16"),
    (("decide", "--robot", "1", "--ball", "12", "--occupied", "x"), "must be home numbers"),
])
def test_errors_are_a_message_and_a_non_zero_exit(run, args, message):
    run("kb", "init", "--paper")
    out = CliRunner().invoke(cli, list(args))
    assert out.exit_code != 0 and message in out.output and "Traceback" not in out.output


def test_a_file_with_an_error_imports_nothing_from_the_cli(run, tmp_path):
    run("kb", "init")
    (tmp_path / "bad.etr").write_text("rule: robot 1 ball 16 -> 2\nrule: robot 1 ball 15 -> 14\n",
                                      encoding="utf-8")
    out = CliRunner().invoke(cli, ["kb", "import", "bad.etr"])
    assert out.exit_code == 1 and "nothing imported" in out.output
    assert json.loads(run("kb", "stats", "--json").output)["rules"] == 0

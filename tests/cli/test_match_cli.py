"""``etkb match`` and ``etkb match compare`` through the CLI runner."""

import json

from click.testing import CliRunner

from etkb.cli import cli


def test_match_writes_the_replay_and_the_log(tmp_path):
    out = tmp_path / "m"
    result = CliRunner().invoke(cli, ["match", "--seed", "0", "--ticks", "60", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert (out / "replay.html").exists() and (out / "match.json").exists()
    assert "goals:" in result.output and "knowledge base:" in result.output
    log = json.loads((out / "match.json").read_text())
    assert len(log["ticks"]) == 60 and log["header"]["seed"] == 0


def test_match_json_summary_names_the_files(tmp_path):
    result = CliRunner().invoke(cli, ["match", "--seed", "1", "--ticks", "30", "--json",
                                      "--decider", "straight", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["summary"]["decider"] == "straight" and data["summary"]["ticks"] == 30
    assert data["files"]["replay"].endswith("replay.html")


def test_the_same_seed_from_the_cli_writes_the_same_log(tmp_path):
    logs = []
    for name in ("a", "b"):
        out = tmp_path / name
        CliRunner().invoke(cli, ["match", "--seed", "5", "--ticks", "80", "--out", str(out)])
        logs.append((out / "match.json").read_bytes())
    assert logs[0] == logs[1]


def test_compare_prints_the_table_with_the_command_that_makes_it(tmp_path):
    result = CliRunner().invoke(cli, ["match", "compare", "--matches", "2", "--ticks", "40",
                                      "--rivals", "zones", "--workers", "1",
                                      "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "etkb match compare --matches 2 --seed 0 --ticks 40 --rivals zones" in result.output
    assert "| kb |" in result.output and "| straight |" in result.output
    saved = json.loads((tmp_path / "comparison.json").read_text())
    assert saved["comparisons"][0]["scenario"] == "zones"


def test_bad_input_is_a_message_and_a_non_zero_exit(tmp_path):
    result = CliRunner().invoke(cli, ["match", "--ticks", "0", "--out", str(tmp_path)])
    assert result.exit_code != 0 and "Traceback" not in result.output
    missing = CliRunner().invoke(cli, ["match", "--rules", str(tmp_path / "nope.etr")])
    assert missing.exit_code != 0 and "does not exist" in missing.output
    broken = tmp_path / "broken.etr"
    broken.write_text("row 1: robot 1 ball -> 2\n")
    bad = CliRunner().invoke(cli, ["match", "--decider", "engine", "--rules", str(broken),
                                   "--ticks", "5", "--out", str(tmp_path / "o")])
    assert bad.exit_code == 1 and "Error:" in bad.output and bad.exception is not None
    assert isinstance(bad.exception, SystemExit)


def test_several_rule_files_of_one_field_are_read_in_order(tmp_path):
    from etkb.lang.paper import paper_rules_path

    extra = tmp_path / "extra.etr"
    # Robot 1 ball 12 with 2 occupied: the paper's row 3 walks to 6; the extra rule to 5.
    extra.write_text("field 4x4 goal 2 3\nrule: robot 1 ball 12 occupied 2 -> 5-6\n",
                     encoding="utf-8")
    result = CliRunner().invoke(cli, ["match", "compare", "--matches", "2", "--ticks", "30",
                                      "--rivals", "zones", "--decider", "engine", "--workers",
                                      "1", "--rules", str(paper_rules_path()), "--rules",
                                      str(extra), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert f"--rules {paper_rules_path()} --rules {extra}" in data["command"]
    from etkb.field import DEFAULT_FIELD as field
    from etkb.match.play import match_engine, rules_for

    engine = match_engine(field, rules_for(field, (str(paper_rules_path()), str(extra))))
    d = engine.decide(1, 12, [2])
    assert d.robot_to == 5 and d.source[0] == str(extra)
    assert engine.decide(1, 12).rule_id == 3


def test_rule_files_of_different_fields_are_refused_with_both_named(tmp_path):
    from etkb.lang.paper import paper_rules_path

    other = tmp_path / "8x6.etr"
    other.write_text("field 8x6\nrule: robot 1 ball 12 -> 2\n", encoding="utf-8")
    for command in (["match", "compare", "--matches", "1", "--ticks", "5", "--workers", "1"],
                    ["match", "--ticks", "5", "--out", str(tmp_path / "m")]):
        result = CliRunner().invoke(cli, [*command, "--rules", str(paper_rules_path()),
                                          "--rules", str(other)])
        assert result.exit_code != 0 and "Traceback" not in result.output
        assert "rule files of different fields never mix" in result.output
        assert str(other) in result.output and "4x4" in result.output and "8x6" in result.output

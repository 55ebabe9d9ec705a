"""``etkb lint``, ``etkb fmt`` and ``etkb show`` through click's runner."""

import json
import os

import pytest

from etkb.cli import cli
from etkb.lang.paper import paper_rules_path
from tests.support import write

CLEAN = "field 4x4 goal 2 3\nrow 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n"




def test_lint_exits_0_on_a_clean_file(runner, tmp_path):
    result = runner.invoke(cli, ["lint", write(tmp_path, CLEAN)])
    assert result.exit_code == 0 and result.output.strip().endswith("0 errors, 0 warnings")


def test_lint_exits_0_on_the_papers_tables_which_have_only_warnings(runner):
    result = runner.invoke(cli, ["lint", str(paper_rules_path())])
    assert result.exit_code == 0
    assert " W302 " in result.output and " E" not in result.output.replace("0 errors", "")


def test_lint_exits_1_on_an_error_and_prints_path_line_col_code(runner, tmp_path):
    path = write(tmp_path, "row 1: robot 6 ball 6-7 -> 2\n")
    result = runner.invoke(cli, ["lint", path])
    assert result.exit_code == 1
    assert f"{path}:1:8: E102 the robot's home 6 is among the ball homes 6-7" in result.output


def test_lint_json_lists_every_diagnostic_with_its_fields(runner, tmp_path):
    path = write(tmp_path, "row 1: robot 1 ball 12 -> 6-2\n")
    result = runner.invoke(cli, ["lint", "--format", "json", path])
    (d,) = json.loads(result.output)
    assert d["code"] == "W202" and d["severity"] == "warning"
    assert (d["path"], d["line"], d["column"]) == (path, 1, 27)


def test_lint_coverage_adds_missing_conditions(runner, tmp_path):
    result = runner.invoke(cli, ["lint", "--coverage", write(tmp_path, CLEAN)])
    assert result.exit_code == 0 and "W601 no rule for robot 16 ball 15" in result.output


def test_lint_usage_errors_exit_2(runner, tmp_path):
    assert runner.invoke(cli, ["lint"]).exit_code == 2
    assert runner.invoke(cli, ["lint", "--format", "xml", write(tmp_path, CLEAN)]).exit_code == 2


@pytest.mark.parametrize("garbage", [
    bytes(range(256)) * 4,
    b"row 3: robot 1 ball 12 -> <u>6-2\nrow 4: robot",
    b"(" * 1000 + b"\n" + b"rule: robot 1 ball 2 -> 1 count " + b"(" * 1000 + b"1",
    b"row 1: robot 1 ball 2 -> " + b"1-" * 5_000_000 + b"1\n",
    b"\x00\x00\n\r\n\t\f",
])
def test_garbage_gives_diagnostics_and_exit_1_never_a_traceback(runner, tmp_path, garbage):
    result = runner.invoke(cli, ["lint", write(tmp_path, garbage)])
    assert result.exit_code == 1
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert "Traceback" not in result.output and " E0" in result.output


def test_lint_a_missing_file_is_an_error_not_a_traceback(runner, tmp_path):
    result = runner.invoke(cli, ["lint", str(tmp_path / "nope.etr")])
    assert result.exit_code == 1 and "E002 cannot read the file" in result.output


def test_fmt_rewrites_to_canonical_form_and_collapses_blank_lines(runner, tmp_path):
    path = write(tmp_path, "\n\nfield   4x4 goal 2 3\n\n\n\nrow 3 :robot 1 ball 12->[6-2] -5  "
                           "count 2 x 1 = 2\n\n")
    result = runner.invoke(cli, ["fmt", path])
    assert result.exit_code == 0 and "reformatted" in result.output
    assert open(path, encoding="utf-8").read() == CLEAN.replace("goal 2 3\n", "goal 2 3\n\n")
    assert runner.invoke(cli, ["fmt", "--check", path]).exit_code == 0


def test_fmt_plain_style_writes_brackets_and_x(runner, tmp_path):
    path = write(tmp_path, CLEAN)
    runner.invoke(cli, ["fmt", "--style", "plain", path])
    assert "-> [6-2]-5 count 2x1=2" in open(path, encoding="utf-8").read()


def test_fmt_check_names_files_that_would_change_and_exits_1(runner, tmp_path):
    good, bad = write(tmp_path, CLEAN, "good.etr"), write(tmp_path, CLEAN + "\n\n", "bad.etr")
    result = runner.invoke(cli, ["fmt", "--check", good, bad])
    assert result.exit_code == 1
    assert f"would reformat {bad}" in result.output and good not in result.output
    assert open(bad, encoding="utf-8").read() == CLEAN + "\n\n"


def test_fmt_check_passes_on_the_papers_tables(runner):
    assert runner.invoke(cli, ["fmt", "--check", str(paper_rules_path())]).exit_code == 0


def test_fmt_refuses_a_file_that_does_not_parse(runner, tmp_path):
    result = runner.invoke(cli, ["fmt", write(tmp_path, "row 1: robot\n")])
    assert result.exit_code == 1 and "expected" in result.output
    assert "Traceback" not in result.output


def test_show_json_gives_the_documented_fields(runner):
    result = runner.invoke(cli, ["show", str(paper_rules_path()), "--format", "json"])
    records = json.loads(result.output)
    assert len(records) == 211
    assert set(records[0]) == {"id", "line", "robot", "balls", "occupied", "free", "contested",
                               "teammates", "trace", "tiers", "goal", "count"}
    by_id = {r["id"]: r for r in records}
    assert by_id[3]["trace"] == "[6-2]-5" and by_id[3]["tiers"] == [[6, 2], [5]]
    assert by_id[19]["tiers"][0] == [2]  # 2<>6: the ball goes to the robot's home
    assert by_id[5]["tiers"] == [] and by_id[5]["goal"] is True and by_id[3]["goal"] is False
    assert by_id[1]["balls"] == [3, 4, 7, 8] and by_id[1]["count"] == 4
    assert by_id[1]["line"] == open(paper_rules_path()).read().splitlines().index(
        "row 1: robot 1 ball 3-4-7-8 -> 2-6-5 count 1+1+1+1=4") + 1


def test_show_json_lists_occupancy_and_null_id_and_count(runner, tmp_path):
    path = write(tmp_path, "rule: robot 6 ball 7 occupied 2 3 free 4 -> [11-10]-8\n")
    (record,) = json.loads(runner.invoke(cli, ["show", path, "--format", "json"]).output)
    assert (record["id"], record["count"], record["occupied"], record["free"]) == \
        (None, None, [2, 3], [4])


def test_show_text_prints_one_line_per_rule(runner):
    result = runner.invoke(cli, ["show", str(paper_rules_path())])
    assert result.exit_code == 0 and len(result.output.splitlines()) == 211


def test_show_a_file_with_a_syntax_error_exits_1_with_the_caret(runner, tmp_path):
    result = runner.invoke(cli, ["show", write(tmp_path, "row 1: robot 1 ball\n")])
    assert result.exit_code == 1 and "^" in result.output


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_lint_refuses_an_endless_file_instead_of_hanging(runner):
    result = runner.invoke(cli, ["lint", "/dev/zero"])
    assert result.exit_code == 1
    assert "E002 cannot read the file: a character device, not a regular" in result.output

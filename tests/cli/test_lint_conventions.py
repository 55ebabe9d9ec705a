"""`etkb lint` and `etkb fmt` as ruff and flake8 users expect them: selection, noqa,
settings in pyproject.toml, folders, stdin, end positions, SARIF, --diff."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import pytest

from etkb.cli import cli
from etkb.lang.lint import lint_text
from etkb.lang.paper import paper_rules_path
from etkb.lang.selection import Selection, filter_findings, parse_codes
from tests.support import write

RULES = Path(paper_rules_path()).parent.parent  # the shipped rules/ folder
# W202 (neighbour 9 of ball home 5 left out) and W302 (count 2 for a trace with no tie).
TWO = "row 7: robot 1 ball 5 -> 2-6-1<>5 count 2\n"


def codes(output: str) -> list[str]:
    return [line.split(": ")[1].split()[0] for line in output.splitlines()
            if line.count(":") >= 3 and not line.startswith(" ")]


def test_select_a_code_over_a_folder(runner):
    result = runner.invoke(cli, ["lint", "--select", "W202", str(RULES)])
    assert result.exit_code == 0
    found = codes(result.output)
    assert found and set(found) == {"W202"}
    # every shipped rule file: the paper's tables and each learned one (the folder walk
    # finds them all, however many the project ships)
    shipped = sorted(RULES.rglob("*.etr"))
    assert len(shipped) >= 6
    assert f"{len(shipped)} files:" in result.output


def test_prefixes_ignore_and_extend_select(runner, tmp_path):
    path = write(tmp_path, TWO)
    assert codes(runner.invoke(cli, ["lint", path]).output) == ["W202", "W302"]
    assert codes(runner.invoke(cli, ["lint", "--select", "W3", path]).output) == ["W302"]
    assert codes(runner.invoke(cli, ["lint", "--ignore", "W2", path]).output) == ["W302"]
    # The longer prefix decides: W selected, W3 ignored, W302 selected again.
    out = runner.invoke(cli, ["lint", "--select", "W", "--ignore", "W3",
                              "--extend-select", "W302", path]).output
    assert codes(out) == ["W202", "W302"]
    assert codes(runner.invoke(cli, ["lint", "--select", "E", path]).output) == []
    bad = runner.invoke(cli, ["lint", "--select", "X9", path])
    assert bad.exit_code == 2 and "'X9' is no code or prefix" in bad.output


def test_noqa_comments_hide_all_or_named_codes(runner, tmp_path):
    line = TWO.rstrip("\n")
    for comment, left in (("# noqa", []), ("# noqa: W202", ["W302"]),
                          ("# NOQA:W302,W202", []), ("# noqa: E402", ["W202", "W302"])):
        path = write(tmp_path, f"{line}  {comment}\n")
        assert codes(runner.invoke(cli, ["lint", path]).output) == left, comment
    whole = write(tmp_path, f"# etkb: noqa: W302\n{TWO}")
    assert codes(runner.invoke(cli, ["lint", whole]).output) == ["W202"]
    # A syntax error is never hidden: the line did not parse.
    broken = write(tmp_path, "row 1: robot 1 ball -> 2  # noqa\n")
    assert codes(runner.invoke(cli, ["lint", broken]).output) == ["E001"]


def test_settings_in_pyproject_and_the_command_line_on_top(runner, tmp_path, monkeypatch):
    (tmp_path / "pyproject.toml").write_text(
        '[tool.etkb.lint]\nignore = ["W302"]\n', encoding="utf-8")
    sub = tmp_path / "deep" / "er"
    sub.mkdir(parents=True)
    path = write(sub, TWO)
    monkeypatch.chdir(sub)  # found in a folder above the working one
    assert codes(runner.invoke(cli, ["lint", path]).output) == ["W202"]
    assert codes(runner.invoke(cli, ["lint", "--isolated", path]).output) == ["W202", "W302"]
    assert codes(runner.invoke(cli, ["lint", "--ignore", "W202", path]).output) == []
    (tmp_path / "pyproject.toml").write_text('[tool.etkb.lint]\nselct = ["W"]\n',
                                             encoding="utf-8")
    bad = runner.invoke(cli, ["lint", path])
    assert bad.exit_code == 2 and "has no setting selct" in bad.output


def test_folders_recursively_and_hidden_folders_skipped(runner, tmp_path):
    (tmp_path / "a" / "b").mkdir(parents=True)
    (tmp_path / ".hidden").mkdir()
    write(tmp_path / "a" / "b", TWO, "deep.etr")
    write(tmp_path / "a", "row 1: robot 1 ball 2 -> Goal\n", "top.etr")
    write(tmp_path / ".hidden", "row 1: robot 1 ball 1 -> 2\n", "skip.etr")
    write(tmp_path / "a", "not rules", "notes.txt")
    result = runner.invoke(cli, ["lint", str(tmp_path)])
    assert result.exit_code == 0 and "2 files: 0 errors, 2 warnings" in result.output
    assert "skip.etr" not in result.output and "deep.etr:1:" in result.output
    empty = tmp_path / "empty"
    empty.mkdir()
    none = runner.invoke(cli, ["lint", str(empty)])
    assert none.exit_code == 0 and "no rule files" in none.output


def test_stdin_with_a_filename(runner):
    result = runner.invoke(cli, ["lint", "-", "--stdin-filename", "rules/mine.etr"],
                           input="row 1: robot 6 ball 6-7 -> 2\n")
    assert result.exit_code == 1
    assert ("rules/mine.etr:1:8: E102 the robot's home 6 is among the ball homes 6-7"
            in result.output)
    plain = runner.invoke(cli, ["lint", "-"], input=TWO)
    assert plain.exit_code == 0 and "-:1:26: W202" in plain.output
    binary = runner.invoke(cli, ["lint", "-"], input=b"\xff\xfe")
    assert binary.exit_code == 1 and "-:1:1: E002 not UTF-8 text" in binary.output


def test_json_has_end_positions(runner, tmp_path):
    path = write(tmp_path, TWO)
    found = json.loads(runner.invoke(cli, ["lint", "--format", "json", path]).output)
    w202 = next(d for d in found if d["code"] == "W202")
    assert (w202["line"], w202["column"], w202["end_line"], w202["end_column"]) == (1, 26, 1, 34)
    assert TWO[w202["column"] - 1:w202["end_column"] - 1] == "2-6-1<>5"
    w302 = next(d for d in found if d["code"] == "W302")
    assert TWO[w302["column"] - 1:w302["end_column"] - 1] == "count 2"


def test_sarif_2_1_0(runner, tmp_path):
    path = write(tmp_path, "row 1: robot 6 ball 6-7 -> 2\n" + TWO)
    result = runner.invoke(cli, ["lint", "--format", "sarif", path])
    assert result.exit_code == 1
    log = json.loads(result.stdout)
    assert log["version"] == "2.1.0" and log["$schema"].endswith("sarif-2.1.0.json")
    (run,) = log["runs"]
    rules = run["tool"]["driver"]["rules"]
    assert run["tool"]["driver"]["name"] == "etkb"
    for res in run["results"]:
        assert rules[res["ruleIndex"]]["id"] == res["ruleId"]
        assert res["level"] in ("error", "warning") and res["message"]["text"]
        loc = res["locations"][0]["physicalLocation"]
        assert loc["artifactLocation"]["uri"] == Path(path).as_posix()
        region = loc["region"]
        assert region["startLine"] >= 1 and region["endColumn"] > region["startColumn"]
    assert [r["ruleId"] for r in run["results"]] == ["E102", "W202", "W202", "W302"]
    assert run["results"][0]["level"] == "error"


def test_fmt_diff_check_and_stdin(runner, tmp_path):
    path = write(tmp_path, "row 1:  robot 1 ball 2 ->   Goal\n")
    before = Path(path).read_text(encoding="utf-8")
    diff = runner.invoke(cli, ["fmt", "--diff", path])
    assert diff.exit_code == 1
    assert f"--- a/{path}" in diff.output and f"+++ b/{path}" in diff.output
    assert "-row 1:  robot 1 ball 2 ->   Goal\n+row 1: robot 1 ball 2 -> Goal" in diff.output
    assert Path(path).read_text(encoding="utf-8") == before  # --diff changes nothing
    out = runner.invoke(cli, ["fmt", "-"], input="row 1:  robot 1 ball 2 ->   Goal\n")
    assert out.exit_code == 0 and out.output == "row 1: robot 1 ball 2 -> Goal\n"
    os.chmod(path, 0o640)
    done = runner.invoke(cli, ["fmt", str(tmp_path)])
    assert done.exit_code == 0 and f"reformatted {path}" in done.output
    assert Path(path).read_text(encoding="utf-8") == "row 1: robot 1 ball 2 -> Goal\n"
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o640  # replaced, its mode kept
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.etr"]  # no temporary left
    clean = runner.invoke(cli, ["fmt", "--diff", path])
    assert clean.exit_code == 0 and clean.output == ""


@pytest.mark.parametrize("select, ignore, expected", [
    (("ALL",), (), {"W202", "W302"}), (("W202",), (), {"W202"}), (("ALL",), ("W",), set()),
    (("E",), (), set()),
])
def test_selection_in_the_library(select, ignore, expected):
    found = lint_text(TWO)
    kept = filter_findings(found, TWO, Selection(select=parse_codes(select, "select"),
                                                 ignore=parse_codes(ignore, "ignore")))
    assert {d.code for d in kept} == expected


def test_kb_import_reports_the_linters_code_and_words(runner, tmp_path):
    path = write(tmp_path, "row 1: robot 1 ball\n")
    linted = runner.invoke(cli, ["lint", path])
    imported = runner.invoke(cli, ["kb", "import", path, "--kb", str(tmp_path / "k.sqlite")])
    assert imported.exit_code == 1
    line = f"{path}:1:16: E001 unexpected end of line; expected a number"
    assert line in linted.output and line in imported.output
    assert "Traceback" not in imported.output
    for command in (["fmt", path], ["show", path],
                    ["decide", "--robot", "1", "--ball", "2", "--rules", path]):
        result = runner.invoke(cli, command)
        assert result.exit_code == 1 and line in result.output, command
    binary = write(tmp_path, b"row 1: robot \xff\n", "binary.etr")
    assert f"{binary}:1:14: E002 not UTF-8 text" in runner.invoke(cli, ["lint", binary]).output
    assert f"{binary}:1:14: E002 not UTF-8 text" in runner.invoke(cli, ["show", binary]).output


def test_the_language_server_filters_as_lint_does(tmp_path):
    pytest.importorskip("pygls")
    from etkb.lang.selection import find_settings
    from etkb.lsp.features import Document, diagnostics

    (tmp_path / "pyproject.toml").write_text('[tool.etkb.lint]\nignore = ["W302"]\n',
                                             encoding="utf-8")
    doc = Document(TWO, str(tmp_path / "r.etr"), selection=find_settings(tmp_path).selection())
    assert [d.code for d in diagnostics(doc)] == ["W202"]
    noqa = Document(TWO.rstrip("\n") + "  # noqa: W202\n")
    assert [d.code for d in diagnostics(noqa)] == ["W302"]


def test_fix_applies_the_edits_and_reports_what_is_left(runner, tmp_path):
    text = ("row 1: robot 1 ball 2 -> 6-5 count 1\n"          # W206: Goal
            "row 2: robot 1 ball 5 -> 2-6-1<>9-9-10 count 1\n"  # E204 (and E203 after)
            "row 3: robot 1 ball 12 -> 6-2-5 count 2\n"         # W302 without a fix
            "row 3: robot 1 ball 12 -> 6-2-5 count 2\n")        # W401 and W404
    path = write(tmp_path, text)
    result = runner.invoke(cli, ["lint", "--fix", path])
    fixed = Path(path).read_text(encoding="utf-8")
    assert fixed.startswith("row 1: robot 1 ball 2 -> Goal count 1\n")
    assert "1<>5" in fixed.splitlines()[1] and fixed.count("row 3:") == 1
    left = codes(result.output)
    assert "W206" not in left and "E204" not in left and "W401" not in left
    assert "W302" in left and "; fixed 3" in result.output
    again = runner.invoke(cli, ["lint", "--fix", path])
    assert "; fixed 0" in again.output and Path(path).read_text(encoding="utf-8") == fixed
    piped = runner.invoke(cli, ["lint", "--fix", "-"], input="row 1: robot 1 ball 2 -> 6-5\n")
    assert piped.stdout == "row 1: robot 1 ball 2 -> Goal\n"
    noqa = write(tmp_path, "row 1: robot 1 ball 2 -> 6-5  # noqa: W206\n", "kept.etr")
    runner.invoke(cli, ["lint", "--fix", noqa])
    assert Path(noqa).read_text(encoding="utf-8").startswith("row 1: robot 1 ball 2 -> 6-5")

"""The paper's Tables 2-17 as data: transcription, errata and the count column."""

import importlib.util
import sys

import pytest

from etkb.lang.counting import paper_count, tie_sizes
from etkb.lang.paper import (
    PAPER_ROWS,
    PAPER_TRACES,
    load_errata,
    load_paper_rules,
    paper_rules_path,
)
from etkb.lang.parser import parse_rule, parse_trace
from etkb.lang.printer import format_rule, format_rule_file, format_trace
from tests.support import ROOT

PAPER = ROOT.parent / "shared" / "paper" / "000_02f791f776ed9ce4.txt"


@pytest.fixture(scope="module")
def printed():
    return load_paper_rules()


@pytest.fixture(scope="module")
def corrected():
    return load_paper_rules(corrected=True)


def test_the_tables_hold_211_rows_numbered_1_to_211(printed):
    assert len(printed.rules) == PAPER_ROWS
    assert [r.id for r in printed.rules] == list(range(1, PAPER_ROWS + 1))


def test_the_count_column_sums_to_the_papers_761_traces(printed):
    assert sum(r.count.total for r in printed.rules) == PAPER_TRACES
    assert sum(r.count.value for r in printed.rules) == PAPER_TRACES


def test_every_row_is_written_for_the_4x4_field_with_goals_2_and_3(printed):
    header = printed.header
    assert (header.width, header.height, header.goals) == (4, 4, (2, 3))


def test_printing_each_row_in_paper_style_gives_back_its_line(printed):
    lines = paper_rules_path().read_text(encoding="utf-8").splitlines()
    by_id = {int(line.split(":")[0][4:]): line for line in lines if line.startswith("row ")}
    for rule in printed.rules:
        assert format_rule(rule, "paper") == by_id[rule.id]


def test_the_file_is_in_canonical_form(printed):
    assert format_rule_file(printed, "paper") == paper_rules_path().read_text(encoding="utf-8")


def test_every_trace_parses_on_its_own_in_both_notations(printed):
    for rule in printed.rules:
        for style in ("paper", "plain"):
            assert parse_trace(format_trace(rule.trace, style)) == rule.trace


def test_row_80_is_transcribed_with_the_underline_moved_out_of_the_number(printed):
    row80 = next(r for r in printed.rules if r.id == 80)
    assert format_trace(row80.trace) == "<u>10-6</u>-<u>11-2-3</u>-<u>12-8</u>-4"


def test_row_66_keeps_the_printed_merged_underline_and_the_errata_split_it(printed, corrected):
    assert format_trace(next(r for r in printed.rules if r.id == 66).trace) == \
        "<u>11-10-7-9-5-3-2</u>-1"
    assert format_trace(next(r for r in corrected.rules if r.id == 66).trace) == \
        "<u>11-10</u>-<u>7-9-5</u>-<u>3-2</u>-1"


def test_every_merged_underline_erratum_makes_the_ties_match_the_count_column(corrected):
    merged = {e.row for e in load_errata() if e.kind == "merged-underline"}
    assert {11, 50, 66, 67, 79, 81, 122, 123, 125, 136, 195} <= merged
    for rule in corrected.rules:
        if rule.id in merged:
            assert paper_count(rule.trace, len(rule.condition.balls)) == rule.count.total


def test_every_erratum_gives_a_reason_and_a_parsable_correction():
    errata = load_errata()
    assert errata and all(e.reason and e.trace for e in errata)
    assert [e.row for e in errata if e.applied] == [80]


def test_correcting_changes_only_the_rows_the_errata_name(printed, corrected):
    fixed = {e.row for e in load_errata() if not e.applied}
    changed = {a.id for a, b in zip(printed.rules, corrected.rules, strict=True)
               if a.trace != b.trace}
    assert changed == fixed


@pytest.mark.skipif(not PAPER.exists(), reason="the paper's text is not beside the checkout")
def test_the_transcription_script_reproduces_the_committed_files(tmp_path):
    spec = importlib.util.spec_from_file_location("transcribe", ROOT / "rules/paper/transcribe.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["transcribe"] = module  # dataclasses look their module up
    try:
        spec.loader.exec_module(module)
    finally:
        sys.modules.pop("transcribe", None)
    assert module.main([str(PAPER), "--out", str(tmp_path)]) == 0
    for name in ("tables.etr", "errata.toml"):
        assert (tmp_path / name).read_text() == (ROOT / "rules/paper" / name).read_text()


def test_the_paper_count_rule_multiplies_ball_homes_by_the_sum_of_factorials():
    rule = parse_rule("row 4: robot 1 ball 9-10-13-14 -> <u>6-5</u>-2 count (1+1+1+1)×(2×1)=8")
    assert tie_sizes(rule.trace) == (2,)
    assert paper_count(rule.trace, len(rule.condition.balls)) == 8


def test_the_committed_paper_findings_are_what_the_linter_finds_today():
    from etkb.lang.findings import findings, findings_markdown

    assert (ROOT / "docs/paper-findings.md").read_text(encoding="utf-8") == findings_markdown()
    f = findings()
    assert f["errors"] == 0 and f["count_column_total"] == PAPER_TRACES


def test_the_language_stage_writes_its_report_and_returns_its_numbers(tmp_path):
    from etkb.stages.language import reproduce_stage

    result = reproduce_stage(tmp_path, seed=0, quick=True)
    assert result["rows"] == PAPER_ROWS and result["errors"] == 0
    assert all((tmp_path / name).exists() for name in result["artefacts"])

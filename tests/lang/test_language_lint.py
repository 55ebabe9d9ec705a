"""Each lint check, on the smallest file that triggers it, and on the paper's tables."""

from collections import Counter

import pytest
from hypothesis import given, settings

from etkb.field import Field
from etkb.lang import strategies as s
from etkb.lang.lint import CODES, lint_file, lint_text
from etkb.lang.paper import paper_rules_path
from etkb.lang.printer import format_rule
from tests.support import ROOT


def codes(text, **kw):
    return [d.code for d in lint_text(text, **kw)]


CLEAN = "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n"


def test_a_rule_that_follows_every_check_lints_clean():
    assert lint_text(CLEAN) == []
    assert lint_text("row 19: robot 2 ball 6 -> 2<>6-(3-7-11-10-5-9-1)\n") == []


@pytest.mark.parametrize("text,code", [
    ("row 1: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1\n", "E001"),
    ("row 1: robot 17 ball 12 -> 6\n", "E101"),
    ("rule: robot 1 ball 2 occupied 99 -> Goal\n", "E101"),
    ("row 1: robot 1 ball 12 -> 6-2-5-17\n", "E101"),
    ("row 1: robot 6 ball 6-7 -> 2\n", "E102"),
    ("field 4x4 goal 9\nrow 1: robot 1 ball 12 -> 6-2-5\n", "E103"),
    ("row 1: robot 1 ball 12 -> 6-2-5\nfield 4x4\n", "E103"),
    ("row 1: robot 1 ball 12 -> 6-2-5-11\n", "E201"),
    ("row 1: robot 1 ball 12 -> 6-2\n", "W202"),
    ("row 1: robot 1 ball 12 -> 6-2-5-6\n", "E203"),
    ("row 1: robot 2 ball 6 -> 3<>6-(2-7-11-10-5-9-1)\n", "E204"),
    ("row 1: robot 1 ball 12 -> 6-2-5-1<>12\n", "E204"),
    ("row 1: robot 1 ball 6 -> Goal\n", "E205"),
    ("row 1: robot 1 ball 2 -> 1<>2-3-5-6-7\n", "W206"),
    ("row 1: robot 10 ball 5 -> 2-6-1-(10<>5-9-14)\n", "W207"),
    ("row 1: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=3\n", "E301"),
    ("row 1: robot 1 ball 12 -> 6-2-5 count 2×1=2\n", "W302"),
    (CLEAN + "row 4: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n", "W401"),
    (CLEAN + "row 4: robot 1 ball 12 -> <u>6-5</u>-2 count 2×1=2\n", "E402"),
    (CLEAN + "row 4: robot 1 ball 11-12 -> <u>6-5</u>-2 count (1+1)×(2×1)=4\n", "W403"),
    (CLEAN + "row 3: robot 1 ball 11 -> <u>6-2</u>-5 count 2×1=2\n", "W404"),
    ("rule: robot 1 ball 12 occupied 1 -> 6-2-5\n", "E501"),
    ("rule: robot 1 ball 12 occupied 12 -> 6-2-5\n", "E501"),
    ("rule: robot 1 ball 12 occupied 6 free 6 -> 2-5\n", "E502"),
])
def test_each_check_fires_on_its_example(text, code):
    assert code in codes(text)


def test_every_code_has_a_severity_matching_its_letter():
    for code, info in CODES.items():
        assert info.severity == ("error" if code[0] == "E" else "warning")


def test_syntax_errors_are_reported_on_every_bad_line_with_expected_tokens_and_a_caret():
    text = "row 1: robot 1 ball\n" + CLEAN + "row 2: robot 1 ball 12 -> <u>6-2\n"
    found = lint_text(text, "f.etr")
    assert [(d.code, d.line) for d in found] == [("E001", 1), ("E001", 3)]
    assert "expected a number" in found[0].message
    assert found[1].format().splitlines()[-1].strip() == "^"
    assert found[1].format().startswith("f.etr:3:")


def test_the_rules_after_a_syntax_error_are_still_checked():
    assert codes("row 1: robot\nrow 2: robot 1 ball 12 -> 6-2\n") == ["E001", "W202"]


def test_a_count_that_splits_a_merged_underline_offers_the_split_as_the_fix():
    text = ("row 66: robot 6 ball 15 -> <u>11-10-7-9-5-3-2</u>-1 "
            "count (2×1)+(3×2×1)+(2×1)=10\n")
    (found,) = [d for d in lint_text(text) if d.code == "W302"]
    assert found.fix == "<u>11-10</u>-<u>7-9-5</u>-<u>3-2</u>-1"


def test_a_count_that_ignores_the_ball_list_says_so():
    (found,) = lint_text("row 165: robot 13 ball 2-6 -> <u>9-10</u>-14 count 2×1=2\n")
    assert found.code == "W302" and "the row lists 2" in found.message


def test_equally_specific_occupancy_rules_that_can_both_match_conflict():
    base = "rule: robot 1 ball 12 occupied 6 -> 2-5\n"
    assert "E402" in codes(base + "rule: robot 1 ball 12 occupied 5 -> 6-2\n")
    # 6 occupied in one and free in the other: never both match.
    assert "E402" not in codes(base + "rule: robot 1 ball 12 free 6 -> 6-2\n")
    # more specific is not a conflict
    assert "E402" not in codes(base + "rule: robot 1 ball 12 occupied 5 6 -> 2\n")


def test_a_merged_row_listed_before_a_single_ball_row_is_a_conflict():
    text = ("row 1: robot 1 ball 11-12 -> <u>6-5</u>-2 count (1+1)×(2×1)=4\n" + CLEAN)
    assert "E402" in codes(text)


def test_coverage_lists_every_condition_without_a_rule():
    found = lint_text(CLEAN, coverage=True)
    missing = [d for d in found if d.code == "W601"]
    assert len(missing) == 16 * 15 - 1
    assert "no rule for robot 1 ball 2" in missing[0].message


def test_the_header_sets_the_field():
    assert codes("field 5x3\nrow 1: robot 15 ball 1 -> 14-10-9\n") == []
    assert "E101" in codes("row 1: robot 15 ball 1 -> 14-10-9-11-12\nrow 2: robot 17 ball 1 -> 1\n")


def test_the_papers_tables_lint_with_no_errors_and_their_inconsistencies_as_warnings():
    found = lint_file(paper_rules_path())
    assert not [d for d in found if d.severity == "error"]
    by_code = Counter(d.code for d in found)
    assert by_code["W302"] >= 22 and by_code["W202"] >= 1 and by_code["W403"] == 1


def test_a_binary_file_is_one_E002(tmp_path):
    path = tmp_path / "x.etr"
    path.write_bytes(b"row 1\xff\xfe")
    assert [d.code for d in lint_file(path)] == ["E002"]


def test_a_home_the_condition_says_is_occupied_may_be_left_out():
    assert codes("rule: robot 1 ball 12 occupied 6 -> 2-5\n") == []


def test_every_code_is_documented_in_the_language_guide():

    guide = (ROOT / "docs/language.md").read_text()
    for code, info in CODES.items():
        assert f"### {code} " in guide, f"{code} ({info.summary}) is not documented"


@settings(max_examples=150, deadline=None)
@given(rule=s.field_rules())
def test_a_rule_that_ranks_every_neighbour_with_the_papers_count_lints_clean(rule):
    assert lint_text(format_rule(rule) + "\n") == []


@settings(max_examples=50, deadline=None)
@given(rule=s.field_rules(Field(5, 3)))
def test_lint_reads_the_field_from_the_header(rule):
    assert lint_text("field 5x3\n" + format_rule(rule) + "\n") == []

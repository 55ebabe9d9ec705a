"""The line cache gives what a fresh parse gives, positions included, whatever the edits."""

from __future__ import annotations

import dataclasses

from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.lang.fixes import apply_edit, fix_edit
from etkb.lang.incremental import LineParser
from etkb.lang.lint import lint_text, parse_leniently
from etkb.lang.paper import paper_rules_path

LINES = st.sampled_from([
    "", "# a comment", "field 4x4 goal 2 3", "field 5x5 goal 3", "row 1: robot 1 ball 2 -> Goal",
    "row 2: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2",
    "rule: robot 6 ball 7 occupied 2 3 -> [11-10]-8",
    "row 3: robot 1 ball 5 -> 2-6-1<>5 count 1", "row 4: robot",
    "row 5: robot 1 ball 5 -> 2-6-1<>5 count 2",
    "row 3: robot 1 ball 5 -> 2-6-1<>5 count 1  # noqa", "row 9: robot 1 ball 1 -> 2", "\t", "×",
])


def spans(node: object) -> list[object]:
    out: list[object] = []
    if isinstance(node, tuple):
        for x in node:
            out += spans(x)
    elif dataclasses.is_dataclass(node) and not isinstance(node, type):
        for f in dataclasses.fields(node):
            value = getattr(node, f.name)
            out += [value] if f.name == "span" else spans(value)
    return out


@settings(max_examples=150, deadline=None)
@given(files=st.lists(st.lists(LINES, max_size=8).map("\n".join), min_size=1, max_size=4),
       final_newline=st.booleans())
def test_a_shared_cache_parses_and_lints_like_a_fresh_parse(files, final_newline):
    parser = LineParser(max_lines=7)  # small: the cache is also emptied on the way
    for text in files:
        text += "\n" * final_newline
        expected_file, expected_errors = parse_leniently(text)
        got_file, got_errors = parser.parse(text)
        assert got_file.entries == expected_file.entries
        assert spans(got_file.entries) == spans(expected_file.entries)
        assert got_errors == expected_errors
        assert parser.lint(text) == lint_text(text)
        # The rule checks kept for a line belong to its file and field.
        assert parser.lint(text, "other.etr") == lint_text(text, "other.etr")


def test_the_paper_tables_lint_the_same_through_the_cache():
    text = paper_rules_path().read_text(encoding="utf-8")
    parser = LineParser()
    assert parser.lint(text) == lint_text(text)
    moved = "# one more line on top\n" + text
    assert [(d.line - 1, d.code) for d in parser.lint(moved)] == \
        [(d.line, d.code) for d in lint_text(text)]


def test_each_fix_that_is_an_edit_removes_its_finding():
    cases = {
        "row 1: robot 1 ball 2 -> 6-5 count 1\n": "W206",
        "row 1: robot 1 ball 5 -> 2-6-1<>9 count 1\n": "E204",
        "row 1: robot 1 ball 5 -> 2-6-1<>5-9-10 count 1+1=3\n": "E301",
        "row 1: robot 1 ball 5 -> 2-6-1<>5-9-10\nrow 2: robot 1 ball 5 -> 2-6-1<>5-9-10\n": "W401",
        "row 1: robot 1 ball 5 occupied 1 -> 2-6-1<>5-9-10\n": "E501",
        "row 1: robot 1 ball 1-5 -> 2-6-1<>5-9-10\n": "E102",
        "field 4x4 goal 2 3\nfield 4x4 goal 2 3\n": "E103",
    }
    for text, code in cases.items():
        (finding,) = [d for d in lint_text(text) if d.code == code]
        edit = fix_edit(finding, text)
        assert edit is not None, text
        fixed = apply_edit(text, edit)
        assert code not in {d.code for d in lint_text(fixed)}, (text, fixed)
    # A fix that needs a person's choice is no edit.
    text = "row 1: robot 1 ball 5 -> 2-6\n"
    (w202,) = [d for d in lint_text(text) if d.code == "W202"]
    assert fix_edit(w202, text) is None

"""The canonical-line scanner (etkb.lang.canonical) against the grammar: the same trees,
spans included, for every line it reads; every other line goes to the grammar."""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from etkb.errors import RuleSyntaxError
from etkb.lang import strategies as S
from etkb.lang.canonical import is_canonical_rule, scan_line, scan_rule, scan_trace
from etkb.lang.paper import paper_rules_path
from etkb.lang.parser import (
    _run,
    parse_lines,
    parse_rule,
    parse_rule_file,
    parse_trace,
    read_rule_text,
    shift_lines,
)
from etkb.lang.printer import format_entry, format_rule, format_rule_file, format_trace
from etkb.lang.syntax import Rule, Span


def tree(node: Any) -> Any:
    """A node as nested tuples, its spans included (node equality leaves them out)."""
    if isinstance(node, Span):
        return ("Span", node.line, node.column, node.end_line, node.end_column)
    if isinstance(node, tuple):
        return tuple(tree(n) for n in node)
    if dataclasses.is_dataclass(node) and not isinstance(node, type):
        return (type(node).__name__,
                *(tree(getattr(node, f.name)) for f in dataclasses.fields(node)))
    return node


def grammar_line(line: str, number: int = 1) -> Any:
    """The one entry the grammar parses ``line`` to, placed on line ``number``."""
    entries = _run("start", line, None)
    assert len(entries) == 1
    return shift_lines(entries[0], number - 1)


def grammar_file(text: str) -> Any:
    """What parse_rule_file gave before the scanner: the whole text through the grammar."""
    if text.endswith("\n"):
        text = text[:-1]
    return tuple(_run("start", text, None))


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(S.rules(), st.integers(1, 5000))
def test_every_printed_rule_is_read_as_the_grammar_reads_it(rule: Rule, number: int) -> None:
    line = format_rule(rule, "paper")
    scanned = scan_line(line, number)
    assert scanned is not None or "(" * 9 in line  # only deep counts go to the grammar
    if scanned is not None:
        assert tree(scanned) == tree(grammar_line(line, number))
        assert scanned == rule
        assert is_canonical_rule(line)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(S.rules())
def test_plain_style_lines_are_read_only_when_they_equal_the_paper_style(rule: Rule) -> None:
    line = format_rule(rule, "plain")
    scanned = scan_line(line, 1)
    if line != format_rule(rule, "paper"):
        assert scanned is None and not is_canonical_rule(line)
    else:
        assert scanned is None or tree(scanned) == tree(grammar_line(line))


_ALPHABET = st.sampled_from(list("0123456789 -<>u/()[]×x*+=:#\t\rabcdefghilnoprtwGfxz"))
_WORDS = st.sampled_from(["row ", "rule:", " robot ", " ball ", " occupied ", " free ", " -> ",
                          "<u>", "</u>", " count ", "  #", "Goal", "field ", " goal ", "<>",
                          "0", "07", "1234567890", "×", "=", "-", "(", ")", " ", "  "])
_MUTANTS = st.lists(st.one_of(_ALPHABET, _WORDS), max_size=40).map("".join)


@settings(max_examples=1500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(_MUTANTS, st.builds(lambda r, a, b: a + format_rule(r) + b,
                                     S.rules(99), _MUTANTS, _MUTANTS)))
@example("row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2  # hi ")
@example("row 03: robot 1 ball 12 -> 6")
@example("rule: robot 1 ball 2 -> 3 count 1234567890")
@example("rule: robot 1 ball 2 -> 3 count (((((((((1)))))))))=1")
@example("rule: robot 1 ball 2 -> 3\r")
@example("field 4x4 goal 2 3")
@example("field 4x4 goal")
@example("# a comment")
@example("#")
def test_any_line_is_read_as_the_grammar_reads_it_or_left_to_it(line: str) -> None:
    """Whatever the scanner accepts, the grammar parses to the same tree and the printer
    prints back as it was; what the grammar refuses, the scanner never accepts."""
    scanned = scan_line(line, 7)
    try:
        expected = grammar_line(line, 7)
    except RuleSyntaxError:
        assert scanned is None
        assert scan_rule(line) is None and not is_canonical_rule(line)
        return
    if scanned is not None:
        assert tree(scanned) == tree(expected)
        assert format_entry(scanned) == line
    assert is_canonical_rule(line) == (isinstance(scanned, Rule))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(S.rule_files(), st.sampled_from(["paper", "plain"]), st.booleans())
def test_whole_files_parse_to_the_grammar_s_trees(rule_file: Any, style: str, crlf: bool
                                                   ) -> None:
    text = format_rule_file(rule_file, style)  # type: ignore[arg-type]
    if crlf:
        text = text.replace("\n", "\r\n")
    assert tree(parse_rule_file(text).entries) == tree(grammar_file(text))


def test_tables_2_17_are_read_as_the_grammar_reads_them() -> None:
    text = read_rule_text(paper_rules_path())
    lines = text.rstrip("\n").split("\n")
    assert tree(parse_rule_file(text).entries) == tree(grammar_file(text))
    scanned = [n for n, line in enumerate(lines, 1) if scan_line(line, n) is not None]
    # Every line of the shipped file but those the grammar reads otherwise is canonical.
    assert len(scanned) > 0.9 * len(lines)
    for n, line in enumerate(lines, 1):
        entry = scan_line(line, n)
        if entry is not None:
            assert tree(entry) == tree(grammar_line(line, n))


@settings(deadline=None)
@given(S.traces())
def test_traces_and_single_rules(trace: Any) -> None:
    text = format_trace(trace, "paper")
    assert scan_trace(text) is not None
    assert tree(parse_trace(text)) == tree(_run("trace", text, None))
    line = f"rule: robot 1 ball 2 -> {text}"
    assert tree(parse_rule(line)) == tree(_run("rule", line, None))


@pytest.mark.parametrize("text", [
    "field 4x4 goal 2 3\nrow 1: robot 1 ball 2 -> 3\nrow 2: robot 1 ball -> 3\n",
    "row 1: robot 1 ball 2 -> 3\nrow 2: robot 1  ball 2 -> 1234567890\n",
    "row 1: robot 1 ball 2 -> 3 count " + "(" * 33 + "1" + ")" * 33 + "=1",
    "row 1: robot 1 ball 2 -> 3\nrow 1: robot 1 ball 2 -> 3 count 2×1=3=3",
])
def test_errors_are_the_grammar_s(text: str) -> None:
    with pytest.raises(RuleSyntaxError) as ours:
        parse_rule_file(text, path="f.etr")
    with pytest.raises(RuleSyntaxError) as grammar:
        _run("start", text.removesuffix("\n"), "f.etr")
    a, b = ours.value, grammar.value
    assert (a.path, a.line, a.column) == (b.path, b.line, b.column)
    # parse_rule_file says "end of line" for the input's end, as it always has.
    said = b.message.replace("end of input", "end of line").replace(
        "end of line, end of line", "end of line")
    assert a.message == said


def test_mixed_lines_keep_their_positions() -> None:
    text = ("field 4x4 goal 2 3\n\n  # indented\nrow 1: robot 1 ball 2 -> 3  # canonical\n"
            "row 2:  robot 1 ball 3 -> [2-4]-7 count 2x1=2\r\n"
            "rule: robot 6 ball 7 occupied 2 3 -> <u>11-10</u>-8\n")
    assert tree(parse_rule_file(text).entries) == tree(grammar_file(text))


def _spanless(node: Any) -> Any:
    """``tree`` of a node with every span replaced by None."""
    if isinstance(node, Span):
        return None
    if isinstance(node, tuple):
        return tuple(_spanless(n) for n in node)
    if dataclasses.is_dataclass(node) and not isinstance(node, type):
        return (type(node).__name__,
                *(_spanless(getattr(node, f.name)) for f in dataclasses.fields(node)))
    return node


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(S.rule_files(), st.sampled_from(["paper", "plain"]))
def test_a_shared_read_gives_the_same_rules_each_trace_read_once(rule_file: Any, style: str
                                                                 ) -> None:
    text = format_rule_file(rule_file, style)  # type: ignore[arg-type]
    text += "".join(f"\n{format_entry(r)}" for r in rule_file.rules)  # every trace twice
    alone, shared = parse_lines(text).entries, parse_lines(text, shared=True).entries
    assert shared == alone
    traces: dict[str, Any] = {}
    # The lines added are canonical unless a count is too deep for the scanner.
    assert any(isinstance(s, Rule) and s.trace.span is None for s in shared) == any(
        is_canonical_rule(format_entry(r)) for r in rule_file.rules)
    for a, s in zip(alone, shared, strict=True):
        if not isinstance(s, Rule) or s.trace.span is not None:
            # Not a shared tree (a line the grammar reads): exactly the unshared read.
            assert tree(s) == tree(a)
            continue
        # The rule and its condition keep their spans; the trace and count have none.
        assert (s.span, s.condition.span) == (a.span, a.condition.span)
        assert _spanless((s.trace, s.count)) == tree((s.trace, s.count))
        assert _spanless((s.trace, s.count)) == _spanless((a.trace, a.count))
        # Every rule of one trace text holds the same tree.
        key = format_trace(s.trace, "paper")
        assert traces.setdefault(key, s.trace) is s.trace
        # Only a canonical line is read into shared trees (the import stores it as is).
        line = text.split("\n")[s.span.line - 1]
        assert is_canonical_rule(line) and format_entry(s) == line

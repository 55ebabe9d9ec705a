"""The paper's count rule, the count column's arithmetic and the tie split it implies."""

import pytest
from hypothesis import given, settings

from etkb.lang import strategies as s
from etkb.lang.counting import (
    Split,
    canonical_count,
    count_expression,
    implied_split,
    orderings,
    paper_count,
    split_ties,
    tie_sizes,
)
from etkb.lang.parser import parse_rule, parse_trace
from etkb.lang.printer import format_count, format_trace


def count_of(text):
    return parse_rule(f"rule: robot 1 ball 2 -> 3 count {text}").count


@pytest.mark.parametrize("trace,balls,expected", [
    ("2-6-5", 4, 4),                       # row 1: no tie, four ball homes
    ("<u>6-2</u>-5", 1, 2),                # row 3
    ("<u>6-5</u>-2", 4, 8),                # row 4
    ("<u>5-6</u>-<u>1-7-3</u>", 1, 8),     # row 13: 2! + 3!
    ("Goal", 2, 2),                        # row 70
])
def test_paper_count_is_ball_homes_times_the_sum_of_factorials(trace, balls, expected):
    assert paper_count(parse_trace(trace), balls) == expected


def test_orderings_multiply_the_factorials_where_the_paper_adds_them():
    trace = parse_trace("<u>5-6</u>-<u>1-7-3</u>")
    assert (paper_count(trace), orderings(trace)) == (8, 12)


@pytest.mark.parametrize("bad", [0, -1, True, 1.0])
def test_ball_count_must_be_a_positive_whole_number(bad):
    with pytest.raises(ValueError, match="balls must be a whole number >= 1, actual value"):
        paper_count(parse_trace("1"), bad)


@pytest.mark.parametrize("text,split", [
    ("1", Split(1, ())),
    ("1+1+1+1=4", Split(4, ())),
    ("2×1=2", Split(1, (2,))),
    ("3×2×1=6", Split(1, (3,))),
    ("(2×1)+(3×2×1)+(2×1)=10", Split(1, (2, 3, 2))),
    ("(1+1)×(2×1)=4", Split(2, (2,))),
    ("(1+1+1+1)×(2×1)=8", Split(4, (2,))),
    ("(1+1)×((2×1)+(2×1))=8", Split(2, (2, 2))),
])
def test_implied_split_reads_the_papers_shapes(text, split):
    assert implied_split(count_of(text)) == split


@pytest.mark.parametrize("text", ["4", "2×2=4", "1+2=3", "(2×1)×(2×1)=4"])
def test_implied_split_refuses_shapes_that_say_nothing_about_ties(text):
    assert implied_split(count_of(text)) is None


def test_split_ties_undoes_row_66s_merged_underline():
    fixed = split_ties(parse_trace("<u>11-10-7-9-5-3-2</u>-1"), (2, 3, 2))
    assert format_trace(fixed) == "<u>11-10</u>-<u>7-9-5</u>-<u>3-2</u>-1"


def test_split_ties_works_inside_blocks_and_keeps_agreeing_traces():
    trace = parse_trace("1-([2-3-4-5]-6)")
    assert format_trace(split_ties(trace, (2, 2)), "plain") == "1-([2-3]-[4-5]-6)"
    assert split_ties(trace, (4,)) is trace


@pytest.mark.parametrize("groups", [(2,), (2, 3), (3, 2, 2)])
def test_split_ties_refuses_a_split_that_is_not_a_cut(groups):
    assert split_ties(parse_trace("<u>6-10-5-14-13</u>-1-2"), groups) is None or \
        sum(groups) == 5


@settings(max_examples=100, deadline=None)
@given(trace=s.traces(16))
def test_the_canonical_count_reads_back_as_its_own_split(trace):
    for balls in (1, 3):
        count = canonical_count(trace, balls)
        assert count.value == count.total == paper_count(trace, balls)
        sizes = tie_sizes(trace)
        if all(k >= 2 for k in sizes):
            assert implied_split(count) == Split(balls, sizes)
        reparsed = count_of(format_count(count))
        assert reparsed == count


def test_count_expression_writes_the_papers_shapes():
    assert count_expression(1, ()) is None
    written = {(b, g): format_count(canonical_count(parse_trace(t), b))
               for b, g, t in [(4, (), "1"), (1, (2,), "[1-2]"), (2, (2,), "[1-2]"),
                               (1, (2, 3), "[1-2]-[3-4-5]")]}
    assert list(written.values()) == ["1+1+1+1=4", "2×1=2", "(1+1)×(2×1)=4", "(2×1)+(3×2×1)=8"]

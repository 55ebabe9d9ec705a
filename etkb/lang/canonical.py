"""Rule-file lines in their canonical form, read without Lark.

Most rule files are written by etkb (``etkb fmt``, ``etkb kb export``, the learner):
each line is exactly what :func:`etkb.lang.printer.format_entry` prints in the
paper's style. Such a line is recognised here by one regular expression and built
straight into the syntax tree, with the spans Lark's parse gives it. Any other line
(other spacing, the plain style, a syntax error, a number too long) is not
recognised (``None``): :mod:`etkb.lang.parser` hands it to the grammar, which stays
the definition of the language and the source of every syntax error.

For every line ``scan_line`` accepts, the tree equals the grammar's parse of it,
spans included, and printing it gives the line back (tests check both, over
generated rules and every row of Tables 2-17).

>>> rule = scan_line("row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2", 1)
>>> rule.trace.items[0], rule.count.total
(Tie(members=(Home(number=6), Home(number=2))), 2)
>>> scan_line("row 3: robot 1  ball 12 -> 6", 1) is None  # two spaces: the grammar's
True
"""

from __future__ import annotations

import re
from typing import Any

from .syntax import (
    Blank,
    Block,
    Comment,
    Condition,
    Count,
    Entry,
    Expr,
    FieldHeader,
    Goal,
    Group,
    Home,
    Joint,
    Num,
    Pass,
    Product,
    Rule,
    Span,
    Step,
    Sum,
    Tie,
    Trace,
)

__all__ = ["scan_line", "scan_rule", "scan_trace", "is_canonical_rule", "Shared"]

_N = r"(?:0|[1-9][0-9]{0,8})"
"""A number as the printer writes it: no leading zero, at most the grammar's 9 digits."""
_STEP = rf"{_N}(?:<>{_N}|>{_N})?"
_TIE = rf"<u>{_STEP}(?:-{_STEP})*</u>"
_BLOCK_ITEM = rf"(?:{_STEP}|{_TIE})"
_ITEM = rf"(?:{_STEP}|{_TIE}|\({_BLOCK_ITEM}(?:-{_BLOCK_ITEM})*\))"
_TRACE = rf"(?:Goal|{_ITEM}(?:-{_ITEM})*)"

_RULE = re.compile(
    rf"(?:row ({_N}):|rule:) (robot ({_N}) ball ({_N}(?:-{_N})*)( contested)?"
    rf"(?: teammates ({_N}(?: {_N})*))?(?: occupied ({_N}(?: {_N})*))?"
    rf"(?: free ({_N}(?: {_N})*))?) -> ({_TRACE})"
    r"(?: count ([0-9()+×]+=[0-9]+|[0-9]+))?(?:  #(.*))?")
"""A rule line as :func:`etkb.lang.printer.format_rule` prints it in the paper's style
(the count is checked by :func:`_count`, the comment's end by :func:`scan_rule`)."""

_HEADER = re.compile(rf"field ({_N})x({_N})(?: goal ({_N}(?: {_N})*))?")
_FLAT_COUNT = re.compile(rf"{_N}(?:[×+]{_N})*={_N}|{_N}")
"""A count column without parentheses, as printed (what :func:`_flat` reads)."""
_NUMBER = re.compile(_N)

_new = object.__new__
_SPAN = tuple(Span.__dict__[name].__set__ for name in ("line", "column", "end_line",
                                                       "end_column"))
_HOME = tuple(Home.__dict__[name].__set__ for name in ("number", "span"))


def _span(line: int | None, column: int, end_column: int) -> Span | None:
    """``Span(line, column, line, end_column)``, made without the dataclass's
    ``__init__``: its fields set through their slots, in half the time (a file of
    100,000 rules has more than a million spans). No line: no span (a shared tree,
    :func:`scan_rule`)."""
    if line is None:
        return None
    span = _new(Span)
    a, b, c, d = _SPAN
    a(span, line)
    b(span, column)
    c(span, line)
    d(span, end_column)
    return span  # type: ignore[no-any-return]


def _home(number: int, span: Span | None) -> Home:
    """``Home(number, span)``, made as :func:`_span` makes a span."""
    home = _new(Home)
    a, b = _HOME
    a(home, number)
    b(home, span)
    return home  # type: ignore[no-any-return]


MAX_DEPTH = 8
"""Deepest parentheses of a count read here; deeper ones (up to the grammar's limit,
:data:`etkb.lang.parser.MAX_NESTING`) go to the grammar."""


def _ints(text: str, sep: str) -> tuple[int, ...]:
    return tuple(map(int, text.split(sep)))


def _step(text: str, line: int | None, at: int) -> Step:
    """The home, joint or pass ``text`` (``6``, ``1<>6``, ``7>9``) at column ``at``."""
    where = _span(line, at, at + len(text))
    if ">" not in text:
        return _home(int(text), where)
    if "<" in text:
        first, _, second = text.partition("<>")
        return Joint(int(first), int(second), where)
    first, _, second = text.partition(">")
    return Pass(int(first), int(second), where)


def _trace(text: str, line: int | None, base: int) -> Trace:
    """The trace ``text`` (already matched by ``_TRACE``), its first character at column
    ``base`` of ``line``.

    Read part by part between the ``-`` (a tie or a block opens and closes on a part's
    edges): the expression has checked the structure already."""
    span = _span(line, base, base + len(text))
    if text == "Goal":
        return Trace((Goal(span),), span)
    items: list[Any] = []
    into = items  # where the next step goes: the trace, an open block or an open tie
    block: list[Any] | None = None
    tie: list[Any] | None = None
    block_at = tie_at = 0
    at = base
    for part in text.split("-"):
        end = at + len(part)
        first = at
        if part[0] == "(":
            block, block_at = [], at
            into = block
            part, first = part[1:], first + 1
        if part[0] == "<":
            tie, tie_at = [], first
            into = tie
            part, first = part[3:], first + 3
        closes_block = part[-1] == ")"
        if closes_block:
            part = part[:-1]
        closes_tie = part[-1] == ">" and part.endswith("</u>")
        if closes_tie:
            part = part[:-4]
        into.append(_step(part, line, first))
        if closes_tie:
            assert tie is not None
            tie_end = end - 1 if closes_block else end
            into = block if block is not None else items
            into.append(Tie(tuple(tie), _span(line, tie_at, tie_end)))
            tie = None
        if closes_block:
            assert block is not None
            items.append(Block(tuple(block), _span(line, block_at, end)))
            block, into = None, items
        at = end + 1
    return Trace(tuple(items), span)


class _Declined(Exception):
    """A count this scanner does not read (the grammar does)."""


def _expr(text: str, pos: int, line: int | None, base: int, depth: int) -> tuple[Expr, int]:
    """The count expression at ``text[pos:]``: the grammar's ``expr`` (``+`` of ``×``)."""
    terms = []
    start = pos
    while True:
        factors = []
        term_start = pos
        while True:
            if pos < len(text) and text[pos] == "(":
                if depth >= MAX_DEPTH:
                    raise _Declined
                inner, end = _expr(text, pos + 1, line, base, depth + 1)
                if end >= len(text) or text[end] != ")":
                    raise _Declined
                factor: Expr = Group(inner, _span(line, base + pos, base + end + 1))
                pos = end + 1
            else:
                m = _NUMBER.match(text, pos)
                if m is None:
                    raise _Declined
                factor = Num(int(m.group()), _span(line, base + pos, base + m.end()))
                pos = m.end()
            factors.append(factor)
            if pos < len(text) and text[pos] == "×":
                pos += 1
                continue
            break
        if len(factors) == 1:
            terms.append(factors[0])
        else:
            terms.append(Product(tuple(factors), _span(line, base + term_start, base + pos)))
        if pos < len(text) and text[pos] == "+":
            pos += 1
            continue
        break
    if len(terms) == 1:
        return terms[0], pos
    return Sum(tuple(terms), _span(line, base + start, base + pos)), pos


def _number(text: str) -> bool:
    """``text`` is a number as printed (the count column's characters are ASCII already)."""
    return 0 < len(text) <= 9 and (text[0] != "0" or text == "0")


def _flat(text: str, line: int | None, base: int) -> Expr | None:
    """A count expression without parentheses (``2×1``, ``1+2×3``): a sum of products
    of numbers, read by splitting (``None``: not one)."""
    terms: list[Expr] = []
    at = base
    for term in text.split("+"):
        if "×" in term:
            factors = []
            factor_at = at
            for factor in term.split("×"):
                if not _number(factor):
                    return None
                end = factor_at + len(factor)
                factors.append(Num(int(factor), _span(line, factor_at, end)))
                factor_at = end + 1
            terms.append(Product(tuple(factors), _span(line, at, at + len(term))))
        else:
            if not _number(term):
                return None
            terms.append(Num(int(term), _span(line, at, at + len(term))))
        at += len(term) + 1
    if len(terms) == 1:
        return terms[0]
    return Sum(tuple(terms), _span(line, base, base + len(text)))


def _count(text: str, line: int | None, base: int) -> Count | None:
    """The count column ``text`` after ``count `` (which starts at column ``base - 6``)."""
    start = base - 6
    expr_text, equals, total = text.rpartition("=")
    if not _number(total) or not total.isdigit():
        return None
    span = _span(line, start, base + len(text))
    if not equals:
        return Count(int(total), None, span)
    if "(" not in expr_text and ")" not in expr_text:
        expr = _flat(expr_text, line, base)
        return None if expr is None else Count(int(total), expr, span)
    try:
        found, end = _expr(expr_text, 0, line, base, 0)
    except _Declined:
        return None
    if end != len(expr_text):
        return None
    return Count(int(total), found, span)


class Shared:
    """What :func:`scan_rule` has read already, by its text: traces and counts (built
    without spans) and tuples of homes. A file of 100,000 generated rules has about
    28,000 distinct traces, a few dozen counts and a few hundred tuples of homes."""

    __slots__ = ("traces", "counts", "homes")

    def __init__(self) -> None:
        self.traces: dict[str, Trace] = {}
        self.counts: dict[str, Count | None] = {}
        self.homes: dict[str, tuple[int, ...]] = {}

    def trace(self, text: str) -> Trace:
        found = self.traces.get(text)
        if found is None:
            found = self.traces[text] = _trace(text, None, 1)
        return found

    def count(self, text: str) -> Count | None:
        if text in self.counts:
            return self.counts[text]
        found = self.counts[text] = _count(text, None, 7)
        return found

    def ints(self, text: str, sep: str) -> tuple[int, ...]:
        found = self.homes.get(text)
        if found is None:
            found = self.homes[text] = _ints(text, sep)
        return found


def scan_rule(text: str, line: int = 1, shared: Shared | None = None) -> Rule | None:
    """The rule ``text`` is, when it is a canonical rule line; ``None`` otherwise.

    ``line`` is the line number its spans get. With ``shared``, the rule's trace and
    count are read once per distinct text and kept there: every rule of that text gets
    the same tree, which has no spans (one tree cannot stand on every line; the rule
    and its condition keep theirs), for a reader that needs no position inside a trace
    or a count (an import without the linter)."""
    m = _RULE.fullmatch(text)
    if m is None:
        return None
    row, _, robot, balls, contested, teammates, occupied, free, trace_text, count_text, \
        comment = m.groups()
    if comment is not None and comment != comment.rstrip():
        return None  # the grammar drops a comment's trailing blanks: not what is printed
    ints = _ints if shared is None else shared.ints
    count = None
    if count_text is not None:
        count = (_count(count_text, line, m.start(10) + 1) if shared is None
                 else shared.count(count_text))
        if count is None:
            return None
    condition = Condition(int(robot), ints(balls, "-"),
                          () if occupied is None else ints(occupied, " "),
                          () if free is None else ints(free, " "),
                          _span(line, m.start(2) + 1, m.end(2) + 1), contested is not None,
                          () if teammates is None else ints(teammates, " "))
    trace = (_trace(trace_text, line, m.start(9) + 1) if shared is None
             else shared.trace(trace_text))
    return Rule(condition, trace, None if row is None else int(row), count, comment,
                _span(line, 1, len(text) + 1))


def scan_trace(text: str) -> Trace | None:
    """The trace ``text`` is, when it is printed in the canonical paper style (line 1)."""
    # Compiled on first use and kept in re's cache: reading a rule file never needs it.
    if re.fullmatch(_TRACE, text) is None:
        return None
    return _trace(text, 1, 1)


def scan_line(text: str, line: int, shared: Shared | None = None) -> Entry | None:
    """The entry of one line of a rule file (spans on ``line``), when the line is in the
    canonical form; ``None`` for any other line. ``shared``: as :func:`scan_rule`."""
    if text.startswith("r"):
        return scan_rule(text, line, shared)
    if not text:
        return Blank(None)
    if text.startswith("#"):
        body = text[1:]
        if body != body.rstrip():
            return None
        return Comment(body, _span(line, 1, len(text) + 1))
    if text.startswith("f"):
        m = _HEADER.fullmatch(text)
        if m is None:
            return None
        w, h, goals = m.groups()
        return FieldHeader(int(w), int(h), () if goals is None else _ints(goals, " "),
                           _span(line, 1, len(text) + 1))
    return None


def is_canonical_rule(text: str) -> bool:
    """True when ``text`` is a rule line exactly as the printer writes it (paper style):
    then ``format_rule(parse_rule(text)) == text``. The same test as :func:`scan_rule`'s,
    without building the rule."""
    m = _RULE.fullmatch(text)
    if m is None:
        return False
    comment, count_text = m.group(11), m.group(10)
    if comment is not None and comment != comment.rstrip():
        return False
    if count_text is None or _FLAT_COUNT.fullmatch(count_text):
        return True
    return "(" in count_text and _count(count_text, 1, m.start(10) + 1) is not None

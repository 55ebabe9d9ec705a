"""Parse the trace language into the AST of :mod:`etkb.lang.syntax`.

The grammar is ``grammar/trace.lark`` (shipped inside the package as
``etkb.grammar``), parsed LALR(1) and turned into frozen dataclasses by a non-recursive
transformer, so no input, however deeply nested, can exhaust the stack.

>>> parse_trace("<u>6-2</u>-5")
Trace(items=(Tie(members=(Home(number=6), Home(number=2))), Home(number=5)))
>>> parse_rule("row 3: robot 1 ball 12 -> [6-2]-5 count 2×1=2").count.total
2
"""

from __future__ import annotations

import dataclasses
import gc
from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from lark import Lark, Token, v_args
from lark.exceptions import (
    UnexpectedCharacters,
    UnexpectedEOF,
    UnexpectedInput,
    UnexpectedToken,
    VisitError,
)
from lark.lexer import Token as LexToken
from lark.tree import Meta
from lark.visitors import Transformer_NonRecursive

from ..errors import RuleSyntaxError
from ..files import read_bounded
from .canonical import scan_line, scan_rule, scan_trace
from .syntax import (
    Blank,
    Block,
    Comment,
    Condition,
    Count,
    Entry,
    FieldHeader,
    Goal,
    Group,
    Home,
    Joint,
    Num,
    Product,
    Rule,
    RuleFile,
    Span,
    Sum,
    Tie,
    Trace,
)

__all__ = ["parse_trace", "parse_rule", "parse_rule_file", "load_rule_file", "read_rule_text",
           "decode_rule_bytes", "grammar_text", "shift_lines", "paused_gc", "MAX_FILE_BYTES",
           "MAX_LINE_LENGTH"]

MAX_NUMBER_DIGITS = 9
"""Home numbers and counts longer than this are syntax errors, not huge ints."""

MAX_NESTING = 32
"""Deepest parenthesis nesting a count expression may have."""

MAX_LINE_LENGTH = 10_000
"""Longest line a rule file may have: a rule is a line a person reads, and the limit
keeps a runaway line (a 10 MB blob) from being lexed at all."""

_EXPECTED_NAMES = {
    "INT": "a number", "_NL": "end of line", "$END": "end of input", "COMMENT": "a comment",
    "MINUS": "'-'", "LPAR": "'('", "RPAR": "')'", "LSQB": "'['", "RSQB": "']'",
    "COLON": "':'", "EQUAL": "'='", "PLUS": "'+'", "TIMES": "'×'", "GOAL": "'Goal'",
}


def grammar_text() -> str:
    """The text of the grammar, read from the installed package."""
    return resources.files("etkb.grammar").joinpath("trace.lark").read_text(encoding="utf-8")


def _span(meta: Meta) -> Span | None:
    if getattr(meta, "empty", True):
        return None
    return Span(meta.line, meta.column, meta.end_line, meta.end_column)


class _Failure(Exception):
    """A semantic syntax error found while building the tree (too many digits ...)."""

    def __init__(self, message: str, token: Any) -> None:
        super().__init__(message)
        self.message = message
        self.line = getattr(token, "line", 1) or 1
        self.column = getattr(token, "column", 1) or 1


def _int(token: Token) -> int:
    if len(token) > MAX_NUMBER_DIGITS:
        raise _Failure(f"number too long ({len(token)} digits; at most {MAX_NUMBER_DIGITS})", token)
    return int(token)


@v_args(meta=True)
class _Build(Transformer_NonRecursive):  # type: ignore[misc]
    """Grammar rule -> AST node, without recursion (no input can exhaust the stack).

    One instance per parse: it keeps the parenthesis depth of the count
    sub-expressions built so far, so parses in several threads never share it.
    """

    def __init__(self) -> None:
        super().__init__()
        self._depths: dict[int, int] = {}

    def _with_depth(self, node: Any, children: Any) -> Any:
        depth = max((self._depths.get(id(x), 0) for x in children), default=0)
        if depth:
            self._depths[id(node)] = depth
        return node

    # traces
    def home(self, meta: Meta, c: list[Token]) -> Home:
        return Home(_int(c[0]), _span(meta))

    def joint(self, meta: Meta, c: list[Token]) -> Joint:
        return Joint(_int(c[0]), _int(c[1]), _span(meta))

    def tie_markup(self, meta: Meta, c: list[Any]) -> Tie:
        return Tie(tuple(c), _span(meta))

    tie_plain = tie_markup

    def block(self, meta: Meta, c: list[Any]) -> Block:
        return Block(tuple(c), _span(meta))

    def goal_trace(self, meta: Meta, c: list[Token]) -> Trace:
        return Trace((Goal(_span(meta)),), _span(meta))

    def trace(self, meta: Meta, c: list[Any]) -> Trace:
        return Trace(tuple(c), _span(meta))

    # count expressions
    def num(self, meta: Meta, c: list[Token]) -> Num:
        return Num(_int(c[0]), _span(meta))

    def group(self, meta: Meta, c: list[Any]) -> Group:
        # Depth is tracked beside the tree (nodes are slotted) so that a printer or
        # evaluator walking the tree recursively can never exhaust the stack.
        depth = self._depths.get(id(c[0]), 0) + 1
        if depth > MAX_NESTING:
            raise _Failure(f"count expression nested deeper than {MAX_NESTING}", meta)
        node = Group(c[0], _span(meta))
        self._depths[id(node)] = depth
        return node

    def sum(self, meta: Meta, c: list[Any]) -> Sum:
        return self._with_depth(Sum(tuple(c), _span(meta)), c)

    def product(self, meta: Meta, c: list[Any]) -> Product:
        factors = tuple(x for x in c if not isinstance(x, LexToken))
        return self._with_depth(Product(factors, _span(meta)), factors)

    def count_expr(self, meta: Meta, c: list[Any]) -> Count:
        return Count(_int(c[1]), c[0], _span(meta))

    def count_total(self, meta: Meta, c: list[Token]) -> Count:
        return Count(_int(c[0]), None, _span(meta))

    # rules
    def row_id(self, meta: Meta, c: list[Token]) -> int:
        return _int(c[0])

    def anonymous_id(self, meta: Meta, c: list[Token]) -> None:
        return None

    def balls(self, meta: Meta, c: list[Token]) -> tuple[int, ...]:
        return tuple(_int(t) for t in c)

    def occupied(self, meta: Meta, c: list[Token]) -> tuple[str, tuple[int, ...]]:
        return ("occupied", tuple(_int(t) for t in c))

    def free(self, meta: Meta, c: list[Token]) -> tuple[str, tuple[int, ...]]:
        return ("free", tuple(_int(t) for t in c))

    def contested(self, meta: Meta, c: list[Any]) -> tuple[str, bool]:
        return ("contested", True)

    def condition(self, meta: Meta, c: list[Any]) -> Condition:
        extra = dict(c[2:])
        return Condition(_int(c[0]), c[1], extra.get("occupied", ()), extra.get("free", ()),
                         _span(meta), bool(extra.get("contested", False)))

    def rule(self, meta: Meta, c: list[Any]) -> Rule:
        rule_id, condition, trace, *rest = c
        count = next((x for x in rest if isinstance(x, Count)), None)
        comment = next((str(x)[1:].rstrip() for x in rest if isinstance(x, LexToken)), None)
        return Rule(condition, trace, rule_id, count, comment, _span(meta))

    def goals(self, meta: Meta, c: list[Token]) -> tuple[int, ...]:
        return tuple(_int(t) for t in c)

    def header(self, meta: Meta, c: list[Any]) -> FieldHeader:
        goals = c[3] if len(c) > 3 else ()
        return FieldHeader(_int(c[0]), _int(c[2]), goals, _span(meta))

    def comment(self, meta: Meta, c: list[Token]) -> Comment:
        return Comment(str(c[0])[1:].rstrip(), _span(meta))

    def blank(self, meta: Meta, c: list[Any]) -> Blank:
        return Blank(None)

    def start(self, meta: Meta, c: list[Any]) -> tuple[Any, ...]:
        return tuple(c)


@cache
def _parser() -> Lark:
    # cache=True keeps the built LALR tables in the temporary folder, keyed by the grammar's
    # hash and Lark's version: every later process loads them instead of building them
    # (about a third of `etkb lint`'s start-up). Lark rebuilds on any unreadable cache file.
    return Lark(
        grammar_text(), start=["start", "trace", "rule"], parser="lalr", lexer="contextual",
        propagate_positions=True, maybe_placeholders=False, cache=True,
    )


def _expected(err: UnexpectedInput) -> tuple[str, ...]:
    names: set[str] = set()
    if isinstance(err, UnexpectedToken) and err.interactive_parser is not None:
        # LALR merges states, so err.expected can list tokens that would fail a
        # step later; asking the parser what it accepts here is exact.
        names = set(err.interactive_parser.accepts())
    elif isinstance(err, (UnexpectedToken, UnexpectedEOF)):
        names = set(err.expected)
    elif isinstance(err, UnexpectedCharacters):
        names = set(err.allowed or ())
    pretty = []
    for n in sorted(names):
        if n in _EXPECTED_NAMES:
            pretty.append(_EXPECTED_NAMES[n])
            continue
        try:
            pattern = _parser().get_terminal(n).pattern
            pretty.append(f"'{pattern.value}'" if pattern.type == "str" else n)
        except KeyError:
            pretty.append(n)
    return tuple(sorted(set(pretty)))


def _source_line(text: str, line: int) -> str:
    start = 0
    for _ in range(line - 1):
        nl = text.find("\n", start)
        if nl < 0:
            return ""
        start = nl + 1
    end = text.find("\n", start)
    return text[start:] if end < 0 else text[start:end]


def _syntax_error(
    err: Exception, text: str, path: str | None, line_offset: int = 0
) -> RuleSyntaxError:
    expected: tuple[str, ...] = ()
    if isinstance(err, _Failure):
        line, column, message, expected = err.line, err.column, err.message, ()
    else:
        assert isinstance(err, UnexpectedInput)
        line = getattr(err, "line", None) or 1
        column = getattr(err, "column", None) or 1
        if line < 1:  # UnexpectedEOF reports -1: point past the end
            lines = text.split("\n")
            line, column = len(lines), len(lines[-1]) + 1
        expected = _expected(err)
        if isinstance(err, UnexpectedCharacters):
            pos = err.pos_in_stream or 0
            got = repr(text[pos]) if pos < len(text) else "end of input"
            message = f"unexpected character {got}"
        elif isinstance(err, UnexpectedToken) and err.token.type != "$END":
            shown = str(err.token)
            shown = shown if len(shown) <= 20 else shown[:17] + "..."
            message = ("unexpected end of line" if err.token.type == "_NL"
                       else f"unexpected {shown!r}")
        else:
            message = "unexpected end of input"
        if expected:
            message += "; expected " + ", ".join(expected)
    return RuleSyntaxError(
        message, path=path, line=line + line_offset, column=column,
        source_line=_source_line(text, line), expected=expected,
    )


def _run(start: str, text: str, path: str | None) -> Any:
    try:
        return _Build().transform(_parser().parse(text, start=start))
    except UnexpectedInput as err:
        raise _syntax_error(err, text, path) from None
    except VisitError as err:
        if isinstance(err.orig_exc, _Failure):
            raise _syntax_error(err.orig_exc, text, path) from None
        raise


def parse_trace(text: str, *, path: str | None = None) -> Trace:
    """Parse one trace in either notation (``<u>6-2</u>-5`` or ``[6-2]-5``)."""
    text = text.strip()
    result = scan_trace(text)
    if result is None:
        result = _run("trace", text, path)
    return result


def parse_rule(text: str, *, path: str | None = None) -> Rule:
    """Parse one rule line, e.g. ``rule: robot 1 ball 12 -> [6-2]-5``."""
    text = text.strip()
    result = scan_rule(text)
    if result is None:
        result = _run("rule", text, path)
    return result


_NODE_FIELDS: dict[type, tuple[str, ...]] = {}


def shift_lines(node: Any, lines: int) -> Any:
    """``node`` with every span moved down by ``lines`` lines (frozen trees are rebuilt)."""
    if isinstance(node, Span):
        return Span(node.line + lines, node.column, node.end_line + lines, node.end_column)
    if isinstance(node, tuple):
        return tuple(shift_lines(n, lines) for n in node)
    if not dataclasses.is_dataclass(node) or isinstance(node, type):
        return node  # numbers and text carry no position
    names = _NODE_FIELDS.get(type(node))
    if names is None:
        names = _NODE_FIELDS[type(node)] = tuple(f.name for f in dataclasses.fields(node))
    changes = {}
    for name in names:
        value = getattr(node, name)
        if value is not None and not isinstance(value, (int, str)):
            changes[name] = shift_lines(value, lines)
    return dataclasses.replace(node, **changes) if changes else node


@contextmanager
def paused_gc() -> Iterator[None]:
    """The cyclic garbage collector paused while a block runs (and resumed after it, if
    it ran before).

    Syntax trees hold no cycles, so pausing it frees nothing late; but a file of
    100,000 rules is millions of tree nodes, and each of the full collections their
    making would trigger walks them all again.
    """
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _entries(text: str, path: str | None) -> tuple[Entry, ...]:
    """The entries of a whole rule file's text, one a line.

    Canonical lines are read by :mod:`etkb.lang.canonical`; any other line is parsed
    by the grammar on its own (the language is line-oriented: a line's syntax never
    depends on another's) and its spans moved to its line. Should a line not parse,
    the whole text goes to the grammar, which raises the error as it always has.
    """
    entries: list[Entry] = []
    for number, line in enumerate(text.split("\n"), start=1):
        entry = scan_line(line, number)
        if entry is None:
            try:
                parsed = _run("start", line, path)
            except RuleSyntaxError:
                return tuple(_run("start", text, path))
            if len(parsed) != 1:  # a line-oriented grammar cannot; stay exact
                return tuple(_run("start", text, path))
            entry = parsed[0] if number == 1 else shift_lines(parsed[0], number - 1)
        entries.append(entry)
    return tuple(entries)


def _check_line_lengths(text: str, path: str | None) -> None:
    if len(text) <= MAX_LINE_LENGTH:
        return
    start = 0
    for number, line in enumerate(text.split("\n"), start=1):
        if len(line) > MAX_LINE_LENGTH:
            raise RuleSyntaxError(
                f"line too long ({len(line)} characters; at most {MAX_LINE_LENGTH})",
                path=path, line=number, column=MAX_LINE_LENGTH + 1,
                source_line=line[:MAX_LINE_LENGTH + 40])
        start += len(line) + 1


def parse_rule_file(text: str, *, path: str | None = None) -> RuleFile:
    """Parse the text of a whole rule file.

    Raises :class:`~etkb.errors.RuleSyntaxError` at the first syntax error, with
    path, line and column; :mod:`etkb.lang.lint` reports every line's error instead.
    """
    if text.startswith("\ufeff"):
        text = text[1:]
    if text.endswith("\n"):
        text = text[:-1]
    _check_line_lengths(text, path)
    try:
        with paused_gc():
            entries = _entries(text, path)
    except RuleSyntaxError as err:
        # A file's last line ends where the input does: say what the reader sees, in
        # the words `etkb lint` uses for the same line.
        message = err.message.replace("end of input", "end of line")
        message = message.replace("end of line, end of line", "end of line")
        raise RuleSyntaxError(message, path=err.path, line=err.line, column=err.column,
                              source_line=err.source_line, expected=err.expected) from None
    return RuleFile(tuple(entries), path)


MAX_FILE_BYTES = 8 * 1024 * 1024
"""Largest rule file (or stored KB text) etkb reads: more is refused unread. Tables
2-17 take 13 KB; 8 MB holds some 150,000 rules (every condition of the largest field)."""


def decode_rule_bytes(data: bytes, path: str | None = None) -> str:
    """The text of a rule file's bytes: UTF-8, a leading byte-order mark dropped.

    Line ends are left as they are: a line ends at ``\\n`` (``\\r\\n`` is one line
    end, a lone ``\\r`` is blank space), for the parser and the linter alike.
    Non-UTF-8 bytes raise :class:`~etkb.errors.RuleSyntaxError` at their line and column.
    """
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        column = err.start - (data.rfind(b"\n", 0, err.start) + 1) + 1
        raise RuleSyntaxError(f"not UTF-8 text ({err.reason} at byte {err.start})",
                              path=path, line=line, column=column, code="E002") from None
    return text[1:] if text.startswith("\ufeff") else text


def read_rule_text(path: str | Path) -> str:
    """The text of a rule file: the one reader every command uses.

    Only a regular file of at most :data:`MAX_FILE_BYTES` is read (a FIFO, a device
    or a folder raises :class:`~etkb.errors.UnreadableFileError`, an ``OSError``,
    before anything is read); see :func:`decode_rule_bytes` for the decoding.
    """
    data = read_bounded(path, MAX_FILE_BYTES, what="rule file")
    return decode_rule_bytes(data, str(path))


def load_rule_file(path: str | Path) -> RuleFile:
    """Read (:func:`read_rule_text`) and parse a rule file."""
    return parse_rule_file(read_rule_text(path), path=str(path))

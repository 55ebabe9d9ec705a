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
import re
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ..errors import RuleSyntaxError
from ..files import read_bounded
from .bounds import MAX_NESTING, MAX_NUMBER_DIGITS
from .canonical import Shared, scan_line, scan_rule, scan_trace
from .syntax import (
    Entry,
    FieldHeader,
    Rule,
    RuleFile,
    Span,
    Trace,
)

__all__ = ["parse_trace", "parse_rule", "parse_rule_file", "parse_lines", "load_rule_file",
           "read_rule_text",
           "decode_rule_bytes", "grammar_text", "shift_lines", "paused_gc", "MAX_FILE_BYTES",
           "MAX_LINE_LENGTH", "MAX_NUMBER_DIGITS", "MAX_NESTING"]


MAX_LINE_LENGTH = 10_000
"""Longest line a rule file may have: a rule is a line a person reads, and the limit
keeps a runaway line (a 10 MB blob) from being lexed at all."""


def grammar_text() -> str:
    """The text of the grammar, read from the installed package."""
    from .grammar import grammar_text

    return grammar_text()


def _run(start: str, text: str, path: str | None) -> Any:
    """The grammar's parse of ``text`` from rule ``start``: Lark is imported only here,
    for a line :mod:`etkb.lang.canonical` did not recognise."""
    from .grammar import run

    return run(start, text, path)


def _text(text: object, name: str = "text") -> str:
    """``text`` if it is a string; else a ``TypeError`` naming it (bytes: decode them)."""
    if isinstance(text, str):
        return text
    hint = " (decode bytes first, e.g. as UTF-8)" if isinstance(text, bytes | bytearray) else ""
    raise TypeError(f"{name} must be a str, actual value: {repr(text)[:80]}{hint}")


def parse_trace(text: str, *, path: str | None = None) -> Trace:
    """Parse one trace in either notation (``<u>6-2</u>-5`` or ``[6-2]-5``)."""
    text = _text(text).strip()
    result = scan_trace(text)
    if result is None:
        result = _run("trace", text, path)
    return result


def parse_rule(text: str, *, path: str | None = None) -> Rule:
    """Parse one rule line, e.g. ``rule: robot 1 ball 12 -> [6-2]-5``."""
    text = _text(text).strip()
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


def _entries(text: str, path: str | None, shared: bool = False) -> tuple[Entry, ...]:
    """The entries of a whole rule file's text, one a line.

    Canonical lines are read by :mod:`etkb.lang.canonical` (``shared``: each distinct
    trace and count once, the same tree without spans for every rule of its text); any
    other line is parsed by the grammar on its own (the language is line-oriented: a
    line's syntax never depends on another's) and its spans moved to its line. Should a
    line not parse, the whole text goes to the grammar, which raises the error as it
    always has.
    """
    entries: list[Entry] = []
    trees = Shared() if shared else None
    for number, line in enumerate(text.split("\n"), start=1):
        entry = scan_line(line, number, trees)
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
    The error quotes its line only if the text is a rule file with a bad line: one in
    which no line is a rule or a field header (a key, a password file) is named by
    position alone, as `etkb lint` names it.
    """
    try:
        return parse_lines(text, path=path)
    except RuleSyntaxError as err:
        if not err.source_line or _holds_a_rule(text):
            raise
        raise RuleSyntaxError(unquoted(err.message), path=err.path, line=err.line,
                              column=err.column, expected=err.expected) from None


def parse_lines(text: str, *, path: str | None = None, shared: bool = False) -> RuleFile:
    """:func:`parse_rule_file`, its error always quoting the line (for the linter, which
    parses a bad file's lines one at a time and judges the file itself).

    ``shared``: the rules of canonical lines share one tree for each distinct trace and
    count, without spans (:func:`etkb.lang.canonical.scan_rule`); for a reader that
    needs no position inside a trace or a count (an import without the linter)."""
    if _text(text).startswith("\ufeff"):
        text = text[1:]
    if text.endswith("\n"):
        text = text[:-1]
    _check_line_lengths(text, path)
    try:
        with paused_gc():
            entries = _entries(text, path, shared)
    except RuleSyntaxError as err:
        # A file's last line ends where the input does: say what the reader sees, in
        # the words `etkb lint` uses for the same line.
        message = err.message.replace("end of input", "end of line")
        message = message.replace("end of line, end of line", "end of line")
        raise RuleSyntaxError(message, path=err.path, line=err.line, column=err.column,
                              source_line=err.source_line, expected=err.expected) from None
    return RuleFile(tuple(entries), path)


_QUOTED = re.compile(r"""^unexpected (?:character )?(?:'(?:[^'\\]|\\.)*'|"(?:[^"\\]|\\.)*")""")


def unquoted(message: str) -> str:
    """A syntax error's message without the token it quotes from the line."""
    return _QUOTED.sub("unexpected text", message)


_RULE_START = re.compile(r"\s*(?:row\s+\d+\s*:|rule\s*:|field\s+\d)")


def starts_like_a_rule(line: str) -> bool:
    """Does ``line`` begin as a rule or a field header does (a rule with a typo)?"""
    return _RULE_START.match(line) is not None


def _holds_a_rule(text: str) -> bool:
    """Does any line of ``text`` parse as a rule or a field header, or begin as one (a
    rule file with a bad line, rather than a file of another kind)?"""
    for line in text.split("\n"):
        if starts_like_a_rule(line):
            return True
        try:
            entries = _entries(line, None)
        except RuleSyntaxError:
            continue
        if any(isinstance(e, Rule | FieldHeader) for e in entries):
            return True
    return False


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

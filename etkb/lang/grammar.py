"""The grammar's side of the parser: Lark, and the tree built from its parse.

:mod:`etkb.lang.parser` reads canonical lines without it (:mod:`etkb.lang.canonical`)
and imports this module only for a line it must hand to the grammar, so that a run
that meets only canonical lines never imports Lark.
"""

from __future__ import annotations

from functools import cache
from importlib import resources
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
from .bounds import MAX_NESTING, MAX_NUMBER_DIGITS
from .syntax import (
    Blank,
    Block,
    Comment,
    Condition,
    Count,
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
    Sum,
    Tie,
    Trace,
)

__all__ = ["run", "grammar_text"]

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

    def pass_step(self, meta: Meta, c: list[Token]) -> Pass:
        return Pass(_int(c[0]), _int(c[1]), _span(meta))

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

    def teammates(self, meta: Meta, c: list[Token]) -> tuple[str, tuple[int, ...]]:
        return ("teammates", tuple(_int(t) for t in c))

    def condition(self, meta: Meta, c: list[Any]) -> Condition:
        extra = dict(c[2:])
        return Condition(_int(c[0]), c[1], extra.get("occupied", ()), extra.get("free", ()),
                         _span(meta), bool(extra.get("contested", False)),
                         extra.get("teammates", ()))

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


def run(start: str, text: str, path: str | None) -> Any:
    """The tree of ``text`` parsed from the grammar's rule ``start``; RuleSyntaxError."""
    try:
        return _Build().transform(_parser().parse(text, start=start))
    except UnexpectedInput as err:
        raise _syntax_error(err, text, path) from None
    except VisitError as err:
        if isinstance(err.orig_exc, _Failure):
            raise _syntax_error(err.orig_exc, text, path) from None
        raise



"""Print the AST back as text, in the paper's markup or in plain text.

Two styles, one printer: ``paper`` writes ties as ``<u>6-2</u>`` and products
with ``×`` as Tables 2-17 do; ``plain`` writes ``[6-2]`` and ``x``, for keyboards
and terminals. For every AST, ``parse(print(ast)) == ast`` in both styles.

>>> from etkb.lang.parser import parse_trace
>>> format_trace(parse_trace("[6-2]-5"), "paper")
'<u>6-2</u>-5'
>>> format_trace(parse_trace("<u>6-2</u> -5"), "plain")
'[6-2]-5'
"""

from __future__ import annotations

from typing import Literal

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
    Item,
    Joint,
    Num,
    Pass,
    Product,
    Rule,
    RuleFile,
    Step,
    Sum,
    Tie,
    Trace,
)

__all__ = ["Style", "STYLES", "format_trace", "format_count", "format_condition", "format_rule",
           "format_entry", "format_rule_file", "collapse_blank_lines", "canonical_text"]

Style = Literal["paper", "plain"]
STYLES: tuple[Style, ...] = ("paper", "plain")

_TIE = {"paper": ("<u>", "</u>"), "plain": ("[", "]")}
_TIMES = {"paper": "×", "plain": "x"}


def _check(style: str) -> None:
    if style not in _TIE:
        raise ValueError(f"style must be 'paper' or 'plain', actual value: {style!r}")


def _step(s: Step) -> str:
    if isinstance(s, Home):
        return str(s.number)
    return f"{s.first}<>{s.second}" if isinstance(s, Joint) else f"{s.first}>{s.second}"


def _item(item: Item | Step, style: Style) -> str:
    kind = type(item)
    if kind is Home:
        return str(item.number)  # type: ignore[union-attr]
    if kind is Joint:
        return f"{item.first}<>{item.second}"  # type: ignore[union-attr]
    if isinstance(item, (Home, Joint, Pass)):
        return _step(item)
    if isinstance(item, Tie):
        left, right = _TIE[style]
        return left + "-".join(_step(m) for m in item.members) + right
    if isinstance(item, Block):
        return "(" + "-".join(_item(i, style) for i in item.items) + ")"
    if isinstance(item, Goal):
        return "Goal"
    raise TypeError(f"not a trace item: {item!r}")


def format_trace(trace: Trace, style: Style = "paper") -> str:
    """``2-3-(7-5-1<>6-10-11-9)``, ``<u>6-2</u>-5`` (paper) or ``[6-2]-5`` (plain)."""
    _check(style)
    return "-".join(_item(i, style) for i in trace.items)


def _expr(e: Expr, times: str) -> str:
    if isinstance(e, Num):
        return str(e.value)
    if isinstance(e, Group):
        return "(" + _expr(e.inner, times) + ")"
    if isinstance(e, Sum):
        return "+".join(_expr(t, times) for t in e.terms)
    if isinstance(e, Product):
        return times.join(_expr(f, times) for f in e.factors)
    raise TypeError(f"not a count expression: {e!r}")


def format_count(count: Count, style: Style = "paper") -> str:
    """``1``, ``2×1=2`` (paper) or ``2x1=2`` (plain)."""
    _check(style)
    if count.expr is None:
        return str(count.total)
    return f"{_expr(count.expr, _TIMES[style])}={count.total}"


def format_condition(condition: Condition) -> str:
    """``robot 6 ball 7 occupied 2 3``; ``robot 14 ball 7 contested occupied 10``;
    ``robot 7 ball 7 teammates 9 occupied 10``."""
    text = f"robot {condition.robot} ball {'-'.join(map(str, condition.balls))}"
    if condition.contested:
        text += " contested"
    if condition.teammates:
        text += " teammates " + " ".join(map(str, condition.teammates))
    if condition.occupied:
        text += " occupied " + " ".join(map(str, condition.occupied))
    if condition.free:
        text += " free " + " ".join(map(str, condition.free))
    return text


def format_rule(rule: Rule, style: Style = "paper") -> str:
    """One rule line, e.g. ``row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2``."""
    head = "rule:" if rule.id is None else f"row {rule.id}:"
    text = f"{head} {format_condition(rule.condition)} -> {format_trace(rule.trace, style)}"
    if rule.count is not None:
        text += f" count {format_count(rule.count, style)}"
    if rule.comment is not None:
        text += f"  #{rule.comment}"
    return text


def format_entry(entry: Entry, style: Style = "paper") -> str:
    """One line of a rule file."""
    if isinstance(entry, Rule):
        return format_rule(entry, style)
    if isinstance(entry, FieldHeader):
        goals = " goal " + " ".join(map(str, entry.goals)) if entry.goals else ""
        return f"field {entry.width}x{entry.height}{goals}"
    if isinstance(entry, Comment):
        return f"#{entry.text}"
    if isinstance(entry, Blank):
        return ""
    raise TypeError(f"not a rule-file entry: {entry!r}")


def format_rule_file(rule_file: RuleFile, style: Style = "paper") -> str:
    """The whole file, one entry a line, ending in a newline."""
    _check(style)
    return "".join(format_entry(e, style) + "\n" for e in rule_file.entries)


def collapse_blank_lines(rule_file: RuleFile) -> RuleFile:
    """Runs of blank lines become one; blank lines at the start and end go."""
    entries: list[Entry] = []
    for entry in rule_file.entries:
        if isinstance(entry, Blank) and (not entries or isinstance(entries[-1], Blank)):
            continue
        entries.append(entry)
    while entries and isinstance(entries[-1], Blank):
        entries.pop()
    return RuleFile(tuple(entries) or (Blank(),), rule_file.path)


def canonical_text(rule_file: RuleFile, style: Style = "paper") -> str:
    """What ``etkb fmt`` writes: one space between parts, one blank line at most."""
    return format_rule_file(collapse_blank_lines(rule_file), style)

"""The linter's ``fix:`` suggestions that are edits, as edits an editor can apply.

Some fixes say what to type (``Goal``, ``1<>5``, a corrected trace, ``=4``); some
say what to remove (a repeated rule, a second field header, a home in the wrong
list). :func:`fix_edit` turns those into one :class:`Edit` of the file's text;
fixes that need a person's choice ("make one condition more specific") give
``None``. The language server offers each edit as a quick fix; ``etkb lint --fix``
applies them all (:func:`fix_text`).

>>> from etkb.lang.lint import lint_text
>>> text = "row 5: robot 1 ball 2 -> 6-5 count 1\\n"
>>> d = next(d for d in lint_text(text) if d.code == "W206")
>>> edit = fix_edit(d, text)
>>> apply_edit(text, edit)
'row 5: robot 1 ball 2 -> Goal count 1\\n'
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from .incremental import LineParser
from .lint import Diagnostic
from .printer import format_condition
from .syntax import Condition, FieldHeader, Rule, Span

__all__ = ["Edit", "fix_edit", "apply_edit", "fix_text", "FIXABLE", "MAX_FIX_PASSES"]

FIXABLE = ("W206", "E204", "W302", "E301", "W401", "E103", "E501", "E102")
"""The codes whose fix :func:`fix_edit` can apply (when the finding has one)."""


@dataclass(frozen=True, slots=True)
class Edit:
    """Replace the text from (line, column) up to (end_line, end_column), 1-based, end
    exclusive, with ``text``; what it does is ``title``."""

    line: int
    column: int
    end_line: int
    end_column: int
    text: str
    title: str


def _entry_on(text: str, line: int, parser: LineParser) -> object | None:
    rule_file, _ = parser.parse(text)
    entries = rule_file.entries
    return entries[line - 1] if 0 < line <= len(entries) else None


def _replace(span: Span | None, text: str, title: str) -> Edit | None:
    if span is None:
        return None
    return Edit(span.line, span.column, span.end_line, span.end_column, text, title)


def _delete_line(line: int, title: str) -> Edit:
    return Edit(line, 1, line + 1, 1, "", title)


def _condition_without(rule: Rule, homes: set[int], *, balls: bool) -> Edit | None:
    c = rule.condition
    if balls:
        kept = tuple(b for b in c.balls if b not in homes)
        if not kept:
            return None  # no ball home left: the rule must go, a person's choice
        new = dataclasses.replace(c, balls=kept)
    else:
        new = dataclasses.replace(c, occupied=tuple(h for h in c.occupied if h not in homes),
                                  free=tuple(h for h in c.free if h not in homes),
                                  teammates=tuple(h for h in c.teammates if h not in homes))
    return _replace(c.span, format_condition(Condition(new.robot, new.balls, new.occupied,
                                                       new.free, contested=new.contested,
                                                       teammates=new.teammates)),
                    f"remove {', '.join(map(str, sorted(homes)))} from the condition")


def fix_edit(diagnostic: Diagnostic, text: str, parser: LineParser | None = None
             ) -> Edit | None:
    """The edit that applies ``diagnostic``'s fix to ``text``, or ``None`` if there is none."""
    if not isinstance(diagnostic, Diagnostic):
        raise TypeError(f"diagnostic must be a Diagnostic, actual value: {diagnostic!r}")
    d, fix = diagnostic, diagnostic.fix
    if fix is None or d.code not in FIXABLE:
        return None
    entry = _entry_on(text, d.line, parser or LineParser())
    if d.code == "E103":
        if fix == "remove it" and isinstance(entry, FieldHeader):
            return _delete_line(d.line, "remove the second field header")
        return None
    if not isinstance(entry, Rule):
        return None
    rule = entry
    if d.code == "W401":
        return _delete_line(d.line, "remove the repeated rule")
    if d.code in ("W206", "W302"):
        return _replace(rule.trace.span, fix, f"replace the trace with {fix}")
    if d.code == "E204":
        step = next((s for s in rule.trace.steps() if s.span is not None
                     and (s.span.line, s.span.column) == (d.line, d.column)), None)
        return _replace(step.span if step else None, fix, f"replace the joint move with {fix}")
    if d.code == "E301" and rule.count is not None and rule.count.span is not None:
        span = rule.count.span
        line_text = text.split("\n")[d.line - 1]
        equals = line_text.rfind("=", span.column - 1, span.end_column - 1)
        if equals < 0:
            return None
        return Edit(d.line, equals + 1, d.line, span.end_column, fix, f"make the total {fix[1:]}")
    if d.code == "E501":
        c = rule.condition
        return _condition_without(rule, set(c.occupied + c.free + c.teammates)
                                  & ({rule.condition.robot} | set(rule.condition.balls)),
                                  balls=False)
    if d.code == "E102":
        return _condition_without(rule, {rule.condition.robot}, balls=True)
    return None


def apply_edit(text: str, edit: Edit) -> str:
    """``text`` with ``edit`` applied (columns count characters)."""
    lines = text.split("\n")

    def offset(line: int, column: int) -> int:
        if line > len(lines):
            return len(text)
        return sum(len(x) + 1 for x in lines[:line - 1]) + column - 1

    start, end = offset(edit.line, edit.column), offset(edit.end_line, edit.end_column)
    return text[:start] + edit.text + text[end:]


MAX_FIX_PASSES = 10
"""Rounds of fixing at most: a fix can reveal another (or, in theory, undo one)."""


def fix_text(text: str, findings: Callable[[str], list[Diagnostic]]) -> tuple[str, int]:
    """``text`` with every finding's edit applied, and how many were applied.

    ``findings(text)`` lints a text (with the caller's selection and ``# noqa``);
    each round applies at most one edit per line, bottom up so that positions hold,
    and lints again, until nothing is left to fix or :data:`MAX_FIX_PASSES` rounds.
    """
    fixed = 0
    parser = LineParser()
    for _ in range(MAX_FIX_PASSES):
        edits: dict[int, Edit] = {}
        for d in findings(text):
            edit = fix_edit(d, text, parser)
            if edit is not None and d.line not in edits:
                edits[d.line] = edit
        if not edits:
            break
        for line in sorted(edits, reverse=True):
            text = apply_edit(text, edits[line])
        fixed += len(edits)
    return text, fixed

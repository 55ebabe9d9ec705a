"""Parse and lint a rule file line by line, reusing what was found on lines seen before.

The trace language is line-oriented: a line's syntax never depends on another's.
An editor re-parses a file on every keystroke, so :class:`LineParser` keeps each
distinct line's parse (at line 1) and only moves its positions to where the line
stands now; a change to one line of the paper's 211-row file re-parses one line.
The result equals :func:`etkb.lang.lint.parse_leniently`'s, positions included.
Likewise a rule's own checks read only the rule and the field, so :meth:`LineParser.lint`
keeps them for each line where it stands and runs them again only on changed lines;
the checks of rules against each other run on the whole file every time.

>>> parser = LineParser()
>>> rule_file, errors = parser.parse("row 1: robot 1 ball 2 -> Goal\\nrow 2: robot\\n")
>>> [type(e).__name__ for e in rule_file.entries], [(d.line, d.code) for d in errors]
(['Rule', 'Blank'], [(2, 'E001')])
>>> moved, _ = parser.parse("\\nrow 1: robot 1 ball 2 -> Goal")
>>> rule_file.rules[0].span.line, moved.rules[0].span.line
(1, 2)
"""

from __future__ import annotations

from ..errors import RuleSyntaxError
from ..field import Field
from ..validate import whole
from .checks import FileView
from .lint import Diagnostic, file_diagnostics, line_syntax_diagnostic, rule_diagnostics
from .parser import parse_lines, shift_lines, starts_like_a_rule
from .syntax import Blank, Entry, FieldHeader, Rule, RuleFile

__all__ = ["LineParser", "MAX_CACHED_LINES"]

MAX_CACHED_LINES = 50_000
"""Distinct lines remembered; past this the cache starts afresh (bounded memory)."""


class LineParser:
    """A rule-file parser with a memory of lines: :meth:`parse` and :meth:`lint`."""

    def __init__(self, max_lines: int = MAX_CACHED_LINES) -> None:
        whole(max_lines, "max_lines", low=1)
        self.max_lines = max_lines
        self._cache: dict[str, Entry | RuleSyntaxError] = {}
        self._placed: dict[tuple[str, int], Entry] = {}
        """Entries moved to their line: most edits leave the other lines where they were."""
        self._checked: dict[tuple[str, Field], dict[tuple[str, int], list[Diagnostic]]] = {}
        """A rule's own findings, by path and field, then by its line's text and number."""
        self._checked_count = 0

    def _line(self, line: str) -> Entry | RuleSyntaxError:
        cached = self._cache.get(line)
        if cached is None:
            try:
                entries = parse_lines(line).entries
                cached = entries[0] if len(entries) == 1 else RuleSyntaxError(
                    "a line parsed as more than one entry")  # a line-oriented grammar cannot
            except RuleSyntaxError as err:
                cached = err
            if len(self._cache) >= self.max_lines:
                self._cache.clear()
            self._cache[line] = cached
        return cached

    def parse(self, text: str, path: str = "<string>") -> tuple[RuleFile, list[Diagnostic]]:
        """The rule file and its syntax errors, as :func:`parse_leniently` gives them."""
        rule_file, errors, _ = self._parse(text, path)
        return rule_file, errors

    def _parse(self, text: str, path: str) -> tuple[RuleFile, list[Diagnostic], list[str]]:
        if not isinstance(text, str):
            raise TypeError(f"text must be a str, actual value: {type(text).__name__}")
        lines = text.split("\n")
        if text.endswith("\n"):
            lines.pop()  # a final newline ends the last line; it starts no new one
        entries: list[Entry] = []
        failures: list[tuple[RuleSyntaxError, int, str]] = []
        for number, line in enumerate(lines, start=1):
            parsed = self._line(line)
            if isinstance(parsed, RuleSyntaxError):
                failures.append((parsed, number, line))
                entries.append(Blank())
            elif number == 1:
                entries.append(parsed)
            else:
                placed = self._placed.get((line, number))
                if placed is None:
                    if len(self._placed) >= self.max_lines:
                        self._placed.clear()
                    placed = self._placed[line, number] = shift_lines(parsed, number - 1)
                entries.append(placed)
        if len(entries) > 1 and failures and failures[-1][1] == len(lines) \
                and not text.endswith("\n"):
            entries.pop()  # as parse_leniently: a bad last line, blanked, ends the file
        # As parse_leniently: a file with no rule and no header is not quoted.
        ours = any(isinstance(e, Rule | FieldHeader) for e in entries) or any(
            starts_like_a_rule(line) for _, _, line in failures)
        errors = [line_syntax_diagnostic(err, path, number, line, quote=ours)
                  for err, number, line in failures]
        return RuleFile(tuple(entries) or (Blank(),), path), errors, lines

    def lint(self, text: str, path: str = "<string>", *, coverage: bool = False
             ) -> list[Diagnostic]:
        """What :func:`etkb.lang.lint.lint_text` finds, re-parsing only new lines."""
        rule_file, diagnostics, lines = self._parse(text, path)
        view = FileView(rule_file, path)
        checked = self._checked.setdefault((path, view.field), {})
        for rule in rule_file.rules:
            number = rule.span.line if rule.span is not None else 0
            key = (lines[number - 1] if 0 < number <= len(lines) else "", number)
            found = checked.get(key)
            if found is None:
                if self._checked_count >= self.max_lines:
                    self._checked.clear()
                    self._checked_count = 0
                    checked = self._checked.setdefault((path, view.field), {})
                found = checked[key] = rule_diagnostics(rule, view)
                self._checked_count += 1
            diagnostics += found
        diagnostics += file_diagnostics(view, coverage=coverage)
        return sorted(diagnostics, key=lambda d: (d.line, d.column, d.code))

"""The language server's answers, computed from the library, in lsprotocol's types.

Positions: etkb counts 1-based lines and columns in characters; the protocol counts
0-based lines and, by default, UTF-16 code units. :class:`Document` converts.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lsprotocol import types

from ..engine.core import Engine, EngineRule
from ..errors import RuleSyntaxError
from ..lang.counting import canonical_count, paper_count
from ..lang.fixes import Edit, fix_edit
from ..lang.incremental import LineParser
from ..lang.lint import Diagnostic, field_of
from ..lang.parser import parse_rule_file
from ..lang.printer import canonical_text, format_condition, format_count, format_trace
from ..lang.selection import Selection, filter_findings
from ..lang.syntax import FieldHeader, Rule, RuleFile, Span
from ..lang.tiers import rule_tiers

__all__ = ["Document", "diagnostics", "formatting", "hover", "code_actions", "symbols"]

SOURCE = "etkb"


@dataclass
class Document:
    """One open rule file: its text, split into lines, parsed through a shared cache."""

    text: str
    path: str = "<string>"
    parser: LineParser = field(default_factory=LineParser)
    selection: Selection = field(default_factory=Selection)
    """What ``etkb lint`` would report here: its settings, then ``# noqa`` comments."""

    def __post_init__(self) -> None:
        self.lines = self.text.split("\n")
        self.rule_file, self.syntax = self.parser.parse(self.text, self.path)

    def character(self, line: int, column: int) -> int:
        """The protocol's character offset (UTF-16) of 1-based ``line``, ``column``."""
        if not 0 < line <= len(self.lines):
            return 0
        before = self.lines[line - 1][:max(column - 1, 0)]
        return len(before) if before.isascii() else len(before.encode("utf-16-le")) // 2

    def column(self, position: types.Position) -> int:
        """The 1-based character column of a protocol position."""
        if not 0 <= position.line < len(self.lines):
            return 1
        text = self.lines[position.line]
        if text.isascii():
            return min(position.character, len(text)) + 1
        units = 0
        for index, ch in enumerate(text):
            if units >= position.character:
                return index + 1
            units += 2 if ord(ch) > 0xFFFF else 1
        return len(text) + 1

    def position(self, line: int, column: int) -> types.Position:
        if line > len(self.lines):  # past the last line: its end
            return types.Position(len(self.lines) - 1, len(self.lines[-1]))
        return types.Position(line - 1, self.character(line, column))

    def range(self, line: int, column: int, end_line: int | None, end_column: int | None
              ) -> types.Range:
        if end_line is None or end_column is None:  # no extent: the rest of the line
            end_line = line
            end_column = len(self.lines[line - 1]) + 1 if 0 < line <= len(self.lines) else column
        return types.Range(self.position(line, column), self.position(end_line, end_column))

    def span_range(self, span: Span) -> types.Range:
        return self.range(span.line, span.column, span.end_line, span.end_column)

    def lint(self) -> list[Diagnostic]:
        return filter_findings(self.parser.lint(self.text, self.path), self.text, self.selection)

    def rule_on(self, line: int) -> Rule | None:
        """The rule on 1-based ``line``, if that line holds one."""
        entries = self.rule_file.entries
        entry = entries[line - 1] if 0 < line <= len(entries) else None
        return entry if isinstance(entry, Rule) else None


def _severity(d: Diagnostic) -> types.DiagnosticSeverity:
    return (types.DiagnosticSeverity.Error if d.severity == "error"
            else types.DiagnosticSeverity.Warning)


def to_lsp(doc: Document, d: Diagnostic) -> types.Diagnostic:
    """One linter finding as a protocol diagnostic (its fix, if any, in ``data``)."""
    message = d.message + (f" (fix: {d.fix})" if d.fix else "")
    return types.Diagnostic(range=doc.range(d.line, d.column, d.end_line, d.end_column),
                            message=message, severity=_severity(d), code=d.code,
                            source=SOURCE, data={"fix": d.fix} if d.fix else None)


def diagnostics(doc: Document, found: list[Diagnostic] | None = None) -> list[types.Diagnostic]:
    """The linter's findings on the document (``found``, or linted now)."""
    return [to_lsp(doc, d) for d in (doc.lint() if found is None else found)]


def formatting(doc: Document, style: str = "paper") -> list[types.TextEdit] | None:
    """One edit giving the canonical text, none when it is already canonical.

    A file with a syntax error is not formatted (``None``): the diagnostics say why.
    """
    try:
        parsed = parse_rule_file(doc.text, path=doc.path)
    except RuleSyntaxError:
        return None
    canonical = canonical_text(parsed, style)  # type: ignore[arg-type]
    if canonical == doc.text:
        return []
    end = types.Position(len(doc.lines), 0)
    return [types.TextEdit(types.Range(types.Position(0, 0), end), canonical)]


def _tiers_text(rule: Rule) -> str:
    tiers = rule_tiers(rule)
    return " > ".join("{" + ", ".join(map(str, t)) + "}" for t in tiers) if tiers else "Goal"


def _empty_field_move(rule: Rule, rule_file: RuleFile, path: str) -> str:
    """What the engine does with this rule alone, on a field empty but for its condition."""
    c = rule.condition
    ball = c.balls[0]
    try:
        engine = Engine([EngineRule(rule, path, rule.span.line if rule.span else None)],
                        field_of(rule_file))
        decision = engine.decide(c.robot, ball, c.occupied, contested=c.contested,
                                 teammates=c.teammates)
    except ValueError as err:
        return f"The engine cannot follow this rule: {err}."
    where = "an empty field"
    if c.occupied:
        verb = "is" if len(c.occupied) == 1 else "are"
        where = f"a field where only {', '.join(map(str, c.occupied))} {verb} occupied"
    if c.teammates:
        where += f", teammates on {', '.join(map(str, c.teammates))}"
    if c.contested:
        where += ", the ball contested,"
    head = f"On {where}, robot {c.robot} ball {ball}"
    if len(c.balls) > 1:
        head += f" (the first of ball homes {'-'.join(map(str, c.balls))})"
    lines = decision.explanation.split("\n")
    return head + ":\n\n```\n" + "\n".join(lines) + "\n```"


def hover_text(rule: Rule, rule_file: RuleFile, path: str) -> str:
    """Markdown for a rule: its tiers, its move on an empty field and why, its count."""
    name = f"row {rule.id}" if rule.id is not None else "rule"
    trace = format_trace(rule.trace, "plain")
    parts = [f"**{name}**: {format_condition(rule.condition)} → `{trace}`",
             f"Ranked tiers (best first): {_tiers_text(rule)}",
             _empty_field_move(rule, rule_file, path)]
    balls = len(rule.condition.balls)
    expected = paper_count(rule.trace, balls)
    written = (f"; the row says {format_count(rule.count, 'plain')}"
               if rule.count is not None else "; the row has no count")
    agree = "" if rule.count is None else (" (they agree)" if rule.count.total == expected
                                           else " (they disagree: W302)")
    parts.append(f"Count under the paper's rule: "
                 f"{format_count(canonical_count(rule.trace, balls), 'plain')}{written}{agree}")
    return "\n\n".join(parts)


def hover(doc: Document, position: types.Position) -> types.Hover | None:
    rule = doc.rule_on(position.line + 1)
    if rule is None or rule.span is None:
        return None
    return types.Hover(contents=types.MarkupContent(types.MarkupKind.Markdown,
                                                    hover_text(rule, doc.rule_file, doc.path)),
                       range=doc.span_range(rule.span))


def _overlaps(doc: Document, d: Diagnostic, wanted: types.Range) -> bool:
    r = doc.range(d.line, d.column, d.end_line, d.end_column)
    return not ((r.end.line, r.end.character) < (wanted.start.line, wanted.start.character)
                or (r.start.line, r.start.character) > (wanted.end.line, wanted.end.character))


def _text_edit(doc: Document, edit: Edit) -> types.TextEdit:
    return types.TextEdit(doc.range(edit.line, edit.column, edit.end_line, edit.end_column),
                          edit.text)


def code_actions(doc: Document, uri: str, wanted: types.Range,
                 found: list[Diagnostic] | None = None) -> list[types.CodeAction]:
    """A quick fix for each finding in ``wanted`` whose ``fix:`` is an edit (of ``found``,
    the document's lint, or linted now)."""
    actions = []
    for d in (doc.lint() if found is None else found):
        if not _overlaps(doc, d, wanted):
            continue
        edit = fix_edit(d, doc.text, doc.parser)
        if edit is None:
            continue
        actions.append(types.CodeAction(
            title=f"{d.code}: {edit.title}", kind=types.CodeActionKind.QuickFix,
            diagnostics=[to_lsp(doc, d)], is_preferred=True,
            edit=types.WorkspaceEdit(changes={uri: [_text_edit(doc, edit)]})))
    return actions


def symbols(doc: Document) -> list[types.DocumentSymbol]:
    """The field header and each rule, by row number (or line) and condition."""
    out = []
    for entry in doc.rule_file.entries:
        if isinstance(entry, FieldHeader) and entry.span is not None:
            rng = doc.span_range(entry.span)
            out.append(types.DocumentSymbol(
                name=f"field {entry.width}x{entry.height}", kind=types.SymbolKind.Namespace,
                range=rng, selection_range=rng))
        elif isinstance(entry, Rule) and entry.span is not None:
            name = f"row {entry.id}" if entry.id is not None else f"rule (line {entry.span.line})"
            condition = entry.condition.span or entry.span
            out.append(types.DocumentSymbol(
                name=name, detail=f"{format_condition(entry.condition)} -> "
                                  f"{format_trace(entry.trace, 'plain')}",
                kind=types.SymbolKind.Function, range=doc.span_range(entry.span),
                selection_range=doc.span_range(condition)))
    return out

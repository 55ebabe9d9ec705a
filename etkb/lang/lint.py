"""Check rule files against the field, the count rule and each other.

Every finding is a :class:`Diagnostic` printed ``path:line:col: CODE message``.
Codes are stable. Each is a registered check (:mod:`etkb.lang.checks`: one function
per code beside its message template, examples and documentation); :data:`CODES`,
built from that registry, lists each with its severity and a one-line summary, and
``docs/language.md`` prints each check's documentation. This module reads and parses
a file and runs the checks. Errors make ``etkb lint`` exit 1; warnings do not.

What is an error and what is a warning follows one line: an **error** is a rule
the engine cannot follow as written (it does not parse, names a home off the
field, moves to a home the robot or ball cannot reach, or two rules answer the
same situation differently with nothing to choose between them); a **warning**
is a rule that can be followed but says something doubtful (a neighbour left out,
a count column that disagrees with its own tie groups). The paper's Tables 2-17
lint with no errors; their inconsistencies are warnings (``docs/paper-findings.md``).

>>> [d.code for d in lint_text("row 1: robot 1 ball 5 -> 2-6-1<>5 count 1\\n")]
['W202']
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import RuleSyntaxError
from ..field import MAX_FIELD_HOMES as _MAX_FIELD_HOMES
from ..files import read_bounded
from .checks import FileView, RuleView, field_of
from .parser import (
    MAX_FILE_BYTES,
    decode_rule_bytes,
    parse_lines,
    starts_like_a_rule,
    unquoted,
)
from .registry import CHECKS, Diagnostic, Severity
from .syntax import Blank, Rule, RuleFile

__all__ = ["Severity", "Code", "CODES", "Diagnostic", "lint_text", "lint_file", "lint_bytes",
           "lint_rule_file", "rule_diagnostics", "file_diagnostics",
           "field_of", "parse_leniently", "line_syntax_diagnostic", "read_rule_bytes",
           "MAX_FIELD_HOMES", "MAX_FILE_BYTES"]

MAX_FIELD_HOMES = _MAX_FIELD_HOMES
"""Largest field a header may declare (:data:`etkb.field.MAX_FIELD_HOMES`)."""


def read_rule_bytes(path: str | Path) -> bytes:
    """The bytes of a rule file, refusing more than :data:`MAX_FILE_BYTES` (OSError)."""
    return read_bounded(path, MAX_FILE_BYTES, what="rule file")


@dataclass(frozen=True, slots=True)
class Code:
    """A code's row: what ``etkb lint``, SARIF and the reports say of it."""

    code: str
    severity: Severity
    summary: str


CODES: dict[str, Code] = {c.code: Code(c.code, c.severity, c.summary) for c in CHECKS.values()}
"""Every code, built from the registry of checks (:data:`etkb.lang.registry.CHECKS`)."""


# -- entry points ------------------------------------------------------------


def lint_file(path: str | Path, *, coverage: bool = False) -> list[Diagnostic]:
    """Lint a rule file on disk; unreadable or non-UTF-8 files give E002."""
    p = Path(path)
    try:
        data = read_rule_bytes(p)
    except OSError as err:
        reason = err.strerror or str(err).removeprefix(f"{p}: ")
        return [Diagnostic(str(p), 1, 1, "E002", f"cannot read the file: {reason}")]
    return lint_bytes(data, str(p), coverage=coverage)


def lint_bytes(data: bytes, path: str = "<string>", *, coverage: bool = False
               ) -> list[Diagnostic]:
    """Lint the bytes of a rule file (standard input, say); non-UTF-8 bytes give E002.

    Decoded as every reader decodes (:func:`etkb.lang.parser.decode_rule_bytes`: a
    byte-order mark dropped, line ends left as they are).
    """
    try:
        text = decode_rule_bytes(data, path)
    except RuleSyntaxError as err:
        return [Diagnostic(path, err.line, err.column, "E002", err.message)]
    return lint_text(text, path, coverage=coverage)


def lint_text(text: str, path: str = "<string>", *, coverage: bool = False) -> list[Diagnostic]:
    """Lint the text of a rule file: syntax errors on every bad line, then the checks."""
    rule_file, diagnostics = parse_leniently(text, path)
    diagnostics += lint_rule_file(rule_file, coverage=coverage)
    return sorted(diagnostics, key=lambda d: (d.line, d.column, d.code))


def parse_leniently(text: str, path: str = "<string>", *, shared: bool = False
                    ) -> tuple[RuleFile, list[Diagnostic]]:
    """Parse what parses; every line that does not becomes an E001 and is left out.

    The language is line-oriented, so a line's syntax never depends on another's:
    after a first failure each line is parsed alone, the bad ones are reported and
    blanked, and the rest is parsed once more so that positions stay true.

    A file in which no line is a rule or a field header is not a rule file (a link to
    a key, a password file, a binary): its lines are not quoted. Each bad line is
    still reported, by position and what the grammar expected there, without the
    line's text or the token found there.

    ``shared``: as :func:`etkb.lang.parser.parse_lines` (for a text that parses).
    """
    try:
        return parse_lines(text, path=path, shared=shared), []
    except RuleSyntaxError:
        pass
    lines = text.split("\n")
    failures = []
    for number, line in enumerate(lines, start=1):
        try:
            parse_lines(line)
        except RuleSyntaxError as err:
            failures.append((err, number, line))
            lines[number - 1] = ""
    try:
        rule_file = parse_lines("\n".join(lines), path=path)
    except RuleSyntaxError as err:  # cannot happen for a line-oriented grammar; stay safe
        return RuleFile((Blank(),), path), [Diagnostic(path, err.line, err.column, "E001",
                                                       unquoted(err.message))]
    ours = rule_file.header is not None or bool(rule_file.rules) or any(
        starts_like_a_rule(line) for _, _, line in failures)
    return rule_file, [line_syntax_diagnostic(err, path, number, line, quote=ours)
                       for err, number, line in failures]




def line_syntax_diagnostic(err: RuleSyntaxError, path: str, number: int, line: str, *,
                           quote: bool = True) -> Diagnostic:
    """The E001 of one line parsed alone (``err``), placed on line ``number`` of ``path``;
    ``quote=False`` leaves out the line's text and the token found (not a rule file)."""
    # Parsed alone, the line's end is the input's end; say what the reader sees.
    message = err.message.replace("end of input", "end of line")
    message = message.replace("end of line, end of line", "end of line")
    if not quote:
        message = unquoted(message)
    return Diagnostic(path, number, err.column, "E001", message,
                      context=err.context() if err.source_line and quote else None,
                      end_line=number, end_column=_word_end(line, err.column))


def _word_end(line: str, column: int) -> int:
    """The column just past the word that starts at ``column`` (at least one past it)."""
    end = column
    while end <= len(line) and not line[end - 1].isspace():
        end += 1
    return max(end, column + 1)


_RULE_RUNS = [(c.run, c.diagnostic) for c in CHECKS.values() if c.scope == "rule" and c.run]
_FILE_CHECKS = [c for c in CHECKS.values() if c.scope == "file"]


def lint_rule_file(rule_file: RuleFile, *, coverage: bool = False) -> list[Diagnostic]:
    """Every registered check but the reader's, on a parsed rule file, in file order.

    ``coverage`` runs the checks that are only run when asked for (W601).
    """
    view = FileView(rule_file, rule_file.path or "<string>")
    out = [d for rule in rule_file.rules for d in rule_diagnostics(rule, view)]
    out += file_diagnostics(view, coverage=coverage)
    return sorted(out, key=lambda d: (d.line, d.column, d.code))


def rule_diagnostics(rule: Rule, view: FileView) -> list[Diagnostic]:
    """The checks of one rule: they read the rule and the file's field, nothing else
    (so an editor may keep them for a line that did not change)."""
    rule_view = RuleView(rule, view)
    return [diagnostic(view.path, found) for run, diagnostic in _RULE_RUNS
            for found in run(rule_view)]


def file_diagnostics(view: FileView, *, coverage: bool = False) -> list[Diagnostic]:
    """The checks of rules against each other and of the header, on the whole file."""
    return [c.diagnostic(view.path, f) for c in _FILE_CHECKS
            if c.run is not None and (coverage or not c.opt_in) for f in c.run(view)]

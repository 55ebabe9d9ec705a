"""The lint checks' registry: one unit per code, as pyflakes' messages and ruff's rules.

A check is a function registered with :func:`check`, which gives it its code, a
one-line summary, its message template (or templates, for a check that can say one
of a few things), an example that passes and one that gives exactly this code, and
its documentation (the function's docstring, the body of the code's section in
``docs/language.md``). The function yields :class:`Finding`\\ s: where, the template's
fields, and the fix when one is known; the registry turns them into
:class:`Diagnostic`\\ s. :data:`CHECKS` lists every check in the order of the codes.

A check reads one rule (``scope="rule"``: called with the rule and its
:class:`~etkb.lang.checks.RuleView`) or the whole file (``scope="file"``: called with
the :class:`~etkb.lang.checks.FileView`). The two codes of the reader (E001, E002)
are registered without a function: the parser and the decoder report them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import asdict, dataclass, field
from typing import Literal

from .syntax import Span

__all__ = ["Severity", "Scope", "Diagnostic", "Finding", "Check", "CHECKS", "check",
           "reader_check", "codes_markdown"]

Severity = Literal["error", "warning"]
Scope = Literal["read", "rule", "file"]


@dataclass(frozen=True, slots=True)
class Diagnostic:
    """One finding: where, which check, what is wrong and, when known, the fix."""

    path: str
    line: int
    column: int
    code: str
    message: str
    fix: str | None = None
    context: str | None = None
    """For syntax errors: the offending line with a caret under the column."""
    end_line: int | None = None
    """Where the finding ends (exclusive, like :class:`Span`); ``None`` when it has no
    extent of its own (a file that cannot be read, a condition with no rule)."""
    end_column: int | None = None

    @property
    def severity(self) -> Severity:
        return CHECKS[self.code].severity

    def format(self) -> str:
        text = f"{self.path}:{self.line}:{self.column}: {self.code} {self.message}"
        if self.fix:
            text += f" (fix: {self.fix})"
        if self.context:
            text += "\n" + self.context
        return text

    def as_dict(self) -> dict[str, object]:
        data = asdict(self)
        data["severity"] = self.severity
        return data


@dataclass(frozen=True, slots=True)
class Finding:
    """What a check yields: where (``None``: line 1, column 1), its template's fields.

    ``variant`` picks one of the check's templates; ``extent=False`` reports the
    start of ``span`` only (a finding about a whole rule, not a part of it).
    """

    span: Span | None
    args: Mapping[str, object] = field(default_factory=dict)
    fix: str | None = None
    variant: str = ""
    extent: bool = True


@dataclass(frozen=True)
class Check:
    """One lint code: what it says, how it is documented, and the function that finds it."""

    code: str
    summary: str
    messages: Mapping[str, str]
    """Message templates (``str.format`` fields), by variant; ``""`` is the only one of
    most checks."""
    good: str | bytes
    """A file this check passes (it lints clean)."""
    bad: str | bytes
    """A file that gives this code and no other."""
    scope: Scope
    run: Callable[..., Iterator[Finding]] | None
    docstring: str
    """The function's docstring, as written (:attr:`doc` is it cleaned)."""
    opt_in: bool = False
    """Reported only when asked for (W601: ``--coverage``)."""

    @property
    def severity(self) -> Severity:
        return "error" if self.code.startswith("E") else "warning"

    @property
    def doc(self) -> str:
        """The documentation in Markdown: what it checks, why, an example, the fix."""
        import inspect  # only the docs need it; a lint run does not

        return inspect.cleandoc(self.docstring)

    def message(self, finding: Finding) -> str:
        return self.messages[finding.variant].format(**finding.args)

    def diagnostic(self, path: str, finding: Finding) -> Diagnostic:
        span = finding.span
        line, column = (span.line, span.column) if span is not None else (1, 1)
        end = span is not None and finding.extent
        return Diagnostic(path, line, column, self.code, self.message(finding), finding.fix,
                          end_line=span.end_line if end and span else None,
                          end_column=span.end_column if end and span else None)


CHECKS: dict[str, Check] = {}
"""Every check by code, in the order they are registered (the codes' order)."""


def check(code: str, summary: str, message: str | Mapping[str, str], *, scope: Scope,
          good: str | bytes, bad: str | bytes, opt_in: bool = False
          ) -> Callable[[Callable[..., Iterator[Finding]]], Callable[..., Iterator[Finding]]]:
    """Register the decorated function as the check of ``code``; its docstring is the doc."""
    if code in CHECKS:
        raise ValueError(f"code {code} is registered twice")
    if code[:1] not in ("E", "W") or not code[1:].isdigit() or len(code) != 4:
        raise ValueError(f"code must be E or W and three digits, actual value: {code!r}")
    messages = {"": message} if isinstance(message, str) else dict(message)

    def register(run: Callable[..., Iterator[Finding]]) -> Callable[..., Iterator[Finding]]:
        CHECKS[code] = Check(code, summary, messages, good, bad, scope,
                             None if scope == "read" else run, run.__doc__ or "", opt_in)
        return run
    return register


def reader_check(code: str, summary: str, message: str, *, good: str | bytes,
                 bad: str | bytes, doc: str) -> None:
    """Register a code the reader reports (no function of its own: see the module)."""
    def reported_by_the_reader() -> Iterator[Finding]:
        return iter(())
    reported_by_the_reader.__doc__ = doc
    check(code, summary, message, scope="read", good=good, bad=bad)(reported_by_the_reader)


def codes_markdown(checks: Mapping[str, Check] | None = None) -> str:
    """The "Lint codes" sections of ``docs/language.md``: one per code, with its anchor."""
    out = []
    for c in (checks or CHECKS).values():
        out += [f'<a id="{c.code}"></a>', "", f"### {c.code} {c.summary}", "", c.doc, ""]
    return "\n".join(out)

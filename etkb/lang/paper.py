"""The paper's Tables 2-17 as a rule file, and the errata that correct them.

``rules/paper/tables.etr`` keeps what the paper printed (see its header);
``rules/paper/errata.toml`` lists the PDF glitches, each with its reason. One is
applied in the file itself (row 80, which does not parse as printed); the others,
rows whose count column splits an underline the PDF merged (row 66), are applied
only on request, so that a comparison can trust the count column over the printed
underlines:

>>> rows = load_paper_rules(corrected=True).rules
>>> from etkb.lang.printer import format_trace
>>> format_trace(next(r for r in rows if r.id == 66).trace)
'<u>11-10</u>-<u>7-9-5</u>-<u>3-2</u>-1'

Both files ship inside the package (as ``etkb.rules``), so an installed wheel finds
them as well as a checkout does.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import EtkbError
from ..rules import RULES_DIR
from .parser import load_rule_file, parse_trace
from .syntax import Rule, RuleFile, Trace

__all__ = ["Erratum", "paper_rules_path", "errata_path", "load_errata",
           "load_paper_rules", "apply_errata", "PAPER_ROWS", "PAPER_TRACES"]

PAPER_ROWS = 211
"""Rows of Tables 2-17."""

PAPER_TRACES = 761
"""Traces the rows summarise (Section 4)."""


@dataclass(frozen=True, slots=True)
class Erratum:
    """One correction to a printed row."""

    row: int
    kind: str
    """``underline-inside-number`` or ``merged-underline``."""
    printed: str
    """The trace as the paper's text has it (whitespace normalised)."""
    corrected: str
    """The trace as it should read."""
    applied: bool
    """True when ``tables.etr`` already carries the correction."""
    reason: str

    @property
    def trace(self) -> Trace:
        """The corrected trace, parsed."""
        return parse_trace(self.corrected)


def _resource(name: str) -> Path:
    return RULES_DIR / "paper" / name


def paper_rules_path() -> Path:
    """The path of ``tables.etr`` (inside the installed package)."""
    return _resource("tables.etr")


def errata_path() -> Path:
    """The path of ``errata.toml`` (inside the installed package)."""
    return _resource("errata.toml")


def load_errata() -> tuple[Erratum, ...]:
    """Every erratum, in row order."""
    data = tomllib.loads(_resource("errata.toml").read_text(encoding="utf-8"))
    out = [Erratum(int(e["row"]), str(e["kind"]), str(e["printed"]), str(e["corrected"]),
                   bool(e["applied"]), str(e["reason"])) for e in data.get("erratum", [])]
    return tuple(sorted(out, key=lambda e: e.row))


def apply_errata(rule_file: RuleFile, errata: tuple[Erratum, ...] | None = None) -> RuleFile:
    """``rule_file`` with every erratum not yet applied put in (traces replaced by row).

    Raises :class:`~etkb.errors.EtkbError` when a row an erratum names is missing or
    does not print the trace the erratum says it prints, so a stale errata list
    cannot silently corrupt the rules.
    """
    from .printer import format_trace  # local: printer imports nothing from here, but keep it lean

    fixes = {e.row: e for e in (load_errata() if errata is None else errata) if not e.applied}
    seen: set[int] = set()
    entries = []
    for entry in rule_file.entries:
        if isinstance(entry, Rule) and entry.id in fixes:
            e = fixes[entry.id]
            if format_trace(entry.trace, "paper") != format_trace(parse_trace(e.printed), "paper"):
                raise EtkbError(f"erratum for row {e.row} expects the trace {e.printed!r}, "
                                f"the file has {format_trace(entry.trace, 'paper')!r}")
            entry = replace(entry, trace=e.trace)
            seen.add(e.row)
        entries.append(entry)
    missing = sorted(set(fixes) - seen)
    if missing:
        raise EtkbError(f"errata name rows missing from the file: {missing}")
    return RuleFile(tuple(entries), rule_file.path)


def load_paper_rules(corrected: bool = False) -> RuleFile:
    """Tables 2-17 as printed, or with every erratum applied when ``corrected``."""
    rule_file = load_rule_file(paper_rules_path())
    return apply_errata(rule_file) if corrected else rule_file

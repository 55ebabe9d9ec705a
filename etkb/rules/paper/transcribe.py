"""Transcribe Tables 2-17 of the paper into ``tables.etr`` and ``errata.toml``.

Usage (from the repository root)::

    python rules/paper/transcribe.py PAPER.txt [--out rules/paper]

``PAPER.txt`` is the text extracted from the paper's PDF. Every row of Tables 2-17
(a tab-separated line ``row, robot, ball, trace, count``) becomes one rule line::

    row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2

What the paper printed is kept. Only three things are normalised: LaTeX in the
count column (``$(2\\times1)+(2\\times1)=4$`` -> ``(2×1)+(2×1)=4``), whitespace
(stray spaces and tabs), and the one glitch that does not parse at all, an
underline that starts inside a number (row 80: ``-1<u>2-8</u>-`` is
``-<u>12-8</u>-``). That correction is recorded in ``errata.toml`` with its
reason, next to the corrections that are *not* applied here: rows whose count
column implies tie groups that the printed underlines merged (row 66). Those are
found by computing, for every row, the split its count expression implies and
whether it is a cut of the printed ties (:func:`etkb.lang.counting.split_ties`).
"""

from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass
from pathlib import Path

from etkb.lang.counting import implied_split, split_ties, tie_sizes
from etkb.lang.paper import Erratum
from etkb.lang.parser import parse_rule, parse_rule_file
from etkb.lang.printer import format_count, format_trace

TABLES = range(2, 18)
"""Tables 2-17: one table per robot home."""

EXPECTED_ROWS = 211

_ROW = re.compile(r"^(\d+)\t(\d+)\t([\d\-]+)\t(.+?)\t(.+)$")
_TABLE = re.compile(r"^Table (\d+)\.")
# An underline opened right after a digit: the PDF put <u> inside a home number.
_SPLIT_NUMBER = re.compile(r"(?<![\d])(\d+)<u>(\d+)")


@dataclass(frozen=True)
class Row:
    number: int
    robot: int
    balls: str
    trace: str
    count: str
    printed_trace: str
    table: int


def _count(text: str) -> str:
    text = text.strip().strip("$")
    text = text.replace("\\times", "×")
    return re.sub(r"\s+", "", text)


def _trace(text: str) -> str:
    return re.sub(r"\s+", "", text)


def read_rows(paper: str) -> tuple[list[Row], list[Erratum]]:
    """The rows of Tables 2-17, normalised, and the corrections applied to them."""
    rows: list[Row] = []
    errata: list[Erratum] = []
    table: int | None = None
    for raw in paper.splitlines():
        heading = _TABLE.match(raw.strip())
        if heading:
            table = int(heading.group(1))
            continue
        if table is None or table not in TABLES:
            continue
        match = _ROW.match(raw.strip())
        if not match:
            continue
        number, robot, balls, trace, count = match.groups()
        printed = _trace(trace)
        fixed = _SPLIT_NUMBER.sub(lambda m: f"<u>{m.group(1)}{m.group(2)}", printed)
        if fixed != printed:
            errata.append(_inside_number(int(number), printed, fixed, _count(count)))
        rows.append(Row(int(number), int(robot), balls, fixed, _count(count), printed, table))
    return rows, errata


def _inside_number(row: int, printed: str, fixed: str, count: str) -> Erratum:
    glitch = _SPLIT_NUMBER.search(printed)
    assert glitch is not None
    rule = parse_rule(f"rule: robot 1 ball 2 -> {fixed} count {count}")
    split = implied_split(rule.count)
    groups = " | ".join("-".join(str(m.number) for m in t.members)  # type: ignore[union-attr]
                        for t in rule.trace.ties())
    agrees = (f"The corrected tie groups {groups} are the ones the count column "
              f"{count} lists. " if split is not None and split.groups == tie_sizes(rule.trace)
              else "")
    return Erratum(
        row=row, kind="underline-inside-number", printed=printed, corrected=fixed,
        reason=f"The underline starts inside a home number: the text prints '{glitch.group(0)}', "
        "which is not a trace (two homes with no '-' between them). The digits belong "
        f"together as one home under the underline. {agrees}Applied in tables.etr, "
        "because the printed text does not parse.",
        applied=True,
    )


def merged_underlines(rows: list[Row]) -> list[Erratum]:
    """Rows whose count column splits a printed underline into several tie groups."""
    out: list[Erratum] = []
    for row in rows:
        rule = parse_rule(f"row {row.number}: robot {row.robot} ball {row.balls} "
                          f"-> {row.trace} count {row.count}")
        split = implied_split(rule.count)
        if split is None or split.groups == tie_sizes(rule.trace):
            continue
        corrected = split_ties(rule.trace, split.groups)
        if corrected is None:
            continue  # not a merge: the linter reports it, nothing here can fix it
        assert rule.count is not None
        printed_groups = " | ".join("-".join(str(m.number) for m in t.members)  # type: ignore[union-attr]
                                    for t in rule.trace.ties())
        groups = " | ".join("-".join(str(m.number) for m in t.members)  # type: ignore[union-attr]
                            for t in corrected.ties())
        out.append(Erratum(
            row=row.number, kind="merged-underline", printed=format_trace(rule.trace, "paper"),
            corrected=format_trace(corrected, "paper"),
            reason=f"The count column {format_count(rule.count)} lists tie groups of sizes "
            f"{', '.join(map(str, split.groups))}, but the printed underlines give "
            f"{printed_groups}: adjacent underlines ran together in the PDF. The count "
            f"column is trusted: the groups are {groups}. Not applied in tables.etr, "
            "which keeps what the paper printed.",
            applied=False,
        ))
    return out


HEADER = """\
# Tables 2-17 of the paper, as printed: 211 rows summarising 761 traces.
#
# One row a line: row number, robot home, ball home(s), eligibility trace and the
# count column ("number of eligibility traces obtained before summarizing").
# <u>a-b</u> is a tie group (the paper's underline), ( ... ) a block descending
# left to right, a<>b the joint move of ball and robot, Goal a score.
#
# Generated by rules/paper/transcribe.py from the paper's text. Only LaTeX in the
# count column and whitespace are normalised; see errata.toml for the one
# correction applied (row 80) and the corrections left to the reader of the
# count column (merged underlines).
field 4x4 goal 2 3
"""


def render_rules(rows: list[Row]) -> str:
    lines = [HEADER]
    table = None
    for row in rows:
        if row.table != table:
            table = row.table
            lines.append(f"\n# Table {table}: the robot in place home {table - 1}\n")
        lines.append(f"row {row.number}: robot {row.robot} ball {row.balls} -> {row.trace} "
                     f"count {row.count}\n")
    return "".join(lines)


def _toml_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def render_errata(errata: list[Erratum]) -> str:
    lines = [
        "# Errata for the text of Tables 2-17, as extracted from the paper's PDF.\n",
        "#\n",
        "# applied = true: corrected in tables.etr (the printed text does not parse).\n",
        "# applied = false: tables.etr keeps what was printed; etkb.lang.paper.load_paper_rules\n",
        "# (corrected=True) applies the correction, trusting the count column over the\n",
        "# printed underlines.\n",
        "#\n",
        "# Generated by rules/paper/transcribe.py.\n",
    ]
    for e in sorted(errata, key=lambda e: e.row):
        lines.append("\n[[erratum]]\n")
        lines.append(f"row = {e.row}\n")
        lines.append(f"kind = {_toml_string(e.kind)}\n")
        lines.append(f"printed = {_toml_string(e.printed)}\n")
        lines.append(f"corrected = {_toml_string(e.corrected)}\n")
        lines.append(f"applied = {'true' if e.applied else 'false'}\n")
        lines.append(f"reason = {_toml_string(e.reason)}\n")
    return "".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("paper", type=Path, help="the paper's text")
    parser.add_argument("--out", type=Path, default=Path(__file__).parent,
                        help="where to write tables.etr and errata.toml")
    args = parser.parse_args(argv)
    rows, errata = read_rows(args.paper.read_text(encoding="utf-8"))
    if len(rows) != EXPECTED_ROWS or [r.number for r in rows] != list(range(1, EXPECTED_ROWS + 1)):
        print(f"expected rows 1..{EXPECTED_ROWS}, found {len(rows)}", file=sys.stderr)
        return 1
    errata += merged_underlines(rows)
    text = render_rules(rows)
    parse_rule_file(text)  # the output must parse
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "tables.etr").write_text(text, encoding="utf-8")
    (args.out / "errata.toml").write_text(render_errata(errata), encoding="utf-8")
    print(f"{len(rows)} rows, {len(errata)} errata -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

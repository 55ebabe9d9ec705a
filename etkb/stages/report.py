"""The report of a pipeline run: one model, written as ``index.html`` and as Markdown.

:func:`report_model` reads the stage results of a run into a :class:`Report`
(title, the rows marked for the summary, one section per stage); the templates
``report.html.j2`` and ``report.md.j2`` print that one model, so the two pages
cannot drift apart. A stage names its files itself: ``figures`` (a file name, or
``{"file", "caption"}``) and ``artefacts`` (file names, or a mapping of names).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from ..pages import render

__all__ = ["Figure", "Section", "Report", "report_model", "report_html", "report_markdown"]


class StageLike(Protocol):
    """What the report reads of a pipeline stage (:class:`etkb.stages.pipeline.Stage`)."""

    @property
    def key(self) -> str: ...
    @property
    def title(self) -> str: ...
    @property
    def glance(self) -> tuple[str, ...]: ...


@dataclass(frozen=True)
class Figure:
    path: str
    """relative to the report"""
    caption: str
    """what the figure shows"""


@dataclass(frozen=True)
class Section:
    title: str
    rows: tuple[tuple[str, str, str], ...]
    """(what, etkb in this run, the paper)"""
    figures: tuple[Figure, ...]
    artefacts: tuple[tuple[str, str], ...]
    """(name, path relative to the report)"""
    seconds: float


@dataclass(frozen=True)
class Report:
    title: str
    glance: tuple[tuple[str, str, str], ...]
    sections: tuple[Section, ...]


def _rows(result: dict[str, Any]) -> tuple[tuple[str, str, str], ...]:
    """``result["headline"]`` rows, or else one row per scalar the stage returned."""
    if "headline" in result:
        rows = [r for r in result["headline"] if isinstance(r, dict)]
    else:
        rows = [{"what": k.replace("_", " "), "ours": v, "paper": ""}
                for k, v in result.items() if isinstance(v, (int, float, str, bool))]
    return tuple((str(r.get("what", "")), str(r.get("ours", "")), str(r.get("paper", "")))
                 for r in rows)


def _figures(result: dict[str, Any], prefix: str) -> tuple[Figure, ...]:
    out = []
    for entry in result.get("figures", ()):
        file, caption = ((entry["file"], entry.get("caption") or entry["file"])
                         if isinstance(entry, dict) else (str(entry), str(entry)))
        out.append(Figure(f"{prefix}{file}", caption))
    return tuple(out)


def _artefacts(result: dict[str, Any], prefix: str) -> tuple[tuple[str, str], ...]:
    value = result.get("artefacts", ())
    names = value.values() if isinstance(value, dict) else value
    return tuple((str(n), f"{prefix}{n}") for n in names)


def report_model(summary: dict[str, Any], stages: Sequence[StageLike], prefix: str = ""
                 ) -> Report:
    """The report of a pipeline ``summary``; file paths start with ``prefix``."""
    title = (f"etkb: the paper, reproduced (seed {summary['seed']}"
             f"{', quick run' if summary['quick'] else ''})")
    if "field" in summary:
        title = (f"etkb: the paper's stages on the {summary['field']} field (seed "
                 f"{summary['seed']}{', quick run' if summary['quick'] else ''})")
    glance: list[tuple[str, str, str]] = []
    sections = []
    for stage in stages:
        result = summary["stages"].get(stage.key)
        if result is None:
            continue
        rows = _rows(result)
        if stage.glance:
            glance += [r for r in rows if any(g in r[0] for g in stage.glance)]
        where = f"{prefix}{stage.key}/"
        sections.append(Section(stage.title, rows, _figures(result, where),
                                _artefacts(result, where),
                                float(summary["seconds"].get(stage.key, 0))))
    return Report(title, tuple(glance), tuple(sections))


def report_html(report: Report) -> str:
    """``index.html``: the report as a page, every value escaped."""
    return render("report.html.j2", report=report)


def report_markdown(report: Report, *, artefacts: bool = True, note: str = "") -> str:
    """The report as Markdown (``report.md``, ``docs/results.md``); ``note`` follows the title."""
    return render("report.md.j2", report=report, artefacts=artefacts, note=note)

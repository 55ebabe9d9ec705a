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

__all__ = ["Figure", "Section", "Report", "GLOSSARY", "report_model", "report_html",
           "report_markdown", "plain_value"]

GLOSSARY: tuple[tuple[str, str], ...] = (
    ("ARI", "adjusted Rand index: how well the homes a method gives the positions agree with "
            "their true homes; 1 is perfect agreement, 0 what random labels score"),
    ("MKFC", "multiple-kernel fuzzy c-means, the paper's clustering of positions into place "
             "homes (Section 4, fourth stage): fuzzy c-means in a space of several kernels"),
    ("MPCK-means", "metric pairwise-constrained k-means: k-means that also learns from answers "
                   "to must-link / cannot-link queries about pairs of positions"),
    ("E&C", "Explore & Consolidate, the way of choosing which pairs of positions to ask about: "
            "first far-apart positions (one per home), then positions beside those"),
    ("GLIE", "greedy in the limit with infinite exploration: exploration that falls to zero "
             "while every action is still tried now and then, so the greedy policy becomes "
             "optimal"),
    ("SARSA(λ)", "the paper's learner: on-policy temporal-difference learning with "
                 "eligibility traces (λ: how far back a reward reaches)"),
    ("Q(λ)", "Watkins' off-policy learner with eligibility traces, cut at each exploring "
             "step"),
    ("apart conditions", "conditions where the robot is not next to the ball, so it walks; "
                         "the others are dribbling conditions (robot next to the ball)"),
    ("top-1", "the paper's first home is one of our best homes"),
    ("exact ties", "the ranked tiers, ties included, are the same as the paper's"),
    ("ceiling", "the most conditions a left-right symmetric model can match: where the "
                "paper's traces for mirror conditions disagree, it matches at most one"),
    ("goals per attack", "goals divided by the attacks that finished (a goal, the ball lost, "
                         "out of play or the time up)"),
    ("goals per match", "goals a match: goals per attack times the attacks a decider plays; "
                        "a decider with shorter attacks plays more of them"),
    ("kb / engine only / straight / random", "the deciders: the knowledge base learning on a "
     "miss; its rules without learning; a run straight at the ball and the goal that reads no "
     "homes; a random legal move"),
    ("hits / misses", "decisions a rule answered / decisions no rule answered (or every home "
                      "it lists was occupied), where the knowledge base learns"),
)
"""The report's words a newcomer may not know, each explained once (``What the words
mean``), in the order a reader meets them."""


def plain_value(value: object) -> str:
    """A measured value as a person reads it: yes / no, not ``True``; thousands grouped."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int) and abs(value) >= 10_000:
        return f"{value:,}"
    if isinstance(value, float) and value.is_integer() and abs(value) >= 10_000:
        return f"{int(value):,}"
    return str(value)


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
    words: tuple[tuple[str, str, str], ...] = ()
    """(term, anchor, meaning): the words of :data:`GLOSSARY` the report uses"""


def _anchor(term: str) -> str:
    return "word-" + "".join(c if c.isalnum() else "-" for c in term.lower()).strip("-")


def _words(text: str) -> tuple[tuple[str, str, str], ...]:
    """The glossary's terms that ``text`` uses (``E&C``, ``top-1``...)."""
    import re

    used = []
    for term, meaning in GLOSSARY:
        parts = [re.escape(p) for p in re.split(r"\s*/\s*", term)]
        if all(re.search(rf"(?<![\w-]){p}(?![\w-])", text) for p in parts):
            used.append((term, _anchor(term), meaning))
    return tuple(used)


def _rows(result: dict[str, Any]) -> tuple[tuple[str, str, str], ...]:
    """``result["headline"]`` rows, or else one row per scalar the stage returned."""
    if "headline" in result:
        rows = [r for r in result["headline"] if isinstance(r, dict)]
    else:
        rows = [{"what": k.replace("_", " "), "ours": v, "paper": ""}
                for k, v in result.items() if isinstance(v, (int, float, str, bool))]
    return tuple((str(r.get("what", "")), plain_value(r.get("ours", "")),
                  plain_value(r.get("paper", ""))) for r in rows)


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
    text = " ".join(" ".join(r) for sec in sections for r in sec.rows)
    text += " ".join(f.caption for sec in sections for f in sec.figures)
    return Report(title, tuple(glance), tuple(sections), _words(text))


def report_html(report: Report) -> str:
    """``index.html``: the report as a page, every value escaped."""
    return render("report.html.j2", report=report)


def report_markdown(report: Report, *, artefacts: bool = True, note: str = "") -> str:
    """The report as Markdown (``report.md``, ``docs/results.md``); ``note`` follows the title."""
    return render("report.md.j2", report=report, artefacts=artefacts, note=note)

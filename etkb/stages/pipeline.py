"""The whole paper, end to end: ``etkb reproduce``.

Each stage of the paper has one module in :mod:`etkb.stages` with one function,
``reproduce_stage(out, *, seed, quick, progress) -> dict``, that writes its
artefacts under ``out`` and returns what it measured. This module runs them in
order and writes the report a person opens first (``index.html``, with the same
content as ``report.md``). Every number in the report comes from the stage
results of this run; none is typed in.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..progress import SILENT, Reporter
from . import knowledge, language, learning, mapping, match
from .report import report_html, report_markdown, report_model

__all__ = ["Stage", "STAGES", "run_pipeline", "write_report", "write_results_doc"]


@dataclass(frozen=True)
class Stage:
    """One stage of the pipeline: where its ``reproduce_stage`` lives and what it shows."""

    key: str
    """short name, also the sub-folder of the output folder"""
    title: str
    """the heading of its section in the report"""
    function: Callable[..., dict[str, Any]]
    """the stage's ``reproduce_stage``"""
    glance: tuple[str, ...] = ()
    """headline rows whose ``what`` contains one of these go into the report's summary"""


STAGES: tuple[Stage, ...] = (
    Stage("language", "The trace language: what the linter finds in Tables 2-17",
          language.reproduce_stage, ("rows transcribed", "traces in the count column")),
    Stage("learn", "Stages 1-2: learning, traces and compression (Figures 3-4, Tables 2-17)",
          learning.reproduce_stage, ("all-optimal", "rows / conditions", "count rule", "top-1")),
    Stage("kb", "Stage 3: the knowledge base and the inference engine", knowledge.reproduce_stage,
          ("conditions of Tables 2-17 answered", "learned on a miss")),
    Stage("mapping", "Stage 4: mapping positions to place homes (Figure 6)",
          mapping.reproduce_stage,
          ("ARI, fixed grid", "ARI, MKFC (the paper", "ARI, k-means", "E&C queries")),
    Stage("match", "Stage 4: the match (Figure 5)", match.reproduce_stage, ("goal rate",)),
)


def run_pipeline(
    out: Path,
    *,
    seed: int = 0,
    quick: bool = False,
    progress: Reporter = SILENT,
    stages: Sequence[Stage] = STAGES,
    echo: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Run every stage into ``out/<stage.key>/`` and write ``out/index.html``.

    Returns ``{"seed", "quick", "stages": {key: result}, "seconds": {key: s}}``;
    the same is written to ``out/results.json``.
    """
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be a whole number >= 0, actual value: {seed!r}")
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, Any] = {}
    seconds: dict[str, float] = {}
    for i, stage in enumerate(stages, 1):
        echo(f"[{i}/{len(stages)}] {stage.title}")
        start = time.perf_counter()
        stage_out = out / stage.key
        stage_out.mkdir(parents=True, exist_ok=True)
        results[stage.key] = stage.function(stage_out, seed=seed, quick=quick, progress=progress)
        seconds[stage.key] = round(time.perf_counter() - start, 2)
        echo(f"      done in {seconds[stage.key]:.1f} s")
    summary = {"seed": seed, "quick": quick, "stages": results, "seconds": seconds}
    (out / "results.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
    write_report(out, summary, stages)
    return summary


# -- the report ---------------------------------------------------------------


def write_report(out: Path, summary: dict[str, Any], stages: Sequence[Stage] = STAGES) -> Path:
    """Write ``report.md`` and ``index.html`` from a pipeline summary; returns the HTML path."""
    report = report_model(summary, stages)
    (out / "report.md").write_text(report_markdown(report), encoding="utf-8")
    page = out / "index.html"
    page.write_text(report_html(report), encoding="utf-8")
    return page


def write_results_doc(out: Path, summary: dict[str, Any], doc: Path,
                      stages: Sequence[Stage] = STAGES) -> Path:
    """Write the report as a Markdown page ``doc`` with its figures in a folder beside it.

    This is how ``docs/results.md`` is made (``etkb reproduce --results-doc
    docs/results.md``): the figures are copied next to the page, so it reads on a
    forge without the output folder.
    """
    report = report_model(summary, stages, prefix=f"{doc.stem}/")
    for section, stage in zip(report.sections, (s for s in stages if s.key in summary["stages"]),
                              strict=True):
        for figure in section.figures:
            target = doc.parent / figure.path
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(out / stage.key / Path(figure.path).name, target)
    command = "etkb reproduce --out out --seed {seed}{quick} --results-doc {doc}".format(
        seed=summary["seed"], quick=" --quick" if summary["quick"] else "", doc=doc.as_posix())
    note = (f"Generated by `{command}`; do not edit by hand. Every number was computed in "
            "that run; the artefacts are in its output folder.")
    doc.write_text(report_markdown(report, artefacts=False, note=note), encoding="utf-8")
    return doc

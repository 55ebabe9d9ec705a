"""The whole paper, end to end: ``etkb reproduce``.

Each stage of the paper has one module in :mod:`etkb.stages` with one function,
``reproduce_stage(out, *, seed, quick, progress) -> dict``, that writes its
artefacts under ``out`` and returns what it measured. This module runs them in
order and writes the report a person opens first (``index.html``, with the same
content as ``report.md``). Every number in the report comes from the stage
results of this run; none is typed in.
"""

from __future__ import annotations

import html
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..files import OutputFolder, atomic_write
from ..progress import SILENT, Reporter
from . import knowledge, language, learning, mapping, match

__all__ = ["Stage", "STAGES", "run_pipeline", "write_report", "write_results_doc"]

REPORT_FILES = ("results.json", "report.md", "index.html")
"""The files of the report, at the top of the output folder."""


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

    ``out`` is an :class:`~etkb.files.OutputFolder`: files etkb did not write there
    are left as they are, and a run that would overwrite one is refused.

    Returns ``{"seed", "quick", "stages": {key: result}, "seconds": {key: s}}``;
    the same is written to ``out/results.json``.
    """
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be a whole number >= 0, actual value: {seed!r}")
    with OutputFolder(out) as folder:
        # The report's own files first: a run that would have to stop at the end, on a
        # page of the user's, stops before it starts (and before it writes anything).
        for name in REPORT_FILES:
            folder.check(out / name)
        results: dict[str, Any] = {}
        seconds: dict[str, float] = {}
        for i, stage in enumerate(stages, 1):
            echo(f"[{i}/{len(stages)}] {stage.title}")
            start = time.perf_counter()
            stage_out = out / stage.key
            stage_out.mkdir(parents=True, exist_ok=True)
            results[stage.key] = stage.function(stage_out, seed=seed, quick=quick,
                                                progress=progress)
            seconds[stage.key] = round(time.perf_counter() - start, 2)
            echo(f"      done in {seconds[stage.key]:.1f} s")
        summary = {"seed": seed, "quick": quick, "stages": results, "seconds": seconds}
        atomic_write(out / "results.json", json.dumps(summary, indent=2, default=str) + "\n")
        write_report(out, summary, stages)
    return summary


# -- the report ---------------------------------------------------------------


def _headline(result: dict[str, Any]) -> list[dict[str, Any]]:
    """``result["headline"]`` rows, or else one row per scalar the stage returned."""
    if "headline" in result:
        return [r for r in result["headline"] if isinstance(r, dict)]
    return [{"what": k.replace("_", " "), "ours": v, "paper": ""}
            for k, v in result.items()
            if isinstance(v, (int, float, str, bool)) and not _is_file(v)]


def _is_file(value: object) -> bool:
    return (isinstance(value, str) and "." in value[-6:] and " " not in value
            and not value.startswith("/"))


def _all_paths(value: object) -> list[str]:
    if isinstance(value, dict):
        return [p for v in value.values() for p in _all_paths(v)]
    if isinstance(value, (list, tuple)):
        return [p for v in value for p in _all_paths(v)]
    return [str(value)] if isinstance(value, (str, Path)) and _is_file(str(value)) else []


def _files(result: dict[str, Any], key: str) -> list[str]:
    """The stage's figures (``key="figures"``) or other artefacts, as paths under its folder."""
    if key in result:
        value = result[key]
        return [str(p) for p in (value.values() if isinstance(value, dict) else value)]
    found = list(dict.fromkeys(_all_paths(result)))
    pngs = [p for p in found if p.endswith(".png")]
    return pngs if key == "figures" else [p for p in found if p not in pngs]


def _title(summary: dict[str, Any]) -> str:
    return (f"etkb: the paper, reproduced (seed {summary['seed']}"
            f"{', quick run' if summary['quick'] else ''})")


def _rows(result: dict[str, Any]) -> list[tuple[str, str, str]]:
    return [tuple(str(r.get(k, "")) for k in ("what", "ours", "paper"))  # type: ignore[misc]
            for r in _headline(result)]


def _glance(summary: dict[str, Any], stages: Sequence[Stage]) -> list[tuple[str, str, str]]:
    """The headline rows each stage marks for the summary at the top of the report."""
    rows: list[tuple[str, str, str]] = []
    for stage in stages:
        result = summary["stages"].get(stage.key)
        if result is not None and stage.glance:
            rows += [r for r in _rows(result) if any(g in r[0] for g in stage.glance)]
    return rows


def _markdown(summary: dict[str, Any], stages: Sequence[Stage], prefix: str,
              artefacts: bool) -> str:
    md: list[str] = [f"# {_title(summary)}", ""]
    glance = _glance(summary, stages)
    if glance:
        md += ["## At a glance", "", "| what | etkb (this run) | the paper |",
               "| --- | --- | --- |"]
        md += [f"| {what} | {ours} | {paper} |" for what, ours, paper in glance]
        md.append("")
    for stage in stages:
        result = summary["stages"].get(stage.key)
        if result is None:
            continue
        md += [f"## {stage.title}", ""]
        rows = _rows(result)
        if rows:
            md += ["| what | etkb (this run) | the paper |", "| --- | --- | --- |"]
            md += [f"| {what} | {ours} | {paper} |" for what, ours, paper in rows]
            md.append("")
        for fig in _files(result, "figures"):
            md += [f"![{fig}]({prefix}{stage.key}/{fig})", ""]
        links = _files(result, "artefacts")
        if artefacts and links:
            md += ["Artefacts: " + ", ".join(f"[{a}]({prefix}{stage.key}/{a})" for a in links), ""]
        md += [f"_{summary['seconds'].get(stage.key, 0):.1f} s_", ""]
    return "\n".join(md)


def _html(summary: dict[str, Any], stages: Sequence[Stage]) -> str:
    e = html.escape
    body: list[str] = []
    glance = _glance(summary, stages)
    if glance:
        body.append("<section><h2>At a glance</h2><table><tr><th>what</th>"
                    "<th>etkb (this run)</th><th>the paper</th></tr>")
        body += ["<tr>" + "".join(f"<td>{e(x)}</td>" for x in row) + "</tr>" for row in glance]
        body.append("</table></section>")
    for stage in stages:
        result = summary["stages"].get(stage.key)
        if result is None:
            continue
        body.append(f"<section><h2>{e(stage.title)}</h2>")
        rows = _rows(result)
        if rows:
            body.append("<table><tr><th>what</th><th>etkb (this run)</th><th>the paper</th></tr>")
            body += ["<tr>" + "".join(f"<td>{e(x)}</td>" for x in row) + "</tr>" for row in rows]
            body.append("</table>")
        for fig in _files(result, "figures"):
            path = e(f"{stage.key}/{fig}")
            body.append(f'<figure><img src="{path}" alt="{e(fig)}"><figcaption>{e(fig)}'
                        "</figcaption></figure>")
        links = _files(result, "artefacts")
        if links:
            body.append("<p>Artefacts: " + ", ".join(
                f'<a href="{e(stage.key + "/" + a)}">{e(a)}</a>' for a in links) + "</p>")
        body.append(f"<p><small>{summary['seconds'].get(stage.key, 0):.1f} s</small></p>")
        body.append("</section>")
    return (
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{e(_title(summary))}</title><style>"
        "body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:.3em .6em;"
        "text-align:left}th{background:#eee}img{max-width:100%;border:1px solid #ddd}"
        "figure{margin:1em 0}</style></head><body>"
        f"<h1>{e(_title(summary))}</h1>"
        "<p>Every number below was computed in this run. "
        "<a href='results.json'>results.json</a> · <a href='report.md'>report.md</a></p>"
        + "".join(body) + "</body></html>\n"
    )


def write_report(out: Path, summary: dict[str, Any], stages: Sequence[Stage] = STAGES) -> Path:
    """Write ``report.md`` and ``index.html`` from a pipeline summary; returns the HTML path."""
    atomic_write(out / "report.md", _markdown(summary, stages, "", artefacts=True))
    page = out / "index.html"
    atomic_write(page, _html(summary, stages))
    return page


def write_results_doc(out: Path, summary: dict[str, Any], doc: Path,
                      stages: Sequence[Stage] = STAGES) -> Path:
    """Write the report as a Markdown page ``doc`` with its figures in a folder beside it.

    This is how ``docs/results.md`` is made (``etkb reproduce --results-doc
    docs/results.md``): the figures are copied next to the page, so it reads on a
    forge without the output folder.
    """
    figures = doc.parent / doc.stem
    for stage in stages:
        result = summary["stages"].get(stage.key)
        for fig in _files(result, "figures") if result else []:
            target = figures / stage.key / fig
            target.parent.mkdir(parents=True, exist_ok=True)
            atomic_write(target, (out / stage.key / fig).read_bytes())
    command = "etkb reproduce --out out --seed {seed}{quick} --results-doc {doc}".format(
        seed=summary["seed"], quick=" --quick" if summary["quick"] else "", doc=doc.as_posix())
    text = _markdown(summary, stages, f"{doc.stem}/", artefacts=False)
    head, _, rest = text.partition("\n")
    atomic_write(doc, f"{head}\n\nGenerated by `{command}`; do not edit by hand. Every number "
                   "was computed in that run; the artefacts are in its output folder.\n"
                   f"{rest}\n")
    return doc

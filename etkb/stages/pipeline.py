"""The whole paper, end to end: ``etkb reproduce``.

Each stage of the paper has one module in :mod:`etkb.stages` with one function,
``reproduce_stage(out, *, seed, quick, progress) -> dict``, that writes its
artefacts under ``out`` and returns what it measured. This module runs them in
order and writes the report a person opens first (``index.html``, with the same
content as ``report.md``). Every number in the report comes from the stage
results of this run; none is typed in.
"""

from __future__ import annotations

import functools
import json
import multiprocessing as mp
import os
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..field import DEFAULT_FIELD, Field
from ..files import OutputFolder, atomic_write
from ..progress import SILENT, Reporter, Silent
from ..validate import whole
from . import field as on_field
from . import knowledge, language, learning, mapping, match
from .report import report_html, report_markdown, report_model

__all__ = ["Stage", "STAGES", "field_stages", "run_pipeline", "write_report",
           "write_results_doc"]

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
    beside: bool = False
    """the stage runs in one process and reads nothing another stage writes: on two
    CPUs or more, :func:`run_pipeline` runs it in a second process, beside the stages
    that keep every CPU busy themselves"""


STAGES: tuple[Stage, ...] = (
    Stage("language", "The trace language: what the linter finds in Tables 2-17",
          language.reproduce_stage, ("rows transcribed", "traces in the count column"),
          beside=True),
    Stage("learn", "Stages 1-2: learning, traces and compression (Figures 3-4, Tables 2-17)",
          learning.reproduce_stage, ("all-optimal", "rows / conditions", "count rule", "top-1"),
          beside=True),
    Stage("kb", "Stage 3: the knowledge base and the inference engine", knowledge.reproduce_stage,
          ("conditions of Tables 2-17 answered", "learned on a miss"), beside=True),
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
    stages: Sequence[Stage] | None = None,
    echo: Callable[[str], None] = print,
    field: Field = DEFAULT_FIELD,
    workers: int | None = None,
) -> dict[str, Any]:
    """Run every stage into ``out/<stage.key>/`` and write ``out/index.html``.

    With ``workers`` >= 2 (default: one per CPU) the stages marked ``beside`` run one
    after another in a second process while this one runs the others, which use
    every CPU on their own (the mapping and the match); each stage's results are the
    same as in a run of one stage after another (``workers=1``), its time is its own
    wall time in that run.

    ``out`` is an :class:`~etkb.files.OutputFolder`: files etkb did not write there
    are left as they are, and a run that would overwrite one is refused.
    ``stages`` defaults to :data:`STAGES` on the paper's field and to
    :func:`etkb.stages.field.field_stages` on any other ``field``.

    Returns ``{"seed", "quick", "stages": {key: result}, "seconds": {key: s}}``
    (and ``"field"`` off the paper's field); the same is written to
    ``out/results.json``.
    """
    whole(seed, "seed", low=0)
    if not isinstance(field, Field):
        raise ValueError(f"field must be an etkb Field, actual value: {field!r}")
    if workers is None:
        workers = os.cpu_count() or 1
    whole(workers, "workers", low=1)
    paper_field = field == DEFAULT_FIELD
    if stages is None:
        if paper_field:
            stages = STAGES
        else:
            from ..learner.algorithm.mdp import check_learnable

            check_learnable(field)  # before any stage runs
            stages = field_stages(field)
    with OutputFolder(out) as folder:
        # The report's own files first: a run that would have to stop at the end, on a
        # page of the user's, stops before it starts (and before it writes anything).
        for name in REPORT_FILES:
            folder.check(out / name)
        results: dict[str, Any] = {}
        seconds: dict[str, float] = {}
        numbered = list(enumerate(stages, 1))
        beside = [(i, s) for i, s in numbered if s.beside]
        if workers < 2 or len(beside) == len(numbered):
            beside = []
        with _beside(beside, out, seed, quick, echo, progress, len(stages)) as collect:
            for i, stage in numbered:
                if any(stage is s for _, s in beside):
                    continue
                echo(f"[{i}/{len(stages)}] {stage.title}")
                results[stage.key], seconds[stage.key] = _run_stage(
                    stage.key, stage.function, out, seed, quick, progress)
                echo(f"      done in {seconds[stage.key]:.1f} s")
            for key, result, took in collect():
                results[key], seconds[key] = result, took
        # In the stages' order, whichever process ran them.
        results = {s.key: results[s.key] for s in stages}
        seconds = {s.key: seconds[s.key] for s in stages}
        summary: dict[str, Any] = {"seed": seed, "quick": quick}
        if not paper_field:
            summary["field"] = f"{field.width}x{field.height}"
            summary["goals"] = list(field.goals)
        summary.update({"stages": results, "seconds": seconds})
        atomic_write(out / "results.json", json.dumps(summary, indent=2, default=str) + "\n")
        write_report(out, summary, stages)
    return summary


def _run_stage(key: str, function: Callable[..., dict[str, Any]], out: Path, seed: int,
               quick: bool, progress: Reporter) -> tuple[dict[str, Any], float]:
    """Run one stage into ``out/<key>/``: its results and its wall time in seconds."""
    start = time.perf_counter()
    stage_out = out / key
    stage_out.mkdir(parents=True, exist_ok=True)
    result = function(stage_out, seed=seed, quick=quick, progress=progress)
    return result, round(time.perf_counter() - start, 2)


class _Notes(Silent):
    """The reporter of stages run beside the others: no bars, and their notes kept to be
    shown when they are done (two processes drawing bars at once would garble both)."""

    def __init__(self) -> None:
        self.notes: list[str] = []

    def say(self, text: str) -> None:
        self.notes.append(text)


def _run_beside(conn: Any, functions: Sequence[tuple[str, Callable[..., dict[str, Any]]]],
                out: Path, seed: int, quick: bool) -> None:
    """The child's side of :func:`_beside`: each stage in turn, then what they gave."""
    done: list[tuple[str, dict[str, Any], float, list[str]]] = []
    try:
        for key, function in functions:
            notes = _Notes()
            result, took = _run_stage(key, function, out, seed, quick, notes)
            done.append((key, result, took, notes.notes))
        conn.send(("done", done))
    except BaseException as err:  # noqa: BLE001 - handed to the parent, which raises it
        try:
            conn.send(("failed", err))
        except Exception:  # noqa: BLE001 - an exception that does not pickle
            conn.send(("failed", RuntimeError(f"{type(err).__name__}: {err}")))
    finally:
        conn.close()


@contextmanager
def _beside(stages: Sequence[tuple[int, Stage]], out: Path, seed: int, quick: bool,
            echo: Callable[[str], None], progress: Reporter, total: int
            ) -> Iterator[Callable[[], list[tuple[str, dict[str, Any], float]]]]:
    """Run ``stages`` in a second process while the block runs; the block's function
    waits for them, tells ``progress`` their notes and gives ``(key, result, seconds)``
    of each.

    The child is forked where the platform allows (nothing is imported again); the
    output folder's list of files etkb wrote is shared through the folder
    (:class:`etkb.files.OutputFolder` merges the names on disk when it saves). If the
    block fails, the child is stopped.
    """
    if not stages:
        yield lambda: []
        return
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    parent, child = ctx.Pipe(duplex=False)
    for i, stage in stages:
        echo(f"[{i}/{total}] {stage.title} (in a second process)")
    functions = [(s.key, s.function) for _, s in stages]
    # Not a daemon: a stage may start worker processes of its own.
    process = ctx.Process(target=_run_beside,  # type: ignore[attr-defined]
                          args=(child, functions, out, seed, quick))
    process.start()
    child.close()

    def collect() -> list[tuple[str, dict[str, Any], float]]:
        try:
            kind, payload = parent.recv()
        except EOFError:
            raise RuntimeError("the stages run in a second process stopped without a "
                               f"result (exit code {process.exitcode})") from None
        if kind == "failed":
            raise payload
        out_: list[tuple[str, dict[str, Any], float]] = []
        for (i, stage), (key, result, took, notes) in zip(stages, payload, strict=True):
            echo(f"[{i}/{total}] {stage.title}")
            for note in notes:
                progress.say(note)
            echo(f"      done in {took:.1f} s")
            out_.append((key, result, took))
        return out_

    try:
        yield collect
    except BaseException:
        process.terminate()
        raise
    finally:
        process.join()
        parent.close()


def field_stages(on: Field) -> tuple[Stage, ...]:
    """The pipeline's stages on a field other than the paper's (:mod:`etkb.stages.field`)."""
    size = f"{on.width}x{on.height}"
    return (
        Stage("learn", f"Stages 1-2 on the {size} field: the default learner and the rules",
              functools.partial(on_field.learn_stage, field=on),
              ("runs all-optimal", "rows / conditions")),
        Stage("kb", f"Stage 3 on the {size} field: the knowledge base and the engine",
              functools.partial(on_field.kb_stage, field=on),
              ("answered before", "learned on a miss")),
        Stage("match", f"Stage 4 on the {size} field: the match",
              functools.partial(on_field.match_stage_on, field=on), ("goal rate",)),
    )


# -- the report ---------------------------------------------------------------


def _stages_of(summary: dict[str, Any]) -> Sequence[Stage]:
    """The stages a summary was made by: :data:`STAGES`, or those of its ``field``."""
    if "field" not in summary:
        return STAGES
    w, h = (int(x) for x in str(summary["field"]).split("x"))
    return field_stages(Field(w, h, tuple(summary.get("goals") or ()) or None))


def write_report(out: Path, summary: dict[str, Any], stages: Sequence[Stage] | None = None
                 ) -> Path:
    """Write ``report.md`` and ``index.html`` from a pipeline summary; returns the HTML path."""
    report = report_model(summary, stages if stages is not None else _stages_of(summary))
    atomic_write(out / "report.md", report_markdown(report))
    page = out / "index.html"
    atomic_write(page, report_html(report))
    return page


def write_results_doc(out: Path, summary: dict[str, Any], doc: Path,
                      stages: Sequence[Stage] | None = None) -> Path:
    """Write the report as a Markdown page ``doc`` with its figures in a folder beside it.

    This is how ``docs/results.md`` is made (``etkb reproduce --results-doc
    docs/results.md``): the figures are copied next to the page, so it reads on a
    forge without the output folder.
    """
    stages = stages if stages is not None else _stages_of(summary)
    report = report_model(summary, stages, prefix=f"{doc.stem}/")
    for section, stage in zip(report.sections, (s for s in stages if s.key in summary["stages"]),
                              strict=True):
        for figure in section.figures:
            target = doc.parent / figure.path
            target.parent.mkdir(parents=True, exist_ok=True)
            atomic_write(target, (out / stage.key / Path(figure.path).name).read_bytes())
    command = "etkb reproduce --out out --seed {seed}{quick}{field} --results-doc {doc}".format(
        seed=summary["seed"], quick=" --quick" if summary["quick"] else "",
        field=f" --field {summary['field']}" if "field" in summary else "", doc=doc.as_posix())
    note = (f"Generated by `{command}`; do not edit by hand. Every number was computed in "
            "that run; the artefacts are in its output folder.")
    atomic_write(doc, report_markdown(report, artefacts=False, note=note))
    return doc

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
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..field import DEFAULT_FIELD, Field
from ..files import OutputFolder, atomic_write
from ..progress import SILENT, Reporter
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
          learning.reproduce_stage, ("all-optimal", "rows / the robot-ball", "count rule", "top-1"),
          beside=True),
    Stage("kb", "Stage 3: the knowledge base and the inference engine", knowledge.reproduce_stage,
          ("conditions of Tables 2-17 answered", "learned on a miss"), beside=True),
    Stage("mapping", "Stage 4a: mapping positions to place homes (Figure 6)",
          mapping.reproduce_stage,
          ("ARI, fixed grid", "ARI, MKFC (the paper", "ARI, k-means", "E&C queries")),
    Stage("match", "Stage 4b: the match (Figure 5)", match.reproduce_stage,
          ("goals per attack",)),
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
        log = _StageLog(numbered, echo, progress)
        if beside:
            here = [i for i, s in numbered if not any(s is b for _, b in beside)]
            echo(f"stages {_span([i for i, _ in beside])} run in a second process beside "
                 f"stage{'s' * (len(here) > 1)} {_span(here)}; each stage is listed, in "
                 "order, once it and those before it are done")
        with _beside(beside, out, seed, quick) as child:
            for i, stage in numbered:
                if any(stage is s for _, s in beside):
                    continue
                notes = _Notes(progress)
                results[stage.key], seconds[stage.key] = _run_stage(
                    stage.key, stage.function, out, seed, quick, notes)
                log.done(i, seconds[stage.key], notes.notes)
                for key, result, took, said in child.ready():
                    results[key], seconds[key] = result, took
                    log.done(_index(numbered, key), took, said)
            for key, result, took, said in child.rest():
                results[key], seconds[key] = result, took
                log.done(_index(numbered, key), took, said)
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
        folder.prune()  # every stage is done: the list names only files that exist
    return summary


def _run_stage(key: str, function: Callable[..., dict[str, Any]], out: Path, seed: int,
               quick: bool, progress: Reporter) -> tuple[dict[str, Any], float]:
    """Run one stage into ``out/<key>/``: its results and its wall time in seconds."""
    start = time.perf_counter()
    stage_out = out / key
    stage_out.mkdir(parents=True, exist_ok=True)
    result = function(stage_out, seed=seed, quick=quick, progress=progress)
    return result, round(time.perf_counter() - start, 2)


def _span(numbers: list[int]) -> str:
    """``[1, 2, 3]`` as ``1-3``, ``[4, 5]`` as ``4 and 5``."""
    if len(numbers) > 2 and numbers == list(range(numbers[0], numbers[-1] + 1)):
        return f"{numbers[0]}-{numbers[-1]}"
    return ", ".join(map(str, numbers[:-1])) + " and " * (len(numbers) > 1) + str(numbers[-1])


def _index(numbered: list[tuple[int, Stage]], key: str) -> int:
    return next(i for i, s in numbered if s.key == key)


class _StageLog:
    """The run's lines on the terminal: one block per stage (its title, its notes, its
    time), always in the stages' order, whichever process finished first."""

    def __init__(self, numbered: list[tuple[int, Stage]], echo: Callable[[str], None],
                 progress: Reporter) -> None:
        self._titles = {i: s.title for i, s in numbered}
        self._echo, self._progress = echo, progress
        self._waiting: dict[int, tuple[float, list[str]]] = {}
        self._next = 1

    def done(self, i: int, seconds: float, notes: list[str]) -> None:
        self._waiting[i] = (seconds, notes)
        while self._next in self._waiting:
            took, said = self._waiting.pop(self._next)
            self._echo(f"[{self._next}/{len(self._titles)}] {self._titles[self._next]}")
            for note in said:
                self._progress.say(note)
            self._echo(f"      done in {took:.1f} s")
            self._next += 1


class _Notes:
    """A stage's reporter whose notes are kept to be shown with the stage's block; its
    bars go to ``bars`` (none for the stages run beside: two processes drawing bars at
    once would garble both)."""

    def __init__(self, bars: Reporter = SILENT) -> None:
        self.notes: list[str] = []
        self._bars = bars

    def bar(self, total: int, label: str) -> AbstractContextManager[Callable[[int], None]]:
        return self._bars.bar(total, label)

    def say(self, text: str) -> None:
        self.notes.append(text)


_Done = tuple[str, dict[str, Any], float, list[str]]
"""A finished stage: its key, its results, its seconds and its notes."""


def _run_beside(conn: Any, functions: Sequence[tuple[str, Callable[..., dict[str, Any]]]],
                out: Path, seed: int, quick: bool) -> None:
    """The child's side of :func:`_beside`: each stage in turn, each sent when done."""
    try:
        for key, function in functions:
            notes = _Notes()
            result, took = _run_stage(key, function, out, seed, quick, notes)
            conn.send(("stage", (key, result, took, notes.notes)))
        conn.send(("done", None))
    except BaseException as err:  # noqa: BLE001 - handed to the parent, which raises it
        try:
            conn.send(("failed", err))
        except Exception:  # noqa: BLE001 - an exception that does not pickle
            conn.send(("failed", RuntimeError(f"{type(err).__name__}: {err}")))
    finally:
        conn.close()


class _Child:
    """The stages run in a second process, as the parent sees them."""

    def __init__(self, conn: Any, process: Any, count: int) -> None:
        self._conn, self._process, self._left = conn, process, count

    def _receive(self) -> _Done | None:
        try:
            kind, payload = self._conn.recv()
        except EOFError:
            raise RuntimeError("the stages run in a second process stopped without a "
                               f"result (exit code {self._process.exitcode})") from None
        if kind == "failed":
            raise payload
        if kind == "done":
            self._left = 0
            return None
        self._left -= 1
        return payload  # type: ignore[no-any-return]

    def ready(self) -> list[_Done]:
        """The stages finished by now, without waiting."""
        got: list[_Done] = []
        while self._left and self._conn.poll():
            done = self._receive()
            if done is not None:
                got.append(done)
        return got

    def rest(self) -> list[_Done]:
        """Every stage not yet received, waiting for them."""
        got: list[_Done] = []
        while self._left:
            done = self._receive()
            if done is not None:
                got.append(done)
        return got


def _shared_imports() -> None:
    """Load what both processes load, once, before the child is forked (it inherits them):
    pyplot (both draw figures) and numba with the engine's compiled loops (both build
    engines; loading numba and its first compiled function costs about 0.7 s of CPU)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401

    from ..engine.core import Engine
    from ..lang.paper import paper_rules_path

    Engine.from_rule_file(paper_rules_path())


class _NoChild(_Child):
    def __init__(self) -> None:
        self._left = 0


@contextmanager
def _beside(stages: Sequence[tuple[int, Stage]], out: Path, seed: int, quick: bool
            ) -> Iterator[_Child]:
    """Run ``stages`` in a second process while the block runs; the block reads each
    finished stage's ``(key, result, seconds, notes)`` from the :class:`_Child`.

    The child is forked where the platform allows (nothing is imported again); the
    output folder's list of files etkb wrote is shared through the folder
    (:class:`etkb.files.OutputFolder` merges the names on disk when it saves). If the
    block fails, the child is stopped.
    """
    if not stages:
        yield _NoChild()
        return
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    if ctx.get_start_method() == "fork":
        _shared_imports()
    parent, child = ctx.Pipe(duplex=False)
    functions = [(s.key, s.function) for _, s in stages]
    # Not a daemon: a stage may start worker processes of its own.
    process = ctx.Process(target=_run_beside,  # type: ignore[attr-defined]
                          args=(child, functions, out, seed, quick))
    process.start()
    child.close()
    try:
        yield _Child(parent, process, len(stages))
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
              functools.partial(on_field.match_stage_on, field=on), ("goals per attack",)),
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

"""Sweeps: a grid of fields x configurations x steps x schedules x seeds, run as tasks.

Each cell of the grid is one :class:`SweepTask`: one seeded run of
:func:`etkb.learner.studies.experiments.run_to_optimal`. Tasks go through
:func:`etkb.learner.studies.backend.map_tasks`, serially or on a Dask cluster; a task
seeds its run from its own seed, so the numbers are the same however the tasks are
spread (only the seconds differ). :func:`write_sweep` writes one row per run
(``sweep.csv``), one per grid cell (``sweep_summary.csv``) and a figure
(``sweep.png``: median episodes to all-optimal per field).

>>> tasks = grid(fields=[(4, 4)], configs=["default"], seeds=[0, 1])
>>> [(t.field, t.config, t.n_steps, t.seed) for t in tasks]
[('4x4', 'default', 1, 0), ('4x4', 'default', 1, 1)]
"""

from __future__ import annotations

import functools
import json
import statistics
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ...field import Field
from ...progress import SILENT, Reporter
from ...validate import whole
from ..algorithm.agents import AgentConfig
from ..algorithm.mdp import check_learnable
from .backend import map_tasks

__all__ = ["SCHEDULES", "SweepTask", "grid", "run_task", "run_sweep", "summarise", "write_sweep",
           "same_numbers", "MAX_RUNS"]

MAX_RUNS = 100_000
"""The most runs (tasks) of one grid: each is a task sent to the backend and a row kept."""

SCHEDULES: dict[str, dict[str, Any]] = {
    "own": {},
    "episode": {"epsilon": 1.0, "epsilon_decay": 0.001, "epsilon_schedule": "episode"},
    "visits": {"epsilon": 1.0, "epsilon_decay": 0.0, "epsilon_schedule": "visits",
               "epsilon_power": 0.5},
    "visits-alpha": {"epsilon": 1.0, "epsilon_decay": 0.0, "epsilon_schedule": "visits",
                     "epsilon_power": 0.05, "alpha": 1.0, "alpha_decay": 0.0,
                     "alpha_schedule": "visits"},
}
"""Schedules a sweep can put on any configuration: ``own`` keeps the configuration's;
``episode`` is epsilon = 1/(1 + k/1000) per episode (tuned on 4 x 4); ``visits`` is
epsilon(s) = N(s)^-0.5; ``visits-alpha`` is epsilon(s) = N(s)^-0.05 with
alpha = 1/N(s, a) (the schedule of ``glie-sarsa-visits``)."""


@dataclass(frozen=True)
class SweepTask:
    """One run of a sweep: picklable, and seeded by ``seed`` alone."""

    field: str
    """``WxH``"""
    goals: tuple[int, ...]
    config: str
    """the name in :data:`etkb.learner.studies.experiments.CONFIGS`"""
    schedule: str
    """the name in :data:`SCHEDULES`"""
    n_steps: int
    seed: int
    max_episodes: int
    eval_every: int

    def agent_config(self) -> AgentConfig:
        from .experiments import CONFIGS

        return replace(CONFIGS[self.config], **SCHEDULES[self.schedule], n_steps=self.n_steps)

    def field_value(self) -> Field:
        w, h = (int(x) for x in self.field.split("x"))
        return Field(w, h, self.goals)


def grid(*, fields: Sequence[tuple[int, int] | Field], configs: Sequence[str],
         seeds: Sequence[int], n_steps: Sequence[int] = (), schedules: Sequence[str] = ("own",),
         max_episodes: int = 2_000_000, eval_every: int = 0) -> list[SweepTask]:
    """Every combination, fields outermost and seeds innermost.

    An empty ``n_steps`` keeps each configuration's own number of steps. Raises
    ``ValueError`` naming the argument for an unknown configuration or schedule, a
    field the learner cannot use, or an empty dimension.
    """
    from .experiments import CONFIGS

    for name, dim in (("fields", fields), ("configs", configs), ("seeds", seeds),
                      ("schedules", schedules)):
        if not dim:
            raise ValueError(f"{name} must name at least one value, actual value: {dim!r}")
    for c in configs:
        if c not in CONFIGS:
            raise ValueError(f"configs must be among {sorted(CONFIGS)}, actual value: {c!r}")
    for sch in schedules:
        if sch not in SCHEDULES:
            raise ValueError(f"schedules must be among {sorted(SCHEDULES)}, actual value: "
                             f"{sch!r}")
    # Counted before anything is built: a grid of a billion seeds is refused at once.
    runs = len(fields) * len(configs) * max(1, len(n_steps)) * len(schedules) * len(seeds)
    whole(runs, "the number of runs of the grid", high=MAX_RUNS)
    for seed in seeds:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seeds must be whole numbers >= 0, actual value: {seed!r}")
    tasks: list[SweepTask] = []
    for f in fields:
        fv = f if isinstance(f, Field) else Field(*f)
        check_learnable(fv)
        for c in configs:
            steps = list(n_steps) or [CONFIGS[c].n_steps]
            for n in steps:
                for sch in schedules:
                    task = SweepTask(f"{fv.width}x{fv.height}", tuple(fv.goals), c, sch, int(n),
                                     0, max_episodes, eval_every)
                    task.agent_config()  # a bad combination fails here, before any task runs
                    tasks.extend(replace(task, seed=int(s)) for s in seeds)
    return tasks


@functools.lru_cache(maxsize=4)
def _model(field: Field, gamma: float) -> tuple[Any, np.ndarray]:
    """The MDP of ``field`` and its Q*, built once per process and field.

    Building the tables and solving them takes longer than many a run (8 x 6: about
    0.2 s, a run of the default learner 0.05-0.15 s), so a worker that plays many
    runs on one field builds them once. Neither is changed by a run.
    """
    from ..algorithm.mdp import HalfFieldMDP
    from ..algorithm.values import value_iteration

    mdp = HalfFieldMDP(field)
    q_star = value_iteration(mdp, gamma)
    q_star.flags.writeable = False
    return mdp, q_star


def run_task(task: SweepTask) -> dict[str, Any]:
    """One run of the grid: the task's fields and what :func:`run_to_optimal` measured."""
    from .experiments import run_to_optimal

    config = task.agent_config()
    mdp, q_star = _model(task.field_value(), config.gamma)
    r = run_to_optimal(mdp, config, task.seed, max_episodes=task.max_episodes,
                       eval_every=task.eval_every, q_star=q_star)
    row = asdict(task)
    row["goals"] = ",".join(map(str, task.goals))
    row.update(asdict(r))
    return row


def run_sweep(tasks: Sequence[SweepTask], *, workers: int = 0, scheduler: str | None = None,
              progress: Reporter = SILENT) -> list[dict[str, Any]]:
    """Every task, serially (``workers`` 0) or on Dask (see :func:`map_tasks`), in order.

    On Dask the runs go in guided batches (``map_tasks(batch=0)``): a run of the
    default learner takes about 0.1 s, and one Dask task per run spent a few
    percent of the cores on the scheduler's and the client's side.
    """
    return map_tasks(run_task, list(tasks), workers=workers, scheduler=scheduler,
                     progress=progress, label="sweep", batch=0)


def same_numbers(a: Sequence[dict[str, Any]], b: Sequence[dict[str, Any]]) -> bool:
    """Two sweeps agree in everything but the seconds."""
    def strip(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
        return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]

    return strip(a) == strip(b)


_CELL = ("field", "goals", "config", "schedule", "n_steps")


def summarise(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per grid cell: runs, all-optimal and staying, median and max episodes, seconds."""
    # statistics.median, not numpy's, which loads numpy.ma (10 ms) to look for a masked
    # array; the two agree (the middle value, or the mean of the middle two).
    cells: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in rows:
        cells.setdefault(tuple(r[k] for k in _CELL), []).append(r)
    out = []
    for key, runs in cells.items():
        ok = [r for r in runs if r["episode"] is not None and r["stays"]]
        eps = [r["episode"] for r in ok]
        secs = [r["seconds"] for r in ok]
        out.append({**dict(zip(_CELL, key, strict=True)), "runs": len(runs),
                    "all_optimal": len(ok),
                    "median_episodes": float(statistics.median(eps)) if eps else None,
                    "max_episodes": max(eps) if eps else None,
                    "median_seconds": float(statistics.median(secs)) if secs else None,
                    "max_seconds": max(secs) if secs else None,
                    "final_percent_min": min(r["final_percent"] for r in runs),
                    "budget": runs[0]["max_episodes"]})
    return out


def write_sweep(out: Path, rows: Sequence[dict[str, Any]], *, name: str = "sweep",
                png: bool = True) -> dict[str, Any]:
    """``<name>.csv`` (runs), ``<name>_summary.csv`` (cells), ``<name>.json``, and with
    ``png`` ``<name>.png``; matplotlib is imported only to draw that figure."""
    from .experiments import write_atomic, write_csv

    if not rows:
        raise ValueError("rows must hold at least one run, actual value: []")
    summary = summarise(rows)
    cols = list(rows[0])
    write_csv(out / f"{name}.csv", cols, [[r[c] if r[c] is not None else "" for c in cols]
                                          for r in rows])
    scols = list(summary[0])
    write_csv(out / f"{name}_summary.csv", scols,
              [[r[c] if r[c] is not None else "" for c in scols] for r in summary])
    write_atomic(out / f"{name}.json", json.dumps({"runs": list(rows), "cells": summary},
                                                  indent=2) + "\n")
    written = {"runs": len(rows), "cells": summary, "csv": f"{name}.csv",
               "summary_csv": f"{name}_summary.csv", "json": f"{name}.json"}
    if png:
        _figure(summary, len(rows), out / f"{name}.png")
        written["png"] = f"{name}.png"
    return written


def _figure(summary: Sequence[dict[str, Any]], n_runs: int, path: Path) -> None:
    """Median episodes to all-optimal per field, one line per configuration and steps."""
    from .experiments import _plt, save_figure

    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    fields = list(dict.fromkeys(r["field"] for r in summary))
    lines: dict[str, list[float]] = {}
    for r in summary:
        label = f"{r['config']} {r['n_steps']} steps" + (
            f" ({r['schedule']})" if r["schedule"] != "own" else "")
        lines.setdefault(label, [float("nan")] * len(fields))
        if r["median_episodes"] is not None:
            lines[label][fields.index(r["field"])] = r["median_episodes"]
    for label, ys in lines.items():
        ax.plot(fields, ys, marker="o", label=label)
    ax.set_yscale("log")
    ax.set_xlabel("field")
    ax.set_ylabel("median episodes to all-optimal (runs that stay)")
    ax.set_title(f"Sweep: {n_runs} runs")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)

"""``etkb learn exact --field 8x6 --max-rivals 3`` on a Dask cluster: 2 workers against 1,
and the time the job would take on 16 and 64 workers, from measured task times.

Run: ``python benchmarks/bench_exact_cluster.py`` (``--sample N`` solve tasks timed on the
clusters, default 16; ``--chunk``, default the command's 64; ``--full`` also times every
task of the whole job serially, which the prediction needs; ``--json``).

What it measures, in one run:

* **2 workers against 1, and against none.** The same ``--sample`` solve tasks (spread
  over the job: every rival count) on a local cluster of 1 worker process, on one of 2,
  and serially in this process, in turn, each cluster started and warmed outside the
  timing (a worker builds the base rules' engine once, on its first task; this process
  has built it before the first round). Wall time; goal >= 1.8x against 1 worker.
* **The scheduler's overhead per task**: tasks that do nothing but return an array the
  size of a solve task's result, through the 2-worker cluster, wall time per task.
* **Every task of the job** (``--full``): the whole ``build_exact`` in this process with
  each task timed on the CPU clock (the solve tasks, the cover tasks, one per robot
  home) and the stages the client runs itself (the base rules, the check).

The prediction for N workers plays the measured tasks in the job's order onto N
workers, each task to the first worker free (what Dask's scheduler does with a map of
independent tasks), adds the scheduler's overhead for each task (the scheduler is one
process: its overhead does not shrink with more workers), the client's own stages and a
worker's warm-up. It assumes the workers run as fast as this machine's one process did
and the network moves a task's result as fast as the loopback did; both are stated
with the figures.
"""

from __future__ import annotations

import argparse
import heapq
import json
import random
from collections.abc import Callable, Sequence
from typing import Any

import harness
import numpy as np

from etkb.field import Field
from etkb.lang.printer import format_rule_file
from etkb.learner.algorithm.mdp import Rewards
from etkb.learner.studies import backend
from etkb.learner.synthesis import exact

FIELD = Field(8, 6)
RIVALS = 3


def _echo(nbytes: int) -> np.ndarray:
    """A task that only returns an array of ``nbytes`` (a solve result's size)."""
    return np.zeros(nbytes, dtype=np.uint8)


def _sample_tasks(text: str, chunk: int, n: int) -> list[Any]:
    every = exact.layouts(FIELD, RIVALS)
    tasks = [exact._SolveTask(FIELD, Rewards(), text, tuple(every[i:i + chunk]))
             for i in range(0, len(every), chunk)]
    step = max(1, len(tasks) // n)
    return tasks[::step][:n]


def _on_cluster(workers: int, tasks: Sequence[Any], warm: Any, nbytes: int,
                overhead_tasks: int) -> dict[str, float]:
    with backend.session(workers=workers) as client:
        with harness.stopwatch() as warmup:
            backend.map_tasks(exact._solve_chunk, [warm] * workers, client=client)  # engines
        with harness.stopwatch() as solve:
            backend.map_tasks(exact._solve_chunk, tasks, client=client)
        with harness.stopwatch() as echo:
            backend.map_tasks(_echo, [nbytes] * overhead_tasks, client=client)
    return {"warmup_s": warmup.wall, "solve_s": solve.wall,
            "overhead_per_task_s": echo.wall / overhead_tasks}


def _serial(tasks: Sequence[Any]) -> dict[str, float]:
    """The same tasks in this process, one after another (its engine already built)."""
    with harness.stopwatch() as solve:
        kept = [exact._solve_chunk(task) for task in tasks]  # held, as a client holds them
    del kept
    return {"solve_s": solve.wall, "solve_cpu_s": solve.cpu}


def _schedule(times: Sequence[float], workers: int, overhead: float) -> float:
    """Tasks in order, each to the first worker free; the scheduler adds ``overhead`` a task
    in series (it is one process)."""
    free = [0.0] * workers
    heapq.heapify(free)
    end = 0.0
    for i, t in enumerate(times):
        start = max(heapq.heappop(free), (i + 1) * overhead)
        heapq.heappush(free, start + t)
        end = max(end, start + t)
    return end


def _full_job(chunk: int) -> dict[str, Any]:
    """The whole build_exact here, each task of each stage timed on the CPU clock."""
    timed: dict[str, list[float]] = {}
    real = exact.map_tasks

    def timing(fn: Callable[[Any], Any], items: Sequence[Any], **_: Any) -> list[Any]:
        out = []
        for item in items:
            with harness.stopwatch() as sw:
                out.append(fn(item))
            timed.setdefault(fn.__name__, []).append(sw.cpu)
        return out

    exact.map_tasks = timing  # type: ignore[assignment]
    try:
        with harness.stopwatch() as base_rules:
            base = exact.obstacle_free_rules(FIELD)
        with harness.stopwatch() as job:
            result = exact.build_exact(FIELD, RIVALS, base, chunk=chunk)
    finally:
        exact.map_tasks = real
    return {"base_rules_s": base_rules.cpu, "solve": timed["_solve_chunk"],
            "cover": timed["_cover_robot"], "check_s": result.seconds["check"],
            "wall_s": job.wall, "rules": len(result.rules),
            "layouts": result.summary()["layouts"]}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sample", type=int, default=16, help="solve tasks timed on the clusters")
    p.add_argument("--chunk", type=int, default=exact.DEFAULT_CHUNK)
    p.add_argument("--rounds", type=int, default=2, help="turns of 1 and 2 workers")
    p.add_argument("--full", action="store_true", help="time every task of the whole job")
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    random.seed(0)
    print(f"etkb learn exact --field 8x6 --max-rivals {RIVALS}, chunk {a.chunk}; "
          f"{harness.machine()}")
    text = format_rule_file(exact.obstacle_free_rules(FIELD), "plain")
    tasks = _sample_tasks(text, a.chunk, a.sample + 1)
    warm, tasks = tasks[0], tasks[1:]
    nbytes = sum(x.nbytes for x in exact._solve_chunk(warm))  # this process's engine, built
    runs: dict[int, list[dict[str, float]]] = {0: [], 1: [], 2: []}
    for r in range(a.rounds):  # in turn, the first to go changing each round
        for workers in (1, 2, 0)[r % 3:] + (1, 2, 0)[:r % 3]:
            runs[workers].append(_serial(tasks) if workers == 0 else
                                 _on_cluster(workers, tasks, warm, nbytes, 4 * a.sample))
    best = {w: min(x["solve_s"] for x in v) for w, v in runs.items()}
    overhead = min(x["overhead_per_task_s"] for x in runs[2])
    speedup = best[1] / best[2]
    out: dict[str, Any] = {"machine": harness.machine(), "sample_tasks": len(tasks),
                           "layouts_per_task": a.chunk, "solve_s": best,
                           "speedup_2_vs_1": speedup, "speedup_2_vs_serial": best[0] / best[2],
                           "serial_cpu_s": min(x["solve_cpu_s"] for x in runs[0]),
                           "overhead_per_task_s": overhead,
                           "result_bytes_per_task": nbytes,
                           "warmup_s": max(x["warmup_s"] for x in runs[2])}
    print(f"{len(tasks)} solve tasks of {a.chunk} layouts: 1 worker {best[1]:.2f} s, 2 workers "
          f"{best[2]:.2f} s wall (best of {a.rounds}): {speedup:.2f}x "
          f"(goal >= 1.8x: {'met' if speedup >= 1.8 else 'NOT met'}); serially in this process "
          f"{best[0]:.2f} s ({out['serial_cpu_s']:.2f} s of CPU): 2 workers "
          f"{best[0] / best[2]:.2f}x, 1 worker {best[1] / best[0]:.2f}x its time")
    print(f"scheduler overhead {overhead * 1000:.1f} ms a task (returning {nbytes / 1e6:.2f} MB, "
          f"a solve result); a worker's warm-up (its engine) {out['warmup_s']:.1f} s")
    if a.full:
        job = _full_job(a.chunk)
        solve, cover = job["solve"], job["cover"]
        serial_parts = job["base_rules_s"] + job["check_s"]
        out["full"] = {k: v for k, v in job.items() if k not in ("solve", "cover")}
        out["full"].update(solve_tasks=len(solve), solve_task_s=float(np.median(solve)),
                           solve_total_s=sum(solve), cover_tasks=len(cover),
                           cover_total_s=sum(cover), cover_max_s=max(cover))
        print(f"the whole job serially here: {job['wall_s']:.0f} s wall, {job['layouts']:,} "
              f"layouts, {job['rules']:,} rules; CPU: base rules {job['base_rules_s']:.1f} s, "
              f"{len(solve)} solve tasks {sum(solve):.0f} s (median {np.median(solve):.2f} s), "
              f"{len(cover)} cover tasks {sum(cover):.0f} s (longest {max(cover):.1f} s), "
              f"check {job['check_s']:.1f} s")
        predicted = {}
        for n in (1, 2, 16, 64):
            t = (serial_parts + out["warmup_s"] + _schedule(solve, n, overhead)
                 + _schedule(cover, n, overhead))
            predicted[n] = t
        out["predicted_s"] = predicted
        print("predicted wall time: " + ", ".join(f"{n} workers {t:.0f} s"
                                                   for n, t in predicted.items()))
    if a.json:
        print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

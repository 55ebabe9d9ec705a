"""Run independent tasks serially or on Dask's ``distributed`` scheduler, in order.

:func:`map_tasks` is the one entry point: ``fn`` applied to each item, results in
the items' order, ``progress`` told of each finished task. ``workers=0`` runs in
this process; ``workers=N`` starts a local cluster of N single-threaded worker
processes (the learning loop is CPU-bound and holds the GIL only briefly, but one
process per core keeps numba, numpy and BLAS from competing for a core);
``scheduler="tcp://HOST:PORT"`` uses a running cluster (``dask scheduler`` and
``dask worker`` on several machines, see docs/learning.md).

A task must be a module-level function of picklable arguments that seeds its own
randomness from its item, so that its result does not depend on where or in
which order it runs: then a distributed run gives exactly the serial numbers.

Many short items can go several to a Dask task (``batch``): each task costs the
scheduler and the client a few milliseconds of CPU, taken from the workers when
they use every core. ``batch=0`` chooses the sizes "guided" (:func:`batch_sizes`):
big batches first, then smaller ones, the last items one by one, so that few
tasks are sent and no worker is left with a long batch at the end.

Dask is an optional dependency (the ``distributed`` extra); asking for workers
without it raises a :class:`BackendError` that says how to install it.
"""

from __future__ import annotations

import functools
import itertools
import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, TypeVar

from ...errors import EtkbError
from ...progress import SILENT, Reporter
from ...validate import whole

__all__ = ["map_tasks", "session", "BackendError", "default_workers", "batch_sizes",
           "MAX_WORKERS"]

T = TypeVar("T")
R = TypeVar("R")


class BackendError(EtkbError, RuntimeError):
    """The distributed backend is missing or its scheduler cannot be reached."""


MAX_WORKERS = 256
"""The most worker processes of a local cluster (each a Python with numpy and numba, about
150 MB); a larger cluster is one of its own, given by ``scheduler``."""


def default_workers() -> int:
    """The machine's cores (the CPUs this process may run on)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


_QUIET = {"distributed.worker.profile.enabled": False,
          "distributed.admin.tick.interval": "1s",
          "distributed.admin.system-monitor.interval": "5s",
          "distributed.scheduler.work-stealing-interval": "1s",
          "distributed.worker.memory.monitor-interval": "1s"}
"""Dask settings of the local cluster: its periodic work, made rarer.

With Dask's defaults an idle 2-worker local cluster used 100 ms of CPU a second
(the workers' profiler sampling the running task every 10 ms, each process's
event-loop tick every 20 ms, the resource monitors every 0.1-0.5 s, work stealing
every 0.1 s), 5 % of a 2-core machine taken from the runs; with these about 20 ms. None
of them changes what runs where; a cluster given by ``scheduler`` keeps its own."""


def _client(workers: int, scheduler: str | None) -> tuple[Any, Any]:
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise BackendError("the distributed backend needs Dask: pip install 'etkb[distributed]'"
                           ) from None
    if scheduler is not None:
        try:
            return Client(scheduler, timeout="10s"), None
        except OSError as err:
            raise BackendError(f"scheduler {scheduler}: cannot connect ({err})") from None
    import dask

    with dask.config.set(_QUIET):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=40)
    return Client(cluster), cluster


def _check(workers: int, scheduler: str | None, batch: int = 1) -> None:
    whole(workers, "workers", low=0, high=MAX_WORKERS)
    whole(batch, "batch", low=0)
    if scheduler is not None and (not isinstance(scheduler, str) or "://" not in scheduler):
        raise ValueError(f"scheduler must be an address like tcp://HOST:PORT, actual value: "
                         f"{scheduler!r}")


@contextmanager
def session(*, workers: int = 0, scheduler: str | None = None) -> Iterator[Any]:
    """One Dask client for several :func:`map_tasks` calls (``None``: run serially).

    A job of several stages pays for starting the local cluster (and each worker's
    imports and compiles) once: pass the yielded value as ``map_tasks(client=...)``.
    """
    _check(workers, scheduler)
    if scheduler is None and workers == 0:
        yield None
        return
    client, cluster = _client(workers, scheduler)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def batch_sizes(n: int, threads: int) -> list[int]:
    """Sizes of consecutive batches of ``n`` items for ``threads`` worker threads, "guided".

    Each batch takes the items left over twice the threads (at least one), so the
    batches shrink towards the end and the last ones are single items: about
    ``2 threads log(n)`` tasks instead of ``n``, and a worker that finishes early
    finds small batches left to take.

    >>> batch_sizes(40, 2)
    [10, 7, 5, 4, 3, 2, 2, 1, 1, 1, 1, 1, 1, 1]
    """
    whole(n, "n", low=0)
    whole(threads, "threads", low=1)
    sizes = []
    left = n
    while left:
        k = max(1, left // (2 * threads))
        sizes.append(k)
        left -= k
    return sizes


def _apply(fn: Callable[[T], R], items: Sequence[T]) -> list[R]:
    """One Dask task of a batch: ``fn`` on each item, in order."""
    return [fn(item) for item in items]


def map_tasks(fn: Callable[[T], R], items: Sequence[T], *, workers: int = 0,
              scheduler: str | None = None, progress: Reporter = SILENT,
              label: str = "tasks", client: Any = None, batch: int = 1) -> list[R]:
    """``[fn(item) for item in items]``, serially or as Dask tasks; the same order either way.

    ``workers`` 0 with no ``scheduler`` (and no ``client``) runs serially here;
    ``client`` is a client of :func:`session` to run on. ``batch`` items go to
    one Dask task (0: :func:`batch_sizes` for the threads of the workers connected
    when the call starts), which changes how the work is sent, never the results.
    A task that raises makes the whole call raise that error.
    """
    _check(workers, scheduler, batch)
    items = list(items)
    if client is None and scheduler is None and workers == 0:
        out = []
        with progress.bar(len(items), label) as update:
            for item in items:
                out.append(fn(item))
                update(1)
        return out
    if client is not None:
        return _run(client, fn, items, progress, label, batch)
    client, cluster = _client(workers, scheduler)
    try:
        return _run(client, fn, items, progress, label, batch)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _run(client: Any, fn: Callable[[T], R], items: list[T], progress: Reporter,
         label: str, batch: int) -> list[R]:
    from distributed import as_completed

    if batch == 1:
        sizes = [1] * len(items)
    elif batch == 0:
        sizes = batch_sizes(len(items), max(1, sum(client.nthreads().values())))
    else:
        sizes = [min(batch, len(items) - i) for i in range(0, len(items), batch)]
    starts = [0, *itertools.accumulate(sizes)]
    if batch == 1:
        futures = client.map(fn, items, pure=False)
    else:  # Dask runs a map's tasks in their order: the big batches first
        futures = client.map(functools.partial(_apply, fn),
                             [items[a:b] for a, b in itertools.pairwise(starts)], pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    results: list[Any] = [None] * len(items)
    with progress.bar(len(items), label) as update:
        for future in as_completed(futures):
            i = index[future.key]
            if batch == 1:
                results[i] = future.result()
            else:
                results[starts[i]:starts[i + 1]] = future.result()
            future.release()  # the worker frees the result now, not when the call ends
            update(sizes[i])
    return results


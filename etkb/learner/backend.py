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

Dask is an optional dependency (the ``distributed`` extra); asking for workers
without it raises a :class:`BackendError` that says how to install it.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, TypeVar

from ..errors import EtkbError
from ..progress import SILENT, Reporter

__all__ = ["map_tasks", "session", "BackendError", "default_workers"]

T = TypeVar("T")
R = TypeVar("R")


class BackendError(EtkbError, RuntimeError):
    """The distributed backend is missing or its scheduler cannot be reached."""


def default_workers() -> int:
    """The machine's cores (the CPUs this process may run on)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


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
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=40)
    return Client(cluster), cluster


def _check(workers: int, scheduler: str | None) -> None:
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise ValueError(f"workers must be a whole number >= 0, actual value: {workers!r}")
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


def map_tasks(fn: Callable[[T], R], items: Sequence[T], *, workers: int = 0,
              scheduler: str | None = None, progress: Reporter = SILENT,
              label: str = "tasks", client: Any = None) -> list[R]:
    """``[fn(item) for item in items]``, serially or as Dask tasks; the same order either way.

    ``workers`` 0 with no ``scheduler`` (and no ``client``) runs serially here;
    ``client`` is a client of :func:`session` to run on. A task that raises makes
    the whole call raise that error.
    """
    _check(workers, scheduler)
    items = list(items)
    if client is None and scheduler is None and workers == 0:
        out = []
        with progress.bar(len(items), label) as update:
            for item in items:
                out.append(fn(item))
                update(1)
        return out
    if client is not None:
        return _run(client, fn, items, progress, label)
    client, cluster = _client(workers, scheduler)
    try:
        return _run(client, fn, items, progress, label)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _run(client: Any, fn: Callable[[T], R], items: list[T], progress: Reporter,
         label: str) -> list[R]:
    from distributed import as_completed

    futures = client.map(fn, items, pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    results: list[Any] = [None] * len(items)
    with progress.bar(len(items), label) as update:
        for future in as_completed(futures):
            results[index[future.key]] = future.result()
            update(1)
    return results


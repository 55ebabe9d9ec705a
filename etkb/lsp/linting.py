"""Work off the server's loop: one worker thread, and each document's latest lint.

A document at the cap takes the linter tens of seconds; done in pygls's loop, the
server would answer nothing meanwhile (not a hover on another document, not
``shutdown``, not ``exit``). :class:`Worker` runs such work on one daemon thread, in
the order it was asked for, and hands each result back to the loop; it never writes
to the client itself, so a client that stops reading cannot hold it, and the process
can end while it is mid-lint (a daemon thread does not keep it alive).

:class:`Lints` keeps, for each open document, only its latest lint:

* a newer version supersedes the lint of an older one: dropped unrun if it was still
  waiting, its result not published if it was running;
* a request on a document answers from that document's latest lint, waiting for it
  if it is still to come (the request's own work then runs on the worker too, after
  it), while the loop goes on answering other documents' messages;
* ``shutdown`` drops every lint no request waits for, answers the requests already
  received, and from then on nothing is published; ``exit`` drops everything at once.
"""

from __future__ import annotations

import asyncio
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

__all__ = ["Job", "Worker", "Lints"]

T = TypeVar("T")


class Job(Generic[T]):
    """One piece of work for the worker; its outcome is :attr:`future` (in the loop)."""

    def __init__(self, work: Callable[[], T], loop: asyncio.AbstractEventLoop) -> None:
        self.work = work
        self.loop = loop
        self.future: asyncio.Future[T] = loop.create_future()
        self.dropped = False
        """Set in the loop; the worker skips a dropped job it has not started."""
        self.future.add_done_callback(self._cancelled)

    def _cancelled(self, future: asyncio.Future[T]) -> None:
        if future.cancelled():
            self.dropped = True

    def drop(self) -> None:
        """Not wanted any more: never run if not started, its outcome ignored."""
        self.dropped = True
        self.future.cancel()

    def settle(self, result: T | None, error: BaseException | None) -> None:
        """Hand the outcome to the loop (from the worker thread)."""
        def done() -> None:
            if self.future.done():
                return  # dropped while it ran
            if error is not None:
                self.future.set_exception(error)
            else:
                self.future.set_result(result)  # type: ignore[arg-type]
        try:
            self.loop.call_soon_threadsafe(done)
        except RuntimeError:  # the loop is closed: the server has ended
            pass


class Worker:
    """One daemon thread running :class:`Job` s in order (see the module)."""

    def __init__(self) -> None:
        self._jobs: deque[Job[Any]] = deque()
        self._ready = threading.Condition()
        self._thread: threading.Thread | None = None
        self._stopped = False

    def submit(self, work: Callable[[], T]) -> Job[T]:
        """Run ``work`` on the worker, after the jobs before it (call from the loop)."""
        job = Job(work, asyncio.get_running_loop())
        with self._ready:
            if self._stopped:
                job.drop()
                return job
            self._jobs.append(job)
            if self._thread is None:
                # A daemon: exit must not wait for a lint the client no longer wants.
                self._thread = threading.Thread(target=self._run, name="etkb-lint",
                                                daemon=True)
                self._thread.start()
            self._ready.notify()
        return job

    def stop(self) -> None:
        """Drop every job waiting and end the thread after the one it runs, if any."""
        with self._ready:
            self._stopped = True
            waiting = list(self._jobs)
            self._jobs.clear()
            self._ready.notify()
        for job in waiting:
            job.drop()

    def _run(self) -> None:
        while True:
            with self._ready:
                while not self._jobs and not self._stopped:
                    self._ready.wait()
                if self._stopped:
                    return
                job = self._jobs.popleft()
            if job.dropped:
                continue
            try:
                result, error = job.work(), None
            except Exception as err:  # noqa: BLE001 - the loop reports it; the worker goes on
                result, error = None, err
            job.settle(result, error)


@dataclass(eq=False)
class Lint:
    """One document's lint, of one text: done in the loop, or a job of the worker."""

    text: str
    version: int | None
    job: Job[Any] | None = None
    result: Any = None
    """The outcome, when linted in the loop (``job`` is None)."""
    waiters: int = field(default=0)
    """Requests waiting for it: a lint a request waits for is never dropped."""


class Lints:
    """Each open document's latest lint (see the module).

    ``publish(uri, version, result)`` sends a lint's diagnostics; ``failed(error)``
    reports a lint that raised. Both are called in the loop only.
    """

    def __init__(self, publish: Callable[[str, int | None, Any], None],
                 failed: Callable[[Exception], None]) -> None:
        self.worker = Worker()
        self._publish = publish
        self._failed = failed
        self._latest: dict[str, Lint] = {}
        self._requests: set[asyncio.Future[Any]] = set()
        self.silent = False
        """After ``shutdown``: nothing is published any more."""

    def now(self, uri: str, version: int | None, text: str, result: Any) -> None:
        """A lint done in the loop: published at once, the older ones superseded."""
        self._supersede(uri)
        self._latest[uri] = Lint(text, version, result=result)
        if not self.silent:
            self._publish(uri, version, result)

    def later(self, uri: str, version: int | None, text: str, work: Callable[[], Any]
              ) -> None:
        """A lint for the worker, published when done if still the latest."""
        self._supersede(uri)
        lint = self._latest[uri] = Lint(text, version, self.worker.submit(work))

        def done(future: asyncio.Future[Any]) -> None:
            if future.cancelled() or self.silent or self._latest.get(uri) is not lint:
                return  # dropped, or superseded while it ran: stale
            error = future.exception()
            if error is not None:
                self._failed(error)  # type: ignore[arg-type]
            else:
                self._publish(uri, lint.version, future.result())
        lint.job.future.add_done_callback(done)  # type: ignore[union-attr]

    def forget(self, uri: str) -> None:
        """The document is closed: nothing of it is linted or published any more."""
        self._supersede(uri)

    def _supersede(self, uri: str) -> None:
        old = self._latest.pop(uri, None)
        if old is not None and old.job is not None and not old.waiters:
            old.job.drop()

    def ready(self, uri: str, text: str) -> tuple[bool, Any]:
        """(True, the result) if the latest lint of ``uri`` is of ``text`` and was done in
        the loop: a request on it is answered at once, in the order of the messages."""
        lint = self._latest.get(uri)
        if lint is not None and lint.text is text and lint.job is None:
            return True, lint.result
        return False, None

    async def answer(self, uri: str, text: str, lint_of: Callable[[], Any],
                     compute: Callable[[Any], T]) -> T:
        """``compute(result)`` on the worker, once the latest lint of ``uri`` (whose text
        is ``text``) is done; ``lint_of()`` lints ``text`` afresh if no lint of it is
        kept (it was done in the loop and superseded since)."""
        task = asyncio.current_task()
        assert task is not None
        self._requests.add(task)
        try:
            lint = self._latest.get(uri)
            if lint is not None and lint.text is text and lint.job is not None:
                lint.waiters += 1
                try:
                    result = await asyncio.shield(lint.job.future)
                finally:
                    lint.waiters -= 1
                return await self.worker.submit(lambda: compute(result)).future
            return await self.worker.submit(lambda: compute(lint_of())).future
        finally:
            self._requests.discard(task)

    def drop_unwaited(self) -> bool:
        """At ``shutdown``: drop every lint no request waits for; are requests waiting?"""
        for lint in self._latest.values():
            if lint.job is not None and not lint.waiters:
                lint.job.drop()
        if not self._requests:
            self.silent = True
        return bool(self._requests)

    async def shutdown(self) -> None:
        """Answer the requests already received (their lints are published), then
        publish nothing more."""
        waiting = [r for r in self._requests if r is not asyncio.current_task()]
        try:
            if waiting:
                await asyncio.wait(waiting)
        except asyncio.CancelledError:
            pass  # the loop is ending (exit came first): pygls's shutdown takes no cancel
        self.silent = True

    def exit(self) -> None:
        """Drop everything, at once: the process is ending."""
        self.silent = True
        self.worker.stop()
        for lint in self._latest.values():
            if lint.job is not None:
                lint.job.drop()

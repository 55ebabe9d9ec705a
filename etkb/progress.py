"""Progress of long library runs, shown by whoever asked for it (the CLI draws bars).

Library functions take a :class:`Reporter` and never print on their own; the
default, :data:`SILENT`, shows nothing. The command line passes one that draws
progress bars and notes on standard error.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from typing import Protocol

__all__ = ["Reporter", "Silent", "SILENT"]


class Reporter(Protocol):
    """Where a long run reports how far it got."""

    def bar(self, total: int, label: str) -> AbstractContextManager[Callable[[int], None]]:
        """A bar of ``total`` units; the context yields ``update(n)`` for ``n`` more done."""
        ...

    def say(self, text: str) -> None:
        """A one-line note on the run (a stage finished, what it found)."""
        ...


class Silent:
    """A reporter that shows nothing."""

    @contextmanager
    def bar(self, total: int, label: str) -> Iterator[Callable[[int], None]]:
        yield _ignore

    def say(self, text: str) -> None:
        pass


def _ignore(n: int) -> None:
    pass


SILENT: Reporter = Silent()
"""The default reporter of every library function."""

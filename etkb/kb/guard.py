"""One promise of every public method of the knowledge base: its errors name the file.

:func:`guarded` wraps a method so that an SQLite error, or a row a hand edit left
inconsistent, becomes a :class:`~etkb.errors.KnowledgeBaseError` naming the
knowledge base's file; the arguments' own errors (``ValueError``, ``TypeError``)
pass unchanged.
"""

from __future__ import annotations

import functools
import json
import sqlite3
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, TypeVar, cast

from ..errors import KnowledgeBaseError, KnowledgeBaseWriteError

__all__ = ["guarded", "sqlite_message", "damaged", "unwritten", "BUSY_TIMEOUT_S"]

BUSY_TIMEOUT_S = 30.0
"""How long a writer waits for another writer's transaction before giving up."""

M = TypeVar("M", bound=Callable[..., Any])


class _HasPath(Protocol):
    path: Path


def unwritten(err: sqlite3.Error) -> bool:
    """Did ``err`` come of a write the disk could not take (full, or an I/O error)?"""
    text = str(err)
    return "full" in text or "disk I/O" in text


def sqlite_message(path: Path, err: sqlite3.Error) -> str:
    """``err`` in words that name ``path`` and say what a user can do."""
    text = str(err)
    if "locked" in text or "busy" in text:
        return (f"{path}: the knowledge base is locked by another process (waited "
                f"{BUSY_TIMEOUT_S:.0f} s); try again when it has finished")
    if "readonly" in text or "read-only" in text:
        return f"{path}: the knowledge base is read-only ({text}); nothing was changed"
    if "full" in text:
        return (f"{path}: could not be written, the disk is full ({text}); nothing was "
                "changed, the knowledge base keeps what it held before")
    if "disk I/O" in text:
        return (f"{path}: could not be written ({text}); nothing was changed, the knowledge "
                "base keeps what it held before")
    if "malformed" in text or "not a database" in text:
        return f"{path}: a damaged SQLite file ({text}); not changed"
    return f"{path}: {text}"


def damaged(path: Path, row: dict[str, Any], what: str) -> KnowledgeBaseError:
    """The error for a stored rule (``row``: its ``id`` and ``line``) that ``what``."""
    line = f" (from line {row.get('line')})" if row.get("line") else ""
    return KnowledgeBaseError(f"{path}: stored rule id {row.get('id')}{line} {what}; "
                              "was the file edited by hand?")


def guarded(method: M) -> M:
    """``method`` of an object with a ``path``, its SQLite errors and hand-edited rows
    raised as a :class:`KnowledgeBaseError` naming the file."""

    @functools.wraps(method)
    def run(self: _HasPath, *args: Any, **kwargs: Any) -> Any:
        try:
            return method(self, *args, **kwargs)
        except sqlite3.Error as err:
            if unwritten(err):
                raise KnowledgeBaseWriteError(sqlite_message(self.path, err), str(err)) from None
            raise KnowledgeBaseError(sqlite_message(self.path, err)) from None
        except (KeyError, IndexError, json.JSONDecodeError, UnicodeDecodeError) as err:
            raise KnowledgeBaseError(f"{self.path}: inconsistent contents ({type(err).__name__}: "
                                     f"{err}); was the file edited by hand?") from None

    return cast(M, run)

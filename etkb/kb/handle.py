"""What the knowledge base's units see of an open knowledge base.

:class:`~etkb.kb.store.KnowledgeBase` is one; the units (:mod:`etkb.kb.schema`,
:mod:`etkb.kb.reads`, :mod:`etkb.kb.importer`, :mod:`etkb.kb.summary`) take it as a
:class:`Handle`, so none of them imports the class that is built from them.
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from ..field import Field
from ..lang.syntax import Rule, RuleFile

if TYPE_CHECKING:
    import sqlite_utils

    from .records import StoredRule

__all__ = ["Handle"]


class Handle(Protocol):
    """An open knowledge-base file."""

    path: Path
    readonly: bool
    field: Field
    db: sqlite_utils.Database
    _parsed: dict[str, Rule]
    """Rules parsed from their texts, by text (each parsed once per open file)."""
    _layout: int
    """The schema version the file's columns are read as."""

    def transaction(self) -> AbstractContextManager[None]: ...

    def snapshot(self) -> AbstractContextManager[None]: ...

    @property
    def schema_version(self) -> int: ...

    def rules(self, *, robot: int | None = None, source_id: int | None = None,
              after: int | None = None) -> list[StoredRule]: ...

    def _lint(self, rf: RuleFile) -> None: ...

    def _from_tree(self, row: dict[str, Any], tree: str) -> Rule: ...

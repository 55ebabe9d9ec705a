"""The knowledge base (the paper's third stage): rules with their provenance, in SQLite.

Section 4, third stage: "a knowledge base is considered to store the desired
eligibility traces obtained so far ... if the existing conditions correspond to one of
the conditions in the knowledge base, the previous eligibility traces will be followed
without new calculations". One SQLite file, written through :mod:`sqlite_utils`.

:class:`KnowledgeBase` is the one object users hold; its work lives in units:

* :mod:`etkb.kb.schema`: the tables, checking a file is a knowledge base, upgrades;
* :mod:`etkb.kb.reads`: sources, rules, look-ups by condition;
* :mod:`etkb.kb.importer`: rule files and learned rules, rows built from the tree;
* :mod:`etkb.kb.summary`: export, diff and statistics;
* :mod:`etkb.kb.keys`, :mod:`etkb.kb.tree`, :mod:`etkb.kb.records`: how conditions and
  trees are stored, and the records handed out;
* :mod:`etkb.kb.guard`: every public method's errors name the file.

Writes are single ``BEGIN IMMEDIATE`` transactions on a WAL-mode file with a busy
timeout, so two processes writing at once both succeed, and a process killed in the
middle of an import leaves the previous contents as they were. See
``docs/knowledge-base.md``.
"""

from __future__ import annotations

import contextlib
import os
import sqlite3
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import sqlite_utils

from ..errors import KnowledgeBaseError, KnowledgeBaseWriteError
from ..field import Field
from ..lang.syntax import Condition, Rule, RuleFile
from . import importer, reads, schema, summary
from .guard import BUSY_TIMEOUT_S, guarded, sqlite_message, unwritten
from .keys import (
    ConditionKey,
    condition_key,
    field_text,
    key_condition,
    parse_field_text,
    same_field,
)
from .records import ImportReport, KBDiff, Source, StoredRule
from .schema import SCHEMA_VERSION

__all__ = [
    "SCHEMA_VERSION", "DEFAULT_KB", "KnowledgeBase", "Source", "StoredRule", "ImportReport",
    "KBDiff", "open_kb", "same_field", "field_text", "parse_field_text", "condition_key",
    "key_condition", "BUSY_TIMEOUT_S",
]

DEFAULT_KB = "etkb.sqlite"
"""The knowledge base the CLI uses without ``--kb``: ``etkb.sqlite`` in the current folder."""


class KnowledgeBase:
    """One knowledge-base file. Open it with :func:`open_kb` or ``KnowledgeBase(path)``.

    ``field`` is recorded when the file is created (default: the paper's 4 x 4) and
    checked against every rule file imported later.
    """

    field: Field
    """The field the rules are written for, as the file records it."""

    def __init__(self, path: str | Path, *, field: Field | None = None,
                 create: bool = True, timeout: float = BUSY_TIMEOUT_S,
                 readonly: bool = False) -> None:
        self.path = _on_disk(path)
        self.readonly = readonly
        """Opened read-only: nothing is created or changed, not even the journal mode."""
        self._parsed: dict[str, Rule] = {}
        existed = self.path.exists()
        if (readonly or not create) and not existed:
            raise KnowledgeBaseError(f"{self.path}: no such knowledge base "
                                     f"(create one with 'etkb kb init')")
        if existed and not self.path.is_file():
            raise KnowledgeBaseError(f"{self.path}: not a regular file, not a knowledge base")
        if not existed and not self.path.absolute().parent.is_dir():
            raise KnowledgeBaseError(f"{self.path}: could not create the knowledge base: the "
                                     f"folder {self.path.parent} does not exist")
        try:
            conn = schema.connect(self.path, timeout, readonly)
            conn.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
            # sqlite-utils plugins are not loaded: finding them scans every installed
            # package's entry points (a fifth of a second, in every process that opens
            # a knowledge base), and none may change how etkb's connection behaves.
            self.db = sqlite_utils.Database(conn, execute_plugins=False)
            if readonly:
                schema.check_schema(self)
                schema.opened(self, field)
            else:
                schema.setup(self, field)
            self._layout = schema.version_of(self)
            """The schema version the file's columns are read as."""
        except BaseException as err:
            if not existed:
                self._forget()
            if isinstance(err, sqlite3.Error):
                kind = KnowledgeBaseWriteError if unwritten(err) else KnowledgeBaseError
                raise kind(self._unopened(err, existed)) from None
            raise
        self._created = not existed
        """This open created the file (an import that cannot be kept removes it again)."""

    def _unopened(self, err: sqlite3.Error, existed: bool) -> str:
        """Why the file could not be opened (or, new, created), in the user's words."""
        text = str(err)
        if not existed:
            return (f"{self.path}: could not create the knowledge base ({text}; is the disk "
                    "full?); no file was left behind")
        if "disk I/O" in text or "full" in text:
            return (f"{self.path}: could not be opened ({text}; SQLite needs room beside the "
                    "file for its -wal and -shm files: is the disk full?); not changed")
        if isinstance(err, sqlite3.DatabaseError) and not isinstance(err, sqlite3.OperationalError):
            return f"{self.path}: not a knowledge base ({err})"
        return sqlite_message(self.path, err)

    def _forget(self) -> None:
        """Close and remove a file this open was creating (and its journal files)."""
        db = getattr(self, "db", None)
        if db is not None:
            db.close()
        for suffix in ("", "-wal", "-shm", "-journal"):
            with contextlib.suppress(OSError):
                os.unlink(f"{self.path}{suffix}")

    # -- the file and its transactions ---------------------------------------------

    @property
    @guarded
    def schema_version(self) -> int:
        return schema.version_of(self)

    def close(self) -> None:
        self.db.close()

    def __enter__(self) -> KnowledgeBase:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextmanager
    def transaction(self) -> Iterator[None]:
        """One write transaction, taken with ``BEGIN IMMEDIATE``.

        IMMEDIATE takes the write lock up front, so two writers queue on the busy
        timeout instead of one failing at its first write with "database is locked".
        """
        conn = self.db.conn
        conn.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            # SQLite may have rolled back already (a full disk, an I/O error).
            if conn.in_transaction:
                conn.execute("ROLLBACK")
            raise
        conn.execute("COMMIT")

    @contextmanager
    def snapshot(self) -> Iterator[None]:
        """A read transaction: every read inside sees one state of the file.

        In WAL mode a reader keeps the snapshot it started with, so a rule can never
        be read beside a source list from before another process added its source.
        Nested uses and reads inside a write transaction share the open transaction.
        """
        conn = self.db.conn
        if conn.in_transaction:
            yield
            return
        conn.execute("BEGIN")
        try:
            yield
        finally:
            conn.execute("COMMIT")

    @guarded
    def version(self) -> tuple[int, int]:
        """Changes whenever the file's contents change, from this process or another."""
        data_version = self.db.execute("PRAGMA data_version").fetchone()[0]
        return (int(data_version), int(self.db.conn.total_changes))

    # -- reading ----------------------------------------------------------------

    @guarded
    def sources(self) -> list[Source]:
        """Every source, oldest first."""
        return reads.sources(self)

    @guarded
    def rules(self, *, robot: int | None = None, source_id: int | None = None,
              after: int | None = None) -> list[StoredRule]:
        """Stored rules in the order they were added, optionally of one robot home or source.

        ``after`` keeps only the rules stored after the rule with that id (what an
        engine kept up to date reads).
        """
        return reads.rules(self, robot=robot, source_id=source_id, after=after)

    @guarded
    def get(self, rule_id: int) -> StoredRule:
        """One stored rule by its KB id."""
        return reads.get(self, rule_id)

    @guarded
    def __len__(self) -> int:
        return reads.count_rules(self)

    def _repr_html_(self) -> str:
        """In a notebook: the summary of ``stats()`` and the field with the rules each
        robot home has."""
        from html import escape

        from ..pictures import field_svg

        s, f = self.stats(), self.field
        picture = field_svg(f.width, f.height, f.goals,
                            labels={h: f"{n} rules" for h, n in s["rules_per_robot"].items()},
                            title="rules per robot home")
        rows = [("rules", f"{s['rules']} ({s['general_rules']} general, {s['specific_rules']} "
                          f"with occupancy conditions)"),
                ("from rule files / learned", f"{s['rules_from_files']} / {s['learned_rules']}"),
                ("coverage", f"{s['covered']} of {s['conditions']} robot/ball conditions have "
                             "a general rule"),
                ("field", str(s["field"]))]
        table = "".join(f"<tr><th style='text-align:left'>{escape(k)}</th><td>{escape(v)}</td>"
                        "</tr>" for k, v in rows)
        return (f"<div><b>{escape(str(self.path))}</b><table>{table}</table>{picture}"
                "<div>the number in a home: rules for the robot on it</div></div>")

    @guarded
    def count_rules(self, *, up_to: int | None = None) -> int:
        """How many rules are stored (with ``up_to``: with an id up to that one)."""
        return reads.count_rules(self, up_to)

    @guarded
    def query(self, robot: int, ball: int, occupied: Iterable[int] | None = None, *,
              contested: bool = False, teammates: Iterable[int] = ()) -> list[StoredRule]:
        """Rules whose condition names this robot and ball, most specific first.

        With ``occupied``, only the rules whose condition holds for that occupancy
        (their occupied homes all occupied, their free homes all free) and for
        ``contested`` (a contested rule holds only when the ball is); the first of the
        list is the one the engine follows. Contested rules come before the others,
        and rules naming teammates before both; with ``occupied``, a rule naming
        teammates holds only when they all stand on ``teammates``.
        """
        return reads.query(self, robot, ball, occupied, contested=contested,
                           teammates=teammates)

    @guarded
    def has_condition(self, condition: Condition) -> bool:
        """True when some stored rule has exactly this condition for one of its balls."""
        return reads.has_condition(self, condition)

    def _from_tree(self, row: dict[str, Any], tree: str) -> Rule:
        """The rule a :class:`StoredRule` was read without (its tree, or its text)."""
        return reads.from_tree(self, row, tree)

    # -- writing ------------------------------------------------------------------

    @guarded
    def import_file(self, source: str | Path | RuleFile, *, lint: bool = True,
                    progress: Callable[[int, Rule], None] | None = None) -> ImportReport:
        """Import a rule file in one transaction: every rule, or (on any error) none.

        The file is parsed and checked against the field (and linted, with ``lint``)
        before anything is written. A rule the KB holds already (the same condition
        and trace for each of its ball homes) is left alone and counted as already
        present; a rule whose condition the KB answers with another trace is a
        conflict and aborts the import. ``progress(i, rule)`` is called inside the
        transaction after each rule is checked; the rules are written together at
        the end of it.
        """
        return importer.import_file(self, source, lint=lint, progress=progress)

    def _removed_if_new(self, err: KnowledgeBaseWriteError) -> KnowledgeBaseWriteError:
        """After a write the disk could not take: a knowledge base this open created and
        that holds no rule is closed and removed (etkb removes only what it created),
        and the error says so; any other is left as it is, and ``err`` returned."""
        if not self._created or self.readonly or self._holds_rules():
            return err
        self._forget()
        return KnowledgeBaseWriteError(
            f"{self.path}: could not be written ({err.reason}; is the disk full?); no rule "
            "was imported, and the new knowledge base was removed: no file was left behind",
            err.reason)

    def _holds_rules(self) -> bool:
        try:
            return self.db.execute("select 1 from rules limit 1").fetchone() is not None
        except sqlite3.Error:
            return True  # unreadable now: kept, not guessed about

    def _lint(self, rf: RuleFile) -> None:
        importer.lint_file(rf)

    @guarded
    def add_rule(self, rule: Rule, *, algorithm: str, params: dict[str, Any] | None = None,
                 seed: int | None = None, episodes: int | None = None,
                 q_values: Sequence[float] | None = None) -> int:
        """Store a learned rule with its learning run; returns its KB id."""
        return importer.add_rule(self, rule, algorithm=algorithm, params=params, seed=seed,
                                 episodes=episodes, q_values=q_values)

    # -- export, diff, statistics -------------------------------------------------

    @guarded
    def rule_file(self) -> RuleFile:
        """Every rule as one rule file: the field header, then rules grouped by source."""
        return summary.rule_file(self)

    @guarded
    def export(self, path: str | Path | None = None, *, style: str = "paper") -> str:
        """The rule file text of :meth:`rule_file`; written to ``path`` if given."""
        return summary.export(self, path, style=style)

    @guarded
    def exploded(self) -> dict[ConditionKey, str]:
        """Every exploded condition and the trace the KB follows for it (first rule wins)."""
        return summary.exploded(self)

    @guarded
    def diff(self, other: KnowledgeBase | RuleFile | str | Path) -> KBDiff:
        """What ``other`` (a knowledge base, its path, a rule file or its path) adds,
        removes and changes relative to this KB."""
        if isinstance(other, KnowledgeBase):
            theirs = other.exploded()
        elif isinstance(other, (str, Path)) and str(other).endswith((".sqlite", ".db",
                                                                      ".sqlite3")):
            with KnowledgeBase(other, readonly=True) as kb:
                theirs = kb.exploded()
        else:
            theirs = summary.rule_file_exploded(other)
        return summary.diff(self.exploded(), theirs)

    @guarded
    def stats(self) -> dict[str, Any]:
        """Rules per robot home, traces summarised, coverage and where rules came from."""
        with self.snapshot():
            return summary.stats(self)


_NOT_PATHS = ("", ":memory:")
"""Names SQLite reads as a database that is not a file on disk."""


def _on_disk(path: str | Path) -> Path:
    """``path`` as the file on disk it names; SQLite's names of in-memory or temporary
    databases raise ``ValueError`` (a knowledge base must keep what it is given).

    Any other name is a path, ``file:y.sqlite`` included: :func:`etkb.kb.schema.connect`
    opens it by its absolute path, so SQLite never reads it as a URI."""
    if not isinstance(path, str | Path):
        raise TypeError(f"path must be a str or a Path, actual value: {path!r}")
    if "\0" in str(path):
        raise ValueError(f"path must name a file on disk, actual value: {str(path)[:200]!r} "
                         "(a NUL character ends a name for SQLite, which would open another "
                         "file)")
    if str(path) in _NOT_PATHS:
        raise ValueError(f"path must name a file on disk, actual value: {str(path)!r} (SQLite "
                         "reads it as a database in memory, which keeps nothing)")
    return Path(path)


def open_kb(path: str | Path = DEFAULT_KB, *, create: bool = False,
            field: Field | None = None, readonly: bool = False) -> KnowledgeBase:
    """Open a knowledge base (``create=True`` makes it if missing; ``readonly=True``
    opens it without ever creating or changing anything)."""
    return KnowledgeBase(path, field=field, create=create, readonly=readonly)

"""The knowledge base (the paper's third stage): rules with their provenance, in SQLite.

Section 4, third stage: "a knowledge base is considered to store the desired
eligibility traces obtained so far ... if the existing conditions correspond to one of
the conditions in the knowledge base, the previous eligibility traces will be followed
without new calculations". One SQLite file, written through :mod:`sqlite_utils`:

``meta``
    ``schema_version`` and the ``field`` the rules are written for.
``sources``
    where rules came from: a rule file (``kind = 'file'``, its path and SHA-256) or
    a learning run (``kind = 'learned'``: algorithm, parameters, seed, episodes).
``rules``
    one row per rule: its condition (robot, ball homes, occupied, free, specificity),
    the trace (paper text and tiers as JSON), the count column, the rule's full text
    (the source of truth, so export gives back the same rule), its syntax tree as
    JSON with the digest of the text it was made from (read back instead of parsing
    the text again, while the digest matches), its source and line, and for learned
    rules the values behind each tier (``q_values``). Indexed on the text, so an
    import's duplicate check is a look-up.
``conditions``
    one row per (rule, ball home), indexed on (robot, ball) and on the whole
    condition: what "query by condition", the engine's look-ups and an import's
    conflict check read.

Writes are single ``BEGIN IMMEDIATE`` transactions on a WAL-mode file with a busy
timeout, so two processes writing at once both succeed, and a process killed in the
middle of an import leaves the previous contents as they were. See
``docs/knowledge-base.md``.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import sqlite3
import urllib.parse
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import sqlite_utils

from ..errors import KnowledgeBaseError, RuleSyntaxError, SchemaVersionError
from ..field import DEFAULT_FIELD, Field
from ..files import atomic_write, display_path
from ..lang.canonical import is_canonical_rule
from ..lang.parser import MAX_LINE_LENGTH, load_rule_file, parse_rule_file, paused_gc
from ..lang.printer import format_condition, format_count, format_rule, format_trace
from ..lang.syntax import (
    Comment,
    Condition,
    FieldHeader,
    Home,
    Joint,
    Rule,
    RuleFile,
    Step,
    Trace,
)
from .tree import count_json, rule_from_json, rule_json, text_digest, trace_json

__all__ = [
    "SCHEMA_VERSION", "DEFAULT_KB", "KnowledgeBase", "Source", "StoredRule", "ImportReport",
    "KBDiff", "open_kb", "same_field", "field_text", "parse_field_text", "condition_key",
    "key_condition", "CONTESTED",
]

SCHEMA_VERSION = 2
"""The schema this etkb writes; files with a higher version are refused, older ones upgraded.

Version 2 added each rule's syntax tree (``parsed``, with the digest of the text it was
made from, ``parsed_from``) and indexes on the rule text and on whole conditions."""

DEFAULT_KB = "etkb.sqlite"
"""The knowledge base the CLI uses without ``--kb``: ``etkb.sqlite`` in the current folder."""

BUSY_TIMEOUT_S = 30.0
"""How long a writer waits for another writer's transaction before giving up."""


def field_text(f: Field) -> str:
    """``4x4 goal 2 3``: how a field is recorded in ``meta``."""
    return f"{f.width}x{f.height} goal {' '.join(map(str, f.goals))}"


def parse_field_text(text: str) -> Field:
    """The inverse of :func:`field_text`."""
    size, _, goals = text.partition(" goal ")
    w, _, h = size.partition("x")
    return Field(int(w), int(h), tuple(int(g) for g in goals.split()) or None)


def same_field(a: Field, b: Field) -> bool:
    """Fields equal as fields: size and goal homes (however the goals were given)."""
    return (a.width, a.height, a.goals) == (b.width, b.height, b.goals)


def _homes(values: Iterable[int]) -> str:
    return " ".join(map(str, sorted(set(values))))


CONTESTED = "contested"
"""The word that opens the ``occupied`` column of a contested condition (``contested 3``)."""


def _occupied_text(condition: Condition) -> str:
    """The ``occupied`` column: the homes, after the word ``contested`` when the ball is.

    A contested condition differs from the uncontested one of the same homes in the
    column every index and look-up already reads, so files written before the word
    existed (which hold none) open and compare unchanged."""
    homes = _homes(condition.occupied)
    if not condition.contested:
        return homes
    return f"{CONTESTED} {homes}" if homes else CONTESTED


def condition_key(condition: Condition, ball: int) -> tuple[int, int, str, str]:
    """``(robot, ball, occupied, free)``: one exploded condition, as the KB indexes it.

    ``occupied`` opens with the word ``contested`` for a contested condition."""
    return (condition.robot, ball, _occupied_text(condition), _homes(condition.free))


def _is_contested(occupied: str) -> bool:
    """The stored ``occupied`` column ``occupied`` is a contested condition's."""
    return occupied.split()[:1] == [CONTESTED]


def key_condition(key: tuple[int, int, str, str]) -> Condition:
    """The one-ball condition of a :func:`condition_key` (``ValueError`` for anything else)."""
    robot, ball, occupied, free = key
    words = occupied.split()
    contested = _is_contested(occupied)
    homes = words[1:] if contested else words
    if not all(w.isdigit() and w.isascii() for w in (*homes, *free.split())):
        raise ValueError(f"not a condition: {key!r}")
    return Condition(robot, (ball,), tuple(map(int, homes)), tuple(map(int, free.split())),
                     contested=contested)


def _step_json(step: Step) -> str:
    return str(step.number) if isinstance(step, Home) else f'"{step.first}<>{step.second}"'


def tiers_json(rule: Rule) -> str:
    """The trace's ranked tiers as JSON: ``[[6, 2], [5]]``; joints as ``"2<>6"``.

    Written directly (what :func:`json.dumps` writes, a test checks)."""
    if rule.trace.is_goal:
        return '["Goal"]'
    return "[" + ", ".join("[" + ", ".join(_step_json(s) for s in tier) + "]"
                           for tier in rule.trace.ranked()) + "]"


@dataclass(frozen=True)
class Source:
    """Where rules came from: a rule file, or a learning run."""

    id: int
    kind: str
    """``file`` or ``learned``"""
    file: str | None = None
    sha256: str | None = None
    algorithm: str | None = None
    params: dict[str, Any] = field(default_factory=dict)
    seed: int | None = None
    episodes: int | None = None
    created_at: str = ""

    def describe(self) -> str:
        if self.kind == "file":
            return f"rule file {self.file}"
        bits = [f"learned by {self.algorithm}"]
        if self.seed is not None:
            bits.append(f"seed {self.seed}")
        if self.episodes is not None:
            bits.append(f"{self.episodes} episodes")
        return ", ".join(bits)


class StoredRule:
    """A rule as stored: the rule itself, its KB id, source, line and tier values.

    Read from a knowledge base, the :class:`~etkb.lang.syntax.Rule` is built from its
    stored tree the first time :attr:`rule` is asked for, so listing many rules
    (:attr:`text`) costs no tree at all. Immutable; equal when id, rule, source, line
    and tier values are.
    """

    __slots__ = ("id", "source", "line", "q_values", "_rule", "_text", "_tree", "_kb")

    id: int
    source: Source
    line: int | None
    q_values: tuple[float, ...] | None
    _rule: Rule | None
    _text: str | None
    _tree: str | None
    _kb: KnowledgeBase | None

    def __init__(self, id: int, rule: Rule | None, source: Source, line: int | None,
                 q_values: tuple[float, ...] | None = None, *, text: str | None = None) -> None:
        if not isinstance(rule, Rule):
            raise ValueError(f"rule must be a Rule, actual value: {rule!r}")
        self._fill(id, source, line, q_values, rule, text, None, None)

    def _fill(self, id: int, source: Source, line: int | None,
              q_values: tuple[float, ...] | None, rule: Rule | None, text: str | None,
              tree: str | None, kb: KnowledgeBase | None) -> None:
        """Set every slot (past the immutability of :meth:`__setattr__`)."""
        put = object.__setattr__
        put(self, "id", id)
        put(self, "source", source)
        put(self, "line", line)
        put(self, "q_values", q_values)
        put(self, "_rule", rule)
        put(self, "_text", text)
        put(self, "_tree", tree)
        put(self, "_kb", kb)

    @classmethod
    def _stored(cls, kb: KnowledgeBase, id: int, source: Source, line: int | None,
                q_values: tuple[float, ...] | None, text: str, tree: str) -> StoredRule:
        """A stored rule whose :attr:`rule` ``kb`` builds from ``tree`` when first asked."""
        self = cls.__new__(cls)
        self._fill(id, source, line, q_values, None, text, tree, kb)
        return self

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"a StoredRule is immutable: cannot set {name!r}")

    @property
    def rule(self) -> Rule:
        """The rule (built from its stored tree on first use)."""
        rule = self._rule
        if rule is None:
            assert self._kb is not None and self._text is not None and self._tree is not None
            rule = self._kb._from_tree({"id": self.id, "line": self.line, "text": self._text},
                                       self._tree)
            object.__setattr__(self, "_rule", rule)
            object.__setattr__(self, "_tree", None)
            object.__setattr__(self, "_kb", None)
        return rule

    @property
    def text(self) -> str:
        """The rule's line in the paper's markup, as ``etkb kb list`` prints it: the
        stored text when etkb wrote it (its tree's digest matches), else the parsed
        rule printed."""
        if self._text is None:
            object.__setattr__(self, "_text", format_rule(self.rule, "paper"))
        assert self._text is not None
        return self._text

    @property
    def condition(self) -> Condition:
        return self.rule.condition

    def _key(self) -> tuple[object, ...]:
        return (self.id, self.rule, self.source, self.line, self.q_values)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, StoredRule):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # Pickled and copied with its rule built: the knowledge base stays behind.
        return _stored_rule, (self.id, self.rule, self.source, self.line, self.q_values,
                              self._text)

    def __repr__(self) -> str:
        return (f"StoredRule(id={self.id!r}, rule={self.rule!r}, source={self.source!r}, "
                f"line={self.line!r}, q_values={self.q_values!r})")


def _stored_rule(id: int, rule: Rule, source: Source, line: int | None,
                 q_values: tuple[float, ...] | None, text: str | None) -> StoredRule:
    return StoredRule(id, rule, source, line, q_values, text=text)


@dataclass(frozen=True)
class ImportReport:
    """What an import did: rules added, rules already present, and the source id."""

    added: int
    unchanged: int
    source_id: int | None
    path: str | None


@dataclass(frozen=True)
class KBDiff:
    """Exploded conditions ``robot ball [occupied] [free]`` present in one side only or changed."""

    added: tuple[tuple[str, str], ...]
    removed: tuple[tuple[str, str], ...]
    changed: tuple[tuple[str, str, str], ...]

    @property
    def empty(self) -> bool:
        return not (self.added or self.removed or self.changed)

    def lines(self) -> list[str]:
        out = [f"+ {c} -> {t}" for c, t in self.added]
        out += [f"- {c} -> {t}" for c, t in self.removed]
        out += [f"~ {c}: {a} => {b}" for c, a, b in self.changed]
        return out


_SCHEMA: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "meta": ({"key": str, "value": str}, {"pk": "key"}),
    "sources": ({"id": int, "kind": str, "file": str, "sha256": str, "algorithm": str,
                 "params": str, "seed": int, "episodes": int, "created_at": str},
                {"pk": "id", "not_null": {"kind"}}),
    "rules": ({"id": int, "row": int, "robot": int, "balls": str, "occupied": str, "free": str,
               "specificity": int, "trace": str, "tiers": str, "count": int, "count_text": str,
               "comment": str, "text": str, "source_id": int, "line": int, "q_values": str,
               "parsed": str, "parsed_from": str},
              {"pk": "id", "not_null": {"robot", "balls", "trace", "text", "source_id"},
               "foreign_keys": [("source_id", "sources", "id")]}),
    "conditions": ({"rule_id": int, "robot": int, "ball": int, "occupied": str, "free": str},
                   {"pk": ("rule_id", "ball"), "foreign_keys": [("rule_id", "rules", "id")]}),
}


class KnowledgeBase:
    """One knowledge-base file. Open it with :func:`open_kb` or ``KnowledgeBase(path)``.

    ``field`` is recorded when the file is created (default: the paper's 4 x 4) and
    checked against every rule file imported later.
    """

    def __init__(self, path: str | Path, *, field: Field | None = None,
                 create: bool = True, timeout: float = BUSY_TIMEOUT_S,
                 readonly: bool = False) -> None:
        self.path = Path(path)
        self.readonly = readonly
        """Opened read-only: nothing is created or changed, not even the journal mode."""
        self._parsed: dict[str, Rule] = {}
        if (readonly or not create) and not self.path.exists():
            raise KnowledgeBaseError(f"{self.path}: no such knowledge base "
                                     f"(create one with 'etkb kb init')")
        if self.path.exists() and not self.path.is_file():
            raise KnowledgeBaseError(f"{self.path}: not a regular file, not a knowledge base")
        try:
            conn = _connect(self.path, timeout, readonly)
            conn.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
            # sqlite-utils plugins are not loaded: finding them scans every installed
            # package's entry points (a fifth of a second, in every process that opens
            # a knowledge base), and none may change how etkb's connection behaves.
            self.db = sqlite_utils.Database(conn, execute_plugins=False)
            if readonly:
                self._check_schema()
                self._opened(field)
            else:
                self._setup(field)
        except sqlite3.DatabaseError as err:
            raise KnowledgeBaseError(f"{self.path}: not a knowledge base ({err})") from None
        except sqlite3.Error as err:
            raise KnowledgeBaseError(_sqlite_message(self.path, err)) from None

    # -- opening and the schema -------------------------------------------------

    def _check_schema(self) -> None:
        """Refuse, changing nothing, an SQLite file that is not a whole etkb knowledge base."""
        tables = set(self.db.table_names())
        if not tables:
            raise KnowledgeBaseError(f"{self.path}: an empty file, not a knowledge base "
                                     f"(create one with 'etkb kb init'); not changed")
        if "meta" in tables:
            self._check_version()
        missing = sorted(set(_SCHEMA) - tables)
        if "meta" not in tables or "schema_version" not in self._meta():
            raise KnowledgeBaseError(
                f"{self.path}: an SQLite file that is not an etkb knowledge base (tables: "
                f"{', '.join(sorted(tables))}); not changed")
        if missing:
            raise KnowledgeBaseError(f"{self.path}: a damaged knowledge base, table"
                                     f"{'s' * (len(missing) > 1)} {', '.join(missing)} missing;"
                                     " not changed")

    def _check_rows(self) -> None:
        """Refuse rows a hand edit left inconsistent, naming the first rule it broke."""
        checks = (
            ("select id, line, source_id from rules where source_id not in "
             "(select id from sources) limit 1", "names source {2!r}, which the sources table "
                                                 "does not hold"),
            ("select rule_id, null, robot, ball from conditions where typeof(robot) != 'integer'"
             " or typeof(ball) != 'integer' or typeof(occupied) not in ('text', 'null') or "
             "typeof(free) not in ('text', 'null') limit 1",
             "has a condition row whose robot or ball is not a home number ({2!r}, {3!r})"),
            ("select rule_id, null from conditions where rule_id not in (select id from rules) "
             "limit 1", "is named by a condition row, but the rules table does not hold it"),
            ("select id, line, robot from rules where typeof(robot) != 'integer' or "
             "typeof(text) != 'text' limit 1", "has a robot or a text of the wrong type"),
        )
        for sql, what in checks:
            row = self.db.execute(sql).fetchone()
            if row is not None:
                raise self._damaged({"id": row[0], "line": row[1]}, what.format(*row))

    def _setup(self, requested: Field | None) -> None:
        tables = set(self.db.table_names())
        if tables:
            # Only a new, empty file gets a schema: anything else is opened as it is.
            self._check_schema()
            self._opened(requested)
            return
        if self.db.journal_mode != "wal":
            self.db.enable_wal()
        with self.transaction():
            tables = set(self.db.table_names())
            for name, (columns, options) in _SCHEMA.items():
                if name not in tables:
                    self.db.table(name).create(columns, **options)
            if "conditions" not in tables:
                self.db.table("conditions").create_index(["robot", "ball"], if_not_exists=True)
                self.db.table("rules").create_index(["robot"], if_not_exists=True)
                _create_indexes(self.db.conn)
            meta = self._meta()
            if "schema_version" not in meta:
                f = requested or DEFAULT_FIELD
                self.db.table("meta").insert_all([
                    {"key": "schema_version", "value": str(SCHEMA_VERSION)},
                    {"key": "field", "value": field_text(f)},
                    {"key": "created_at", "value": _now()},
                ])
        self._opened(requested)

    def _opened(self, requested: Field | None) -> None:
        self._check_version()
        text = self._meta().get("field")
        try:
            if not isinstance(text, str):
                raise ValueError("no field recorded")
            self.field = parse_field_text(text)
        except ValueError as err:
            raise KnowledgeBaseError(f"{self.path}: the meta table's field {text!r} is not a "
                                     f"field ({err}); was the file edited by hand?") from None
        self._check_rows()
        if int(self._meta()["schema_version"]) < SCHEMA_VERSION and not self.readonly:
            # A read-only open reads the older schema as it is (the texts are parsed).
            self._upgrade()
        if requested is not None and not same_field(requested, self.field):
            raise KnowledgeBaseError(f"{self.path}: written for the field {field_text(self.field)},"
                                     f" not {field_text(requested)}")

    def _meta(self) -> dict[str, str]:
        return {str(r["key"]): r["value"] for r in self.db.table("meta").rows}

    def _check_version(self) -> None:
        raw = self._meta().get("schema_version")
        if raw is None:
            return
        try:
            version = int(raw)
        except ValueError:
            raise KnowledgeBaseError(f"{self.path}: unreadable schema version {raw!r}") from None
        if version > SCHEMA_VERSION:
            raise SchemaVersionError(
                f"{self.path}: written by a newer etkb (knowledge-base schema version {version}; "
                f"this etkb reads versions up to {SCHEMA_VERSION}). Upgrade etkb to open it; "
                f"the file was not changed.")

    def _upgrade(self) -> None:
        """Bring a file of an older schema to :data:`SCHEMA_VERSION`, in one transaction.

        Version 1 to 2: the ``parsed`` and ``parsed_from`` columns, filled by parsing
        every stored text once, and the indexes on the text and the whole condition.
        """
        with self.transaction():
            version = int(self._meta()["schema_version"])
            if version >= SCHEMA_VERSION:
                return  # another process upgraded the file while this one waited
            conn = self.db.conn
            columns = {r[1] for r in conn.execute("PRAGMA table_info(rules)")}
            for name in ("parsed", "parsed_from"):
                if name not in columns:
                    conn.execute(f"ALTER TABLE rules ADD COLUMN {name} TEXT")
            _create_indexes(conn)
            rows = conn.execute("select id, text from rules").fetchall()
            texts = list(dict.fromkeys(t for _, t in rows))
            if texts:
                parsed = self._parse_stored([{"id": i, "text": t} for i, t in rows], texts)
                conn.executemany("update rules set parsed = ?, parsed_from = ? where id = ?",
                                 [(rule_json(parsed[t]), text_digest(t), i) for i, t in rows])
            conn.execute("update meta set value = ? where key = 'schema_version'",
                         [str(SCHEMA_VERSION)])

    @property
    def schema_version(self) -> int:
        return int(self._meta()["schema_version"])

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

    # -- reading ----------------------------------------------------------------

    def _source(self, row: dict[str, Any]) -> Source:
        return Source(
            id=row["id"], kind=row["kind"], file=row["file"], sha256=row["sha256"],
            algorithm=row["algorithm"], params=json.loads(row["params"] or "{}"),
            seed=row["seed"], episodes=row["episodes"], created_at=row["created_at"] or "",
        )

    def sources(self) -> list[Source]:
        """Every source, oldest first."""
        return [self._source(r) for r in self.db.table("sources").rows_where(order_by="id")]

    def _stored(self, rows: list[dict[str, Any]]) -> list[StoredRule]:
        if not rows:
            return []
        sources = {s.id: s for s in self.sources()}
        for r in rows:
            if r["source_id"] not in sources:
                raise self._damaged(r, f"names source {r['source_id']!r}, which the sources "
                                       "table does not hold")
        # The text is the source of truth. Its stored tree is used while the digest of
        # the text it was made from still matches (the rule is then built from the tree
        # when first asked for); any other text (edited by hand, or with no tree) is
        # parsed now, the lot in a single parse, which is much faster than one per
        # rule. Each text is parsed once per open KB.
        out: list[StoredRule | None] = []
        new: list[str] = []
        for r in rows:
            text = r["text"]
            rule = self._parsed.get(text)
            tree = r.get("parsed")
            if rule is None and tree is not None and isinstance(text, str) \
                    and r.get("parsed_from") == text_digest(text):
                out.append(StoredRule._stored(self, r["id"], sources[r["source_id"]], r["line"],
                                              self._q_values(r), text, tree))
                continue
            if rule is None:
                new.append(text)
            out.append(None)
        if new:
            self._parsed.update(self._parse_stored(rows, list(dict.fromkeys(new))))
        return [s if s is not None else
                StoredRule(r["id"], self._parsed[r["text"]], sources[r["source_id"]], r["line"],
                           self._q_values(r))
                for s, r in zip(out, rows, strict=True)]

    def _from_tree(self, row: dict[str, Any], tree: str) -> Rule:
        """The rule of a stored row from its tree; a damaged tree: the text, parsed."""
        text = row["text"]
        rule = self._parsed.get(text)
        if rule is not None:
            return rule
        try:
            rule = rule_from_json(tree)
        except ValueError:
            rule = self._parse_stored([row], [text])[text]
        self._parsed[text] = rule
        return rule

    def _damaged(self, row: dict[str, Any], what: str) -> KnowledgeBaseError:
        line = f" (from line {row.get('line')})" if row.get("line") else ""
        return KnowledgeBaseError(f"{self.path}: stored rule id {row.get('id')}{line} {what}; "
                                  "was the file edited by hand?")

    def _parse_stored(self, rows: list[dict[str, Any]], texts: list[str]) -> dict[str, Rule]:
        """Stored rule texts parsed and checked like a rule file's lines: each must be
        one rule, within the line limit, on the knowledge base's field."""
        row_of = {r["text"]: r for r in rows}
        for t in texts:
            if not isinstance(t, str) or "\n" in t or "\r" in t or len(t) > MAX_LINE_LENGTH:
                raise self._damaged(row_of[t], "has a text that is not one rule line")
        try:
            parsed = parse_rule_file("\n".join(texts)).rules
        except RuleSyntaxError:
            parsed = ()
        if len(parsed) != len(texts):
            for t in texts:  # find the culprit
                try:
                    if len(parse_rule_file(t).rules) != 1:
                        raise self._damaged(row_of[t], f"has a text that is not a rule: {t!r}")
                except RuleSyntaxError as err:
                    raise self._damaged(row_of[t], f"does not parse: {err.message} at column "
                                                   f"{err.column} of {t[:80]!r}") from None
        out = dict(zip(texts, parsed, strict=True))
        for t, rule in out.items():
            bad = _off_field(rule, self.field)
            if bad:
                raise self._damaged(row_of[t], f"names homes {bad} that are not on the "
                                               f"{self.field.width}x{self.field.height} field")
        return out

    def _q_values(self, row: dict[str, Any]) -> tuple[float, ...] | None:
        if row["q_values"] is None:
            return None
        try:
            values = json.loads(row["q_values"])
            return tuple(float(v) for v in values)
        except (TypeError, ValueError):
            raise self._damaged(row, f"has q_values that are not a list of numbers: "
                                     f"{str(row['q_values'])[:80]!r}") from None

    def rules(self, *, robot: int | None = None, source_id: int | None = None,
              after: int | None = None) -> list[StoredRule]:
        """Stored rules in the order they were added, optionally of one robot home or source.

        ``after`` keeps only the rules stored after the rule with that id (what an
        engine kept up to date reads).
        """
        where, args = [], []
        if after is not None:
            where.append("id > ?")
            args.append(int(after))
        if robot is not None:
            where.append("robot = ?")
            args.append(self.field.check(robot, "robot"))
        if source_id is not None:
            where.append("source_id = ?")
            args.append(source_id)
        with self.snapshot():
            rows = list(self.db.table("rules").rows_where(" and ".join(where) or None, args,
                                                          order_by="id",
                                                          select=self._read_columns()))
            return self._stored(rows)

    def _read_columns(self) -> str:
        """The columns a stored rule is read from (an older schema has no tree)."""
        have = {r[1] for r in self.db.execute("PRAGMA table_info(rules)")}
        return ", ".join(c for c in ("id", "text", "source_id", "line", "q_values", "parsed",
                                     "parsed_from") if c in have or c in ("id", "text"))

    def get(self, rule_id: int) -> StoredRule:
        """One stored rule by its KB id."""
        with self.snapshot():
            rows = list(self.db.table("rules").rows_where("id = ?", [rule_id],
                                                          select=self._read_columns()))
            if not rows:
                raise KnowledgeBaseError(f"{self.path}: no rule with id {rule_id}")
            return self._stored(rows)[0]

    def __len__(self) -> int:
        return self.db.table("rules").count

    def count_rules(self, *, up_to: int | None = None) -> int:
        """How many rules are stored (with ``up_to``: with an id up to that one)."""
        if up_to is None:
            return len(self)
        row = self.db.execute("select count(*) from rules where id <= ?", [int(up_to)]).fetchone()
        return int(row[0])

    def query(self, robot: int, ball: int, occupied: Iterable[int] | None = None, *,
              contested: bool = False) -> list[StoredRule]:
        """Rules whose condition names this robot and ball, most specific first.

        With ``occupied``, only the rules whose condition holds for that occupancy
        (their occupied homes all occupied, their free homes all free) and for
        ``contested`` (a contested rule holds only when the ball is); the first of the
        list is the one the engine follows. Contested rules come before the others.
        """
        robot = self.field.check(robot, "robot")
        ball = self.field.check(ball, "ball")
        with self.snapshot():
            ids = [r["rule_id"] for r in self.db.query(
                "select rule_id from conditions where robot = ? and ball = ? order by rule_id",
                [robot, ball])]
            if not ids:
                return []
            rows = list(self.db.table("rules").rows_where(
                f"id in ({','.join('?' * len(ids))})", ids, order_by="id",
                select=self._read_columns()))
            found = self._stored(rows)
        if occupied is not None:
            if isinstance(occupied, str | bytes) or not hasattr(occupied, "__iter__"):
                raise TypeError(f"occupied must be an iterable of home numbers, actual value: "
                                f"{occupied!r}")
            occ = {self.field.check(h, "occupied") for h in occupied}
            found = [s for s in found if set(s.condition.occupied) <= occ
                     and not set(s.condition.free) & occ
                     and (contested or not s.condition.contested)]
        # Stable: equal precedence keeps KB order.
        found.sort(key=lambda s: tuple(-p for p in s.condition.precedence))
        return found

    def version(self) -> tuple[int, int]:
        """Changes whenever the file's contents change, from this process or another."""
        data_version = self.db.execute("PRAGMA data_version").fetchone()[0]
        return (int(data_version), int(self.db.conn.total_changes))

    # -- writing ------------------------------------------------------------------

    def _check_rules(self, rules: Sequence[Rule], path: str | None,
                     source_lines: Sequence[str] | None = None) -> list[str]:
        """Refuse rules that name homes off the field, before anything is written.

        Returns each rule's canonical text (what is stored). ``source_lines`` are the
        lines of the text the rules were just parsed from: a rule whose line is
        canonical already (:func:`etkb.lang.canonical.is_canonical_rule`) is stored
        as that line, which is what printing it would give."""
        problems = []
        texts = []
        f = self.field
        traces: dict[str, list[int]] | None = None if source_lines is None else {}
        for r in rules:
            line = r.span.line if r.span else "?"
            text = None
            if source_lines is not None and r.span is not None:
                text = source_lines[r.span.line - 1]
                if not is_canonical_rule(text):
                    text = None
            if text is None:
                text = format_rule(r, "paper")
            texts.append(text)
            # Parsed rules hold plain ints: their trace's homes follow from its text.
            bad = _off_field(r, f, traces, text)
            if bad:
                column = r.condition.span.column if r.condition.span else 1
                problems.append(f"{path or '<rules>'}:{line}:{column}: E101 homes "
                                f"{', '.join(map(str, bad))} are not on the "
                                f"{f.width}x{f.height} field")
            elif len(text) > MAX_LINE_LENGTH:
                # Stored as its canonical line, the rule could never be read back.
                problems.append(f"{path or '<rules>'}:{line}: the rule's canonical text is "
                                f"longer than {MAX_LINE_LENGTH} characters")
        if problems:
            raise KnowledgeBaseError("nothing imported:\n" + "\n".join(problems))
        return texts

    def _read_rules(self, path: str | Path) -> tuple[RuleFile, list[str], str]:
        """Parse a rule file: the rules, the lines they were parsed from and the SHA-256
        of the bytes read. What does not parse raises :class:`RuleSyntaxError` in the
        linter's words, with its code (E001, E002), as ``etkb lint`` prints it."""
        from ..lang import lint

        data = lint.read_rule_bytes(path)
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            found, text = lint.lint_bytes(data, str(path)), ""
        else:
            rf, found = lint.parse_leniently(text, str(path))
            if not found:
                return rf, text.split("\n"), hashlib.sha256(data).hexdigest()
        first = found[0]
        more = (f" (and {len(found) - 1} more; `etkb lint {path}` lists every one)"
                if len(found) > 1 else "")
        lines = text.split("\n")
        raise RuleSyntaxError(f"{first.message}{more}", path=str(path), code=first.code,
                              line=first.line, column=first.column,
                              source_line=lines[first.line - 1] if first.line <= len(lines)
                              else "")

    def _lint(self, rf: RuleFile) -> None:
        from ..lang import lint

        errors = _lint_errors(lint, rf)
        if errors:
            raise KnowledgeBaseError("nothing imported, the linter reports errors:\n"
                                     + "\n".join(errors))

    def import_file(self, source: str | Path | RuleFile, *, lint: bool = True,
                    progress: Callable[[int, Rule], None] | None = None) -> ImportReport:
        """Import a rule file in one transaction: every rule, or (on any error) none.

        The file is parsed and checked against the field (and linted, with ``lint``)
        before anything is written. Rules already in the KB with the same text are
        left alone; a rule whose condition the KB already answers with another trace
        is a conflict and aborts the import. ``progress(i, rule)`` is called inside
        the transaction after each rule is checked; the rules are written together
        at the end of it.
        """
        # The cyclic garbage collector waits: the trees of a large file are millions of
        # objects, freed (by their counts) when the import returns.
        with paused_gc():
            return self._import(source, lint, progress)

    def _import(self, source: str | Path | RuleFile, lint: bool,
                progress: Callable[[int, Rule], None] | None) -> ImportReport:
        source_lines = digest = None
        if isinstance(source, RuleFile):
            rf = source
            if rf.path is not None and Path(rf.path).exists():
                digest = hashlib.sha256(Path(rf.path).read_bytes()).hexdigest()
        else:
            rf, source_lines, digest = self._read_rules(source)
        rules = rf.rules  # a new tuple each time it is asked for
        header = rf.header
        if header is not None:
            theirs = Field(header.width, header.height, header.goals or None)
            if not same_field(theirs, self.field):
                raise KnowledgeBaseError(
                    f"nothing imported: {rf.path or 'the rule file'} is written for the field "
                    f"{field_text(theirs)}, the knowledge base for {field_text(self.field)}")
        texts = self._check_rules(rules, rf.path, source_lines)
        if lint:
            self._lint(rf)
        src = {"kind": "file", "file": display_path(rf.path) if rf.path else None,
               "sha256": digest}
        lines = [r.span.line if r.span else None for r in rules]
        return self._write(rules, texts, src, lines, [None] * len(rules), progress,
                           rf.path, parsed=source_lines is not None)

    def add_rule(self, rule: Rule, *, algorithm: str, params: dict[str, Any] | None = None,
                 seed: int | None = None, episodes: int | None = None,
                 q_values: Sequence[float] | None = None) -> int:
        """Store a learned rule with its learning run; returns its KB id."""
        texts = self._check_rules([rule], None)
        src = {"kind": "learned", "algorithm": algorithm,
               "params": json.dumps(params or {}, sort_keys=True, default=str),
               "seed": seed, "episodes": episodes}
        q = None if q_values is None else [float(v) for v in q_values]
        report = self._write([rule], texts, src, [None], [q], None, None)
        if report.added != 1:
            raise KnowledgeBaseError(f"{self.path}: the rule is already stored: "
                                     f"{format_rule(rule, 'plain')}")
        rid = self.db.execute("select max(id) from rules where source_id = ?",
                              [report.source_id]).fetchone()[0]
        return int(rid)

    def _write(self, rules: Sequence[Rule], texts: Sequence[str], src: dict[str, Any],
               lines: Sequence[int | None], q_values: Sequence[list[float] | None],
               progress: Callable[[int, Rule], None] | None, path: str | None, *,
               parsed: bool = False) -> ImportReport:
        """Store ``rules`` (with their canonical ``texts``) in one transaction.

        ``parsed``: the rules were parsed from their texts just now, so a rule's count
        column and the JSON of its count follow from its text (a count tree built by
        hand may print like another)."""
        added = unchanged = 0
        # The JSON of a trace follows from its printed text (both print each number
        # with str): worked out once per distinct trace of the import.
        traces: dict[str, tuple[str, str]] = {}
        counts: dict[str, str] = {}
        conn = self.db.conn
        rule_rows: list[tuple[Any, ...]] = []
        condition_rows: list[tuple[Any, ...]] = []
        with self.transaction():
            last = self.db.table("sources").insert({**src, "created_at": _now()}).last_pk
            source_id = int(last)  # type: ignore[arg-type]
            # The write lock is held: ids after the largest one are this import's.
            next_id = int(conn.execute("select coalesce(max(id), 0) from rules").fetchone()[0])
            # Rules already stored (same text) are left alone: one indexed look-up of
            # every text of the import, not one query per rule.
            stored = _stored_texts(conn, texts) if next_id else set()
            keys_of: list[list[tuple[int, int, str, str]]] = []
            for i, (rule, text, line, q) in enumerate(zip(rules, texts, lines, q_values,
                                                          strict=True)):
                if text in stored:
                    unchanged += 1
                    continue
                c = rule.condition
                occupied = _occupied_text(c) if c.occupied or c.contested else ""
                free = _homes(c.free) if c.free else ""
                balls = c.balls
                keys = [(c.robot, balls[0], occupied, free)] if len(balls) == 1 else \
                    list(dict.fromkeys((c.robot, b, occupied, free) for b in balls))
                keys_of.append(keys)
                next_id += 1
                # "<head> robot ... -> <trace>[ count <count>][  #<comment>]"
                trace_text, _, rest = text.split(" -> ", 1)[1].partition(" ")
                known = traces.get(trace_text)
                if known is None:
                    known = traces[trace_text] = (tiers_json(rule), trace_json(rule.trace))
                count = rule.count
                count_text = count_tree = None
                if count is not None:
                    if parsed:
                        count_text = rest[6:].split(" ", 1)[0]
                        count_tree = counts.get(count_text)
                        if count_tree is None:
                            count_tree = counts[count_text] = count_json(count)
                    else:
                        count_text = format_count(count)
                rule_rows.append((
                    next_id, rule.id, c.robot, "-".join(map(str, balls)), occupied, free,
                    c.specificity, trace_text, known[0],
                    None if count is None else count.total, count_text,
                    rule.comment, text, source_id, line, None if q is None else json.dumps(q),
                    rule_json(rule, trace=known[1], count=count_tree), text_digest(text)))
                condition_rows.extend((next_id, *k) for k in keys)
                added += 1
                if progress is not None:
                    progress(i, rule)
            # Rules of this same file may disagree (the paper's rows 206 and 208 both
            # answer robot 16 ball 5): that is the linter's to report, and the engine
            # follows the first. A clash with rules already stored is refused: the
            # first clashing rule of the import, on its first clashing condition.
            clash = _first_clash(conn, rule_rows, keys_of) if next_id > len(rule_rows) \
                else None
            if clash is not None:
                k, t, line = clash
                where = f"{path}:{line}: " if path else ""
                raise KnowledgeBaseError(
                    f"nothing imported: {where}{format_condition(key_condition(k))}"
                    f" is already answered by another trace: {t}")
            # Written together at the end: one statement each for the whole import.
            conn.executemany(
                "insert into rules (id, row, robot, balls, occupied, free, specificity, trace, "
                "tiers, count, count_text, comment, text, source_id, line, q_values, parsed, "
                "parsed_from) values (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                rule_rows)
            conn.executemany("insert into conditions (rule_id, robot, ball, occupied, free) "
                             "values (?, ?, ?, ?, ?)", condition_rows)
            if not added:
                self.db.table("sources").delete(source_id)
        return ImportReport(added, unchanged, source_id if added else None, path)

    def has_condition(self, condition: Condition) -> bool:
        """True when some stored rule has exactly this condition for one of its balls."""
        for b in condition.balls:
            k = condition_key(condition, b)
            if self.db.execute("select 1 from conditions where robot = ? and ball = ? and "
                               "occupied = ? and free = ? limit 1", list(k)).fetchone():
                return True
        return False

    # -- export, diff, statistics -------------------------------------------------

    def rule_file(self) -> RuleFile:
        """Every rule as one rule file: the field header, then rules grouped by source."""
        f = self.field
        entries: list[Any] = [FieldHeader(f.width, f.height, f.goals)]
        last = None
        for s in self.rules():
            if s.source.id != last:
                entries.append(Comment(f" source {s.source.id}: {s.source.describe()}"))
                last = s.source.id
            entries.append(s.rule)
        return RuleFile(tuple(entries), str(self.path))

    def export(self, path: str | Path | None = None, *, style: str = "paper") -> str:
        """The rule file text of :meth:`rule_file`; written to ``path`` if given."""
        from ..lang.printer import format_rule_file

        text = format_rule_file(self.rule_file(), style)  # type: ignore[arg-type]
        if path is not None:
            atomic_write(path, text)
        return text

    def exploded(self) -> dict[tuple[int, int, str, str], str]:
        """Every exploded condition and the trace the KB follows for it (first rule wins)."""
        out: dict[tuple[int, int, str, str], str] = {}
        for row in self.db.query(
                "select c.rule_id, c.robot, c.ball, c.occupied, c.free, r.trace from "
                "conditions c join rules r on r.id = c.rule_id order by r.id"):
            key = (row["robot"], row["ball"], row["occupied"], row["free"])
            if not (self.field.contains(key[0]) and self.field.contains(key[1])
                    and all(isinstance(k, str) for k in key[2:]) and _is_key(key)
                    and isinstance(row["trace"], str)):
                raise self._damaged({"id": row["rule_id"]},
                                    f"has a condition row that is not a condition: {key!r}")
            out.setdefault(key, row["trace"])
        return out

    def diff(self, other: KnowledgeBase | RuleFile | str | Path) -> KBDiff:
        """What ``other`` adds, removes and changes relative to this KB."""
        mine = self.exploded()
        theirs = _exploded(other)
        def show(k: tuple[int, int, str, str]) -> str:
            return format_condition(key_condition(k))
        added = tuple((show(k), theirs[k]) for k in sorted(theirs) if k not in mine)
        removed = tuple((show(k), mine[k]) for k in sorted(mine) if k not in theirs)
        changed = tuple((show(k), mine[k], theirs[k]) for k in sorted(mine)
                        if k in theirs and mine[k] != theirs[k])
        return KBDiff(added, removed, changed)

    def stats(self) -> dict[str, Any]:
        """Rules per robot home, traces summarised, coverage and where rules came from."""
        with self.snapshot():
            return self._stats()

    def _stats(self) -> dict[str, Any]:
        f = self.field
        rows = list(self.db.query("select robot, balls, occupied, specificity, trace, tiers, "
                                  "count, source_id from rules"))
        for r in rows:
            r["contested"] = _is_contested(str(r["occupied"] or ""))
        pairs = {(r["robot"], r["ball"]) for r in self.db.query(
            "select distinct robot, ball from conditions where occupied = '' and free = ''")}
        any_pairs = {(r["robot"], r["ball"]) for r in self.db.query(
            "select distinct robot, ball from conditions")}
        all_pairs = [(r, b) for r in f.homes for b in f.homes if r != b]
        kinds: Counter[str] = Counter()
        for r in rows:
            tiers = json.loads(r["tiers"])
            if tiers == ["Goal"]:
                kinds["goal"] += 1
            elif tiers and isinstance(tiers[0][0], str):
                kinds["joint first"] += 1
            else:
                kinds["ties" if any(len(t) > 1 for t in tiers) else "strict ranking"] += 1
        sources = Counter(s["kind"] for s in self.db.query(
            "select s.kind from rules r join sources s on s.id = r.source_id"))
        return {
            "path": str(self.path),
            "schema_version": self.schema_version,
            "field": field_text(f),
            "rules": len(rows),
            "general_rules": sum(1 for r in rows if not r["specificity"] and not r["contested"]),
            "specific_rules": sum(1 for r in rows if r["specificity"] or r["contested"]),
            "contested_rules": sum(1 for r in rows if r["contested"]),
            "rules_from_files": sources.get("file", 0),
            "learned_rules": sources.get("learned", 0),
            "traces_summarised": sum(r["count"] or 0 for r in rows),
            "rules_per_robot": {h: sum(1 for r in rows if r["robot"] == h) for h in f.homes},
            "trace_kinds": dict(sorted(kinds.items())),
            "conditions": len(all_pairs),
            "covered": len(pairs),
            "covered_any_occupancy": len(any_pairs),
            "uncovered": [f"robot {r} ball {b}" for r, b in all_pairs if (r, b) not in pairs],
        }


def _is_key(key: tuple[int, int, str, str]) -> bool:
    try:
        key_condition(key)
    except ValueError:
        return False
    return True


def _trace_of(text: str) -> str:
    """The trace of a canonical rule line, as :func:`format_trace` prints it: the word
    after the first ``->`` (a printed condition has no arrow, a trace no space)."""
    return text.split(" -> ", 1)[1].split(" ", 1)[0]


_CHUNK = 500
"""Parameters per ``in (...)`` look-up: under SQLite's limit on bound parameters."""


def _stored_texts(conn: sqlite3.Connection, texts: Sequence[str]) -> set[str]:
    """Those of ``texts`` that some stored rule has (the index on the text answers)."""
    found: set[str] = set()
    unique = list(dict.fromkeys(texts))
    for i in range(0, len(unique), _CHUNK):
        chunk = unique[i:i + _CHUNK]
        found.update(t for (t,) in conn.execute(
            f"select text from rules where text in ({','.join('?' * len(chunk))})", chunk))
    return found


def _first_clash(conn: sqlite3.Connection, rule_rows: Sequence[tuple[Any, ...]],
                 keys_of: Sequence[Sequence[tuple[int, int, str, str]]]
                 ) -> tuple[tuple[int, int, str, str], str, int | None] | None:
    """The first of the new rules (``rule_rows``, not written yet) whose condition, for
    one of its ball homes (``keys_of``), a stored rule answers with another trace:
    that condition, the stored rule's text and the new rule's line.

    One query over a temporary table of every (condition, trace) of the import, each
    row an indexed look-up of the whole condition."""
    conn.execute("create temp table if not exists import_keys (pos integer primary key, "
                 "robot integer, ball integer, occupied text, free text, trace text, "
                 "line integer)")
    conn.execute("delete from temp.import_keys")
    rows: list[tuple[Any, ...]] = []
    for row, keys in zip(rule_rows, keys_of, strict=True):
        for k in keys:
            rows.append((len(rows), *k, row[7], row[14]))
    conn.executemany("insert into temp.import_keys values (?, ?, ?, ?, ?, ?, ?)", rows)
    found = conn.execute(
        "select k.robot, k.ball, k.occupied, k.free, k.line, (select r.text from conditions c "
        "join rules r on r.id = c.rule_id where c.robot = k.robot and c.ball = k.ball and "
        "c.occupied = k.occupied and c.free = k.free and r.trace != k.trace order by r.id "
        "limit 1) as other from temp.import_keys k where other is not null order by k.pos "
        "limit 1").fetchone()
    conn.execute("delete from temp.import_keys")
    if found is None:
        return None
    return (found[0], found[1], found[2], found[3]), found[5], found[4]


def _create_indexes(conn: sqlite3.Connection) -> None:
    """The indexes of schema version 2: an import's duplicate and conflict checks."""
    conn.execute("create index if not exists idx_rules_text on rules (text)")
    conn.execute("create index if not exists idx_conditions_whole on conditions "
                 "(robot, ball, occupied, free)")


def _exploded(source: KnowledgeBase | RuleFile | str | Path
              ) -> dict[tuple[int, int, str, str], str]:
    if isinstance(source, KnowledgeBase):
        return source.exploded()
    if isinstance(source, (str, Path)) and str(source).endswith((".sqlite", ".db", ".sqlite3")):
        with KnowledgeBase(source, readonly=True) as kb:
            return kb.exploded()
    rf = source if isinstance(source, RuleFile) else load_rule_file(source)
    out: dict[tuple[int, int, str, str], str] = {}
    for r in rf.rules:
        for b in r.condition.balls:
            out.setdefault(condition_key(r.condition, b), format_trace(r.trace, "paper"))
    return out


def _off_field(rule: Rule, f: Field, traces: dict[str, list[int]] | None = None,
               text: str | None = None) -> list[int]:
    """The homes of ``rule`` (condition and trace) that are not on the field ``f``.

    With ``traces`` (for rules just parsed, whose homes are plain ints) and the rule's
    canonical ``text``, the trace's part is looked up by the trace's text, each
    distinct trace walked once."""
    c = rule.condition
    size = f.size
    # Plain ints in range are on the field; anything else is asked of the field.
    odd = [h for h in (c.robot, *c.balls, *c.occupied, *c.free)
           if type(h) is not int or not 1 <= h <= size]
    if traces is None or text is None:
        odd += _odd_steps(rule.trace, size)
    else:
        key = _trace_of(text)
        found = traces.get(key)
        if found is None:
            found = traces[key] = _odd_steps(rule.trace, size)
        odd += found
    return sorted({h for h in odd if not f.contains(h)}) if odd else []


def _odd_steps(trace: Trace, size: int) -> list[int]:
    """The homes of ``trace`` that are not plain ints from 1 to ``size``."""
    homes: list[int] = []
    for s in trace.steps():
        homes.extend((s.first, s.second) if isinstance(s, Joint) else (s.number,))
    return [h for h in homes if type(h) is not int or not 1 <= h <= size]


def _connect(path: Path, timeout: float, readonly: bool) -> sqlite3.Connection:
    """A connection to ``path``; read-only ones never create or change the file.

    A WAL-mode file in a folder we may not write cannot get its shared-memory
    file, so it is opened as immutable there (nobody can be writing to it then
    through this folder's permissions, and its last checkpointed state is read).
    """
    if not readonly:
        return sqlite3.connect(str(path), timeout=timeout)
    if os.access(path, os.W_OK) and os.access(path.parent, os.W_OK):
        # Opened for writing but refusing every change (query_only), so that as the
        # last connection it removes the -wal and -shm files SQLite makes for readers
        # of a WAL-mode file: a read leaves the folder as it found it.
        conn = sqlite3.connect(str(path), timeout=timeout)
        conn.execute("PRAGMA query_only = 1")
        return conn
    uri = "file:" + urllib.parse.quote(str(path.absolute())) + "?mode=ro"
    conn = sqlite3.connect(uri, uri=True, timeout=timeout)
    try:
        conn.execute("select count(*) from sqlite_master").fetchone()
    except sqlite3.OperationalError:
        conn.close()
        if os.access(path.parent, os.W_OK):
            raise
        conn = sqlite3.connect(uri + "&immutable=1", uri=True, timeout=timeout)
    return conn


def _sqlite_message(path: Path, err: sqlite3.Error) -> str:
    text = str(err)
    if "locked" in text or "busy" in text:
        return (f"{path}: the knowledge base is locked by another process (waited "
                f"{BUSY_TIMEOUT_S:.0f} s); try again when it has finished")
    if "readonly" in text or "read-only" in text:
        return f"{path}: the knowledge base is read-only ({text}); nothing was changed"
    return f"{path}: {text}"


def _guarded(method: Callable[..., Any]) -> Callable[..., Any]:
    """``method``, with SQLite errors and hand-edited rows turned into a
    :class:`KnowledgeBaseError` naming the file (arguments' own errors pass)."""

    @functools.wraps(method)
    def run(self: KnowledgeBase, *args: Any, **kwargs: Any) -> Any:
        try:
            return method(self, *args, **kwargs)
        except sqlite3.Error as err:
            raise KnowledgeBaseError(_sqlite_message(self.path, err)) from None
        except (KeyError, IndexError, json.JSONDecodeError, UnicodeDecodeError) as err:
            raise KnowledgeBaseError(f"{self.path}: inconsistent contents ({type(err).__name__}: "
                                     f"{err}); was the file edited by hand?") from None

    return run


# Every public method of the knowledge base reads or writes SQLite; none lets an
# sqlite3 error or a hand-edited row's KeyError escape without naming the file.
for _name in ("sources", "rules", "get", "__len__", "query", "version", "import_file",
              "add_rule", "has_condition", "rule_file", "export", "exploded", "diff", "stats",
              "schema_version"):
    _attr = KnowledgeBase.__dict__[_name]
    if isinstance(_attr, property):
        setattr(KnowledgeBase, _name, property(_guarded(_attr.fget)))  # type: ignore[arg-type]
    else:
        setattr(KnowledgeBase, _name, _guarded(_attr))
del _name, _attr


def _lint_errors(lint: Any, rf: RuleFile) -> list[str]:
    """Error-severity diagnostics of :mod:`etkb.lang.lint` for ``rf``, one line each."""
    return [d.format() for d in lint.lint_rule_file(rf) if d.severity == "error"]


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def open_kb(path: str | Path = DEFAULT_KB, *, create: bool = False,
            field: Field | None = None, readonly: bool = False) -> KnowledgeBase:
    """Open a knowledge base (``create=True`` makes it if missing; ``readonly=True``
    opens it without ever creating or changing anything)."""
    return KnowledgeBase(path, field=field, create=create, readonly=readonly)

"""The knowledge base's tables: creating them, checking a file holds them, upgrading it.

``meta``
    ``schema_version`` and the ``field`` the rules are written for.
``sources``
    where rules came from: a rule file (``kind = 'file'``, its path and SHA-256) or
    a learning run (``kind = 'learned'``: algorithm, parameters, seed, episodes).
``rules``
    one row per rule: its condition (robot, ball homes, contested, occupied, free,
    teammates, specificity), the trace (paper text and tiers as JSON), the count column, the
    rule's full text (the source of truth, so export gives back the same rule), its
    syntax tree as JSON with the digest of the text it was made from
    (:mod:`etkb.kb.tree`), its source and line, and for learned rules the values
    behind each tier (``q_values``).
``conditions``
    one row per (rule, ball home), indexed on (robot, ball) and on the whole
    condition (:mod:`etkb.kb.keys`): what "query by condition", the engine's
    look-ups and an import's duplicate and conflict checks read.

Version 2 added each rule's tree (``parsed``, ``parsed_from``) and the indexes on the
text and the whole condition; version 3 the ``contested`` column (before it, the
word ``contested`` opened the ``occupied`` column) and the whole condition's index
with it, and dropped the indexes on the text and on (robot, ball), which the whole
condition's index answers; version 4 the ``teammates`` column (the homes a pass may go
to, empty for every rule before it) and the whole condition's index with it. An older
file opened for writing is upgraded in one transaction; opened read-only it is read as
it is.
"""

from __future__ import annotations

import os
import sqlite3
import urllib.parse
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import KnowledgeBaseError, SchemaVersionError
from ..field import DEFAULT_FIELD, Field
from .guard import damaged
from .keys import (
    condition_shown,
    field_text,
    key_columns,
    parse_field_text,
    same_field,
    teammates_column,
)
from .tree import rule_json, text_digest

if TYPE_CHECKING:
    from .handle import Handle

__all__ = ["SCHEMA_VERSION", "TABLES", "connect", "setup", "check_schema", "meta", "now"]

SCHEMA_VERSION = 4
"""The schema this etkb writes; files with a higher version are refused, older ones upgraded."""

TABLES: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "meta": ({"key": str, "value": str}, {"pk": "key"}),
    "sources": ({"id": int, "kind": str, "file": str, "sha256": str, "algorithm": str,
                 "params": str, "seed": int, "episodes": int, "created_at": str},
                {"pk": "id", "not_null": {"kind"}}),
    "rules": ({"id": int, "row": int, "robot": int, "balls": str, "contested": int,
               "occupied": str, "free": str, "teammates": str, "specificity": int,
               "trace": str, "tiers": str,
               "count": int, "count_text": str, "comment": str, "text": str, "source_id": int,
               "line": int, "q_values": str, "parsed": str, "parsed_from": str},
              {"pk": "id", "not_null": {"robot", "balls", "trace", "text", "source_id"},
               "foreign_keys": [("source_id", "sources", "id")]}),
    "conditions": ({"rule_id": int, "robot": int, "ball": int, "contested": int, "occupied": str,
                    "free": str, "teammates": str},
                   {"pk": ("rule_id", "ball"), "foreign_keys": [("rule_id", "rules", "id")]}),
}
"""Every table of :data:`SCHEMA_VERSION`: its columns and sqlite-utils' options."""


def now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _uri(path: Path, **query: str) -> str:
    """The SQLite URI of the file ``path``: its absolute path, every special character
    quoted, so that no part of a file's name is read as SQLite's (``:memory:``, ``?``)."""
    tail = "".join(f"&{k}={v}" for k, v in query.items())
    return "file:" + urllib.parse.quote(str(path.absolute())) + ("?" + tail[1:] if tail else "")


def connect(path: Path, timeout: float, readonly: bool) -> sqlite3.Connection:
    """A connection to the file ``path``; read-only ones never create or change it.

    A WAL-mode file in a folder we may not write cannot get its shared-memory
    file, so it is opened as immutable there (nobody can be writing to it then
    through this folder's permissions, and its last checkpointed state is read).
    """
    if not readonly:
        return sqlite3.connect(_uri(path), uri=True, timeout=timeout)
    if os.access(path, os.W_OK) and os.access(path.parent, os.W_OK):
        # Opened for writing but refusing every change (query_only), so that as the
        # last connection it removes the -wal and -shm files SQLite makes for readers
        # of a WAL-mode file: a read leaves the folder as it found it.
        conn = sqlite3.connect(_uri(path, mode="rw"), uri=True, timeout=timeout)
        conn.execute("PRAGMA query_only = 1")
        return conn
    conn = sqlite3.connect(_uri(path, mode="ro"), uri=True, timeout=timeout)
    try:
        conn.execute("select count(*) from sqlite_master").fetchone()
    except sqlite3.OperationalError:
        conn.close()
        if os.access(path.parent, os.W_OK):
            raise
        conn = sqlite3.connect(_uri(path, mode="ro", immutable="1"), uri=True, timeout=timeout)
    return conn


def meta(kb: Handle) -> dict[str, str]:
    """The ``meta`` table as a dict."""
    return {str(r["key"]): r["value"] for r in kb.db.table("meta").rows}


def version_of(kb: Handle) -> int:
    """The file's schema version (its ``meta`` checked before by :func:`check_schema`)."""
    return int(meta(kb)["schema_version"])


def check_schema(kb: Handle) -> None:
    """Refuse, changing nothing, an SQLite file that is not a whole etkb knowledge base."""
    tables = set(kb.db.table_names())
    if not tables:
        raise KnowledgeBaseError(f"{kb.path}: an empty file, not a knowledge base "
                                 f"(create one with 'etkb kb init'); not changed")
    if "meta" in tables:
        _check_version(kb)
    missing = sorted(set(TABLES) - tables)
    if "meta" not in tables or "schema_version" not in meta(kb):
        raise KnowledgeBaseError(
            f"{kb.path}: an SQLite file that is not an etkb knowledge base (tables: "
            f"{', '.join(sorted(tables))}); not changed")
    if missing:
        raise KnowledgeBaseError(f"{kb.path}: a damaged knowledge base, table"
                                 f"{'s' * (len(missing) > 1)} {', '.join(missing)} missing;"
                                 " not changed")
    _check_objects(kb)
    _check_pages(kb)


_LEGACY_COLUMNS = {"rules": {"contested", "teammates", "parsed", "parsed_from"},
                   "conditions": {"contested", "teammates"}}
"""Columns a file of an older schema may lack (its upgrade adds them)."""


def _check_objects(kb: Handle) -> None:
    """Refuse a file whose schema is not etkb's: a trigger or a view (which would change
    what an import writes or a read sees), or a table short of a column."""
    conn = kb.db.conn
    odd = conn.execute("select type, name from sqlite_master where type in ('trigger', 'view') "
                       "order by name limit 1").fetchone()
    if odd is not None:
        raise KnowledgeBaseError(
            f"{kb.path}: holds a {odd[0]} {odd[1]!r} that etkb did not make (it could change "
            f"what is written or read); not a knowledge base etkb can trust, not changed")
    current = version_of(kb) >= SCHEMA_VERSION
    for table, (columns, _) in TABLES.items():
        missing = sorted(set(columns) - _columns(conn, table)
                         - (set() if current else _LEGACY_COLUMNS.get(table, set())))
        if missing:
            raise KnowledgeBaseError(f"{kb.path}: a damaged knowledge base, the {table} table "
                                     f"has no column {', '.join(missing)}; not changed")


def _check_pages(kb: Handle) -> None:
    """Refuse a file SQLite's own check finds damaged (``PRAGMA quick_check``: every
    page well formed; a few hundredths of a second at 100,000 rules)."""
    found = [r[0] for r in kb.db.conn.execute("PRAGMA quick_check(3)")]
    if found != ["ok"]:
        says = " ".join(" ".join(map(str, found)).split())[:300]
        raise KnowledgeBaseError(f"{kb.path}: a damaged SQLite file (its integrity check "
                                 f"says: {says}); not changed")


def _check_rows(kb: Handle) -> None:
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
        ("select rule_id, null, robot, ball from conditions where robot not between 1 and ? "
         "or ball not between 1 and ? limit 1",
         "names robot {2!r} and ball {3!r}, not both homes of the field"),
        # The condition rows are the index every query and import reads: a rule without
        # one, or with one of another robot, would be missed or found where it is not.
        ("select id, line from rules where id not in (select rule_id from conditions) "
         "limit 1", "has no condition row (the index that queries and imports read)"),
        ("select c.rule_id, r.line, c.robot, r.robot from conditions c join rules r on "
         "r.id = c.rule_id where c.robot != r.robot limit 1",
         "has a condition row of robot {2!r}, but the rule is robot {3!r}'s"),
    )
    size = kb.field.size
    for sql, what in checks:
        row = kb.db.execute(sql, [size, size] if "?" in sql else []).fetchone()
        if row is not None:
            raise damaged(kb.path, {"id": row[0], "line": row[1]}, what.format(*row))
    _check_index(kb)


def _check_index(kb: Handle) -> None:
    """Refuse condition rows that are not the condition the rule's text gives.

    In two steps, both over the whole file at SQL's speed: each rule's condition
    columns (``robot``, ``balls``, ``contested``, ``teammates``, ``occupied``,
    ``free``) are its text's, and its condition rows are those columns, one row per
    ball home. A text is compared as etkb prints it (``row 3: robot 1 ball 12 ->
    ...``); the few that are not printed so (homes out of order, an older etkb's) are
    parsed."""
    version = version_of(kb)
    c_contested, c_occupied = key_columns(version, "c")
    r_contested, r_occupied = key_columns(version, "r")
    c_mates, r_mates = teammates_column(version, "c"), teammates_column(version, "r")
    columns = (f"r.robot, r.balls, {r_contested}, coalesce({r_mates}, ''), "
               f"coalesce({r_occupied}, ''), coalesce(r.free, '')")
    # NULL columns print as empty ones (a CASE on NULL takes its ELSE); each term is
    # evaluated once a row, the slow part being the text built for it.
    printed = (f"'robot ' || r.robot || ' ball ' || r.balls || case when {r_contested} "
               f"then ' contested' else '' end || case when {r_mates} != '' then "
               f"' teammates ' || {r_mates} else '' end || case when {r_occupied} != '' then "
               f"' occupied ' || {r_occupied} else '' end || case when r.free != '' then "
               f"' free ' || r.free else '' end")
    odd = [{"id": row[0], "line": row[1], "text": row[2], "key": tuple(row[3:9])}
           for row in kb.db.execute(
               f"select r.id, r.line, r.text, {columns} from rules r where "
               f"typeof(r.text) != 'text' or instr(r.text, ': ') = 0 or "
               f"instr(r.text, ': ' || {printed} || ' -> ') != instr(r.text, ': ')")]
    if odd:
        from .reads import check_condition, parse_stored

        texts = list(dict.fromkeys(r["text"] for r in odd))
        parsed = parse_stored(kb, odd, texts)
        for row in odd:
            check_condition(kb, row, parsed[row["text"]])
    row = kb.db.execute(
        f"select c.rule_id, r.line, c.robot, c.ball, {c_contested}, "
        f"coalesce({c_mates}, ''), coalesce({c_occupied}, ''), coalesce(c.free, ''), "
        f"{columns} from conditions c join rules r on r.id = c.rule_id where "
        f"instr('-' || r.balls || '-', '-' || c.ball || '-') = 0 or "
        f"{c_contested} != {r_contested} or coalesce({c_occupied}, '') != "
        f"coalesce({r_occupied}, '') or coalesce(c.free, '') != coalesce(r.free, '') or "
        f"coalesce({c_mates}, '') != coalesce({r_mates}, '') limit 1").fetchone()
    if row is not None:
        raise damaged(kb.path, {"id": row[0], "line": row[1]},
                      f"has a condition row ({condition_shown(row[2:8])}) that is not its "
                      f"condition ({condition_shown(row[8:14])})")
    # A rule of several ball homes has a row for each (one of one home has its row: the
    # checks above found it, and that it is of that home).
    for rule_id, line, balls, indexed in kb.db.execute(
            "select r.id, r.line, r.balls, group_concat(c.ball, ' ') from rules r join "
            "conditions c on c.rule_id = r.id where r.balls like '%-%' group by r.id"):
        missing = sorted(set(str(balls).split("-")) - set(str(indexed).split()), key=str)
        if missing:
            raise damaged(kb.path, {"id": rule_id, "line": line},
                          f"has no condition row for its ball home {missing[0]} (of "
                          f"{balls}): the index that queries and imports read")


def setup(kb: Handle, requested: Field | None) -> None:
    """Give a new, empty file the schema; open any other file as it is (upgraded)."""
    db = kb.db
    tables = set(db.table_names())
    if tables:
        check_schema(kb)
        opened(kb, requested)
        return
    if db.journal_mode != "wal":
        db.enable_wal()
    with kb.transaction():
        tables = set(db.table_names())
        for name, (columns, options) in TABLES.items():
            if name not in tables:
                db.table(name).create(columns, **options)
        if "conditions" not in tables:
            db.table("rules").create_index(["robot"], if_not_exists=True)
            _create_indexes(db.conn)
        if "schema_version" not in meta(kb):
            f = requested or DEFAULT_FIELD
            db.table("meta").insert_all([
                {"key": "schema_version", "value": str(SCHEMA_VERSION)},
                {"key": "field", "value": field_text(f)},
                {"key": "created_at", "value": now()},
            ])
    opened(kb, requested)


def opened(kb: Handle, requested: Field | None) -> None:
    """Read the field of a checked file, refuse inconsistent rows, upgrade an older file."""
    _check_version(kb)
    text = meta(kb).get("field")
    try:
        if not isinstance(text, str):
            raise ValueError("no field recorded")
        kb.field = parse_field_text(text)
    except ValueError as err:
        raise KnowledgeBaseError(f"{kb.path}: the meta table's field {text!r} is not a "
                                 f"field ({err}); was the file edited by hand?") from None
    _check_rows(kb)
    if version_of(kb) < SCHEMA_VERSION and not kb.readonly:
        _upgrade(kb)
    if requested is not None and not same_field(requested, kb.field):
        raise KnowledgeBaseError(f"{kb.path}: written for the field {field_text(kb.field)},"
                                 f" not {field_text(requested)}")


def _check_version(kb: Handle) -> None:
    raw = meta(kb).get("schema_version")
    if raw is None:
        return
    try:
        version = int(raw)
    except ValueError:
        raise KnowledgeBaseError(f"{kb.path}: unreadable schema version {raw!r}") from None
    if version > SCHEMA_VERSION:
        raise SchemaVersionError(
            f"{kb.path}: written by a newer etkb (knowledge-base schema version {version}; "
            f"this etkb reads versions up to {SCHEMA_VERSION}). Upgrade etkb to open it; "
            f"the file was not changed.")


def _create_indexes(conn: sqlite3.Connection) -> None:
    """The index of the whole condition: an import's duplicate and conflict checks, and
    (its first two columns) every look-up by robot and ball."""
    conn.execute("create index if not exists idx_conditions_whole on conditions "
                 "(robot, ball, contested, occupied, free, teammates)")


def _columns(conn: sqlite3.Connection, table: str) -> set[str]:
    return {r[1] for r in conn.execute(f"PRAGMA table_info({table})")}


def _upgrade(kb: Handle) -> None:
    """Bring a file of an older schema to :data:`SCHEMA_VERSION`, in one transaction.

    Version 1 to 2: the ``parsed`` and ``parsed_from`` columns, filled by parsing
    every stored text once. Version 2 to 3: the ``contested`` column of ``rules`` and
    ``conditions``, the word taken out of ``occupied``. Version 3 to 4: the
    ``teammates`` column of both, empty. Then the indexes.
    """
    from .reads import parse_stored

    with kb.transaction():
        version = version_of(kb)
        if version >= SCHEMA_VERSION:
            return  # another process upgraded the file while this one waited
        conn = kb.db.conn
        if version < 2:
            for name in ("parsed", "parsed_from"):
                if name not in _columns(conn, "rules"):
                    conn.execute(f"ALTER TABLE rules ADD COLUMN {name} TEXT")
            rows = conn.execute("select id, text from rules").fetchall()
            texts = list(dict.fromkeys(t for _, t in rows))
            if texts:
                parsed = parse_stored(kb, [{"id": i, "text": t} for i, t in rows], texts)
                conn.executemany("update rules set parsed = ?, parsed_from = ? where id = ?",
                                 [(rule_json(parsed[t]), text_digest(t), i) for i, t in rows])
        for table in ("rules", "conditions"):
            if "contested" not in _columns(conn, table):
                conn.execute(f"ALTER TABLE {table} ADD COLUMN contested INTEGER NOT NULL "
                             "DEFAULT 0")
            if version < 3:
                conn.execute(f"update {table} set contested = 1, occupied = case when "
                             "occupied = 'contested' then '' else substr(occupied, 11) end "
                             "where occupied = 'contested' or occupied like 'contested %'")
            if "teammates" not in _columns(conn, table):
                conn.execute(f"ALTER TABLE {table} ADD COLUMN teammates TEXT NOT NULL "
                             "DEFAULT ''")
        # Version 2's index on the text served a duplicate check by text; duplicates
        # are now found by condition and trace, on the index of the whole condition.
        conn.execute("drop index if exists idx_rules_text")
        conn.execute("drop index if exists idx_conditions_whole")
        # The whole condition's index opens with (robot, ball): it answers those look-ups.
        conn.execute("drop index if exists idx_conditions_robot_ball")
        _create_indexes(conn)
        conn.execute("update meta set value = ? where key = 'schema_version'",
                     [str(SCHEMA_VERSION)])

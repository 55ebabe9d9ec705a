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

import hashlib
import json
import sqlite3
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
from ..files import display_path
from ..lang.parser import load_rule_file, parse_rule_file
from ..lang.printer import format_condition, format_count, format_rule, format_trace
from ..lang.syntax import Comment, Condition, FieldHeader, Home, Joint, Rule, RuleFile, Step
from .tree import rule_from_json, rule_json, text_digest

__all__ = [
    "SCHEMA_VERSION", "DEFAULT_KB", "KnowledgeBase", "Source", "StoredRule", "ImportReport",
    "KBDiff", "open_kb", "same_field", "field_text", "parse_field_text", "condition_key",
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
    return " ".join(str(v) for v in sorted(set(values)))


def condition_key(condition: Condition, ball: int) -> tuple[int, int, str, str]:
    """``(robot, ball, occupied, free)``: one exploded condition, as the KB indexes it."""
    return (condition.robot, ball, _homes(condition.occupied), _homes(condition.free))


def _step_json(step: Step) -> int | str:
    return step.number if isinstance(step, Home) else f"{step.first}<>{step.second}"


def tiers_json(rule: Rule) -> str:
    """The trace's ranked tiers as JSON: ``[[6, 2], [5]]``; joints as ``"2<>6"``."""
    if rule.trace.is_goal:
        return json.dumps(["Goal"])
    return json.dumps([[_step_json(s) for s in tier] for tier in rule.trace.ranked()])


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


@dataclass(frozen=True)
class StoredRule:
    """A rule as stored: the rule itself, its KB id, source, line and tier values."""

    id: int
    rule: Rule
    source: Source
    line: int | None
    q_values: tuple[float, ...] | None = None

    @property
    def condition(self) -> Condition:
        return self.rule.condition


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
                 create: bool = True, timeout: float = BUSY_TIMEOUT_S) -> None:
        self.path = Path(path)
        self._parsed: dict[str, Rule] = {}
        if not create and not self.path.exists():
            raise KnowledgeBaseError(f"{self.path}: no such knowledge base "
                                     f"(create one with 'etkb kb init')")
        try:
            conn = sqlite3.connect(str(self.path), timeout=timeout)
            conn.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
            self.db = sqlite_utils.Database(conn)
            self._setup(field)
        except sqlite3.DatabaseError as err:
            raise KnowledgeBaseError(f"{self.path}: not a knowledge base ({err})") from None

    # -- opening and the schema -------------------------------------------------

    def _setup(self, requested: Field | None) -> None:
        tables = set(self.db.table_names())
        if "meta" in tables:
            self._check_version()
        elif tables - {"sources", "rules", "conditions"}:
            raise KnowledgeBaseError(f"{self.path}: an SQLite file that is not an etkb "
                                     f"knowledge base (tables: {', '.join(sorted(tables))})")
        if set(_SCHEMA) <= tables and "schema_version" in self._meta():
            self._opened(requested)  # nothing to create: no write lock needed to open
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
        if int(self._meta()["schema_version"]) < SCHEMA_VERSION:
            self._upgrade()
        self.field = parse_field_text(self._meta()["field"])
        if requested is not None and not same_field(requested, self.field):
            raise KnowledgeBaseError(f"{self.path}: written for the field {field_text(self.field)},"
                                     f" not {field_text(requested)}")

    def _meta(self) -> dict[str, str]:
        return {r["key"]: r["value"] for r in self.db.table("meta").rows}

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
                parsed = dict(zip(texts, parse_rule_file("\n".join(texts)).rules, strict=True))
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
        # The text is the source of truth. Its stored tree is used while the digest of
        # the text it was made from still matches; any other text (edited by hand,
        # or with no tree) is parsed, the lot in a single parse, which is much faster
        # than one per rule. Each text is read once per open KB.
        new = []
        for r in rows:
            text = r["text"]
            if text in self._parsed:
                continue
            tree = r.get("parsed")
            if tree is not None and r.get("parsed_from") == text_digest(text):
                try:
                    self._parsed[text] = rule_from_json(tree)
                    continue
                except ValueError:
                    pass  # a damaged tree: the text decides
            new.append(text)
        new = list(dict.fromkeys(new))
        if new:
            parsed = parse_rule_file("\n".join(new)).rules
            self._parsed.update(zip(new, parsed, strict=True))
        return [
            StoredRule(r["id"], self._parsed[r["text"]], sources[r["source_id"]], r["line"],
                       None if r["q_values"] is None else tuple(json.loads(r["q_values"])))
            for r in rows
        ]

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
                                                          order_by="id"))
            return self._stored(rows)

    def get(self, rule_id: int) -> StoredRule:
        """One stored rule by its KB id."""
        with self.snapshot():
            rows = list(self.db.table("rules").rows_where("id = ?", [rule_id]))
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

    def query(self, robot: int, ball: int, occupied: Iterable[int] | None = None
              ) -> list[StoredRule]:
        """Rules whose condition names this robot and ball, most specific first.

        With ``occupied``, only the rules whose condition holds for that occupancy
        (their occupied homes all occupied, their free homes all free); the first of
        the list is the one the engine follows.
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
                f"id in ({','.join('?' * len(ids))})", ids, order_by="id"))
            found = self._stored(rows)
        if occupied is not None:
            occ = {self.field.check(h, "occupied") for h in occupied}
            found = [s for s in found if set(s.condition.occupied) <= occ
                     and not set(s.condition.free) & occ]
        found.sort(key=lambda s: -s.condition.specificity)  # stable: equal keeps KB order
        return found

    def version(self) -> tuple[int, int]:
        """Changes whenever the file's contents change, from this process or another."""
        data_version = self.db.execute("PRAGMA data_version").fetchone()[0]
        return (int(data_version), int(self.db.conn.total_changes))

    # -- writing ------------------------------------------------------------------

    def _check_rules(self, rules: Sequence[Rule], path: str | None) -> None:
        """Refuse rules that name homes off the field, before anything is written."""
        problems = []
        f = self.field
        for r in rules:
            c = r.condition
            homes = [c.robot, *c.balls, *c.occupied, *c.free]
            for s in r.trace.steps():
                homes.extend((s.first, s.second) if isinstance(s, Joint) else (s.number,))
            bad = sorted({h for h in homes if not f.contains(h)})
            if bad:
                line = r.span.line if r.span else "?"
                column = r.condition.span.column if r.condition.span else 1
                problems.append(f"{path or '<rules>'}:{line}:{column}: E101 homes "
                                f"{', '.join(map(str, bad))} are not on the "
                                f"{f.width}x{f.height} field")
        if problems:
            raise KnowledgeBaseError("nothing imported:\n" + "\n".join(problems))

    def _read_rules(self, path: str | Path) -> RuleFile:
        """Parse a rule file; what does not parse raises :class:`RuleSyntaxError` in the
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
                return rf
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
        rf = source if isinstance(source, RuleFile) else self._read_rules(source)
        header = rf.header
        if header is not None:
            theirs = Field(header.width, header.height, header.goals or None)
            if not same_field(theirs, self.field):
                raise KnowledgeBaseError(
                    f"nothing imported: {rf.path or 'the rule file'} is written for the field "
                    f"{field_text(theirs)}, the knowledge base for {field_text(self.field)}")
        self._check_rules(rf.rules, rf.path)
        if lint:
            self._lint(rf)
        digest = None
        if rf.path is not None and Path(rf.path).exists():
            digest = hashlib.sha256(Path(rf.path).read_bytes()).hexdigest()
        src = {"kind": "file", "file": display_path(rf.path) if rf.path else None,
               "sha256": digest}
        lines = [r.span.line if r.span else None for r in rf.rules]
        return self._write(rf.rules, src, lines, [None] * len(rf.rules), progress, rf.path)

    def add_rule(self, rule: Rule, *, algorithm: str, params: dict[str, Any] | None = None,
                 seed: int | None = None, episodes: int | None = None,
                 q_values: Sequence[float] | None = None) -> int:
        """Store a learned rule with its learning run; returns its KB id."""
        self._check_rules([rule], None)
        src = {"kind": "learned", "algorithm": algorithm,
               "params": json.dumps(params or {}, sort_keys=True, default=str),
               "seed": seed, "episodes": episodes}
        q = None if q_values is None else [float(v) for v in q_values]
        report = self._write([rule], src, [None], [q], None, None)
        if report.added != 1:
            raise KnowledgeBaseError(f"{self.path}: the rule is already stored: "
                                     f"{format_rule(rule, 'plain')}")
        rid = self.db.execute("select max(id) from rules where source_id = ?",
                              [report.source_id]).fetchone()[0]
        return int(rid)

    def _write(self, rules: Sequence[Rule], src: dict[str, Any], lines: Sequence[int | None],
               q_values: Sequence[list[float] | None],
               progress: Callable[[int, Rule], None] | None, path: str | None) -> ImportReport:
        added = unchanged = 0
        conn = self.db.conn
        rule_rows: list[tuple[Any, ...]] = []
        condition_rows: list[tuple[Any, ...]] = []
        with self.transaction():
            last = self.db.table("sources").insert({**src, "created_at": _now()}).last_pk
            source_id = int(last)  # type: ignore[arg-type]
            # The write lock is held: ids after the largest one are this import's.
            next_id = int(conn.execute("select coalesce(max(id), 0) from rules").fetchone()[0])
            for i, (rule, line, q) in enumerate(zip(rules, lines, q_values, strict=True)):
                text = format_rule(rule, "paper")
                trace = format_trace(rule.trace, "paper")
                keys = list(dict.fromkeys(condition_key(rule.condition, b)
                                          for b in rule.condition.balls))
                if conn.execute("select 1 from rules where text = ? and source_id != ? "
                                "limit 1", [text, source_id]).fetchone():
                    unchanged += 1
                    continue
                # Rules of this same file may disagree (the paper's rows 206 and 208 both
                # answer robot 16 ball 5): that is the linter's to report, and the engine
                # follows the first. A clash with rules already stored is refused.
                clash = self._clash(keys, trace, source_id)
                if clash is not None:
                    k, t = clash
                    where = f"{path}:{line}: " if path else ""
                    raise KnowledgeBaseError(
                        f"nothing imported: {where}robot {k[0]} ball {k[1]}"
                        f"{' occupied ' + k[2] if k[2] else ''}{' free ' + k[3] if k[3] else ''}"
                        f" is already answered by another trace: {t}")
                c = rule.condition
                next_id += 1
                rule_rows.append((
                    next_id, rule.id, c.robot, "-".join(map(str, c.balls)), _homes(c.occupied),
                    _homes(c.free), c.specificity, trace, tiers_json(rule),
                    None if rule.count is None else rule.count.total,
                    None if rule.count is None else format_count(rule.count),
                    rule.comment, text, source_id, line, None if q is None else json.dumps(q),
                    rule_json(rule), text_digest(text)))
                condition_rows.extend((next_id, *k) for k in keys)
                added += 1
                if progress is not None:
                    progress(i, rule)
            # Written together at the end: one statement each for the whole import. The
            # checks above read only other sources' rows, so they need none of these.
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

    def _clash(self, keys: Sequence[tuple[int, int, str, str]], trace: str, source_id: int
               ) -> tuple[tuple[int, int, str, str], str] | None:
        """The first stored rule of another source with one of ``keys`` and another trace."""
        for k in keys:
            row = self.db.execute(
                "select r.text from conditions c join rules r on r.id = c.rule_id "
                "where c.robot = ? and c.ball = ? and c.occupied = ? and c.free = ? "
                "and r.source_id != ? and r.trace != ? order by r.id limit 1",
                [*k, source_id, trace]).fetchone()
            if row is not None:
                return k, row[0]
        return None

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
            Path(path).write_text(text, encoding="utf-8")
        return text

    def exploded(self) -> dict[tuple[int, int, str, str], str]:
        """Every exploded condition and the trace the KB follows for it (first rule wins)."""
        out: dict[tuple[int, int, str, str], str] = {}
        for row in self.db.query(
                "select c.robot, c.ball, c.occupied, c.free, r.trace from conditions c "
                "join rules r on r.id = c.rule_id order by r.id"):
            out.setdefault((row["robot"], row["ball"], row["occupied"], row["free"]),
                           row["trace"])
        return out

    def diff(self, other: KnowledgeBase | RuleFile | str | Path) -> KBDiff:
        """What ``other`` adds, removes and changes relative to this KB."""
        mine = self.exploded()
        theirs = _exploded(other)
        def show(k: tuple[int, int, str, str]) -> str:
            return format_condition(Condition(k[0], (k[1],), tuple(map(int, k[2].split())),
                                              tuple(map(int, k[3].split()))))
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
        rows = list(self.db.query("select robot, balls, specificity, trace, tiers, count, "
                                  "source_id from rules"))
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
            "general_rules": sum(1 for r in rows if not r["specificity"]),
            "specific_rules": sum(1 for r in rows if r["specificity"]),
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
        with KnowledgeBase(source, create=False) as kb:
            return kb.exploded()
    rf = source if isinstance(source, RuleFile) else load_rule_file(source)
    out: dict[tuple[int, int, str, str], str] = {}
    for r in rf.rules:
        for b in r.condition.balls:
            out.setdefault(condition_key(r.condition, b), format_trace(r.trace, "paper"))
    return out


def _lint_errors(lint: Any, rf: RuleFile) -> list[str]:
    """Error-severity diagnostics of :mod:`etkb.lang.lint` for ``rf``, one line each."""
    return [d.format() for d in lint.lint_rule_file(rf) if d.severity == "error"]


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def open_kb(path: str | Path = DEFAULT_KB, *, create: bool = False,
            field: Field | None = None) -> KnowledgeBase:
    """Open a knowledge base (``create=True`` makes it if missing)."""
    return KnowledgeBase(path, field=field, create=create)

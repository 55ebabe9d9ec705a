"""Writing a knowledge base: rule files and learned rules, each import in one transaction.

Every column of a rule's row is built from its syntax tree (:mod:`etkb.lang.syntax`):
the condition's columns by :func:`etkb.kb.keys.condition_keys`, the trace's text,
tiers and tree once per distinct trace, the count's once per distinct count. The
rule's text is its line when that line is canonical (what printing the tree gives),
else the tree printed.

A rule is already present when, for each of its ball homes, a stored rule has the
same condition and the same trace; it is not stored again. A rule whose condition a
stored rule answers with another trace (and none with its own) is a conflict: the
import is refused whole.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import KnowledgeBaseError, RuleSyntaxError
from ..field import Field
from ..files import display_path
from ..lang.canonical import is_canonical_rule
from ..lang.parser import MAX_LINE_LENGTH, paused_gc
from ..lang.printer import format_condition, format_count, format_rule, format_trace
from ..lang.syntax import Count, Home, Pass, Rule, RuleFile, Step, Trace
from .keys import ConditionKey, condition_keys, field_text, key_condition, same_field
from .reads import off_field
from .records import ImportReport
from .schema import now
from .tree import condition_flags, count_json, text_digest, trace_json, tree_json

if TYPE_CHECKING:
    from .handle import Handle

__all__ = ["import_file", "add_rule", "tiers_json", "MAX_RULE_ID"]

MAX_RULE_ID = 2**63 - 1
"""SQLite's largest integer: no rule id can be larger."""


def _step_json(step: Step) -> str:
    if isinstance(step, Home):
        return str(step.number)
    return f'"{step.first}>{step.second}"' if isinstance(step, Pass) \
        else f'"{step.first}<>{step.second}"'


def tiers_json(trace: Trace) -> str:
    """The trace's ranked tiers as JSON: ``[[6, 2], [5]]``; joints as ``"2<>6"``, passes
    as ``"7>9"``.

    Written directly (what :func:`json.dumps` writes, a test checks)."""
    if trace.is_goal:
        return '["Goal"]'
    return "[" + ", ".join("[" + ", ".join(_step_json(s) for s in tier) + "]"
                           for tier in trace.ranked()) + "]"


def _lint_errors(lint: Any, rf: RuleFile) -> list[str]:
    """Error-severity diagnostics of :mod:`etkb.lang.lint` for ``rf``, one line each."""
    return [d.format() for d in lint.lint_rule_file(rf) if d.severity == "error"]


def _source_text(lines: Sequence[str], span: Any) -> str | None:
    """The text a one-line ``span`` covers in ``lines`` (None: no span)."""
    if span is None or span.line != span.end_line:
        return None
    return lines[span.line - 1][span.column - 1:span.end_column - 1]


def _tree_key(lines: Sequence[str], node: Trace | Count) -> object:
    """What the import's memos know a trace or a count just parsed from ``lines`` by:
    the source text its span covers (the same text parses to the same tree), or, for a
    tree the reader shared among the rules of its text (it has no span), the tree
    itself by its identity, which is cheaper to hash than its value (every tree
    outlives the import)."""
    if node.span is None:
        return id(node)
    return _source_text(lines, node.span)


def _check_rules(kb: Handle, rules: Sequence[Rule], path: str | None,
                 source_lines: Sequence[str] | None = None
                 ) -> tuple[list[str], list[object], list[object]]:
    """Refuse rules that name homes off the field, before anything is written.

    Returns each rule's canonical text (what is stored), and the keys of its trace and
    its count (:func:`_tree_key`; what the import's memos of each distinct trace and
    count are keyed by; None for a rule not parsed from ``source_lines``).
    ``source_lines`` are the lines of the text the rules were just parsed from: a rule
    whose line is canonical already (:func:`etkb.lang.canonical.is_canonical_rule`;
    every rule whose trace the reader shared is) is stored as that line, which is what
    printing it would give."""
    problems = []
    texts: list[str] = []
    trace_keys: list[object] = []
    count_keys: list[object] = []
    f = kb.field
    size = f.size
    traces: dict[object, list[int]] = {}
    for r in rules:
        text = key = count_key = None
        c = r.condition
        if source_lines is not None and r.span is not None:
            text = source_lines[r.span.line - 1]
            if r.trace.span is not None and not is_canonical_rule(text):
                text = None
            key = _tree_key(source_lines, r.trace)
            if r.count is not None:
                count_key = _tree_key(source_lines, r.count)
        if text is None:
            text = format_rule(r, "paper")
        texts.append(text)
        trace_keys.append(key)
        count_keys.append(count_key)
        if key is not None and 0 < c.robot <= size and _homes_in(c.balls, size) \
                and _homes_in(c.occupied, size) and _homes_in(c.free, size) \
                and _homes_in(c.teammates, size):
            # Parsed rules hold plain ints: only the trace is left, walked once a trace.
            found = traces.get(key)
            if found is None:
                found = traces[key] = off_field(r, f)
            bad = found
        else:
            bad = off_field(r, f)
        if bad:
            line = r.span.line if r.span else "?"
            column = c.span.column if c.span else 1
            problems.append(f"{path or '<rules>'}:{line}:{column}: E101 homes "
                            f"{', '.join(map(str, bad))} are not on the "
                            f"{f.width}x{f.height} field")
        elif len(text) > MAX_LINE_LENGTH:
            # Stored as its canonical line, the rule could never be read back.
            line = r.span.line if r.span else "?"
            problems.append(f"{path or '<rules>'}:{line}: the rule's canonical text is "
                            f"longer than {MAX_LINE_LENGTH} characters")
    if problems:
        raise KnowledgeBaseError("nothing imported:\n" + "\n".join(problems))
    return texts, trace_keys, count_keys


def _homes_in(homes: tuple[int, ...], size: int) -> bool:
    """Every one of ``homes`` from 1 to ``size``, for a rule just parsed (whose homes the
    parser made plain ints)."""
    return not homes or (0 < min(homes) and max(homes) <= size)


def _read_rules(path: str | Path, shared: bool) -> tuple[RuleFile, list[str], str]:
    """Parse a rule file: the rules, the lines they were parsed from and the SHA-256
    of the bytes read (``shared``: the trees of equal traces and counts shared, without
    spans, :func:`etkb.lang.parser.parse_lines`). What does not parse raises
    :class:`RuleSyntaxError` in the linter's words, with its code (E001, E002), as
    ``etkb lint`` prints it."""
    from ..lang import lint

    data = lint.read_rule_bytes(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        found, text = lint.lint_bytes(data, str(path)), ""
    else:
        rf, found = lint.parse_leniently(text, str(path), shared=shared)
        if not found:
            return rf, text.split("\n"), hashlib.sha256(data).hexdigest()
    first = found[0]
    more = (f" (and {len(found) - 1} more; `etkb lint {path}` lists every one)"
            if len(found) > 1 else "")
    lines = text.split("\n")
    # The linter quotes a line only of a rule file (first.context); a file of another
    # kind, a secret's say, is named by position alone.
    quoted = first.context is not None and first.line <= len(lines)
    raise RuleSyntaxError(f"{first.message}{more}", path=str(path), code=first.code,
                          line=first.line, column=first.column,
                          source_line=lines[first.line - 1] if quoted else "")


def lint_file(rf: RuleFile) -> None:
    """Refuse a rule file the linter finds errors in."""
    from ..lang import lint

    errors = _lint_errors(lint, rf)
    if errors:
        raise KnowledgeBaseError("nothing imported, the linter reports errors:\n"
                                 + "\n".join(errors))


def import_file(kb: Handle, source: str | Path | RuleFile, *, lint: bool = True,
                progress: Callable[[int, Rule], None] | None = None) -> ImportReport:
    """Import a rule file in one transaction (see ``Handle.import_file``)."""
    # The cyclic garbage collector waits: the trees of a large file are millions of
    # objects, freed (by their counts) when the import returns.
    with paused_gc():
        source_lines = digest = None
        if isinstance(source, RuleFile):
            rf = source
            if rf.path is not None and Path(rf.path).exists():
                digest = hashlib.sha256(Path(rf.path).read_bytes()).hexdigest()
        else:
            # The linter reports positions inside traces: only an import without it
            # reads each distinct trace once.
            rf, source_lines, digest = _read_rules(source, shared=not lint)
        rules = rf.rules  # a new tuple each time it is asked for
        header = rf.header
        if header is not None:
            theirs = Field(header.width, header.height, header.goals or None)
            if not same_field(theirs, kb.field):
                raise KnowledgeBaseError(
                    f"nothing imported: {rf.path or 'the rule file'} is written for the field "
                    f"{field_text(theirs)}, the knowledge base for {field_text(kb.field)}")
        texts, trace_keys, count_keys = _check_rules(kb, rules, rf.path, source_lines)
        if lint:
            kb._lint(rf)
        src = {"kind": "file", "file": display_path(rf.path) if rf.path else None,
               "sha256": digest}
        lines = [r.span.line if r.span else None for r in rules]
        return _write(kb, rules, texts, src, lines, [None] * len(rules), progress, rf.path,
                      trace_keys, count_keys)


def add_rule(kb: Handle, rule: Rule, *, algorithm: str,
             params: dict[str, Any] | None = None, seed: int | None = None,
             episodes: int | None = None, q_values: Sequence[float] | None = None) -> int:
    """Store a learned rule with its learning run; returns its KB id."""
    texts, _, _ = _check_rules(kb, [rule], None)
    src = {"kind": "learned", "algorithm": algorithm,
           "params": json.dumps(params or {}, sort_keys=True, default=str),
           "seed": seed, "episodes": episodes}
    q = None if q_values is None else [float(v) for v in q_values]
    report = _write(kb, [rule], texts, src, [None], [q], None, None)
    if report.added != 1:
        raise KnowledgeBaseError(f"{kb.path}: the rule is already stored: "
                                 f"{format_rule(rule, 'plain')}")
    rid = kb.db.execute("select max(id) from rules where source_id = ?",
                        [report.source_id]).fetchone()[0]
    return int(rid)


_RULE_INSERT = (
    "insert into rules (id, row, robot, balls, contested, occupied, free, teammates, "
    "specificity, trace, tiers, count, count_text, comment, text, source_id, line, q_values, "
    "parsed, parsed_from) values (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)")
_CONDITION_INSERT = ("insert into conditions (rule_id, robot, ball, contested, occupied, free, "
                     "teammates) values (?, ?, ?, ?, ?, ?, ?)")


def _write(kb: Handle, rules: Sequence[Rule], texts: Sequence[str], src: dict[str, Any],
           lines: Sequence[int | None], q_values: Sequence[list[float] | None],
           progress: Callable[[int, Rule], None] | None, path: str | None,
           trace_keys: Sequence[object] | None = None,
           count_keys: Sequence[object] | None = None) -> ImportReport:
    """Store ``rules`` (with their canonical ``texts``) in one transaction.

    Each distinct trace is printed and serialised once, and each distinct count: found
    again by the source text of the trace or count (``trace_keys``, ``count_keys``,
    from :func:`_check_rules`), or by the tree itself when a rule has none."""
    no_keys: list[object] = [None] * len(rules)
    trace_keys = trace_keys or no_keys
    count_keys = count_keys or no_keys
    traces: dict[object, tuple[str, str, str]] = {}
    counts: dict[object, tuple[str, str]] = {}
    homes: dict[tuple[int, ...], tuple[str, str, str]] = {(): ("", "[]", "")}
    conn = kb.db.conn
    with kb.transaction():
        last = kb.db.table("sources").insert({**src, "created_at": now()}).last_pk
        source_id = int(last)  # type: ignore[arg-type]
        # The write lock is held: ids after the largest one are this import's.
        first_id = int(conn.execute("select coalesce(max(id), 0) from rules").fetchone()[0])
        if first_id > MAX_RULE_ID - len(rules):
            raise KnowledgeBaseError(
                f"{kb.path}: nothing imported: stored rule id {first_id} leaves no room for "
                f"{len(rules)} more under SQLite's largest id ({MAX_RULE_ID})")
        present: set[int] = set()
        if first_id:
            keys_of = [condition_keys(r.condition) for r in rules]
            present = _present(kb, conn, rules, keys_of, lines, path)
        rule_rows: list[tuple[Any, ...]] = []
        condition_rows: list[tuple[Any, ...]] = []
        next_id = first_id
        for i, rule in enumerate(rules):
            if i in present:
                continue
            next_id += 1
            trace = rule.trace
            memo: object = trace_keys[i] or trace
            known = traces.get(memo)
            if known is None:
                known = traces[memo] = (format_trace(trace, "paper"), tiers_json(trace),
                                        trace_json(trace))
            count = rule.count
            count_text = count_tree = None
            if count is not None:
                memo = count_keys[i] or count
                shown = counts.get(memo)
                if shown is None:
                    shown = counts[memo] = (format_count(count), count_json(count))
                count_text, count_tree = shown
            c = rule.condition
            robot, balls, contested = c.robot, c.balls, 1 if c.contested else 0
            mates = " ".join(map(str, sorted(set(c.teammates)))) if c.teammates else ""
            # Each distinct tuple of homes: its column text (sorted, each once), JSON and
            # the balls' column text.
            parts = []
            for group in (balls, c.occupied, c.free):
                found = homes.get(group)
                if found is None:
                    found = homes[group] = (" ".join(map(str, sorted(set(group)))),
                                            "[" + ",".join(map(str, group)) + "]",
                                            "-".join(map(str, group)))
                parts.append(found)
            occupied, free = parts[1][0], parts[2][0]
            tree = (f'{{"c":[{robot},{parts[0][1]},{parts[1][1]},{parts[2][1]}'
                    f'{condition_flags(c.contested, c.teammates)}],"t":{known[2]}')
            text = texts[i]
            q = q_values[i]
            rule_rows.append((
                next_id, rule.id, robot, parts[0][2], contested, occupied,
                free, mates, c.specificity, known[0], known[1],
                None if count is None else count.total, count_text, rule.comment, text,
                source_id, lines[i], None if q is None else json.dumps(q),
                tree_json(tree, rule, count_tree), text_digest(text)))
            if len(balls) == 1:
                condition_rows.append((next_id, robot, balls[0], contested, occupied, free,
                                       mates))
            else:
                condition_rows.extend((next_id, robot, b, contested, occupied, free, mates)
                                      for b in dict.fromkeys(balls))
            if progress is not None:
                progress(i, rule)
        # Written together at the end: one statement each for the whole import.
        conn.executemany(_RULE_INSERT, rule_rows)
        conn.executemany(_CONDITION_INSERT, condition_rows)
        added = len(rule_rows)
        _check_kept(kb, conn, first_id, added, len(condition_rows))
        if not added:
            kb.db.table("sources").delete(source_id)
    return ImportReport(added, len(present), source_id if added else None, path)


def _present(kb: Handle, conn: sqlite3.Connection, rules: Sequence[Rule],
             keys_of: Sequence[Sequence[ConditionKey]], lines: Sequence[int | None],
             path: str | None) -> set[int]:
    """The positions of ``rules`` already present in the KB; a conflict raises.

    One query over a temporary table of every (condition, trace) of the import, each
    row an indexed look-up of the whole condition. Rules of one import may disagree
    (the paper's rows 206 and 208 both answer robot 16 ball 5): that is the linter's
    to report, and the engine follows the first."""
    conn.execute("create temp table if not exists import_keys (pos integer primary key, "
                 "rule integer, robot integer, ball integer, contested integer, "
                 "occupied text, free text, teammates text, trace text)")
    conn.execute("delete from temp.import_keys")
    shown: dict[Trace, str] = {}
    rows: list[tuple[Any, ...]] = []
    for i, (rule, keys) in enumerate(zip(rules, keys_of, strict=True)):
        trace = shown.get(rule.trace)
        if trace is None:
            trace = shown[rule.trace] = format_trace(rule.trace, "paper")
        for k in keys:
            rows.append((len(rows), i, *k, trace))
    conn.executemany("insert into temp.import_keys values (?, ?, ?, ?, ?, ?, ?, ?, ?)", rows)
    same_condition = ("from conditions c join rules r on r.id = c.rule_id where "
                      "c.robot = k.robot and c.ball = k.ball and c.contested = k.contested and "
                      "c.occupied = k.occupied and c.free = k.free and "
                      "c.teammates = k.teammates")
    found = conn.execute(
        f"select k.rule, k.robot, k.ball, k.contested, k.occupied, k.free, k.teammates, "
        f"exists(select 1 {same_condition} and r.trace = k.trace), "
        f"(select r.text {same_condition} and r.trace != k.trace order by r.id limit 1) "
        f"from temp.import_keys k order by k.pos").fetchall()
    conn.execute("delete from temp.import_keys")
    answered: dict[int, bool] = {}
    for i, robot, ball, contested, occupied, free, mates, same, other in found:
        if other is not None and not same:
            where = f"{path}:{lines[i]}: " if path else ""
            key = key_condition((robot, ball, contested, occupied, free, mates))
            raise KnowledgeBaseError(f"nothing imported: {where}{format_condition(key)}"
                                     f" is already answered by another trace: {other}")
        answered[i] = answered.get(i, True) and bool(same)
    return {i for i, yes in answered.items() if yes}


def _check_kept(kb: Handle, conn: sqlite3.Connection, first_id: int, rules: int,
                conditions: int) -> None:
    """Refuse to commit an import whose rows are not all there (something in the file,
    a trigger, took them away): it must keep what it reports."""
    kept = conn.execute("select count(*), coalesce(min(id), 0), coalesce(max(id), 0) from "
                        "rules where id > ?", [first_id]).fetchone()
    held = conn.execute("select count(*) from conditions where rule_id > ?",
                        [first_id]).fetchone()[0]
    if tuple(kept) != ((rules, first_id + 1, first_id + rules) if rules else (0, 0, 0)) \
            or held != conditions:
        raise KnowledgeBaseError(
            f"{kb.path}: nothing imported: of {rules} rules and {conditions} condition rows "
            f"written, the file kept {kept[0]} and {held}; something in the file (a "
            "trigger?) changes what is written")

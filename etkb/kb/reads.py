"""Reading a knowledge base: its sources, its rules and the look-ups by condition.

The text of a rule is its source of truth. Its stored tree (:mod:`etkb.kb.tree`) is
used while the digest of the text it was made from still matches; any other text
(edited by hand, or from a file with no trees) is parsed and checked like a rule
file's lines. Each function takes the open :class:`~etkb.kb.store.Handle`.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

from ..errors import KnowledgeBaseError, RuleSyntaxError
from ..field import Field
from ..lang.parser import MAX_LINE_LENGTH, parse_rule_file
from ..lang.printer import format_rule
from ..lang.syntax import Condition, Home, Rule, Trace
from .guard import damaged
from .keys import (
    condition_key,
    condition_shown,
    homes_text,
    key_columns,
    teammates_column,
)
from .records import Source, StoredRule
from .tree import rule_from_json, text_digest

if TYPE_CHECKING:
    from .handle import Handle

__all__ = ["sources", "rules", "get", "query", "has_condition", "count_rules", "parse_stored",
           "from_tree", "off_field", "read_columns", "check_condition"]


def _source(row: dict[str, Any]) -> Source:
    return Source(
        id=row["id"], kind=row["kind"], file=row["file"], sha256=row["sha256"],
        algorithm=row["algorithm"], params=json.loads(row["params"] or "{}"),
        seed=row["seed"], episodes=row["episodes"], created_at=row["created_at"] or "",
    )


def sources(kb: Handle) -> list[Source]:
    """Every source, oldest first."""
    return [_source(r) for r in kb.db.table("sources").rows_where(order_by="id")]


def stored(kb: Handle, rows: list[dict[str, Any]]) -> list[StoredRule]:
    """The stored rules of ``rows`` (columns of :func:`read_columns`), in their order."""
    if not rows:
        return []
    by_id = {s.id: s for s in sources(kb)}
    for r in rows:
        if r["source_id"] not in by_id:
            raise damaged(kb.path, r, f"names source {r['source_id']!r}, which the sources "
                                      "table does not hold")
    # A row with a current tree becomes a stored rule whose rule is built from the tree
    # when first asked for; the other texts are parsed now, the lot in a single parse
    # (much faster than one per rule). Each text is parsed once per open KB.
    cache = kb._parsed
    out: list[StoredRule | None] = []
    new: list[str] = []
    for r in rows:
        text = r["text"]
        rule = cache.get(text)
        tree = r.get("parsed")
        if rule is None and tree is not None and isinstance(text, str) \
                and r.get("parsed_from") == text_digest(text):
            out.append(StoredRule._stored(kb, r["id"], by_id[r["source_id"]], r["line"],
                                          _q_values(kb, r), text, tree))
            continue
        if rule is None:
            new.append(text)
        out.append(None)
    if new:
        cache.update(parse_stored(kb, rows, list(dict.fromkeys(new))))
    return [s if s is not None else
            StoredRule(r["id"], cache[r["text"]], by_id[r["source_id"]], r["line"],
                       _q_values(kb, r))
            for s, r in zip(out, rows, strict=True)]


def check_condition(kb: Handle, row: dict[str, Any], rule: Rule) -> None:
    """Refuse a rule whose text does not give the condition columns of its row (``key``:
    robot, balls, contested, teammates, occupied, free; what its condition rows are
    checked against)."""
    c = rule.condition
    given = (c.robot, "-".join(map(str, c.balls)), int(c.contested), homes_text(c.teammates),
             homes_text(c.occupied), homes_text(c.free))
    if tuple(row["key"]) != given:
        raise damaged(kb.path, row, f"is indexed under a condition "
                                    f"({condition_shown(row['key'])}) that its text does not "
                                    f"give ({condition_shown(given)})")


MAX_TREE_LENGTH = 8 * MAX_LINE_LENGTH
"""The longest stored tree read: a rule's tree is a few times its text's length, and
its text is at most one line of a rule file."""


def from_tree(kb: Handle, row: dict[str, Any], tree: str) -> Rule:
    """The rule of a stored row from its tree, verified against its text.

    The tree is trusted only as far as it agrees with the text (the digest covers the
    text alone): the rule it gives must print as the text, or equal the text's parse
    (a text an older etkb did not print canonically), and name only homes of the
    field. A tree that does not parse is the text's, parsed; one that disagrees with
    the text is refused, naming the rule."""
    text = row["text"]
    cache = kb._parsed
    rule = cache.get(text)
    if rule is not None:
        return rule
    try:
        if len(tree) > MAX_TREE_LENGTH:
            raise ValueError("too long")
        rule = rule_from_json(tree)
    except ValueError:
        rule = None
    if rule is None:
        rule = parse_stored(kb, [row], [text])[text]
    elif format_rule(rule, "paper") != text:
        if parse_stored(kb, [row], [text])[text] != rule:
            raise damaged(kb.path, row, "has a stored tree that does not agree with its text")
    else:
        bad = off_field(rule, kb.field)
        if bad:
            raise damaged(kb.path, row, f"names homes {bad} that are not on the "
                                        f"{kb.field.width}x{kb.field.height} field")
    cache[text] = rule
    return rule


def parse_stored(kb: Handle, rows: list[dict[str, Any]], texts: list[str]
                 ) -> dict[str, Rule]:
    """Stored rule texts parsed and checked like a rule file's lines: each must be
    one rule, within the line limit, on the knowledge base's field."""
    row_of = {r["text"]: r for r in rows}
    for t in texts:
        if not isinstance(t, str) or "\n" in t or "\r" in t or len(t) > MAX_LINE_LENGTH:
            raise damaged(kb.path, row_of[t], "has a text that is not one rule line")
    try:
        parsed = parse_rule_file("\n".join(texts)).rules
    except RuleSyntaxError:
        parsed = ()
    if len(parsed) != len(texts):
        for t in texts:  # find the culprit
            try:
                if len(parse_rule_file(t).rules) != 1:
                    raise damaged(kb.path, row_of[t], f"has a text that is not a rule: {t!r}")
            except RuleSyntaxError as err:
                raise damaged(kb.path, row_of[t], f"does not parse: {err.message} at column "
                                                  f"{err.column} of {t[:80]!r}") from None
    out = dict(zip(texts, parsed, strict=True))
    for t, rule in out.items():
        bad = off_field(rule, kb.field)
        if bad:
            raise damaged(kb.path, row_of[t], f"names homes {bad} that are not on the "
                                              f"{kb.field.width}x{kb.field.height} field")
    return out


def _q_values(kb: Handle, row: dict[str, Any]) -> tuple[float, ...] | None:
    if row["q_values"] is None:
        return None
    try:
        values = json.loads(row["q_values"])
        return tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise damaged(kb.path, row, f"has q_values that are not a list of numbers: "
                                    f"{str(row['q_values'])[:80]!r}") from None


def read_columns(kb: Handle) -> str:
    """The columns a stored rule is read from (an older schema has no tree)."""
    have = {r[1] for r in kb.db.execute("PRAGMA table_info(rules)")}
    return ", ".join(c for c in ("id", "text", "source_id", "line", "q_values", "parsed",
                                 "parsed_from") if c in have or c in ("id", "text"))


def rules(kb: Handle, *, robot: int | None = None, source_id: int | None = None,
          after: int | None = None) -> list[StoredRule]:
    """Stored rules in the order they were added (see ``Handle.rules``)."""
    where, args = [], []
    if after is not None:
        where.append("id > ?")
        args.append(int(after))
    if robot is not None:
        where.append("robot = ?")
        args.append(kb.field.check(robot, "robot"))
    if source_id is not None:
        where.append("source_id = ?")
        args.append(source_id)
    with kb.snapshot():
        rows = list(kb.db.table("rules").rows_where(" and ".join(where) or None, args,
                                                    order_by="id", select=read_columns(kb)))
        return stored(kb, rows)


def get(kb: Handle, rule_id: int) -> StoredRule:
    """One stored rule by its KB id."""
    with kb.snapshot():
        rows = list(kb.db.table("rules").rows_where("id = ?", [rule_id],
                                                    select=read_columns(kb)))
        if not rows:
            raise KnowledgeBaseError(f"{kb.path}: no rule with id {rule_id}")
        return stored(kb, rows)[0]


def count_rules(kb: Handle, up_to: int | None = None) -> int:
    """How many rules are stored (with ``up_to``: with an id up to that one)."""
    if up_to is None:
        return kb.db.table("rules").count
    row = kb.db.execute("select count(*) from rules where id <= ?", [int(up_to)]).fetchone()
    return int(row[0])


def query(kb: Handle, robot: int, ball: int, occupied: Iterable[int] | None = None, *,
          contested: bool = False, teammates: Iterable[int] = ()) -> list[StoredRule]:
    """Rules whose condition names this robot and ball, most specific first (see
    ``Handle.query``)."""
    robot = kb.field.check(robot, "robot")
    ball = kb.field.check(ball, "ball")
    with kb.snapshot():
        ids = [r["rule_id"] for r in kb.db.query(
            "select rule_id from conditions where robot = ? and ball = ? order by rule_id",
            [robot, ball])]
        if not ids:
            return []
        rows = list(kb.db.table("rules").rows_where(
            f"id in ({','.join('?' * len(ids))})", ids, order_by="id",
            select=read_columns(kb)))
        found = stored(kb, rows)
    if occupied is not None:
        if isinstance(occupied, str | bytes) or not hasattr(occupied, "__iter__"):
            raise TypeError(f"occupied must be an iterable of home numbers, actual value: "
                            f"{occupied!r}")
        if isinstance(teammates, str | bytes) or not hasattr(teammates, "__iter__"):
            raise TypeError(f"teammates must be an iterable of home numbers, actual value: "
                            f"{teammates!r}")
        mates = {kb.field.check(h, "teammates") for h in teammates}
        occ = {kb.field.check(h, "occupied") for h in occupied} | mates
        found = [s for s in found if set(s.condition.occupied) <= occ
                 and not set(s.condition.free) & occ
                 and set(s.condition.teammates) <= mates
                 and (contested or not s.condition.contested)]
    # Stable: equal precedence keeps KB order.
    found.sort(key=lambda s: tuple(-p for p in s.condition.precedence))
    return found


def has_condition(kb: Handle, condition: Condition) -> bool:
    """True when some stored rule has exactly this condition for one of its balls."""
    contested, occupied = key_columns(kb._layout)
    mates_column = teammates_column(kb._layout)
    for b in condition.balls:
        robot, ball, c, occ, free, mates = condition_key(condition, b)
        if kb.db.execute(f"select 1 from conditions where robot = ? and ball = ? and "
                         f"{contested} = ? and {occupied} = ? and free = ? and "
                         f"{mates_column} = ? limit 1",
                         [robot, ball, c, occ, free, mates]).fetchone():
            return True
    return False


def off_field(rule: Rule, f: Field) -> list[int]:
    """The homes of ``rule`` (condition and trace) that are not on the field ``f``."""
    c = rule.condition
    size = f.size
    # Plain ints in range are on the field; anything else is asked of the field.
    odd = [h for h in (c.robot, *c.balls, *c.occupied, *c.free, *c.teammates)
           if type(h) is not int or not 1 <= h <= size]
    odd += _odd_steps(rule.trace, size)
    return sorted({h for h in odd if not f.contains(h)}) if odd else []


def _odd_steps(trace: Trace, size: int) -> list[int]:
    """The homes of ``trace`` that are not plain ints from 1 to ``size``."""
    homes: list[int] = []
    for s in trace.steps():
        homes.extend((s.number,) if isinstance(s, Home) else (s.first, s.second))
    return [h for h in homes if type(h) is not int or not 1 <= h <= size]

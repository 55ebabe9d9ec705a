"""A knowledge base as a whole: exported as a rule file, compared, summarised."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..files import atomic_write
from ..lang.parser import load_rule_file
from ..lang.printer import format_condition, format_trace
from ..lang.syntax import Comment, FieldHeader, RuleFile
from .guard import damaged
from .keys import (
    ConditionKey,
    condition_key,
    field_text,
    key_columns,
    key_condition,
    teammates_column,
)
from .records import KBDiff

if TYPE_CHECKING:
    from .handle import Handle

__all__ = ["rule_file", "export", "exploded", "diff", "stats"]


def rule_file(kb: Handle) -> RuleFile:
    """Every rule as one rule file: the field header, then rules grouped by source."""
    f = kb.field
    entries: list[Any] = [FieldHeader(f.width, f.height, f.goals)]
    last = None
    for s in kb.rules():
        if s.source.id != last:
            entries.append(Comment(f" source {s.source.id}: {s.source.describe()}"))
            last = s.source.id
        entries.append(s.rule)
    return RuleFile(tuple(entries), str(kb.path))


def export(kb: Handle, path: str | Path | None = None, *, style: str = "paper") -> str:
    """The rule file text of :func:`rule_file`; written to ``path`` if given."""
    from ..lang.printer import format_rule_file

    text = format_rule_file(rule_file(kb), style)  # type: ignore[arg-type]
    if path is not None:
        atomic_write(path, text)
    return text


def _is_key(key: ConditionKey) -> bool:
    try:
        key_condition(key)
    except ValueError:
        return False
    return True


def exploded(kb: Handle) -> dict[ConditionKey, str]:
    """Every exploded condition and the trace the KB follows for it (first rule wins)."""
    contested, occupied = key_columns(kb._layout, "c")
    mates = teammates_column(kb._layout, "c")
    out: dict[ConditionKey, str] = {}
    f = kb.field
    for rule_id, *key, trace in kb.db.execute(
            f"select c.rule_id, c.robot, c.ball, {contested}, {occupied}, c.free, {mates}, "
            "r.trace "
            "from conditions c join rules r on r.id = c.rule_id order by r.id"):
        k = tuple(key)
        if not (f.contains(k[0]) and f.contains(k[1]) and k[2] in (0, 1)
                and all(isinstance(v, str) for v in k[3:]) and _is_key(k)  # type: ignore[arg-type]
                and isinstance(trace, str)):
            raise damaged(kb.path, {"id": rule_id},
                          f"has a condition row that is not a condition: {k!r}")
        out.setdefault(k, trace)  # type: ignore[arg-type]
    return out


def rule_file_exploded(source: RuleFile | str | Path) -> dict[ConditionKey, str]:
    """:func:`exploded` of a rule file's rules (a path is read)."""
    rf = source if isinstance(source, RuleFile) else load_rule_file(source)
    out: dict[ConditionKey, str] = {}
    for r in rf.rules:
        for b in r.condition.balls:
            out.setdefault(condition_key(r.condition, b), format_trace(r.trace, "paper"))
    return out


def diff(mine: dict[ConditionKey, str], theirs: dict[ConditionKey, str]) -> KBDiff:
    """What ``theirs`` adds, removes and changes relative to ``mine`` (both
    :func:`exploded`)."""

    def show(k: ConditionKey) -> str:
        return format_condition(key_condition(k))

    added = tuple((show(k), theirs[k]) for k in sorted(theirs) if k not in mine)
    removed = tuple((show(k), mine[k]) for k in sorted(mine) if k not in theirs)
    changed = tuple((show(k), mine[k], theirs[k]) for k in sorted(mine)
                    if k in theirs and mine[k] != theirs[k])
    return KBDiff(added, removed, changed)


def stats(kb: Handle) -> dict[str, Any]:
    """Rules per robot home, traces summarised, coverage and where rules came from."""
    f = kb.field
    contested, occupied = key_columns(kb._layout)
    db = kb.db
    rows = list(db.query(f"select robot, balls, {contested} as contested, specificity, trace, "
                         "tiers, count, source_id from rules"))
    pairs = {(r["robot"], r["ball"]) for r in db.query(
        f"select distinct robot, ball from conditions where {occupied} = '' and free = '' "
        f"and not {contested} and {teammates_column(kb._layout)} = ''")}
    any_pairs = {(r["robot"], r["ball"]) for r in db.query(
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
    sources = Counter(s["kind"] for s in db.query(
        "select s.kind from rules r join sources s on s.id = r.source_id"))
    return {
        "path": str(kb.path),
        "schema_version": kb.schema_version,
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

"""How the knowledge base writes a field and a condition in its columns.

A rule's condition is stored exploded, one row per ball home: ``(robot, ball,
contested, occupied, free, teammates)``, the homes as sorted space-separated numbers
and ``contested`` as 0 or 1. That tuple (a :data:`ConditionKey`) is what every index,
look-up, conflict check and diff compares.
"""

from __future__ import annotations

from collections.abc import Iterable

from ..field import Field
from ..lang.syntax import Condition

__all__ = ["ConditionKey", "field_text", "parse_field_text", "same_field", "homes_text",
           "condition_key", "condition_keys", "key_condition", "key_columns",
           "teammates_column", "condition_shown"]

ConditionKey = tuple[int, int, int, str, str, str]
"""``(robot, ball, contested, occupied, free, teammates)``: one exploded condition."""


def field_text(f: Field) -> str:
    """``4x4 goal 2 3``: how a field is recorded in ``meta``."""
    return f"{f.width}x{f.height} goal {' '.join(map(str, f.goals))}"


def parse_field_text(text: str) -> Field:
    """The inverse of :func:`field_text` (``ValueError`` for anything else)."""
    size, _, goals = text.partition(" goal ")
    w, _, h = size.partition("x")
    return Field(int(w), int(h), tuple(int(g) for g in goals.split()) or None)


def same_field(a: Field, b: Field) -> bool:
    """Fields equal as fields: size and goal homes (however the goals were given)."""
    return (a.width, a.height, a.goals) == (b.width, b.height, b.goals)


def homes_text(values: Iterable[int]) -> str:
    """``2 6``: homes as a column holds them, sorted, each once."""
    return " ".join(map(str, sorted(set(values))))


def condition_key(condition: Condition, ball: int) -> ConditionKey:
    """``condition`` for the ball home ``ball``, as the KB indexes it."""
    return (condition.robot, ball, int(condition.contested), homes_text(condition.occupied),
            homes_text(condition.free), homes_text(condition.teammates))


def condition_keys(condition: Condition) -> list[ConditionKey]:
    """One :func:`condition_key` per distinct ball home of ``condition``, in its order."""
    c = condition
    contested = 1 if c.contested else 0
    occupied = homes_text(c.occupied) if c.occupied else ""
    free = homes_text(c.free) if c.free else ""
    mates = homes_text(c.teammates) if c.teammates else ""
    balls = c.balls
    if len(balls) == 1:
        return [(c.robot, balls[0], contested, occupied, free, mates)]
    return list(dict.fromkeys((c.robot, b, contested, occupied, free, mates) for b in balls))


def key_condition(key: ConditionKey) -> Condition:
    """The one-ball condition of a :func:`condition_key` (``ValueError`` for anything else)."""
    robot, ball, contested, occupied, free, mates = key
    words = (*occupied.split(), *free.split(), *mates.split())
    if contested not in (0, 1) or not all(w.isdigit() and w.isascii() for w in words):
        raise ValueError(f"not a condition: {key!r}")
    return Condition(robot, (ball,), tuple(map(int, occupied.split())),
                     tuple(map(int, free.split())), contested=bool(contested),
                     teammates=tuple(map(int, mates.split())))


def key_columns(version: int, table: str = "") -> tuple[str, str]:
    """SQL of the ``contested`` and ``occupied`` of a ``conditions`` or ``rules`` row in
    a file of schema ``version`` (``table``: the alias the query gives the table).

    Before version 3 a contested condition was the word ``contested`` opening the
    ``occupied`` column (``contested 3``); a file opened read-only is read as it is,
    so its columns are read through these expressions."""
    t = f"{table}." if table else ""
    if version >= 3:
        return f"{t}contested", f"{t}occupied"
    return (f"({t}occupied = 'contested' or {t}occupied like 'contested %')",
            f"(case when {t}occupied = 'contested' then '' when {t}occupied like "
            f"'contested %' then substr({t}occupied, 11) else {t}occupied end)")


def teammates_column(version: int, table: str = "") -> str:
    """SQL of the ``teammates`` of a ``conditions`` or ``rules`` row in a file of schema
    ``version``: before version 4 no condition named teammates (a file opened
    read-only is read as it is)."""
    return f"{table}.teammates" if table and version >= 4 else (
        "teammates" if version >= 4 else "''")


def condition_shown(columns: Iterable[object]) -> str:
    """A condition as its columns give it, ``(robot, balls, contested, teammates,
    occupied, free)``, in the words of a rule file: ``robot 1 ball 12 occupied 2 6``."""
    robot, balls, contested, mates, occupied, free = columns
    words = [f"robot {robot} ball {balls}"]
    words += ["contested"] if contested else []
    words += [f"teammates {mates}"] if mates else []
    words += [f"occupied {occupied}"] if occupied else []
    words += [f"free {free}"] if free else []
    return " ".join(words)

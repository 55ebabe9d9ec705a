"""Mirror rules left to right, measure a rule file's symmetry, and reflect it to the whole field.

The paper's first innovation (Section 1; Section 5, initiative 1) is "removing half
of the field symmetrically, and generalising the eligibility traces obtained to the
whole field". It gives no procedure; this module is ours.

**Mirroring.** :func:`mirror_rule` maps every home of a rule through
:meth:`etkb.field.Field.mirror`: the robot, the ball homes, the occupied and free
homes, every trace home, and each joint ``a<>b`` homewise to ``m(a)<>m(b)``. The
ranking, the tie groups, the blocks, the count and the comment are kept; lists keep
their order, so mirroring twice gives back the same tree (an involution).

*Tie groups keep their printed order, homewise mirrored; they are not reversed.*
The engine takes the first free home of a tie scanning right to left in printed
order (the paper: "the agent moves from right to left in these homes"), so the
printed order is a preference, not a direction on the field. Row 3, robot 1 ball
12, ``<u>6-2</u>-5`` prefers 2 over 6; its mirror, robot 4 ball 9, must prefer
m(2) = 3 over m(6) = 7, which ``<u>7-3</u>-8`` does and the reversed
``<u>3-7</u>-8`` would not. With the order kept, the engine's decision on the
mirrored file in the mirrored situation is the mirror of its decision on the
original (``tests/test_transform.py`` checks it for every paper row).

>>> from etkb.lang.parser import parse_rule
>>> from etkb.lang.printer import format_rule
>>> format_rule(mirror_rule(parse_rule("row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2")))
'row 3: robot 4 ball 9 -> <u>7-3</u>-8 count 2×1=2'

**Symmetry.** :func:`symmetry` pairs every condition with its mirror condition and
says whether the one rule's trace, mirrored, equals the other's exactly, in ranking
only (the same destination homes in the same printed order, tie groups and blocks
ignored), or not at all.

**The whole field.** :func:`reflect_rule_file` writes a half field's rules on the
whole field of ``2 * height`` rows through :meth:`etkb.field.Field.reflect`: the
rules of the side that attacks the far goal, in the far half.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Literal

from ..field import Field
from .lint import field_of
from .printer import format_trace
from .syntax import (
    Block,
    Comment,
    Condition,
    Entry,
    FieldHeader,
    Goal,
    Home,
    Item,
    Joint,
    Pass,
    Rule,
    RuleFile,
    Step,
    Tie,
    Trace,
)
from .tiers import tiers as trace_tiers

__all__ = [
    "mirror_trace", "mirror_condition", "mirror_rule", "mirror_rule_file", "mirror_tiers",
    "reflect_rule_file", "whole_field", "Agreement", "AGREEMENTS", "ConditionKey",
    "MirrorPair", "SymmetryReport", "condition_keys", "mirror_key", "symmetry",
]

Tiers = tuple[tuple[int, ...], ...]
HomeMap = Callable[[int], int]


# -- mapping a tree homewise ----------------------------------------------------


def _checked(field: Field, fn: HomeMap, what: str) -> HomeMap:
    """``fn`` with a ValueError that names the home's role and the field."""
    def map_home(home: int) -> int:
        if not field.contains(home):
            raise ValueError(f"{what} must name homes 1..{field.size} of the "
                             f"{field.width}x{field.height} field, actual value: {home!r}")
        return fn(home)
    return map_home


def _map_step(step: Step, m: HomeMap) -> Step:
    if isinstance(step, Home):
        return Home(m(step.number))
    if isinstance(step, Pass):
        return Pass(m(step.first), m(step.second))
    return Joint(m(step.first), m(step.second))


def _map_item(item: Item, m: HomeMap) -> Item:
    if isinstance(item, (Home, Joint, Pass)):
        return _map_step(item, m)
    if isinstance(item, Tie):
        # Printed order kept: the right-to-left scan then prefers the mirrored home of
        # the one it preferred before (see the module doc).
        return Tie(tuple(_map_step(s, m) for s in item.members))
    if isinstance(item, Block):
        return Block(tuple(_map_item(i, m) for i in item.items))  # type: ignore[misc]
    if isinstance(item, Goal):
        return Goal()
    raise TypeError(f"not a trace item: {item!r}")


def _map_trace(trace: Trace, m: HomeMap) -> Trace:
    return Trace(tuple(_map_item(i, m) for i in trace.items))


def _map_condition(condition: Condition, m: HomeMap) -> Condition:
    return Condition(m(condition.robot), tuple(map(m, condition.balls)),
                     tuple(map(m, condition.occupied)), tuple(map(m, condition.free)),
                     contested=condition.contested,
                     teammates=tuple(map(m, condition.teammates)))


def _map_rule(rule: Rule, m: HomeMap, keep_ids: bool) -> Rule:
    return Rule(_map_condition(rule.condition, m), _map_trace(rule.trace, m),
                rule.id if keep_ids else None, rule.count, rule.comment)


def _rule_name(rule: Rule) -> str:
    return "rule" if rule.id is None else f"row {rule.id}"


# -- mirroring ------------------------------------------------------------------


def mirror_trace(trace: Trace, field: Field) -> Trace:
    """``trace`` with every home mirrored left to right; ranking and ties kept."""
    return _map_trace(trace, _checked(field, field.mirror, "trace"))


def mirror_condition(condition: Condition, field: Field) -> Condition:
    """``condition`` with robot, ball, occupied and free homes mirrored, in their order."""
    return _map_condition(condition, _checked(field, field.mirror, "condition"))


def mirror_rule(rule: Rule, field: Field | None = None, *, keep_ids: bool = True) -> Rule:
    """The left-right mirror image of ``rule`` on ``field`` (the paper's 4 x 4 by default).

    ``keep_ids=False`` drops the row number (the mirrored row is not the paper's row).
    Raises ``ValueError`` when the rule names a home off the field.
    """
    field = field or Field()
    if not isinstance(rule, Rule):
        raise ValueError(f"rule must be a Rule, actual value: {rule!r}")
    return _map_rule(rule, _checked(field, field.mirror, _rule_name(rule)), keep_ids)


def _mirror_header(header: FieldHeader, field: Field) -> FieldHeader:
    m = _checked(field, field.mirror, "the field header's goal homes")
    # The mirror reverses the goal row, so reversing the list keeps `goal 2 3` ascending
    # and mirroring twice still gives the list back.
    return FieldHeader(header.width, header.height, tuple(map(m, reversed(header.goals))))


def mirror_rule_file(rule_file: RuleFile, *, keep_ids: bool = True) -> RuleFile:
    """Every rule of ``rule_file`` mirrored on the field of its header; the rest kept.

    Comments and blank lines stay where they are, the header's goal homes are
    mirrored too (they are the same set on a field whose goal is centred), and
    ``mirror_rule_file(mirror_rule_file(f)) == f``. Raises ``ValueError`` for a header
    that describes no field or a home off the field.
    """
    field = field_of(rule_file)
    entries: list[Entry] = []
    for entry in rule_file.entries:
        if isinstance(entry, Rule):
            entries.append(mirror_rule(entry, field, keep_ids=keep_ids))
        elif isinstance(entry, FieldHeader):
            entries.append(_mirror_header(entry, field))
        else:
            entries.append(dataclasses.replace(entry, span=None))
    return RuleFile(tuple(entries))


def mirror_tiers(field: Field, tiers: Tiers) -> Tiers:
    """Ranked tiers of destination homes, every home mirrored, order kept."""
    return tuple(tuple(field.mirror(h) for h in tier) for tier in tiers)


# -- symmetry -------------------------------------------------------------------

Agreement = Literal["exact", "ranking", "differ"]
AGREEMENTS: tuple[Agreement, ...] = ("exact", "ranking", "differ")

ConditionKey = tuple[int, int, tuple[int, ...], tuple[int, ...]]
"""``(robot, ball, occupied, free)``, occupancy sorted: one situation a rule names."""


def condition_keys(rule: Rule) -> tuple[ConditionKey, ...]:
    """One key per ball home of the rule (a merged row names several conditions)."""
    c = rule.condition
    occupied, free = tuple(sorted(set(c.occupied))), tuple(sorted(set(c.free)))
    return tuple((c.robot, b, occupied, free) for b in c.balls)


def mirror_key(field: Field, key: ConditionKey) -> ConditionKey:
    """The condition key of the mirror situation."""
    robot, ball, occupied, free = key
    return (field.mirror(robot), field.mirror(ball), tuple(sorted(field.mirror_all(occupied))),
            tuple(sorted(field.mirror_all(free))))


def _key_dict(key: ConditionKey) -> dict[str, object]:
    return {"robot": key[0], "ball": key[1], "occupied": list(key[2]), "free": list(key[3])}


@dataclass(frozen=True)
class MirrorPair:
    """A condition, its mirror condition, the rule each is answered by, and how they agree.

    ``agreement``: ``exact`` when the first rule's trace, mirrored, is the second's
    (ties in the same printed order); ``ranking`` when, tie groups ignored, the two
    name the same destination homes in the same printed order (they group them into
    ties or blocks differently, or write a joint the other way round); ``differ``
    otherwise. The printed order inside a tie is part of the ranking: the engine
    reads it as a preference. ``same_tiers`` says whether the ranked tiers agree as
    an ordered list of sets (the order inside a tie aside): the two rules consider
    the same homes equal, whatever their preference among them.
    """

    condition: ConditionKey
    mirror: ConditionKey
    rule: Rule
    other: Rule
    agreement: Agreement
    same_tiers: bool

    def as_dict(self) -> dict[str, object]:
        return {"condition": _key_dict(self.condition), "mirror": _key_dict(self.mirror),
                "row": self.rule.id, "mirror_row": self.other.id,
                "trace": format_trace(self.rule.trace, "plain"),
                "mirror_trace": format_trace(self.other.trace, "plain"),
                "agreement": self.agreement, "same_tiers": self.same_tiers}


@dataclass(frozen=True)
class SymmetryReport:
    """Every mirror pair of a rule file, and the conditions whose mirror has no rule."""

    field: Field
    pairs: tuple[MirrorPair, ...]
    unpaired: tuple[ConditionKey, ...]

    def count(self, agreement: Agreement) -> int:
        return sum(p.agreement == agreement for p in self.pairs)

    def summary(self) -> dict[str, int]:
        """Headline figures: pairs, each agreement, pairs with the same tiers, unpaired."""
        return {"pairs": len(self.pairs), **{a: self.count(a) for a in AGREEMENTS},
                "same_tiers": sum(p.same_tiers for p in self.pairs),
                "unpaired": len(self.unpaired)}

    def as_dict(self) -> dict[str, object]:
        return {"field": f"{self.field.width}x{self.field.height}", **self.summary(),
                "mirror_pairs": [p.as_dict() for p in self.pairs],
                "unpaired_conditions": [_key_dict(k) for k in self.unpaired]}


def _flat(t: Tiers) -> tuple[int, ...]:
    return tuple(h for tier in t for h in tier)


def _agreement(field: Field, rule: Rule, other: Rule, mirror_robot: int
               ) -> tuple[Agreement, bool]:
    mirrored = mirror_trace(rule.trace, field)
    mine = trace_tiers(mirrored, mirror_robot)
    theirs = trace_tiers(other.trace, mirror_robot)
    same_tiers = tuple(map(frozenset, mine)) == tuple(map(frozenset, theirs))
    if mirrored == other.trace:
        return "exact", True
    if mirrored.is_goal == other.trace.is_goal and _flat(mine) == _flat(theirs):
        return "ranking", same_tiers
    return "differ", same_tiers


def symmetry(rule_file: RuleFile) -> SymmetryReport:
    """Pair each condition of ``rule_file`` with its mirror condition and compare traces.

    A condition is one ball home of a rule with its occupancy. Where several rules
    name one condition, the first in the file answers it (the engine's choice among
    equally specific rules). Each unordered pair is listed once, the condition that
    comes first in the file first; a condition that is its own mirror (on the middle
    column of a field of odd width) pairs with itself. Raises ``ValueError`` for a
    header that describes no field or a home off the field.
    """
    field = field_of(rule_file)
    first: dict[ConditionKey, Rule] = {}
    for rule in rule_file.rules:
        for key in condition_keys(rule):
            if not all(field.contains(h) for h in (key[0], key[1], *key[2], *key[3])):
                raise ValueError(f"rule_file must name homes 1..{field.size} of the "
                                 f"{field.width}x{field.height} field, actual value: "
                                 f"{_rule_name(rule)} (robot {key[0]} ball {key[1]})")
            first.setdefault(key, rule)
    pairs: list[MirrorPair] = []
    unpaired: list[ConditionKey] = []
    done: set[ConditionKey] = set()
    for key, rule in first.items():
        if key in done:
            continue
        mk = mirror_key(field, key)
        done.update((key, mk))
        other = first.get(mk)
        if other is None:
            unpaired.append(key)
            continue
        agreement, same_tiers = _agreement(field, rule, other, mk[0])
        pairs.append(MirrorPair(key, mk, rule, other, agreement, same_tiers))
    return SymmetryReport(field, tuple(pairs), tuple(unpaired))


# -- the whole field ------------------------------------------------------------


def whole_field(field: Field) -> Field:
    """The whole field: ``2 * height`` rows, numbered on from the half field's goal line."""
    return Field(field.width, 2 * field.height, field.goals)


def _header_comments(field: Field) -> Iterable[Comment]:
    whole = whole_field(field)
    far = "-".join(map(str, sorted(field.reflect(g) for g in field.goals)))
    lines = (
        f" Whole field {whole.width}x{whole.height}: the {field.width}x{field.height} half "
        "field's rules reflected",
        f" across the halfway line (home h in row r goes to row {2 * field.height - 1}-r). "
        f"They hold in the far",
        f" half, homes {field.size + 1}..{whole.size}, for the side attacking the far goal "
        f"(homes {far}).",
        " A field header names only goal homes of the first row, so the header below",
        " declares the near goal: lint reports the Goal rows as E205 and the engine does",
        " not score with them. The near half's rules are the half-field file's own.",
    )
    return (Comment(text) for text in lines)


def reflect_rule_file(rule_file: RuleFile, *, keep_ids: bool = True) -> RuleFile:
    """The half field's rules written on the whole field by :meth:`Field.reflect`.

    The whole field has ``2 * height`` rows numbered on from the half field's goal
    line, so the reflected rules sit in the far half and attack the far goal: they
    are the same policy for the side that plays towards the other goal (for the
    opponents, that is a reflection, not a rotation: their left and right are
    swapped, which matters only where the rules are not left-right symmetric, see
    :func:`symmetry`). Comment lines explaining this open the file; the header
    declares the whole field. Raises ``ValueError`` like :func:`mirror_rule_file`.
    """
    field = field_of(rule_file)
    whole = whole_field(field)
    m = _checked(field, field.reflect, "the rule file")
    entries: list[Entry] = list(_header_comments(field))
    header_written = False
    for entry in rule_file.entries:
        if isinstance(entry, Rule):
            if not header_written:
                entries.append(FieldHeader(whole.width, whole.height, whole.goals))
                header_written = True
            entries.append(_map_rule(entry, m, keep_ids))
        elif isinstance(entry, FieldHeader):
            if not header_written:
                entries.append(FieldHeader(whole.width, whole.height, whole.goals))
                header_written = True
        else:
            entries.append(dataclasses.replace(entry, span=None))
    if not header_written:
        entries.append(FieldHeader(whole.width, whole.height, whole.goals))
    return RuleFile(tuple(entries))

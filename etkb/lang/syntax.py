"""The abstract syntax of the trace language (paper: Tables 2-17).

Every node is a frozen dataclass; children are tuples; source positions live in
``span`` and take no part in equality, so two trees compare by meaning. The
grammar (``grammar/trace.lark``) builds these nodes and :mod:`etkb.lang.printer`
prints them back.

A trace ranks candidate homes::

    2-3-(7-5-1<>6-10-11-9)
    | |  '--------------'  a Block: the tail, descending left to right
    | '- Home 3
    '- Home 2                (1<>6 is a Joint: ball and robot swap homes)

    <u>6-2</u>-5             a Tie of 6 and 2, then Home 5

    7>9-11-10                a Pass from 7 to the teammate's home 9, then Home 11, 10
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TypeAlias

__all__ = [
    "Span", "Home", "Joint", "Pass", "Tie", "Block", "Goal", "Trace",
    "Num", "Group", "Sum", "Product", "Count",
    "Condition", "Rule", "FieldHeader", "Comment", "Blank", "RuleFile",
    "Step", "Item", "Expr", "Entry",
]


@dataclass(frozen=True, slots=True)
class Span:
    """Where a node stands in its source: 1-based line and column, end exclusive."""

    line: int
    column: int
    end_line: int
    end_column: int


def _span() -> Span | None:
    return field(default=None, compare=False, repr=False)  # type: ignore[return-value]


# -- traces ------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Home:
    """A place home: where the robot goes, or where it dribbles the ball."""

    number: int
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Joint:
    """``a<>b``: the ball and the robot swap homes ({a, b} = {robot, ball})."""

    first: int
    second: int
    span: Span | None = _span()

    @property
    def homes(self) -> frozenset[int]:
        return frozenset((self.first, self.second))


@dataclass(frozen=True, slots=True)
class Pass:
    """``a>b``: the ball goes alone from ``a`` (the ball's home, where the robot holds
    it) to ``b``, a teammate's home the condition names; the robot stays."""

    first: int
    second: int
    span: Span | None = _span()


Step: TypeAlias = Home | Joint | Pass


@dataclass(frozen=True, slots=True)
class Tie:
    """Homes of equal cumulative reward; the order among them is decided at run time."""

    members: tuple[Step, ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Block:
    """``( ... )``: a tail whose cumulative reward descends left to right."""

    items: tuple[Step | Tie, ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Goal:
    """``Goal``: the ball lies in a goal home next to the robot; score."""

    span: Span | None = _span()


Item: TypeAlias = Home | Joint | Pass | Tie | Block | Goal


@dataclass(frozen=True, slots=True)
class Trace:
    """An eligibility trace: items in rank order. ``Goal`` stands alone."""

    items: tuple[Item, ...]
    span: Span | None = _span()

    @property
    def is_goal(self) -> bool:
        return len(self.items) == 1 and isinstance(self.items[0], Goal)

    def steps(self) -> tuple[Step, ...]:
        """Every home and joint move in printed order, ties and blocks opened."""
        out: list[Step] = []
        for item in self.items:
            if isinstance(item, (Home, Joint, Pass)):
                out.append(item)
            elif isinstance(item, Tie):
                out.extend(item.members)
            elif isinstance(item, Block):
                for sub in item.items:
                    out.extend(sub.members if isinstance(sub, Tie) else (sub,))
        return tuple(out)

    def ranked(self) -> tuple[tuple[Step, ...], ...]:
        """The trace as ranked tiers: each tie one tier, every other step a tier of one."""
        tiers: list[tuple[Step, ...]] = []
        for item in self.items:
            if isinstance(item, (Home, Joint, Pass)):
                tiers.append((item,))
            elif isinstance(item, Tie):
                tiers.append(item.members)
            elif isinstance(item, Block):
                for sub in item.items:
                    tiers.append(sub.members if isinstance(sub, Tie) else (sub,))
        return tuple(tiers)

    def passes(self) -> tuple[Pass, ...]:
        """Every pass step, in printed order."""
        return tuple(s for s in self.steps() if isinstance(s, Pass))

    def ties(self) -> tuple[Tie, ...]:
        """Every tie group, in printed order (inside blocks too)."""
        out: list[Tie] = []
        for item in self.items:
            if isinstance(item, Tie):
                out.append(item)
            elif isinstance(item, Block):
                out.extend(sub for sub in item.items if isinstance(sub, Tie))
        return tuple(out)


# -- count expressions -------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Num:
    value: int
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Group:
    """A parenthesised sub-expression, kept because the paper prints it."""

    inner: Expr
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Sum:
    terms: tuple[Expr, ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Product:
    factors: tuple[Expr, ...]
    span: Span | None = _span()


Expr: TypeAlias = Num | Group | Sum | Product


def evaluate(expr: Expr) -> int:
    """The value of a count expression."""
    if isinstance(expr, Num):
        return expr.value
    if isinstance(expr, Group):
        return evaluate(expr.inner)
    if isinstance(expr, Sum):
        return sum(evaluate(t) for t in expr.terms)
    value = 1
    for f in expr.factors:
        value *= evaluate(f)
    return value


@dataclass(frozen=True, slots=True)
class Count:
    """The count column: ``1``, ``2×1=2`` or ``(1+1)×(2×1)=4``."""

    total: int
    expr: Expr | None = None
    span: Span | None = _span()

    @property
    def value(self) -> int:
        """What the expression evaluates to (the total when there is none)."""
        return self.total if self.expr is None else evaluate(self.expr)


# -- rules and rule files ----------------------------------------------------


@dataclass(frozen=True, slots=True)
class Condition:
    """When a rule applies: robot home, ball home(s), the contested ball, teammates and
    occupancy.

    ``occupied`` homes must hold an obstacle and ``free`` homes must not, for the
    rule to match; a rule with neither is general. ``contested``: the rule applies
    only when the ball is contested (a rival in the ball's home or next to it), and
    then it beats every rule without the word. A robot home that is the one ball
    home (``robot 7 ball 7``) is the robot on the ball's home. ``teammates``: a
    teammate stands on each of these homes (the homes a pass step may go to); a rule
    naming teammates holds only when they are there, and then beats every rule that
    names fewer.
    """

    robot: int
    balls: tuple[int, ...]
    occupied: tuple[int, ...] = ()
    free: tuple[int, ...] = ()
    span: Span | None = _span()
    contested: bool = False
    teammates: tuple[int, ...] = ()

    @property
    def specificity(self) -> int:
        """How many occupancy facts the condition asks for; more specific wins.

        The contested ball is not counted here: it ranks above any number of
        occupancy facts (:attr:`precedence`)."""
        return len(self.occupied) + len(self.free)

    @property
    def precedence(self) -> tuple[int, int, int]:
        """``(teammates, contested, specificity)``: of the rules that hold, the highest
        decides. A rule naming teammates (a pass is open) beats every rule naming fewer;
        a rule naming none has ``(contested, specificity)`` as before."""
        return (len(self.teammates), int(self.contested), len(self.occupied) + len(self.free))

    @property
    def on_ball(self) -> bool:
        """The robot on the ball's home: ``robot 7 ball 7``."""
        return self.balls == (self.robot,)


@dataclass(frozen=True, slots=True)
class Rule:
    """One row: ``row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2``."""

    condition: Condition
    trace: Trace
    id: int | None = None
    count: Count | None = None
    comment: str | None = None
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class FieldHeader:
    """``field 4x4 goal 2 3``: the field the rules are written for."""

    width: int
    height: int
    goals: tuple[int, ...] = ()
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Comment:
    """A whole-line comment, text after ``#`` kept verbatim."""

    text: str
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Blank:
    """An empty line, kept so that formatting keeps a file's paragraphs."""

    span: Span | None = _span()


Entry: TypeAlias = FieldHeader | Rule | Comment | Blank


@dataclass(frozen=True, slots=True)
class RuleFile:
    """A whole rule file, line by line."""

    entries: tuple[Entry, ...]
    path: str | None = field(default=None, compare=False)

    @property
    def header(self) -> FieldHeader | None:
        for e in self.entries:
            if isinstance(e, FieldHeader):
                return e
        return None

    @property
    def rules(self) -> tuple[Rule, ...]:
        return tuple(e for e in self.entries if isinstance(e, Rule))

"""The abstract syntax of the trace language (paper: Tables 2-17).

Every node is a frozen dataclass; children are tuples; source positions live in
``span`` and take no part in equality, so two trees compare by meaning. The
grammar (``grammar/trace.lark``) builds these nodes and :mod:`etkb.lang.printer`
prints them back.

The nodes are made cheaply: ``dataclass(init=False, repr=False, eq=False, slots=True)``
gives the fields, ``dataclasses.fields``, ``replace`` and ``asdict``, and each class
writes its ``__init__`` and :class:`Node` its equality, hash, ``repr``, frozenness and
pickling, from the fields. A frozen dataclass compiles six generated methods at import
(about 0.75 ms a class on Python 3.11), which was most of a short lint's start-up; these
are compiled once into the bytecode. A test checks they behave as the frozen dataclass
would.

A trace ranks candidate homes::

    2-3-(7-5-1<>6-10-11-9)
    | |  '--------------'  a Block: the tail, descending left to right
    | '- Home 3
    '- Home 2                (1<>6 is a Joint: ball and robot swap homes)

    <u>6-2</u>-5             a Tie of 6 and 2, then Home 5

    7>9-11-10                a Pass from 7 to the teammate's home 9, then Home 11, 10
"""

from __future__ import annotations

from dataclasses import FrozenInstanceError, dataclass, field, fields
from operator import attrgetter

TYPE_CHECKING = False  # typing.TYPE_CHECKING, without importing typing
if TYPE_CHECKING:
    from collections.abc import Callable
    from typing import Any, TypeAlias

__all__ = [
    "Span", "Home", "Joint", "Pass", "Tie", "Block", "Goal", "Trace",
    "Num", "Group", "Sum", "Product", "Count",
    "Condition", "Rule", "FieldHeader", "Comment", "Blank", "RuleFile",
    "Step", "Item", "Expr", "Entry", "Node",
]

_set = object.__setattr__


class Node:
    """What every node shares, from its fields (:func:`_node`): equality and hash over the
    fields that compare (not ``span``), the ``repr`` of those shown, assignment refused
    (``dataclasses.FrozenInstanceError``), and pickling."""

    __slots__ = ()
    _key: Callable[[Any], tuple[Any, ...]]
    _shown: tuple[str, ...]
    _names: tuple[str, ...]

    def __eq__(self, other: object) -> bool:
        if other.__class__ is self.__class__:
            return self._key(self) == self._key(other)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self._key(self))

    def __repr__(self) -> str:
        shown = ", ".join(f"{name}={getattr(self, name)!r}" for name in self._shown)
        return f"{self.__class__.__qualname__}({shown})"

    def __setattr__(self, name: str, value: object) -> None:
        raise FrozenInstanceError(f"cannot assign to field {name!r}")

    def __delattr__(self, name: str) -> None:
        raise FrozenInstanceError(f"cannot delete field {name!r}")

    def __getstate__(self) -> tuple[object, ...]:
        return tuple(getattr(self, name) for name in self._names)

    def __setstate__(self, state: tuple[object, ...]) -> None:
        for name, value in zip(self._names, state, strict=True):
            _set(self, name, value)


def _key(names: list[str]) -> Callable[[Any], tuple[Any, ...]]:
    if len(names) > 1:
        return attrgetter(*names)
    if names:
        get = attrgetter(names[0])
        return lambda node: (get(node),)
    return lambda node: ()


if TYPE_CHECKING:
    from typing import TypeVar, dataclass_transform

    _T = TypeVar("_T")

    @dataclass_transform(frozen_default=True, field_specifiers=(field,))
    def _node(cls: type[_T]) -> type[_T]: ...
else:
    def _node(cls):
        """``cls`` (its fields annotated, its ``__init__`` written) as a frozen dataclass."""
        cls = dataclass(init=False, repr=False, eq=False, slots=True)(cls)
        found = fields(cls)
        cls._key = staticmethod(_key([f.name for f in found if f.compare]))
        cls._shown = tuple(f.name for f in found if f.repr)
        cls._names = tuple(f.name for f in found)
        return cls


@_node
class Span(Node):
    """Where a node stands in its source: 1-based line and column, end exclusive."""

    line: int
    column: int
    end_line: int
    end_column: int

    def __init__(self, line: int, column: int, end_line: int, end_column: int) -> None:
        _set(self, "line", line)
        _set(self, "column", column)
        _set(self, "end_line", end_line)
        _set(self, "end_column", end_column)


def _span() -> Span | None:
    return field(default=None, compare=False, repr=False)  # type: ignore[return-value]


# -- traces ------------------------------------------------------------------


@_node
class Home(Node):
    """A place home: where the robot goes, or where it dribbles the ball."""

    number: int
    span: Span | None = _span()

    def __init__(self, number: int, span: Span | None = None) -> None:
        _set(self, "number", number)
        _set(self, "span", span)


@_node
class Joint(Node):
    """``a<>b``: the ball and the robot swap homes ({a, b} = {robot, ball})."""

    first: int
    second: int
    span: Span | None = _span()

    def __init__(self, first: int, second: int, span: Span | None = None) -> None:
        _set(self, "first", first)
        _set(self, "second", second)
        _set(self, "span", span)

    @property
    def homes(self) -> frozenset[int]:
        return frozenset((self.first, self.second))


@_node
class Pass(Node):
    """``a>b``: the ball goes alone from ``a`` (the ball's home, where the robot holds
    it) to ``b``, a teammate's home the condition names; the robot stays."""

    first: int
    second: int
    span: Span | None = _span()

    def __init__(self, first: int, second: int, span: Span | None = None) -> None:
        _set(self, "first", first)
        _set(self, "second", second)
        _set(self, "span", span)


Step: TypeAlias = Home | Joint | Pass


@_node
class Tie(Node):
    """Homes of equal cumulative reward; the order among them is decided at run time."""

    members: tuple[Step, ...]
    span: Span | None = _span()

    def __init__(self, members: tuple[Step, ...], span: Span | None = None) -> None:
        _set(self, "members", members)
        _set(self, "span", span)


@_node
class Block(Node):
    """``( ... )``: a tail whose cumulative reward descends left to right."""

    items: tuple[Step | Tie, ...]
    span: Span | None = _span()

    def __init__(self, items: tuple[Step | Tie, ...], span: Span | None = None) -> None:
        _set(self, "items", items)
        _set(self, "span", span)


@_node
class Goal(Node):
    """``Goal``: the ball lies in a goal home next to the robot; score."""

    span: Span | None = _span()

    def __init__(self, span: Span | None = None) -> None:
        _set(self, "span", span)


Item: TypeAlias = Home | Joint | Pass | Tie | Block | Goal


@_node
class Trace(Node):
    """An eligibility trace: items in rank order. ``Goal`` stands alone."""

    items: tuple[Item, ...]
    span: Span | None = _span()

    def __init__(self, items: tuple[Item, ...], span: Span | None = None) -> None:
        _set(self, "items", items)
        _set(self, "span", span)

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


@_node
class Num(Node):
    """A number of a count expression."""
    value: int
    span: Span | None = _span()

    def __init__(self, value: int, span: Span | None = None) -> None:
        _set(self, "value", value)
        _set(self, "span", span)


@_node
class Group(Node):
    """A parenthesised sub-expression, kept because the paper prints it."""

    inner: Expr
    span: Span | None = _span()

    def __init__(self, inner: Expr, span: Span | None = None) -> None:
        _set(self, "inner", inner)
        _set(self, "span", span)


@_node
class Sum(Node):
    """Terms added: ``(1+1)``'s inside."""
    terms: tuple[Expr, ...]
    span: Span | None = _span()

    def __init__(self, terms: tuple[Expr, ...], span: Span | None = None) -> None:
        _set(self, "terms", terms)
        _set(self, "span", span)


@_node
class Product(Node):
    """Factors multiplied: ``2×1``."""
    factors: tuple[Expr, ...]
    span: Span | None = _span()

    def __init__(self, factors: tuple[Expr, ...], span: Span | None = None) -> None:
        _set(self, "factors", factors)
        _set(self, "span", span)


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


@_node
class Count(Node):
    """The count column: ``1``, ``2×1=2`` or ``(1+1)×(2×1)=4``."""

    total: int
    expr: Expr | None = None
    span: Span | None = _span()

    def __init__(self, total: int, expr: Expr | None = None, span: Span | None = None) -> None:
        _set(self, "total", total)
        _set(self, "expr", expr)
        _set(self, "span", span)

    @property
    def value(self) -> int:
        """What the expression evaluates to (the total when there is none)."""
        return self.total if self.expr is None else evaluate(self.expr)


# -- rules and rule files ----------------------------------------------------


@_node
class Condition(Node):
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

    def __init__(self, robot: int, balls: tuple[int, ...], occupied: tuple[int, ...] = (),
                 free: tuple[int, ...] = (), span: Span | None = None,
                 contested: bool = False, teammates: tuple[int, ...] = ()) -> None:
        _set(self, "robot", robot)
        _set(self, "balls", balls)
        _set(self, "occupied", occupied)
        _set(self, "free", free)
        _set(self, "span", span)
        _set(self, "contested", contested)
        _set(self, "teammates", teammates)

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


@_node
class Rule(Node):
    """One row: ``row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2``."""

    condition: Condition
    trace: Trace
    id: int | None = None
    count: Count | None = None
    comment: str | None = None
    span: Span | None = _span()

    def __init__(self, condition: Condition, trace: Trace, id: int | None = None,
                 count: Count | None = None, comment: str | None = None,
                 span: Span | None = None) -> None:
        _set(self, "condition", condition)
        _set(self, "trace", trace)
        _set(self, "id", id)
        _set(self, "count", count)
        _set(self, "comment", comment)
        _set(self, "span", span)


@_node
class FieldHeader(Node):
    """``field 4x4 goal 2 3``: the field the rules are written for."""

    width: int
    height: int
    goals: tuple[int, ...] = ()
    span: Span | None = _span()

    def __init__(self, width: int, height: int, goals: tuple[int, ...] = (),
                 span: Span | None = None) -> None:
        _set(self, "width", width)
        _set(self, "height", height)
        _set(self, "goals", goals)
        _set(self, "span", span)


@_node
class Comment(Node):
    """A whole-line comment, text after ``#`` kept verbatim."""

    text: str
    span: Span | None = _span()

    def __init__(self, text: str, span: Span | None = None) -> None:
        _set(self, "text", text)
        _set(self, "span", span)


@_node
class Blank(Node):
    """An empty line, kept so that formatting keeps a file's paragraphs."""

    span: Span | None = _span()

    def __init__(self, span: Span | None = None) -> None:
        _set(self, "span", span)


Entry: TypeAlias = FieldHeader | Rule | Comment | Blank


@_node
class RuleFile(Node):
    """A whole rule file, line by line."""

    entries: tuple[Entry, ...]
    path: str | None = field(default=None, compare=False)

    def __init__(self, entries: tuple[Entry, ...], path: str | None = None) -> None:
        _set(self, "entries", entries)
        _set(self, "path", path)

    @property
    def header(self) -> FieldHeader | None:
        for e in self.entries:
            if isinstance(e, FieldHeader):
                return e
        return None

    @property
    def rules(self) -> tuple[Rule, ...]:
        return tuple(e for e in self.entries if isinstance(e, Rule))

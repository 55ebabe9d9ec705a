"""The inference engine: facts in (robot, ball, occupied homes), a move out.

The paper's second and third stages (Section 4) read a trace as a ranking of the
homes a robot may move to next. The engine applies that reading:

* A trace is a sequence of ranked **tiers** (:meth:`etkb.lang.syntax.Trace.ranked`):
  every tie group is one tier, every other step a tier of one. The first tier with
  a free home wins.
* Inside a tie the homes are scanned **right to left** in printed order and the
  first empty one is taken: the paper's "right-to-left prioritization of the place
  homes not currently occupied". Row 3, ``<u>6-2</u>-5``: 2 if it is empty, else
  6, else 5.
* When the robot is **not next to** the ball a tier home is where the robot walks.
  When it **is next to** the ball a tier home is where it dribbles the ball, and the
  robot takes the ball's old home. A joint ``a<>b`` swaps them: the ball goes to the
  robot's home and the robot to the ball's (always legal, both homes are theirs).
  ``Goal`` scores.
* A rule whose condition says ``contested`` holds only when the caller says the
  ball is contested (``decide(..., contested=True)``: a rival in the ball's home or
  next to it), and then it beats every rule without the word, whatever their
  occupancy; among contested rules (and among the others) occupancy decides as
  follows.
* The robot on the ball's home (``robot 7 ball 7``) reads its trace as the robot
  next to the ball does: a home is where it dribbles the ball, and the robot stays
  in its home, now beside the ball; ``Goal`` scores from a goal home; a joint has
  nothing to swap. Without such a rule it is a fact with no move
  (:attr:`Decision.on_ball`).
* A rule whose condition names occupied or free homes beats a general rule for the
  same robot and ball: among the rules whose condition holds, the most specific
  decides, and only it (a blocked specific rule does not fall back to a general one;
  that situation is a miss for :class:`etkb.decide.learning.LearningDecider`). Two matching
  rules of equal specificity are a lint error; the engine takes the first in order.
* Steps a trace cannot mean on this field (a home that is not a neighbour of the
  mover, a joint that is not {robot, ball}) are never chosen; the linter reports them.

Every possible outcome is numbered once, when the engine is made, so a query is a
table look-up and a short scan; the :class:`Decision` behind an outcome is made the
first time a query reaches it and kept (one object per outcome), and
:attr:`Decision.explanation` is written only when asked for. A robot and ball with
many occupancy-conditioned rules get a table of the outcome of every occupancy
pattern of the homes their rules name, so a query costs the same whatever the number
of rules; rules with the same trace for the same robot and ball share one reading of
it; adding rules rebuilds only their conditions (:meth:`Engine.extended`).

>>> from etkb.lang.parser import parse_rule_file
>>> engine = Engine.from_rule_file(parse_rule_file(
...     "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\\n"
...     "row 19: robot 2 ball 6 -> 2<>6-(3-7-11-10-5-9) count 1\\n"))
>>> engine.decide(1, 12).robot_to, engine.decide(1, 12, occupied=[2]).robot_to
(2, 6)
>>> engine.decide(1, 12, occupied=[2, 6]).robot_to
5
>>> d = engine.decide(2, 6)
>>> d.ball_to, d.robot_to
(2, 6)
"""

from __future__ import annotations

import array
import numbers
import operator
import threading
import weakref
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Literal, overload

import numpy as np

from ..field import DEFAULT_FIELD, MAX_FIELD_HOMES, Field
from ..files import display_path, openable_path
from ..kb.store import KnowledgeBase
from ..lang.parser import load_rule_file, paused_gc
from ..lang.printer import format_condition, format_trace
from ..lang.syntax import Goal, Home, Joint, Rule, RuleFile, Step, Trace
from ..validate import whole
from . import kernels

__all__ = ["Decision", "Engine", "EngineRule", "BatchDecisions", "occupied_mask",
           "occupancy_words", "Move", "Target", "destination_tiers"]

Move = Literal["walk", "dribble", "joint", "goal", "none"]

_BY_KB: weakref.WeakKeyDictionary[KnowledgeBase, _Cached] = weakref.WeakKeyDictionary()
"""The engine last built over each open knowledge base, with the KB version it saw."""


@dataclass(frozen=True)
class EngineRule:
    """A rule as the engine holds it: the rule, where it was written, and a reference.

    ``ref`` is opaque to the engine; a knowledge base puts its rule id there so that a
    decision can be traced back to its provenance.
    """

    rule: Rule
    file: str | None = None
    line: int | None = None
    ref: int | None = None


@dataclass(frozen=True, eq=False)
class Decision:
    """The answer to one query: the move, the rule that fired, and why.

    ``robot_to`` is where the robot goes (``None`` when there is no legal move);
    ``ball_to`` is where the ball goes, ``None`` when the robot moves without it.
    ``goal`` is true for a ``Goal`` trace (the ball lies in a goal home next to the
    robot: score). ``tier`` is the index (from 0) of the tier that gave the move;
    ``skipped`` the occupied homes passed over before it, in scanning order.

    An engine builds each possible decision once and returns the same object for
    every query that leads to it, so decisions compare by identity.
    """

    robot: int
    ball: int
    legal: bool
    robot_to: int | None
    ball_to: int | None
    goal: bool
    scores: bool
    """the move scores: a ``Goal`` trace, or the ball dribbled into a goal home"""
    move: Move
    rule: Rule | None
    source: tuple[str | None, int | None] | None
    tier: int | None
    skipped: tuple[int, ...]
    ref: int | None = None
    index: int = field(default=-1, repr=False)
    """The outcome's number inside its engine (what the batch API returns)."""
    _tiers: tuple[tuple[int, ...], ...] = field(default=(), repr=False)
    _why_none: str = field(default="", repr=False)

    @property
    def on_ball(self) -> bool:
        """The robot stands on the ball's home: a rule ``robot B ball B`` answers it,
        else it is a fact of the continuous world with no move."""
        return self.robot == self.ball

    @property
    def contested(self) -> bool:
        """The rule that fired is a contested rule (the caller said the ball is contested)."""
        return self.rule is not None and self.rule.condition.contested

    @property
    def rule_id(self) -> int | None:
        """The row number of the rule that fired (``None`` for anonymous or no rule)."""
        return None if self.rule is None else self.rule.id

    @cached_property
    def explanation(self) -> str:
        """Why this move: the condition matched, the tier chosen, homes skipped, ties."""
        return _explain(self)

    def as_dict(self) -> dict[str, object]:
        """A JSON-ready summary (the CLI's ``--json``).

        ``tier`` counts from 1, as the explanation does (the attribute counts from 0);
        ``row`` is the rule's row number in its file (null for a rule written
        ``rule:``, as learned rules are), ``kb_rule`` its knowledge-base id (null
        outside a knowledge base); ``file`` is a path that opens from here.
        """
        file, line = self.source if self.source else (None, None)
        return {
            "robot": self.robot, "ball": self.ball, "legal": self.legal,
            "robot_to": self.robot_to, "ball_to": self.ball_to, "goal": self.goal,
            "scores": self.scores,
            "move": self.move, "row": self.rule_id, "kb_rule": self.ref,
            "condition": None if self.rule is None else format_condition(self.rule.condition),
            "trace": None if self.rule is None else format_trace(self.rule.trace, "plain"),
            "file": None if file is None else openable_path(display_path(file)), "line": line,
            "tier": None if self.tier is None else self.tier + 1, "skipped": list(self.skipped),
            "explanation": self.explanation,
        }


def _name(rule: Rule) -> str:
    return "rule" if rule.id is None else f"row {rule.id}"


def _explain(d: Decision) -> str:
    if d.robot == d.ball and d.rule is None:
        return (f"the robot stands on the ball's home {d.ball}: the discrete model has no such "
                f"situation and no rule names it; read the robot as beside the ball (its "
                f"previous or nearest neighbour home) and decide again")
    if d.rule is None:
        return (f"no rule for robot {d.robot} ball {d.ball}: no legal move "
                f"(the knowledge base has no condition for this situation)")
    where = ""
    if d.source and d.source[0] is not None:

        shown = openable_path(display_path(d.source[0]))
        where = f" ({shown}:{d.source[1]})" if d.source[1] else f" ({shown})"
    elif d.ref is not None:
        where = f" (knowledge-base rule {d.ref})"
    cond = format_condition(d.rule.condition)
    lines = [f"condition: {cond} matched {_name(d.rule)}{where}"]
    if d.rule.condition.contested:
        lines.append("  the ball is contested, so this contested rule beats every rule "
                     "without the word")
    spec = d.rule.condition.specificity
    if spec:
        lines.append(f"  the rule names {spec} occupancy fact(s), so it beats a general rule")
    lines.append(f"trace: {format_trace(d.rule.trace, 'plain')}")
    if d.skipped:
        lines.append("skipped as occupied: " + ", ".join(map(str, d.skipped)))
    if not d.legal:
        lines.append(f"no legal move: {d._why_none}")
        return "\n".join(lines)
    assert d.tier is not None
    tier = d._tiers[d.tier] if d.tier < len(d._tiers) else ()
    if d.move == "goal":
        lines.append(f"tier 1 (Goal): the ball lies in goal home {d.ball}; score")
        return "\n".join(lines)
    if d.move == "joint":
        lines.append(f"tier {d.tier + 1}: joint move {d.robot}<>{d.ball}: the ball goes to "
                     f"{d.ball_to}, the robot to {d.robot_to}")
    elif d.move == "dribble" and d.robot == d.ball:
        lines.append(f"tier {d.tier + 1}: the robot stands on the ball's home, so it dribbles "
                     f"the ball to {d.ball_to} and stays in home {d.robot_to}, beside it")
    elif d.move == "dribble":
        lines.append(f"tier {d.tier + 1}: the robot is next to the ball, so it dribbles the ball "
                     f"to {d.ball_to} and takes the ball's home {d.robot_to}")
    else:
        lines.append(f"tier {d.tier + 1}: the robot walks to {d.robot_to}")
    if d.scores:
        lines.append(f"the ball enters goal home {d.ball_to}: this move scores")
    if len(tier) > 1:
        target = d.ball_to if d.move == "dribble" else d.robot_to
        order = " then ".join(map(str, reversed(tier)))
        lines.append(f"tie: {'-'.join(map(str, tier))} have equal cumulative reward; scanning "
                     f"right to left ({order}), {target} is the first empty home")
    return "\n".join(lines)


def occupied_mask(homes: Iterable[int], size: int = MAX_FIELD_HOMES) -> int:
    """The bit mask the batch API takes: bit ``h - 1`` set for each occupied home ``h``.

    Each home must be a whole number 1..``size`` (by default the most homes a field may
    have), else ``ValueError`` naming ``homes``: the mask never grows past the field.

    >>> occupied_mask([1, 3]), occupied_mask(np.array([16]), 16)
    (5, 32768)
    """
    size = whole(size, "size", low=1, high=MAX_FIELD_HOMES)
    mask = 0
    for h in _homes_of(homes, "homes"):
        mask |= 1 << (_as_home(h, "homes", size) - 1)
    return mask


def _homes_of(homes: object, name: str) -> Iterable[Any]:
    """``homes`` as an iterable of home numbers: a 1-d numpy array as a list, a string or
    anything not iterable a ``ValueError`` naming ``name``."""
    if isinstance(homes, np.ndarray):
        if homes.ndim != 1:
            raise ValueError(f"{name} must be a sequence of home numbers, actual value: "
                             f"array of shape {homes.shape}")
        return homes.tolist()  # type: ignore[no-any-return]
    if isinstance(homes, str | bytes) or not hasattr(homes, "__iter__"):
        raise ValueError(f"{name} must be a sequence of home numbers, actual value: {homes!r}")
    return homes  # type: ignore[return-value]


@dataclass(frozen=True)
class BatchDecisions:
    """The batch API's answer: one entry per query, as arrays.

    ``robot_to`` and ``ball_to`` hold -1 where the value is ``None``; ``rule`` holds
    the index of the rule in :attr:`Engine.rules` (-1: none); ``tier`` -1 when there
    is no legal move; ``outcome`` indexes :attr:`Engine.outcomes` (the full
    :class:`Decision`, explanation included, for any entry).
    """

    legal: np.ndarray
    robot_to: np.ndarray
    ball_to: np.ndarray
    goal: np.ndarray
    rule: np.ndarray
    tier: np.ndarray
    outcome: np.ndarray

    def __len__(self) -> int:
        return int(self.outcome.shape[0])


# -- compiling rules into outcomes --------------------------------------------

TABLE_MIN_RULES = 9
"""A condition with fewer rules than this is answered by scanning them (a bounded scan)."""

TABLE_MAX_HOMES = 16
"""A condition's outcome table covers at most this many relevant homes (2**16 patterns).

Past it the condition's rules are scanned; see :class:`Engine`."""


class _Plan:
    """A trace read for one (robot, ball), whatever rule it belongs to: its scan.

    ``needs[k]`` is the bit of the home step ``k`` needs free (0: always legal), and
    ``steps[k]`` where it leads: ``(move, robot_to, ball_to, goal, scores, tier,
    number of homes skipped before it, tiers shown or None for the trace's)``, the
    homes skipped being the first ones of ``skipped``. Outcome ``len(steps)`` is
    "every home occupied" (or "no usable step": ``why``). Rules with equal traces for
    the same robot and ball share one plan.
    """

    __slots__ = ("needs", "steps", "skipped", "trace", "why", "_columns", "_fields", "_shown")

    def __init__(self, needs: tuple[int, ...], steps: tuple[_Step, ...],
                 skipped: tuple[int, ...], trace: Trace, why: str) -> None:
        self.needs = needs
        self.steps = steps
        self.skipped = skipped
        self.trace = trace
        self.why = why
        self._columns: tuple[tuple[int, ...], ...] | None = None
        self._fields: list[dict[str, object] | None] | None = None
        self._shown: tuple[tuple[int, ...], ...] | None = None

    def __len__(self) -> int:
        """The number of outcomes: one per step, and "blocked"."""
        return len(self.steps) + 1

    def fields(self, k: int) -> dict[str, object]:
        """The fields of outcome ``k``'s :class:`Decision` that the rule does not give."""
        made = self._fields
        if made is None:
            made = self._fields = [None] * len(self)
        f = made[k]
        if f is None:
            f = made[k] = self._make_fields(k)
        return f

    def _make_fields(self, k: int) -> dict[str, object]:
        if k < len(self.steps):
            move, robot_to, ball_to, goal, scores, tier, n, tiers = self.steps[k]
            return {"legal": True, "robot_to": robot_to, "ball_to": ball_to, "goal": goal,
                    "scores": scores, "move": move, "tier": tier, "skipped": self.skipped[:n],
                    "_tiers": self.shown() if tiers is None else tiers, "_why_none": ""}
        return {"legal": False, "robot_to": None, "ball_to": None, "goal": False,
                "scores": False, "move": "none", "tier": None, "skipped": self.skipped,
                "_tiers": self.shown(), "_why_none": self.why}

    def shown(self) -> tuple[tuple[int, ...], ...]:
        """The trace's tiers as printed (a joint by its first home), for the explanation."""
        if self._shown is None:
            self._shown = tuple(tuple(_step_home(s) for s in tier) for tier in self.trace.ranked())
        return self._shown

    def columns(self) -> tuple[tuple[int, ...], ...]:
        """The batch API's columns, one entry per outcome: robot_to, ball_to (-1: None),
        legal, goal, tier (-1: None)."""
        if self._columns is None:
            steps = self.steps
            self._columns = (
                (*(s[1] for s in steps), -1),
                (*(-1 if s[2] is None else s[2] for s in steps), -1),
                (*(1 for _ in steps), 0),
                (*(int(s[3]) for s in steps), 0),
                (*(s[5] for s in steps), -1),
            )
        return self._columns


_Step = tuple[Move, int, "int | None", bool, bool, int, int,
              "tuple[tuple[int, ...], ...] | None"]

_Compiled = tuple[int, int, _Plan, int]
"""One rule for one (robot, ball): occupied mask, free mask, its plan, its first outcome.

Outcome ``base + k`` is step ``k`` of the plan; ``base + len(plan.needs)`` is "blocked"."""

_Group = tuple[EngineRule, int, int, int, _Plan]
"""What a run of outcomes is made from: the rule, its index, the robot, the ball, the plan."""


@dataclass(frozen=True)
class _Pair:
    """Everything the engine knows for one (robot, ball).

    ``rules`` holds the matching rules, most specific first (equal specificity in rule
    order), with their scans; ``indices`` their places in :attr:`Engine.rules`. When
    the condition has many rules, ``table`` holds the outcome number of every
    occupancy pattern of its relevant ``homes`` (the homes its rules name or scan),
    indexed by the pattern's bits (``bits[h]`` is home ``h``'s bit), so a query costs
    a few dict look-ups whatever the number of rules; otherwise ``scan`` holds the
    rules with their decisions, scanned in order.
    """

    indices: tuple[int, ...]
    rules: tuple[_Compiled, ...]
    no_rule: Decision
    scan: tuple[tuple[int, int, tuple[tuple[int, Decision], ...], Decision], ...] = ()
    """A condition of few rules: each rule's masks, its scan and its "blocked" decision."""
    homes: tuple[int, ...] = ()
    bits: tuple[int, ...] | None = None
    """Per home (indexed by its number): its bit in the table's patterns, 0 for the
    homes the table does not read and for the robot's and the ball's own homes."""
    table: array.array[int] | None = None
    """The outcome number of every pattern (-1: no rule holds)."""
    table_index: np.ndarray | None = None
    """``table`` as a numpy array, for the batch API."""
    seen: list[Decision | None] | None = None
    """Per pattern, its decision once a query has met it (None until then)."""


class _Outcomes(Sequence[Decision]):
    """Every outcome of an engine (and of the engines :meth:`Engine.extended` makes from it).

    A compiled rule reserves a run of outcome numbers; the :class:`Decision` behind a
    number is made the first time it is asked for and kept, so each outcome is still
    one object, and an engine of 200,000 rules does not build the million decisions
    most queries never reach.
    """

    __slots__ = ("made", "bases", "groups", "owner", "size", "_lock")

    def __init__(self) -> None:
        self.made: dict[int, Decision] = {}
        self.bases: list[int] = []
        self.groups: list[_Group] = []
        self.owner = array.array("i")
        """The group of each outcome, filled in when an outcome past it is made."""
        self.size = 0
        self._lock = threading.Lock()

    def reserve(self, group: _Group) -> int:
        base = self.size
        self.groups.append(group)  # before its base: a group with a base is complete
        self.bases.append(base)
        self.size = base + len(group[4])
        return base

    def _own(self) -> None:
        """Extend :attr:`owner` over the outcomes reserved since it was last extended."""
        with self._lock:
            owner = self.owner
            first = owner[-1] + 1 if owner else 0
            bases = self.bases[first:]
            if not bases:
                return
            last = first + len(bases) - 1
            ends = np.array([*bases[1:], bases[-1] + len(self.groups[last][4])], dtype=np.int64)
            lengths = ends - np.array(bases, dtype=np.int64)
            owner.frombytes(np.repeat(np.arange(first, last + 1, dtype=np.intc),
                                      lengths).tobytes())

    def __len__(self) -> int:
        return self.size

    @overload
    def __getitem__(self, index: int) -> Decision: ...

    @overload
    def __getitem__(self, index: slice) -> list[Decision]: ...

    def __getitem__(self, index: int | slice) -> Decision | list[Decision]:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(self.size))]
        i = operator.index(index)
        if i < 0:
            i += self.size
        if not 0 <= i < self.size:
            raise IndexError(f"outcome index out of range: {index!r}")
        d = self.made.get(i)
        return d if d is not None else self.make(i)

    def make(self, i: int) -> Decision:
        """The decision of outcome ``i`` (0 <= i < size), made on first use."""
        if i >= len(self.owner):
            self._own()
        g = self.owner[i]
        er, _, robot, ball, plan = self.groups[g]
        d = object.__new__(Decision)
        # Not through __init__: a frozen dataclass sets each field with object.__setattr__.
        fields = d.__dict__
        fields.update(plan.fields(i - self.bases[g]))
        fields.update(robot=robot, ball=ball, rule=er.rule, source=(er.file, er.line),
                      ref=er.ref, index=i)
        return self.made.setdefault(i, d)  # one object per outcome, even across threads


def _as_home(value: object, name: str, size: int) -> int:
    if isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_):
        v = int(value)
        if 1 <= v <= size:
            return v
    raise ValueError(f"{name} must be a home 1..{size} of the field, actual value: {value!r}")


def _bits_of(mask: int) -> Iterator[int]:
    """The homes of a mask (bit ``h - 1`` for home ``h``), lowest first."""
    while mask:
        low = mask & -mask
        yield low.bit_length()
        mask ^= low


class Engine:
    """Decides moves from rules: ``decide(robot, ball, occupied)`` and ``decide_batch``.

    Build it with :meth:`from_rule_file` (a path or a parsed :class:`RuleFile`),
    :meth:`from_kb` (a :class:`etkb.kb.store.KnowledgeBase`) or directly from
    :class:`EngineRule` objects. The engine is immutable; :meth:`extended` makes the
    engine with more rules by recompiling only the conditions they name.

    Any field size works: occupancy is a Python int (scalar queries) or 64-bit words
    per query (the batch API). A condition with many rules answers from a table
    over its relevant homes, so :meth:`decide` costs the same at 200 rules or
    200,000; a condition whose rules name more than :data:`TABLE_MAX_HOMES` homes
    between them scans its rules instead.
    """

    def __init__(self, rules: Sequence[EngineRule], field: Field = DEFAULT_FIELD) -> None:
        self.field = field
        self.rules: tuple[EngineRule, ...] = tuple(rules)
        self._outcomes = _Outcomes()
        self.outcomes: Sequence[Decision] = self._outcomes
        """Every outcome compiled, indexed by :attr:`Decision.index` (each made on first
        use). Engines made by :meth:`extended` share it and append to it: an engine's own
        outcomes are the ones its rules lead to."""
        self._plans: dict[int, tuple[dict[Trace, _Plan], dict[Step, _Resolved]]] = {}
        """Per (robot, ball): the plan of each trace read, and each step resolved."""
        self._made = self._outcomes.made
        n = field.size
        self._stride = n + 1
        self._words = (n + 63) // 64
        self._pairs: list[_Pair | None] = [None] * (self._stride * self._stride)
        self._cpairs: list[_Pair | None] = [None] * (self._stride * self._stride)
        """Per (robot, ball) with a contested rule: its rules when the ball is contested
        (the contested ones first, then the others); None where it has none."""
        self._layout: kernels.BatchLayout | None = None
        self._clayout: kernels.BatchLayout | None = None
        self._no_rule: dict[int, Decision] = {}
        self._add(range(len(self.rules)))

    def extended(self, rules: Iterable[EngineRule]) -> Engine:
        """This engine with ``rules`` added after its own; only their conditions are rebuilt.

        The result decides exactly as ``Engine(self.rules + rules, self.field)`` would;
        this engine is left as it was.
        """
        new = list(rules)
        for er in new:
            if not isinstance(er, EngineRule):
                raise TypeError(f"rules must be EngineRule objects, actual value: {er!r}")
        out = Engine.__new__(Engine)
        out.field = self.field
        out.rules = self.rules + tuple(new)
        out.outcomes = out._outcomes = self._outcomes
        out._made = self._made
        out._plans = self._plans
        out._stride, out._words = self._stride, self._words
        out._pairs = list(self._pairs)
        out._cpairs = list(self._cpairs)
        out._layout = out._clayout = None
        out._no_rule = self._no_rule
        out._add(range(len(self.rules), len(out.rules)))
        return out

    def _add(self, indices: Iterable[int]) -> None:
        """Compile the rules at ``indices`` (new, after every rule already compiled)."""
        # Everything built here lives as long as the engine and holds no cycle, so the
        # collector's passes over a growing heap are paused (a third of a large build).
        with paused_gc():
            self._compile_pairs(self._by_pair(indices))

    def _by_pair(self, indices: Iterable[int]) -> dict[int, list[int]]:
        """The rules at ``indices`` by the (robot, ball) they name, off-field ones left out."""
        field = self.field
        size = field.size
        rules = self.rules
        stride = self._stride
        by_pair: dict[int, list[int]] = {}
        for index in indices:
            c = rules[index].rule.condition
            robot = c.robot
            if type(robot) is not int or not 0 < robot <= size:
                if not field.contains(robot):
                    continue
            ok = True
            for h in c.occupied + c.free:
                if type(h) is not int or not 0 < h <= size:
                    if not field.contains(h):
                        ok = False  # a condition on a home off the field can never hold
                        break
            if not ok:
                continue
            balls = c.balls
            for ball in (balls if len(balls) == 1 else dict.fromkeys(balls)):
                if type(ball) is int and 0 < ball <= size or field.contains(ball):
                    # The robot's home in a merged row's ball list is the linter's E102;
                    # alone it is the robot on the ball's home, a condition of its own.
                    if robot != ball or len(set(balls)) == 1:
                        by_pair.setdefault(robot * stride + ball, []).append(index)
        return by_pair

    def _compile_pairs(self, by_pair: dict[int, list[int]]) -> None:
        """Recompile each (robot, ball) of ``by_pair`` with its new rules added.

        The uncontested pair holds the rules without ``contested``; a pair with a
        contested rule also gets the contested pair: every rule, contested first."""
        rules = self.rules

        def order(e: tuple[int, _Compiled]) -> tuple[int, int, int]:
            # Contested first, then most specific; equal keeps rule order (lint: E402).
            c = rules[e[0]].rule.condition
            return (-c.contested, -c.specificity, e[0])

        for p, fresh in by_pair.items():
            robot, ball = divmod(p, self._stride)
            old = self._pairs[p]
            old_c = self._cpairs[p]
            entries = list(zip(old.indices, old.rules, strict=True)) if old is not None else []
            cache = self._plans.get(p)
            if cache is None:
                cache = self._plans[p] = ({}, {})
            plans, resolved = cache
            made = [(i, self._compile(robot, ball, i, plans, resolved)) for i in fresh]
            no_rule = old.no_rule if old is not None else self._no_rule_decision(robot, ball)
            plain = [e for e in made if not rules[e[0]].rule.condition.contested]
            if plain:
                entries_p = sorted(entries + plain, key=order)
                self._pairs[p] = self._tabulate(tuple(e[0] for e in entries_p),
                                                tuple(e[1] for e in entries_p), no_rule)
            if old_c is not None or len(plain) < len(made):
                base = (list(zip(old_c.indices, old_c.rules, strict=True)) if old_c is not None
                        else entries)
                entries_c = sorted(base + made, key=order)
                self._cpairs[p] = self._tabulate(tuple(e[0] for e in entries_c),
                                                 tuple(e[1] for e in entries_c), no_rule)

    # -- construction ----------------------------------------------------------

    @classmethod
    def from_rule_file(cls, source: str | Path | RuleFile, field: Field | None = None) -> Engine:
        """An engine over one rule file (its ``field`` header, if any, sets the field)."""
        rf = source if isinstance(source, RuleFile) else load_rule_file(source)
        if field is None:
            header = rf.header
            field = (Field(header.width, header.height, header.goals or None)
                     if header is not None else DEFAULT_FIELD)
        rules = [EngineRule(r, rf.path, r.span.line if r.span else None) for r in rf.rules]
        return cls(rules, field)

    @classmethod
    def from_kb(cls, kb: KnowledgeBase, field: Field | None = None) -> Engine:
        """An engine over every rule of a knowledge base, rebuilt only as far as the KB changed.

        File and line of each rule are kept, and its KB id becomes the decision's
        ``ref``, so a decision can be traced back to where the rule came from. The
        engine last built over ``kb`` is kept: when the KB has only gained rules since
        (rules are only ever added), it is :meth:`extended` with the new ones.
        """
        if not isinstance(kb, KnowledgeBase):
            raise TypeError(f"kb must be a KnowledgeBase, actual value: {kb!r}")
        with kb.snapshot():
            version = kb.version()
            cached = _BY_KB.get(kb) if field is None else None
            if cached is not None and cached.version == version:
                return cached.engine
            after = None
            if cached is not None and kb.count_rules(up_to=cached.last_id) == cached.count:
                after = cached.last_id
            stored = kb.rules(after=after)
            rules = []
            for s in stored:
                file = s.source.file if s.source.kind == "file" else None
                rules.append(EngineRule(s.rule, file, s.line if file else None, s.id))
            if cached is not None and after is not None:
                engine = cached.engine.extended(rules)
                count = cached.count + len(rules)
            else:
                engine = cls(rules, field or kb.field)
                count = len(rules)
            if field is None:
                last = max((s.id for s in stored), default=after or 0)
                _BY_KB[kb] = _Cached(version, engine, last, count)
            return engine

    def _compile(self, robot: int, ball: int, index: int, plans: dict[Trace, _Plan],
                 resolved: dict[Step, _Resolved]) -> _Compiled:
        """Rule ``index`` for this robot and ball; ``plans`` and ``resolved`` are the pair's."""
        er = self.rules[index]
        rule = er.rule
        plan = plans.get(rule.trace)
        if plan is None:
            plan = plans[rule.trace] = _plan(self.field, rule, robot, ball, resolved)
        occ = free = 0
        for h in set(rule.condition.occupied):
            occ |= 1 << (h - 1)
        for h in set(rule.condition.free):
            free |= 1 << (h - 1)
        return occ, free, plan, self._outcomes.reserve((er, index, robot, ball, plan))

    def _tabulate(self, indices: tuple[int, ...], rules: tuple[_Compiled, ...],
                  no_rule: Decision) -> _Pair:
        """One (robot, ball)'s rules, with the table of outcomes when they are many."""
        outcomes = self._outcomes
        if len(rules) >= TABLE_MIN_RULES:
            pair = _table_pair(indices, rules, no_rule, self._words, self.field.size,
                               no_rule.robot, no_rule.ball)
            if pair is not None:
                return pair
        outcomes._own()
        made = outcomes.made
        make = outcomes.make

        def decision(i: int) -> Decision:
            d = made.get(i)
            return d if d is not None else make(i)

        scan = tuple((occ, free, tuple((bit, decision(base + k))
                                       for k, bit in enumerate(plan.needs)),
                      decision(base + len(plan.needs)))
                     for occ, free, plan, base in rules)
        return _Pair(indices, rules, no_rule, scan)

    # -- queries ----------------------------------------------------------------

    def _no_rule_decision(self, robot: int, ball: int) -> Decision:
        key = robot * self._stride + ball
        d = self._no_rule.get(key)
        if d is None:  # one object however many threads ask at once
            d = self._no_rule.setdefault(key, _no_rule(robot, ball))
        return d

    def decide(self, robot: int, ball: int, occupied: Iterable[int] = (), *,
               contested: bool = False) -> Decision:
        """Where the robot goes now, and why.

        ``occupied`` lists the homes holding an obstacle (team mates, opponents,
        anything else); ``contested`` says that a rival stands in the ball's home or
        next to it (the caller reads it from the world): then a contested rule that
        holds decides before any other. Raises ``ValueError`` naming the argument for
        a home off the field or a ``contested`` that is not a bool.

        The continuous world has situations the discrete model does not, and they are
        facts, not errors: a robot standing on the ball's home is answered by a rule
        ``robot B ball B`` when there is one, else with a decision with no legal move
        and no rule (:attr:`Decision.on_ball`; a caller reads the robot as beside the
        ball first, :func:`etkb.control.read_robot_home`), and an obstacle on the
        robot's or the ball's own home is left out (no move of the discrete model
        enters the robot's home, and going into the ball's is going for the ball).
        """
        size = self.field.size
        if type(robot) is not int or not 0 < robot <= size:
            robot = _as_home(robot, "robot", size)
        if type(ball) is not int or not 0 < ball <= size:
            ball = _as_home(ball, "ball", size)
        key = robot * self._stride + ball
        pair = None
        if contested is not False:
            if not isinstance(contested, bool | np.bool_):
                raise ValueError(f"contested must be a bool, actual value: {contested!r}")
            if contested:
                pair = self._cpairs[key]
        if pair is None:
            pair = self._pairs[key]
        bits = pair.bits if pair is not None else None
        mask = index = 0
        cls = occupied.__class__
        if cls is not tuple and cls is not list and cls is not set and cls is not frozenset:
            occupied = _homes_of(occupied, "occupied")  # an array, a generator; else refused
        if occupied:
            if bits is not None:
                for h in occupied:
                    if type(h) is not int or not 0 < h <= size:
                        h = _as_home(h, "occupied", size)
                    index |= bits[h]
            else:
                for h in occupied:
                    if type(h) is not int or not 0 < h <= size:
                        h = _as_home(h, "occupied", size)
                    if h != robot and h != ball:
                        mask |= 1 << (h - 1)
        if pair is None:
            return self._no_rule_decision(robot, ball)
        seen = pair.seen
        if seen is not None:
            d = seen[index]
            return d if d is not None else self._pattern(pair, index)
        for occ, free, scan, none in pair.scan:
            if occ & mask == occ and not free & mask:
                for bit, d in scan:
                    if not bit & mask:
                        return d
                return none
        return pair.no_rule

    def _pattern(self, pair: _Pair, index: int) -> Decision:
        """The decision of a table's pattern met for the first time (kept in ``seen``)."""
        assert pair.table is not None and pair.seen is not None
        i = pair.table[index]
        if i < 0:
            d = pair.no_rule
        else:
            d = self._made.get(i) or self._outcomes.make(i)
        pair.seen[index] = d  # the one object for outcome i, whichever thread stores it
        return d

    def rules_for(self, robot: int, ball: int, *, contested: bool = False
                  ) -> tuple[EngineRule, ...]:
        """The rules whose condition names this robot and ball, most specific first
        (with ``contested``: the contested rules too, first)."""
        key = (_as_home(robot, "robot", self.field.size) * self._stride
               + _as_home(ball, "ball", self.field.size))
        pair = (self._cpairs[key] if contested else None) or self._pairs[key]
        if pair is None:
            return ()
        return tuple(self.rules[i] for i in pair.indices)

    def covers(self, robot: int, ball: int) -> bool:
        """True when some rule without ``contested`` names this robot and ball (in any
        occupancy)."""
        return self._pairs[robot * self._stride + ball] is not None

    # -- the batch API ------------------------------------------------------------

    def _batch_layout(self, contested: bool = False) -> kernels.BatchLayout:
        if contested:
            if self._clayout is None:
                self._clayout = self._build_layout(
                    [c if c is not None else p for c, p in zip(self._cpairs, self._pairs,
                                                               strict=True)])
            return self._clayout
        if self._layout is None:
            self._layout = self._build_layout(self._pairs)
        return self._layout

    def _build_layout(self, all_pairs: list[_Pair | None]) -> kernels.BatchLayout:
        """The pairs laid out for the batch loop, with the records of the outcomes their
        tables and scans can reach (see :mod:`etkb.engine.kernels`)."""
        pairs = np.zeros((self._stride * self._stride, 5), dtype=np.int64)
        lut_byte: list[int] = []
        luts: list[np.ndarray] = []
        locals_: list[np.ndarray] = []
        reach: list[np.ndarray] = []  # the outcome of each record past row 0, in order
        n_table = 0
        n_records = 1
        widest = 0
        r_occ: list[int] = []
        r_free: list[int] = []
        r_start: list[int] = []
        r_none: list[int] = []
        c_home: list[int] = []
        c_out: list[int] = []
        for p, pair in enumerate(all_pairs):
            if pair is None:
                continue
            row = pairs[p]
            if pair.table_index is not None:
                # Each distinct outcome of the table once, its patterns by local number.
                distinct, local = np.unique(pair.table_index, return_inverse=True)
                row[kernels.KIND] = 1
                row[kernels.FIRST] = len(lut_byte)
                for k, lut in _byte_luts(pair.homes, _pair_homes(pair)):
                    lut_byte.append(k)
                    luts.append(lut)
                row[kernels.LAST] = len(lut_byte)
                row[kernels.START] = n_table
                row[kernels.BASE] = n_records
                locals_.append(local.reshape(-1))
                reach.append(distinct)
                n_table += len(local)
                n_records += len(distinct)
                widest = max(widest, len(distinct))
                continue
            row[kernels.KIND] = 2
            row[kernels.FIRST] = len(r_occ)
            for occ, free, plan, base in pair.rules:
                r_occ.append(occ)
                r_free.append(free)
                r_start.append(len(c_home))
                r_none.append(base + len(plan.needs))
                for k, bit in enumerate(plan.needs):
                    c_home.append(bit.bit_length())
                    c_out.append(base + k)
            row[kernels.LAST] = len(r_occ)
        r_start.append(len(c_home))
        # The scans' outcomes get records too, each distinct one once.
        scanned = np.array(r_none + c_out, dtype=np.int64)
        distinct, at = np.unique(scanned, return_inverse=True)
        at = (at.reshape(-1) + n_records).astype(np.int32)
        reach.append(distinct)
        words = self._words
        return kernels.BatchLayout(
            pairs=pairs, lut_byte=np.array(lut_byte, dtype=np.int64),
            lut=np.array(luts, dtype=np.uint16).reshape(-1, 256),
            tables=(np.concatenate(locals_) if locals_ else np.zeros(0, dtype=np.int64)
                    ).astype(np.uint16 if widest <= 1 << 16 else np.int32),
            r_occ=_words_of(r_occ, words), r_free=_words_of(r_free, words),
            r_start=np.array(r_start, dtype=np.int64), r_none=at[:len(r_none)],
            c_home=np.array(c_home, dtype=np.int64), c_out=at[len(r_none):],
            records=self._records(np.concatenate(reach)))

    def _records(self, reached: np.ndarray) -> np.ndarray:
        """Row 0 "no rule", then one record per outcome of ``reached`` (-1: no rule)."""
        o_robot, o_ball, o_legal, o_goal, o_rule, o_tier, n = self._outcome_columns()
        at = np.concatenate([[n], np.where(reached < 0, n, reached)])  # entry n: no rule
        return kernels.pack_record(np.concatenate([[-1], np.where(reached < 0, -1, reached)]),
                                   o_rule[at], o_robot[at], o_ball[at], o_tier[at],  # type: ignore[index]
                                   o_legal[at], o_goal[at])  # type: ignore[index]

    def _outcome_columns(self) -> tuple[np.ndarray | int, ...]:
        """Every outcome's robot_to, ball_to, legal, goal, rule and tier, and their count.

        One extra entry past the outcomes stands for "no rule" (expanded per query)."""
        outcomes = self._outcomes
        n = outcomes.size
        robot_to: list[int] = []
        ball_to: list[int] = []
        legal: list[int] = []
        goal: list[int] = []
        tier: list[int] = []
        lengths: list[int] = []
        rule: list[int] = []
        for _er, index, _robot, _ball, plan in outcomes.groups:
            c_robot, c_ball, c_legal, c_goal, c_tier = plan.columns()
            robot_to.extend(c_robot)
            ball_to.extend(c_ball)
            legal.extend(c_legal)
            goal.extend(c_goal)
            tier.extend(c_tier)
            lengths.append(len(c_robot))
            rule.append(index)
        rules = np.repeat(np.array(rule, dtype=np.int32), np.array(lengths, dtype=np.int64))
        return (np.array([*robot_to, -1], dtype=np.int16), np.array([*ball_to, -1], dtype=np.int16),
                np.array([*legal, False], dtype=np.bool_), np.array([*goal, False], dtype=np.bool_),
                np.append(rules, np.int32(-1)), np.array([*tier, -1], dtype=np.int16), n)

    def decide_batch(self, robots: object, balls: object, occupied_mask: object = 0,
                     contested: object = False) -> BatchDecisions:
        """Decide many situations at once: numpy arrays in, arrays out.

        ``robots`` and ``balls`` are integer arrays of equal length. ``occupied_mask``
        sets bit ``h - 1`` for each occupied home ``h`` (:func:`occupied_mask` builds
        one): an integer array with one mask per query, one integer for all, or, for a
        field of any size, a ``(n, words)`` array of 64-bit words per query, bit
        ``(h - 1) % 64`` of word ``(h - 1) // 64`` (:func:`occupancy_words` builds
        one). ``contested`` is one bool for all or a bool array of the robots' shape:
        where true, the ball is contested (see :meth:`decide`). The same bad input as
        :meth:`decide` raises ``ValueError`` naming the argument and the first bad index.
        """
        size = self.field.size
        r = np.ascontiguousarray(robots)
        b = np.ascontiguousarray(balls)
        for name, a in (("robots", r), ("balls", b)):
            if a.ndim != 1 or not np.issubdtype(a.dtype, np.integer):
                raise ValueError(f"{name} must be a 1-d integer array, actual value: "
                                 f"array of dtype {a.dtype} and shape {a.shape}")
        if r.shape != b.shape:
            raise ValueError(f"balls must have the shape of robots {r.shape}, "
                             f"actual value: {b.shape}")
        m = self._mask_words(occupied_mask, r.shape[0])
        c = np.asarray(contested)
        if c.dtype != np.bool_ or c.ndim not in (0, 1) or (c.ndim == 1 and c.shape != r.shape):
            raise ValueError(f"contested must be a bool or a bool array of the shape of robots "
                             f"{r.shape}, actual value: array of dtype {c.dtype} and shape "
                             f"{c.shape}")
        # Read as given (an int8 row stays 1 byte); only uint64, which numba cannot mix
        # with signed numbers, becomes int64 (a value past 2**63 is then off the field).
        if r.dtype == np.uint64:
            r = r.astype(np.int64)
        if b.dtype == np.uint64:
            b = b.astype(np.int64)
        layout = self._batch_layout()
        n = r.shape[0]
        outs = kernels.BatchOut(
            outcome=np.empty(n, np.int32), robot_to=np.empty(n, np.int16),
            ball_to=np.empty(n, np.int16), legal=np.empty(n, np.bool_),
            goal=np.empty(n, np.bool_), rule=np.empty(n, np.int32), tier=np.empty(n, np.int16))
        # One compiled pass checks every entry and decides it; the first bad entry stops it.
        bad = np.zeros(2, dtype=np.int64)
        kernels.decide_batch(r, b, m, size, self._stride, layout, outs, bad)
        if bad[0]:
            kind, i = int(bad[0]), int(bad[1])
            value: object = {1: r, 2: b}[kind][i] if kind < 4 else _mask_value(m[i])
            what = {
                1: f"robots must be homes 1..{size} of the field",
                2: f"balls must be homes 1..{size} of the field",
                4: f"occupied_mask must set only bits 0..{size - 1}",
            }[kind]
            raise ValueError(f"{what}, actual value at index {i}: {int(value)!r}")  # type: ignore[call-overload]
        which = np.flatnonzero(np.broadcast_to(c, r.shape)) if c.any() else None
        if which is not None and len(which):
            # The contested entries again, over the pairs with their contested rules.
            sub = kernels.BatchOut(*(np.empty(len(which), o.dtype) for o in outs))
            kernels.decide_batch(np.ascontiguousarray(r[which]), np.ascontiguousarray(b[which]),
                                 np.ascontiguousarray(m[which]), size, self._stride,
                                 self._batch_layout(contested=True), sub, bad)
            for o, part in zip(outs, sub, strict=True):
                o[which] = part
        outcome, robot_to, ball_to, legal, goal, rule, tier = outs
        return BatchDecisions(legal=legal, robot_to=robot_to, ball_to=ball_to, goal=goal,
                              rule=rule, tier=tier, outcome=outcome)

    def _mask_words(self, occupied_mask: object, n: int) -> np.ndarray:
        """The batch API's occupancy as an ``(n, words)`` array of 64-bit words."""
        words = self._words
        if isinstance(occupied_mask, numbers.Integral) and not isinstance(occupied_mask, bool):
            value = int(occupied_mask)
            if value < 0:
                raise ValueError(f"occupied_mask must be a non-negative bit mask, "
                                 f"actual value: {value!r}")
            if value >> (64 * words):
                raise ValueError(f"occupied_mask must set only bits 0..{self.field.size - 1}, "
                                 f"actual value: {value!r}")
            return np.tile(_words_of([value], words), (n, 1))
        m = np.asarray(occupied_mask)
        if not np.issubdtype(m.dtype, np.integer):
            raise ValueError(f"occupied_mask must be an integer bit mask array, actual value: "
                             f"array of dtype {m.dtype}")
        if m.ndim == 0:
            return self._mask_words(int(m), n)
        if m.ndim == 1 and m.shape == (n,):
            m = m.astype(np.uint64, copy=False).reshape(n, 1)
            if words > 1:
                m = np.hstack([m, np.zeros((n, words - 1), dtype=np.uint64)])
        elif m.ndim != 2 or m.shape != (n, words):
            raise ValueError(f"occupied_mask must have the shape of robots ({n},) or be "
                             f"({n}, {words}) words, actual value: {m.shape}")
        return np.ascontiguousarray(m.astype(np.uint64, copy=False))

    def outcome(self, index: int, robot: int, ball: int) -> Decision:
        """The :class:`Decision` behind a batch entry (``outcome`` -1 means no rule)."""
        return self.outcomes[index] if index >= 0 else self._no_rule_decision(robot, ball)


@dataclass(frozen=True)
class _Cached:
    """The engine last built over a knowledge base, and what it was built from."""

    version: tuple[int, int]
    engine: Engine
    last_id: int
    count: int


def _no_rule(robot: int, ball: int) -> Decision:
    return Decision(robot=robot, ball=ball, legal=False, robot_to=None, ball_to=None,
                    goal=False, scores=False, move="none", rule=None, source=None,
                    tier=None, skipped=())


def _plan(f: Field, rule: Rule, robot: int, ball: int, resolved: dict[Step, _Resolved]
          ) -> _Plan:
    """How ``rule``'s trace reads for this robot and ball: the scan, step by step.

    ``resolved`` caches :func:`_resolve` for this robot and ball."""
    adjacent = robot == ball or f.adjacent(robot, ball)  # on the ball: dribbles as beside it
    needs: list[int] = []
    steps: list[_Step] = []
    skipped: list[int] = []
    trace = rule.trace
    for item in trace.items:
        if isinstance(item, Goal):
            if adjacent and ball in f.goals:
                steps.append(("goal", robot, ball, True, True, 0, 0, ((ball,),)))
                needs.append(0)
            break
    goals = f.goals
    for t, tier in enumerate(trace.ranked()):
        for step in reversed(tier):  # right to left inside a tie
            try:
                move = resolved[step]
            except KeyError:
                move = resolved[step] = _resolve(f, robot, ball, adjacent, step)
            if move is None:
                continue
            kind, robot_to, ball_to, free = move
            steps.append((kind, robot_to, ball_to, False, ball_to in goals, t, len(skipped),
                          None))
            if free is None:
                needs.append(0)
                break  # an always-legal step ends the scan: nothing after it is reachable
            needs.append(1 << (free - 1))
            skipped.append(free)
        if needs and needs[-1] == 0:
            break
    why = ("every home of the trace is occupied" if needs
           else "the trace names no move this field allows here")
    return _Plan(tuple(needs), tuple(steps), tuple(skipped), trace, why)


def _column(masks: list[int], words: int) -> np.ndarray:
    """Python-int masks as an ``(n, words)`` uint64 array (fast when one word holds them)."""
    if words == 1:
        return np.array(masks, dtype=np.uint64).reshape(-1, 1)
    return _words_of(masks, words)


def _table_pair(indices: tuple[int, ...], rules: tuple[_Compiled, ...], no_rule: Decision,
                words: int, size: int, robot: int, ball: int) -> _Pair | None:
    """The pair with its table of outcomes, or None when its rules name too many homes."""
    n = len(rules)
    occ_masks = [r[0] for r in rules]
    free_masks = [r[1] for r in rules]
    plans = [r[2] for r in rules]
    needs = [bit for plan in plans for bit in plan.needs]
    named = 0
    for m in (*occ_masks, *free_masks, *dict.fromkeys(needs)):
        named |= m
    homes = tuple(_bits_of(named))
    if len(homes) > TABLE_MAX_HOMES:
        return None
    # Every mask rewritten in the pattern's bits (home homes[j] is bit j), all at once.
    occ, free, need = (_column(m, words) for m in (occ_masks, free_masks, needs))
    packed = [np.zeros(len(a), dtype=np.int64) for a in (occ, free, need)]
    for j, h in enumerate(homes):
        w, b = divmod(h - 1, 64)
        for a, out in zip((occ, free, need), packed, strict=True):
            out |= ((a[:, w] >> np.uint64(b)) & np.uint64(1)).astype(np.int64) << j
    lengths = np.array([len(plan.needs) for plan in plans], dtype=np.int64)
    bases = np.array([r[3] for r in rules], dtype=np.int64)
    r_start = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(lengths, out=r_start[1:])
    c_out = (np.arange(len(needs), dtype=np.int64) - np.repeat(r_start[:-1], lengths)
             + np.repeat(bases, lengths)).astype(np.int32)
    table = np.empty(1 << len(homes), dtype=np.int32)
    kernels.fill_table(len(table), packed[0], packed[1], r_start,
                       (bases + lengths).astype(np.int32), packed[2], c_out, table)
    looked_up = array.array("i")
    looked_up.frombytes(table.astype(np.intc).tobytes())
    bits = [0] * (size + 1)
    for j, h in enumerate(homes):
        if h != robot and h != ball:  # an obstacle there is left out (see Engine.decide)
            bits[h] = 1 << j
    return _Pair(indices, rules, no_rule, (), homes, tuple(bits), looked_up, table,
                 [None] * len(table))


def _pair_homes(pair: _Pair) -> tuple[int, int]:
    """The robot's and the ball's homes of a pair (an obstacle there is left out)."""
    return pair.no_rule.robot, pair.no_rule.ball


def _byte_luts(homes: tuple[int, ...], skip: tuple[int, int]) -> list[tuple[int, np.ndarray]]:
    """For each byte of occupancy that holds one of a table's ``homes`` (home ``homes[j]``
    is the pattern's bit ``j``): the byte's number and the 256 patterns its values give;
    the homes of ``skip`` give no bit."""
    by_byte: dict[int, list[tuple[int, int]]] = {}
    for j, h in enumerate(homes):
        if h not in skip:
            by_byte.setdefault((h - 1) // 8, []).append(((h - 1) % 8, j))
    values = np.arange(256, dtype=np.int64)
    out = []
    for k, bits in sorted(by_byte.items()):
        lut = np.zeros(256, dtype=np.int64)
        for bit, j in bits:
            lut |= ((values >> bit) & 1) << j
        out.append((k, lut))
    return out


def _words_of(masks: Sequence[int], words: int) -> np.ndarray:
    """Python-int masks as a ``(len(masks), words)`` array of 64-bit words."""
    out = np.zeros((len(masks), words), dtype=np.uint64)
    low = (1 << 64) - 1
    for i, mask in enumerate(masks):
        for w in range(words):
            out[i, w] = (mask >> (64 * w)) & low
    return out


def _mask_value(row: np.ndarray) -> int:
    return sum(int(v) << (64 * w) for w, v in enumerate(row.tolist()))


def occupancy_words(masks: Iterable[int] | Iterable[Iterable[int]], size: int) -> np.ndarray:
    """Occupancy for :meth:`Engine.decide_batch` on a field of ``size`` homes, any size.

    Each entry is a Python-int mask (:func:`occupied_mask`) or the occupied homes
    themselves; the result has one row of ``ceil(size / 64)`` 64-bit words per entry.

    >>> occupancy_words([[1, 65], 0b101], 70).tolist()
    [[1, 1], [5, 0]]
    """
    if isinstance(size, bool) or not isinstance(size, numbers.Integral) or size < 1:
        raise ValueError(f"size must be a positive number of homes, actual value: {size!r}")
    values = [m if isinstance(m, numbers.Integral) else occupied_mask(m)  # type: ignore[arg-type]
              for m in masks]
    return _words_of([int(v) for v in values], (int(size) + 63) // 64)


@dataclass(frozen=True)
class Target:
    """One step of a trace, read for a robot and ball: the move and where each goes."""

    move: Move
    robot_to: int
    ball_to: int | None
    must_be_free: int | None
    """the home that must be empty for the step to be legal (None: always legal)"""


def destination_tiers(field: Field, rule: Rule, robot: int, ball: int
                      ) -> tuple[tuple[Target, ...], ...]:
    """The rule's ranked tiers as moves for this robot and ball, in printed order.

    Steps this field cannot mean here are left out (see the module doc); a ``Goal``
    trace gives one tier with the scoring move. Row 19 for robot 2, ball 6:
    the joint (ball to 2), then ball to 3, 7, 11, 10, 5, 9.
    """
    adjacent = robot == ball or field.adjacent(robot, ball)
    if rule.trace.is_goal:
        ok = adjacent and ball in field.goals
        return ((Target("goal", robot, ball, None),),) if ok else ()
    out = []
    for tier in rule.trace.ranked():
        targets = []
        for step in tier:
            move = _resolve(field, robot, ball, adjacent, step)
            if move is not None:
                targets.append(Target(*move))
        if targets:
            out.append(tuple(targets))
    return tuple(out)


_Resolved = tuple[Move, int, "int | None", "int | None"] | None


def _step_home(step: Step) -> int:
    return step.number if isinstance(step, Home) else step.first


def _resolve(f: Field, robot: int, ball: int, adjacent: bool, step: Step) -> _Resolved:
    """``(move, robot_to, ball_to, home that must be free)`` for a step, or None if unusable.

    The robot on the ball's home (``robot == ball``) dribbles the ball to a neighbour
    of its home and stays where it is; a joint has nothing to swap there."""
    if isinstance(step, Joint):
        if robot != ball and step.homes == frozenset((robot, ball)) and adjacent:
            return ("joint", ball, robot, None)
        return None
    h = step.number
    if not f.contains(h) or h == ball:
        return None
    if adjacent:
        if h == robot:  # dribbling the ball onto the robot's home is the swap
            return ("joint", ball, robot, None)
        if not f.adjacent(ball, h):
            return None
        return ("dribble", ball, h, h)
    if h == robot or not f.adjacent(robot, h):
        return None
    return ("walk", h, None, h)

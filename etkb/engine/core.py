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

import copy
import numbers
import weakref
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..field import DEFAULT_FIELD, MAX_FIELD_HOMES, Field
from ..kb.store import KnowledgeBase
from ..lang.parser import load_rule_file
from ..lang.syntax import Rule, RuleFile
from ..pictures import Picture
from ..validate import whole
from . import kernels
from .compile import (
    TABLE_MAX_HOMES,
    TABLE_MIN_RULES,
    Compilation,
    Pair,
    resolve_step,
    words_of,
)
from .decision import Decision, EngineRule, Move

__all__ = ["Decision", "Engine", "EngineRule", "BatchDecisions", "occupied_mask",
           "occupancy_words", "Move", "Target", "destination_tiers", "TABLE_MIN_RULES",
           "TABLE_MAX_HOMES"]

_BY_KB: weakref.WeakKeyDictionary[KnowledgeBase, _Cached] = weakref.WeakKeyDictionary()
"""The engine last built over each open knowledge base, with the KB version it saw."""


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
        if not isinstance(h, numbers.Integral) or isinstance(h, bool | np.bool_) \
                or not 1 <= int(h) <= size:
            raise ValueError(f"homes must be home numbers 1..{size}, actual value: {h!r}")
        mask |= 1 << (int(h) - 1)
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


def _as_home(value: object, name: str, size: int) -> int:
    if isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_):
        v = int(value)
        if 1 <= v <= size:
            return v
    raise ValueError(f"{name} must be a home 1..{size} of the field, actual value: {value!r}")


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
        self._use(Compilation.of(rules, field))

    def _use(self, compiled: Compilation) -> None:
        """Answer from ``compiled``: what the queries read, held as plain attributes."""
        self._compiled = compiled
        self.field = compiled.field
        self.rules: tuple[EngineRule, ...] = compiled.rules
        self.outcomes: Sequence[Decision] = compiled.outcomes
        """Every outcome compiled, indexed by :attr:`Decision.index` (each made on first
        use). Engines made by :meth:`extended` share it and append to it: an engine's own
        outcomes are the ones its rules lead to."""
        self._outcomes = compiled.outcomes
        self._made = compiled.outcomes.made
        self._size = compiled.field.size
        self._stride = compiled.stride
        self._words = compiled.words
        self._pairs = compiled.pairs
        self._cpairs = compiled.cpairs
        # The tables a query reads, by robot then ball (see decide).
        stride = compiled.stride
        self._rows = [compiled.looks[r * stride:(r + 1) * stride] for r in range(stride)]
        self._crows = [compiled.clooks[r * stride:(r + 1) * stride] for r in range(stride)]
        self._layout: kernels.BatchLayout | None = None
        self._clayout: kernels.BatchLayout | None = None
        # The rules naming teammates, one engine per set of teammate homes, the sets of
        # most homes first (equal sizes in the order their first rule came).
        teams = sorted(compiled.mates.items(), key=lambda kv: -len(kv[0]))
        self._mates: tuple[tuple[frozenset[int], Engine], ...] = tuple(
            (frozenset(team), Engine._over(sub)) for team, sub in teams)

    @classmethod
    def _over(cls, compiled: Compilation) -> Engine:
        engine = cls.__new__(cls)
        engine._use(compiled)
        return engine

    def extended(self, rules: Iterable[EngineRule]) -> Engine:
        """This engine with ``rules`` added after its own; only their conditions are rebuilt.

        The result decides exactly as ``Engine(self.rules + rules, self.field)`` would;
        this engine is left as it was.
        """
        new = list(rules)
        for er in new:
            if not isinstance(er, EngineRule):
                raise TypeError(f"rules must be EngineRule objects, actual value: {er!r}")
        out = copy.copy(self)
        out._use(self._compiled.extended(new))
        return out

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

    # -- queries ----------------------------------------------------------------

    def picture(self, decision: Decision, occupied: Iterable[int] = ()) -> Picture:
        """``decision`` drawn on this engine's field: the robot, the ball, the occupied
        homes and an arrow where each goes (a notebook shows it)."""
        return self.field.picture(robot=decision.robot, ball=decision.ball,
                                  occupied=occupied, robot_to=decision.robot_to,
                                  ball_to=decision.ball_to)

    def _no_rule_decision(self, robot: int, ball: int) -> Decision:
        return self._compiled.no_rule_decision(robot, ball)

    def decide(self, robot: int, ball: int, occupied: Iterable[int] = (), *,
               contested: bool = False, teammates: Iterable[int] = ()) -> Decision:
        """Where the robot goes now, and why.

        ``occupied`` lists the homes holding an obstacle (opponents, anything else);
        ``contested`` says that a rival stands in the ball's home or next to it (the
        caller reads it from the world): then a contested rule that holds decides
        before any other. ``teammates`` lists the homes the robot's teammates stand on:
        a rule naming teammates holds when they all stand there, and then decides
        before every rule naming fewer (its pass steps go to them); every teammate is
        an obstacle to the other steps, as ``occupied`` is. Raises ``ValueError`` naming
        the argument for a home off the field or a ``contested`` that is not a bool.

        The continuous world has situations the discrete model does not, and they are
        facts, not errors: a robot standing on the ball's home is answered by a rule
        ``robot B ball B`` when there is one, else with a decision with no legal move
        and no rule (:attr:`Decision.on_ball`; a caller reads the robot as beside the
        ball first, :func:`etkb.control.read_robot_home`), and an obstacle on the
        robot's or the ball's own home is left out (no move of the discrete model
        enters the robot's home, and going into the ball's is going for the ball).
        """
        if type(robot) is int and type(ball) is int and not teammates \
                and (contested is False or contested is True):
            # The common query, read in one pass: whole-number homes on a table.
            # Anything else (a home off the field, a scanned pair, a pattern met for
            # the first time) is left to the checked reading below, which answers it
            # or refuses it.
            cls = type(occupied)
            if (cls is tuple or cls is list) and robot > 0 and ball > 0:
                try:
                    look = (self._crows if contested else self._rows)[robot][ball]
                    if look is not None:
                        by_home, seen = look
                        index = 0
                        for h in occupied:
                            if type(h) is not int or h <= 0:
                                break
                            index |= by_home[h]
                        else:
                            d = seen[index]
                            if d is not None:
                                return d
                except IndexError:  # a robot, ball or home past the field
                    pass
        if teammates:
            return self._with_teammates(robot, ball, occupied, contested, teammates)
        size = self._size
        if type(robot) is not int or not 0 < robot <= size:
            robot = _as_home(robot, "robot", size)
        if type(ball) is not int or not 0 < ball <= size:
            ball = _as_home(ball, "ball", size)
        key = robot * self._stride + ball
        cls = occupied.__class__
        if contested is False:
            pair = self._pairs[key]
        else:
            if not isinstance(contested, bool | np.bool_):
                raise ValueError(f"contested must be a bool, actual value: {contested!r}")
            pair = (self._cpairs[key] if contested else None) or self._pairs[key]
        if cls is not tuple and cls is not list and cls is not set and cls is not frozenset:
            occupied = _homes_of(occupied, "occupied")  # an array, a generator; else refused
        if pair is not None and pair.seen is not None:  # a table: one look-up
            bits = pair.bits
            index = 0
            for h in occupied:
                if type(h) is not int or not 0 < h <= size:
                    h = _as_home(h, "occupied", size)
                index |= bits[h]  # type: ignore[index]
            d = pair.seen[index]
            return d if d is not None else self._pattern(pair, index)
        mask = 0
        for h in occupied:
            if type(h) is not int or not 0 < h <= size:
                h = _as_home(h, "occupied", size)
            if h != robot and h != ball:
                mask |= 1 << (h - 1)
        if pair is None:
            return self._no_rule_decision(robot, ball)
        for occ, free, scan, none in pair.scan:
            if occ & mask == occ and not free & mask:
                for bit, d in scan:
                    if not bit & mask:
                        return d
                return none
        return pair.no_rule

    def _with_teammates(self, robot: int, ball: int, occupied: Iterable[int],
                        contested: bool, teammates: Iterable[int]) -> Decision:
        """:meth:`decide` where teammates stand on the field: the rules naming the most
        of them first, then the others, with every teammate an obstacle."""
        size = self._size
        mates = {_as_home(h, "teammates", size) for h in _homes_of(teammates, "teammates")}
        if not isinstance(occupied, tuple | list | set | frozenset):
            occupied = _homes_of(occupied, "occupied")
        occ = [*occupied, *mates]
        for team, engine in self._mates:
            if team <= mates:
                d = engine.decide(robot, ball, occ, contested=contested)
                if d.rule is not None:
                    return d
        return self.decide(robot, ball, occ, contested=contested)

    def _pattern(self, pair: Pair, index: int) -> Decision:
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
                self._clayout = self._compiled.layout(
                    [c if c is not None else p for c, p in zip(self._cpairs, self._pairs,
                                                               strict=True)])
            return self._clayout
        if self._layout is None:
            self._layout = self._compiled.layout(self._pairs)
        return self._layout

    def decide_batch(self, robots: object, balls: object, occupied_mask: object = 0,
                     contested: object = False) -> BatchDecisions:
        """Decide many situations at once: numpy arrays in, arrays out.

        ``robots`` and ``balls`` are integer arrays of equal length. ``occupied_mask``
        sets bit ``h - 1`` for each occupied home ``h`` (:func:`occupied_mask` builds
        one): an integer array with one mask per query, one integer for all, or, for a
        field of any size, a ``(n, words)`` array of 64-bit words per query, bit
        ``(h - 1) % 64`` of word ``(h - 1) // 64`` (:func:`occupancy_words` builds
        one). The batch takes no teammates: it answers as :meth:`decide` does with none
        on the field (a rule naming teammates never holds here; a teammate's home is
        told as occupied). ``contested`` is one bool for all or a bool array of the robots' shape:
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
            return np.tile(words_of([value], words), (n, 1))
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
    return words_of([int(v) for v in values], (int(size) + 63) // 64)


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
            move = resolve_step(field, robot, ball, adjacent, step)
            if move is not None:
                targets.append(Target(*move))
        if targets:
            out.append(tuple(targets))
    return tuple(out)



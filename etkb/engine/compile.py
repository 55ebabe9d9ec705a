"""Compiling rules into outcomes: what the engine builds once, before any query.

Every rule for each (robot, ball) it names is read once into a :class:`Plan` (its
trace's scan for that robot and ball, shared by the rules with the same trace), its
outcomes numbered in :class:`Outcomes`, and the pair's rules sorted (contested first,
then most specific) into a :class:`Pair`: a scan of few rules, or a table of the outcome
of every occupancy pattern of the homes they name. :class:`Compilation` holds all of it
for one engine; :meth:`Compilation.extended` recompiles only the pairs new rules name.
:meth:`Compilation.layout` lays the pairs out for the compiled batch loop
(:mod:`etkb.engine.kernels`). The queries are :class:`etkb.engine.core.Engine`'s.
"""

from __future__ import annotations

import array
import dataclasses
import operator
import threading
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import NamedTuple, overload

import numpy as np

from ..field import Field
from ..lang.parser import paused_gc
from ..lang.syntax import Goal, Home, Joint, Pass, Rule, Step, Trace
from . import kernels
from .decision import Decision, EngineRule, Move, decision_without_rule

__all__ = ["TABLE_MIN_RULES", "TABLE_MAX_HOMES", "TABLE_SMALL_HOMES", "Compilation",
           "CompiledRule", "Look", "OutcomeGroup", "Outcomes", "Pair", "Plan", "ScanStep",
           "read_trace", "resolve_step", "pass_lane", "words_of"]

# -- compiling rules into outcomes --------------------------------------------

TABLE_MIN_RULES = 9
"""A condition with fewer rules than this is answered by scanning them (a bounded scan),
unless its rules name at most :data:`TABLE_SMALL_HOMES` homes."""

TABLE_SMALL_HOMES = 8
"""A condition whose rules name this few homes gets a table however few its rules: 256
patterns at most, and a query is then one look-up instead of a scan in Python."""

TABLE_MAX_HOMES = 16
"""A condition's outcome table covers at most this many relevant homes (2**16 patterns).

Past it the condition's rules are scanned; see :class:`Engine`."""


class Plan:
    """A trace read for one (robot, ball), whatever rule it belongs to: its scan.

    ``needs[k]`` is the bit of the home step ``k`` needs free (0: always legal), and
    ``steps[k]`` where it leads: ``(move, robot_to, ball_to, goal, scores, tier,
    number of homes skipped before it, tiers shown or None for the trace's)``, the
    homes skipped being the first ones of ``skipped``. Outcome ``len(steps)`` is
    "every home occupied" (or "no usable step": ``why``). Rules with equal traces for
    the same robot and ball share one plan.
    """

    __slots__ = ("needs", "steps", "skipped", "trace", "why", "_columns", "_fields", "_shown")

    def __init__(self, needs: tuple[int, ...], steps: tuple[ScanStep, ...],
                 skipped: tuple[int, ...], trace: Trace, why: str) -> None:
        self.needs = needs
        self.steps = steps
        self.skipped = skipped
        self.trace = trace
        self.why = why
        self._columns: tuple[tuple[int, ...], ...] | None = None
        self._fields: list[tuple[object, ...] | None] | None = None
        self._shown: tuple[tuple[int, ...], ...] | None = None

    def __len__(self) -> int:
        """The number of outcomes: one per step, and "blocked"."""
        return len(self.steps) + 1

    def fields(self, k: int) -> tuple[object, ...]:
        """The fields of outcome ``k``'s :class:`Decision` that the rule does not give, in
        the order of :data:`PLAN_FIELDS`."""
        made = self._fields
        if made is None:
            made = self._fields = [None] * len(self)
        f = made[k]
        if f is None:
            f = made[k] = self._make_fields(k)
        return f

    def _make_fields(self, k: int) -> tuple[object, ...]:
        if k < len(self.steps):
            s = self.steps[k]
            return (True, s.robot_to, s.ball_to, s.goal, s.scores, s.move, s.tier,
                    self.skipped[:s.skipped], self.shown() if s.tiers is None else s.tiers, "")
        return (False, None, None, False, False, "none", None, self.skipped, self.shown(),
                self.why)

    def shown(self) -> tuple[tuple[int, ...], ...]:
        """The trace's tiers as printed (a joint by its first home), for the explanation."""
        if self._shown is None:
            self._shown = tuple(tuple(step_home(s) for s in tier) for tier in self.trace.ranked())
        return self._shown

    def columns(self) -> tuple[tuple[int, ...], ...]:
        """The batch API's columns, one entry per outcome: robot_to, ball_to (-1: None),
        legal, goal, tier (-1: None)."""
        if self._columns is None:
            steps = self.steps
            self._columns = (
                (*(s.robot_to for s in steps), -1),
                (*(-1 if s.ball_to is None else s.ball_to for s in steps), -1),
                (*(1 for _ in steps), 0),
                (*(int(s.goal) for s in steps), 0),
                (*(s.tier for s in steps), -1),
            )
        return self._columns


PLAN_FIELDS = ("legal", "robot_to", "ball_to", "goal", "scores", "move", "tier", "skipped",
               "_tiers", "_why_none")
"""The fields of a :class:`Decision` its plan gives (:meth:`Plan.fields`)."""


class ScanStep(NamedTuple):
    """One step of a plan's scan: the move it makes when its home is free."""

    move: Move
    robot_to: int
    ball_to: int | None
    goal: bool
    """a ``Goal`` trace: the ball lies in a goal home next to the robot"""
    scores: bool
    """the move scores (a ``Goal`` trace, or the ball dribbled into a goal home)"""
    tier: int
    skipped: int
    """how many of the plan's ``skipped`` homes the scan passed before this step"""
    tiers: tuple[tuple[int, ...], ...] | None
    """the tiers the explanation shows (None: the trace's own)"""


class CompiledRule(NamedTuple):
    """One rule for one (robot, ball).

    Outcome ``base + k`` is step ``k`` of the plan; ``base + len(plan.needs)`` is "blocked"."""

    occupied: int
    """the mask of the homes its condition says are occupied (bit ``h - 1``)"""
    free: int
    """the mask of the homes its condition says are free"""
    plan: Plan
    base: int
    """its first outcome"""


class OutcomeGroup(NamedTuple):
    """What a run of outcomes is made from."""

    rule: EngineRule
    rule_index: int
    """the rule's place in the engine's rules"""
    robot: int
    ball: int
    plan: Plan


@dataclass(frozen=True)
class Pair:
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
    rules: tuple[CompiledRule, ...]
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
    look: Look | None = None
    """``(bits, seen)`` of a table: what :meth:`etkb.engine.core.Engine.decide` reads."""


Look = tuple[tuple[int, ...], list[Decision | None]]
"""A table's ``bits`` and ``seen``, which a query reads (see :attr:`Compilation.looks`)."""


_NOWHERE = (None, None)
"""The source of a rule with no file and no line (one tuple for all their decisions)."""


class Outcomes(Sequence[Decision]):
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
        self.groups: list[OutcomeGroup] = []
        self.owner = array.array("i")
        """The group of each outcome, filled in when an outcome past it is made."""
        self.size = 0
        self._lock = threading.Lock()

    def reserve(self, group: OutcomeGroup) -> int:
        base = self.size
        self.groups.append(group)  # before its base: a group with a base is complete
        self.bases.append(base)
        self.size = base + len(group.plan)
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
            ends = np.array([*bases[1:], bases[-1] + len(self.groups[last].plan)], dtype=np.int64)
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
        # Each field set on the object itself, never through d.__dict__, which would give
        # every decision a dict of its own: without one, the decisions queries return lie
        # close together in memory, and at 200,000 rules a query's cost is mostly
        # reaching its decision.
        put = object.__setattr__
        for name, value in zip(PLAN_FIELDS, plan.fields(i - self.bases[g]), strict=True):
            put(d, name, value)
        put(d, "robot", robot)
        put(d, "ball", ball)
        put(d, "rule", er.rule)
        put(d, "source", (er.file, er.line) if er.file is not None or er.line is not None
            else _NOWHERE)
        put(d, "ref", er.ref)
        put(d, "index", i)
        return self.made.setdefault(i, d)  # one object per outcome, even across threads


@dataclass
class Compilation:
    """Everything compiled for one engine: its rules, their outcomes and pairs.

    Engines made by :meth:`extended` share :attr:`outcomes`, :attr:`plans` and
    :attr:`no_rule` with the one they came from (those only grow) and copy the pair
    lists (those are replaced pair by pair)."""

    field: Field
    rules: tuple[EngineRule, ...]
    outcomes: Outcomes = dataclasses.field(default_factory=lambda: Outcomes())
    """Every outcome compiled, indexed by :attr:`Decision.index` (each made on first use)."""
    plans: dict[int, tuple[dict[Trace, Plan], dict[Step, Resolved]]] = \
        dataclasses.field(default_factory=dict)
    """Per (robot, ball): the plan of each trace read, and each step resolved."""
    pairs: list[Pair | None] = dataclasses.field(default_factory=list)
    """Per (robot, ball), ``robot * stride + ball``: its rules without ``contested``."""
    cpairs: list[Pair | None] = dataclasses.field(default_factory=list)
    """Per (robot, ball) with a contested rule: its rules when the ball is contested
    (the contested ones first, then the others); None where it has none."""
    looks: list[Look | None] = dataclasses.field(default_factory=list)
    """Per (robot, ball): the table a query without ``contested`` reads (None: its rules
    are scanned, or it has none)."""
    clooks: list[Look | None] = dataclasses.field(default_factory=list)
    """Per (robot, ball): the table a contested query reads (its contested pair's, else
    its pair's)."""
    no_rule: dict[int, Decision] = dataclasses.field(default_factory=dict)
    """Per (robot, ball): its decision when no rule holds (one object, made on first use)."""
    team: tuple[int, ...] = ()
    """The teammate homes every rule of this compilation names (sorted, each once); empty
    for an engine's own compilation, which holds the rules naming no teammates."""
    mates: dict[tuple[int, ...], Compilation] = dataclasses.field(default_factory=dict)
    """The rules naming teammates, compiled apart by the teammate homes they name: such
    a rule holds only where those teammates stand, and then beats the rules naming fewer
    (:meth:`etkb.engine.core.Engine.decide`)."""

    def __post_init__(self) -> None:
        if not self.pairs:
            self.pairs = [None] * (self.stride * self.stride)
            self.cpairs = [None] * (self.stride * self.stride)
            self.looks = [None] * (self.stride * self.stride)
            self.clooks = [None] * (self.stride * self.stride)

    @property
    def stride(self) -> int:
        """(robot, ball) is pair ``robot * stride + ball``."""
        return self.field.size + 1

    @property
    def words(self) -> int:
        """64-bit words of occupancy per query in the batch loop."""
        return (self.field.size + 63) // 64

    @classmethod
    def of(cls, rules: Sequence[EngineRule], field: Field) -> Compilation:
        """``rules`` compiled on ``field``."""
        out = cls(field, tuple(rules))
        out.add(range(len(out.rules)))
        return out

    def extended(self, rules: Sequence[EngineRule]) -> Compilation:
        """This compilation with ``rules`` added after its own; only the pairs they name
        are rebuilt, and this one is left as it was."""
        out = dataclasses.replace(self, rules=self.rules + tuple(rules),
                                  pairs=list(self.pairs), cpairs=list(self.cpairs),
                                  looks=list(self.looks), clooks=list(self.clooks),
                                  mates=dict(self.mates))
        out.add(range(len(self.rules), len(out.rules)))
        return out

    def add(self, indices: Iterable[int]) -> None:
        """Compile the rules at ``indices`` (new, after every rule already compiled)."""
        plain: list[int] = []
        teamed: dict[tuple[int, ...], list[EngineRule]] = {}
        field = self.field
        for index in indices:
            er = self.rules[index]
            mates = er.rule.condition.teammates
            if self.team or not mates:
                plain.append(index)
            elif all(field.contains(h) for h in mates):  # else it can never hold
                teamed.setdefault(tuple(sorted(set(mates))), []).append(er)
        # Everything built here lives as long as the engine and holds no cycle, so the
        # collector's passes over a growing heap are paused (a third of a large build).
        with paused_gc():
            self._compile_pairs(self._by_pair(plain))
        for team, new in teamed.items():
            sub = self.mates.get(team)
            if sub is None:
                sub = Compilation(field, (), team=team)
            self.mates[team] = sub.extended(new)

    def _by_pair(self, indices: Iterable[int]) -> dict[int, list[int]]:
        """The rules at ``indices`` by the (robot, ball) they name, off-field ones left out."""
        field = self.field
        size = field.size
        rules = self.rules
        stride = self.stride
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

        def order(e: tuple[int, CompiledRule]) -> tuple[int, int, int]:
            # Contested first, then most specific; equal keeps rule order (lint: E402).
            c = rules[e[0]].rule.condition
            return (-c.contested, -c.specificity, e[0])

        for p, fresh in by_pair.items():
            robot, ball = divmod(p, self.stride)
            old = self.pairs[p]
            old_c = self.cpairs[p]
            entries = list(zip(old.indices, old.rules, strict=True)) if old is not None else []
            cache = self.plans.get(p)
            if cache is None:
                cache = self.plans[p] = ({}, {})
            plans, resolved = cache
            made = [(i, self._compile(robot, ball, i, plans, resolved)) for i in fresh]
            no_rule = old.no_rule if old is not None else self.no_rule_decision(robot, ball)
            plain = [e for e in made if not rules[e[0]].rule.condition.contested]
            if plain:
                entries_p = sorted(entries + plain, key=order)
                self.pairs[p] = self._tabulate(tuple(e[0] for e in entries_p),
                                                tuple(e[1] for e in entries_p), no_rule)
            if old_c is not None or len(plain) < len(made):
                base = (list(zip(old_c.indices, old_c.rules, strict=True)) if old_c is not None
                        else entries)
                entries_c = sorted(base + made, key=order)
                self.cpairs[p] = self._tabulate(tuple(e[0] for e in entries_c),
                                                 tuple(e[1] for e in entries_c), no_rule)
            pair = self.pairs[p]
            either = self.cpairs[p] or pair
            self.looks[p] = pair.look if pair is not None else None
            self.clooks[p] = either.look if either is not None else None

    def _compile(self, robot: int, ball: int, index: int, plans: dict[Trace, Plan],
                 resolved: dict[Step, Resolved]) -> CompiledRule:
        """Rule ``index`` for this robot and ball; ``plans`` and ``resolved`` are the pair's."""
        er = self.rules[index]
        rule = er.rule
        plan = plans.get(rule.trace)
        if plan is None:
            plan = plans[rule.trace] = read_trace(self.field, rule, robot, ball, resolved)
        occ = free = 0
        for h in set(rule.condition.occupied):
            occ |= 1 << (h - 1)
        for h in set(rule.condition.free):
            free |= 1 << (h - 1)
        return CompiledRule(occ, free, plan,
                            self.outcomes.reserve(OutcomeGroup(er, index, robot, ball, plan)))

    def _tabulate(self, indices: tuple[int, ...], rules: tuple[CompiledRule, ...],
                  no_rule: Decision) -> Pair:
        """One (robot, ball)'s rules, with the table of outcomes when they are many or
        name few homes."""
        outcomes = self.outcomes
        pair = table_pair(indices, rules, no_rule, self.words, self.field.size,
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
        return Pair(indices, rules, no_rule, scan)

    def no_rule_decision(self, robot: int, ball: int) -> Decision:
        key = robot * self.stride + ball
        d = self.no_rule.get(key)
        if d is None:  # one object however many threads ask at once
            d = self.no_rule.setdefault(key, decision_without_rule(robot, ball))
        return d

    def layout(self, all_pairs: list[Pair | None]) -> kernels.BatchLayout:
        """The pairs laid out for the batch loop, with the records of the outcomes their
        tables and scans can reach (see :mod:`etkb.engine.kernels`)."""
        pairs = np.zeros((self.stride * self.stride, 5), dtype=np.int64)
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
        words = self.words
        return kernels.BatchLayout(
            pairs=pairs, lut_byte=np.array(lut_byte, dtype=np.int64),
            lut=np.array(luts, dtype=np.uint16).reshape(-1, 256),
            tables=(np.concatenate(locals_) if locals_ else np.zeros(0, dtype=np.int64)
                    ).astype(np.uint16 if widest <= 1 << 16 else np.int32),
            r_occ=words_of(r_occ, words), r_free=words_of(r_free, words),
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
        outcomes = self.outcomes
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



def bits_of(mask: int) -> Iterator[int]:
    """The homes of a mask (bit ``h - 1`` for home ``h``), lowest first."""
    while mask:
        low = mask & -mask
        yield low.bit_length()
        mask ^= low


def read_trace(f: Field, rule: Rule, robot: int, ball: int, resolved: dict[Step, Resolved]
          ) -> Plan:
    """How ``rule``'s trace reads for this robot and ball: the scan, step by step.

    ``resolved`` caches :func:`resolve_step` for this robot and ball."""
    adjacent = robot == ball or f.adjacent(robot, ball)  # on the ball: dribbles as beside it
    needs: list[int] = []
    steps: list[ScanStep] = []
    skipped: list[int] = []
    trace = rule.trace
    for item in trace.items:
        if isinstance(item, Goal):
            if adjacent and ball in f.goals:
                steps.append(ScanStep("goal", robot, ball, True, True, 0, 0, ((ball,),)))
                needs.append(0)
            break
    goals = f.goals
    mates = rule.condition.teammates
    for t, tier in enumerate(trace.ranked()):
        for step in reversed(tier):  # right to left inside a tie
            if type(step) is Pass:
                lane = pass_lane(f, robot, ball, adjacent, step, mates)
                if lane is None:
                    continue
                # The ball to the teammate, the robot where it is; open while no
                # obstacle stands on the lane (several homes: a mask, not one bit).
                steps.append(ScanStep("pass", robot, step.second, False, False, t,
                                      len(skipped), None))
                need = 0
                for h in lane:
                    need |= 1 << (h - 1)
                needs.append(need)
                if not need:
                    break
                continue
            try:
                move = resolved[step]
            except KeyError:
                move = resolved[step] = resolve_step(f, robot, ball, adjacent, step)
            if move is None:
                continue
            kind, robot_to, ball_to, free = move
            steps.append(ScanStep(kind, robot_to, ball_to, False, ball_to in goals, t,
                                  len(skipped), None))
            if free is None:
                needs.append(0)
                break  # an always-legal step ends the scan: nothing after it is reachable
            needs.append(1 << (free - 1))
            skipped.append(free)
        if needs and needs[-1] == 0:
            break
    why = ("every home of the trace is occupied" if needs
           else "the trace names no move this field allows here")
    return Plan(tuple(needs), tuple(steps), tuple(skipped), trace, why)


def _column(masks: list[int], words: int) -> np.ndarray:
    """Python-int masks as an ``(n, words)`` uint64 array (fast when one word holds them)."""
    if words == 1:
        return np.array(masks, dtype=np.uint64).reshape(-1, 1)
    return words_of(masks, words)


def table_pair(indices: tuple[int, ...], rules: tuple[CompiledRule, ...], no_rule: Decision,
                words: int, size: int, robot: int, ball: int) -> Pair | None:
    """The pair with its table of outcomes, or None when its rules name too many homes."""
    n = len(rules)
    occ_masks = [r.occupied for r in rules]
    free_masks = [r.free for r in rules]
    plans = [r.plan for r in rules]
    needs = [bit for plan in plans for bit in plan.needs]
    named = 0
    for m in (*occ_masks, *free_masks, *dict.fromkeys(needs)):
        named |= m
    homes = tuple(bits_of(named))
    if len(homes) > TABLE_MAX_HOMES or (n < TABLE_MIN_RULES and len(homes) > TABLE_SMALL_HOMES):
        return None
    # Every mask rewritten in the pattern's bits (home homes[j] is bit j), all at once.
    occ, free, need = (_column(m, words) for m in (occ_masks, free_masks, needs))
    packed = [np.zeros(len(a), dtype=np.int64) for a in (occ, free, need)]
    for j, h in enumerate(homes):
        w, b = divmod(h - 1, 64)
        for a, out in zip((occ, free, need), packed, strict=True):
            out |= ((a[:, w] >> np.uint64(b)) & np.uint64(1)).astype(np.int64) << j
    lengths = np.array([len(plan.needs) for plan in plans], dtype=np.int64)
    bases = np.array([r.base for r in rules], dtype=np.int64)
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
    seen: list[Decision | None] = [None] * len(table)
    by_home = tuple(bits)
    return Pair(indices, rules, no_rule, (), homes, by_home, looked_up, table, seen,
                (by_home, seen))


def _pair_homes(pair: Pair) -> tuple[int, int]:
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


def words_of(masks: Sequence[int], words: int) -> np.ndarray:
    """Python-int masks as a ``(len(masks), words)`` array of 64-bit words."""
    out = np.zeros((len(masks), words), dtype=np.uint64)
    low = (1 << 64) - 1
    for i, mask in enumerate(masks):
        for w in range(words):
            out[i, w] = (mask >> (64 * w)) & low
    return out


Resolved = tuple[Move, int, "int | None", "int | None"] | None


def step_home(step: Step) -> int:
    """The home a step is shown by: a home's number, a joint's first, a pass's target."""
    if isinstance(step, Home):
        return step.number
    return step.second if isinstance(step, Pass) else step.first


def pass_lane(f: Field, robot: int, ball: int, adjacent: bool, step: Pass,
              teammates: tuple[int, ...]) -> tuple[int, ...] | None:
    """The homes that must be free for a pass step, or None when it is unusable here.

    A pass goes from the ball's home, which the robot holds (the ball next to it or
    under it), to a teammate's home of the condition; the robot's own home on the lane
    is no obstacle."""
    to = step.second
    if not adjacent or step.first != ball or to not in teammates or not f.contains(to) \
            or to in (robot, ball):
        return None
    return tuple(h for h in f.lane(ball, to) if h != robot)


def resolve_step(f: Field, robot: int, ball: int, adjacent: bool, step: Step) -> Resolved:
    """``(move, robot_to, ball_to, home that must be free)`` for a step, or None if unusable.

    The robot on the ball's home (``robot == ball``) dribbles the ball to a neighbour
    of its home and stays where it is; a joint has nothing to swap there. A pass needs
    its rule's teammates and a lane of homes (:func:`pass_lane`), so it is read by
    :func:`read_trace` and never here."""
    if isinstance(step, Pass):
        return None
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

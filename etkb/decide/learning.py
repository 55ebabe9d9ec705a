"""Learning on a miss: a decider that answers from the knowledge base and learns what it lacks.

Section 4, third stage: "To perform each new move, if the existing conditions
correspond to one of the conditions in the knowledge base, the previous eligibility
traces will be followed without new calculations, otherwise, a new trace will be
determined. If the new trace leads us to the desired goal, it will be added to the
other previous traces in the knowledge base along with the environmental conditions."

:class:`LearningDecider` does exactly that:

* **hit** — the engine over the KB finds a legal move: it is returned, nothing is
  computed;
* **miss** — there is no rule for the robot and ball (10 of the 240 conditions of
  the 4 x 4 field have no row in Tables 2-17), or the matching rule's every tier is
  occupied. The learner (:func:`etkb.learner.synthesis.solve.learn_rule`, imported here and only
  here) computes a trace for the current situation; if its rollout reaches the goal
  the trace is stored as a new rule with its condition and provenance, and the move
  is taken from it;
* **loop** — given the attack's :class:`AttackHistory`, a legal answer that would
  follow a trace back to a situation the robot has already been in during this
  attack, under the same occupancy, is a miss too: that trace does not lead to
  the goal, the robot sees it from its own history, and a new trace is learned
  for the current situation under the current obstacles (stored only if its
  rollout reaches the goal, with the loop in its provenance). The engine then
  prefers the new, more specific rule.

Which occupied homes become the condition
    the occupied **candidate homes** of the move: the robot's neighbours when it
    walks to the ball, the ball's neighbours when it dribbles. Those are the only
    homes that can make a tier legal or illegal, and the learned trace leaves them
    out, so the rule must not fire when they are free (a general rule, or a less
    specific one, answers then). Obstacles farther away shape the learned values but
    not which moves exist; putting them in the condition would make a rule that
    almost never recurs. If a rule with exactly that condition already exists (it
    was blocked by a larger layout), the condition names every occupied home of the
    layout instead, which is then strictly more specific.

A situation found **unlearnable** (no free candidate home, no trace that reaches the
goal, or its condition's rule already stored and blocked) is remembered by the
decider: met again, it is answered as before (a miss, unlearnable, the KB's own
answer followed) without asking the learner or the KB again (``remembered`` counts
those). Whether a situation can be learned does not depend on the rules stored, and
rules are only ever added, so the memory never goes stale.

**Learning off the tick** (``defer`` >= 1): a miss hands the solve to a background
thread and the robot plays the *safe move* meanwhile, the answer the decider gives
an unlearnable situation (no legal tier: hold; a loop: the KB's own answer, legal);
:meth:`LearningDecider.advance` (once a tick, by the match) stores the result at the
``defer``-th tick after the miss, waiting for it only if it is not ready by then
(``waits``). The tick a rule is stored at never depends on the machine's speed, so
a seeded series is reproducible; :meth:`LearningDecider.settle` stores what is still
pending (the end of a match).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Literal

from ..engine.core import Decision, Engine
from ..errors import KnowledgeBaseError
from ..kb.store import KnowledgeBase
from ..lang.syntax import Condition, Count, Rule, Trace
from ..validate import whole

__all__ = ["LearningDecider", "LearnEvent", "AttackHistory", "Situation", "learning_condition",
           "learned_count"]

Reason = Literal["no rule", "blocked", "loop"]

Situation = tuple[int, int]
"""``(robot, ball)``: where the robot and the ball are, in homes."""

_Key = tuple[int, int, tuple[int, ...]]
"""``(robot, ball, occupied)``: a situation under its obstacles (``occupied`` sorted)."""


class AttackHistory:
    """The situations one robot has reached by following its decisions in one attack.

    A chain of ``(robot, ball)`` situations under one occupancy, each the one the
    previous decision leads to. :meth:`observe` adds the situation a robot is in
    and returns the loop it closes, if any: the situations from its last visit back
    to it. The chain starts afresh when the occupancy changes or the robot ends up
    somewhere its last decision does not lead (a tackle, the ball rolling, a home
    clipped on the way): only a return made by following the traces themselves is
    a loop. A situation already found on a loop in this attack does not count again,
    so an attack misses at most once per situation. :meth:`interrupt` ends the
    chain without forgetting those.

    One history per robot; :meth:`clear` it when a new attack begins.
    """

    __slots__ = ("_chain", "_last", "_index", "_occupied", "_expect", "_settled")

    def __init__(self) -> None:
        self._chain: list[Situation] = []
        self._index: dict[Situation, int] = {}
        self._last: Situation | None = None
        self._occupied: tuple[int, ...] | None = None
        self._expect: Situation | None = None
        self._settled: set[tuple[Situation, tuple[int, ...]]] = set()

    def clear(self) -> None:
        """Forget the attack: the next situation starts a new chain."""
        self.interrupt()
        self._settled.clear()

    def interrupt(self) -> None:
        """End the chain: what the robot does for now is no trace to go round.

        A match interrupts the history of a robot off the ball: while a teammate
        carries it or a shot is on its way, the robot's own trace does not make the
        attack go on or stall, and its coming and going is no loop to learn from.
        The next situation observed starts a new chain; the situations already
        found on a loop in this attack stay counted.
        """
        self._chain.clear()
        self._index.clear()
        self._last = self._occupied = self._expect = None

    @property
    def chain(self) -> tuple[Situation, ...]:
        """The situations of the current chain, in the order they were reached."""
        return tuple(self._chain)

    def observe(self, robot: int, ball: int, occupied: tuple[int, ...]
                ) -> tuple[Situation, ...] | None:
        """Add the situation the robot is in; the loop it closes (first = last), or ``None``.

        ``occupied`` must be sorted. Observing the situation the robot is already in
        (a robot stays in a home for several ticks) changes nothing.
        """
        here = (robot, ball)
        if here == self._last and occupied == self._occupied:
            return None
        if occupied != self._occupied or here != self._expect:
            self._restart(here, occupied)
            return None
        at = self._index.get(here)
        self._append(here)
        if at is None or (here, occupied) in self._settled:
            return None
        self._settled.add((here, occupied))
        return tuple(self._chain[at:])

    def follow(self, robot_to: int | None, ball_to: int | None, ball: int) -> None:
        """Note where the decision just taken leads (no legal move: nowhere new)."""
        if robot_to is None:
            self._expect = self._last
        else:
            self._expect = (robot_to, ball if ball_to is None else ball_to)

    def _restart(self, here: Situation, occupied: tuple[int, ...]) -> None:
        self._chain.clear()
        self._index.clear()
        self._occupied = occupied
        self._append(here)

    def _append(self, here: Situation) -> None:
        # The index keeps each situation's latest place: a loop is read from there.
        self._index[here] = len(self._chain)
        self._chain.append(here)
        self._last = here


@dataclass(frozen=True)
class LearnEvent:
    """One miss: the situation, why it missed, and what learning did about it."""

    robot: int
    ball: int
    occupied: tuple[int, ...]
    reason: Reason
    outcome: Literal["learned", "unlearnable"]
    rule_id: int | None
    """the KB id of the rule stored (None when nothing was stored)"""
    detail: str = ""
    loop: tuple[Situation, ...] = ()
    """for a loop: the ``(robot, ball)`` situations of the loop, from this one back to it"""


def learning_condition(kb_field: Any, robot: int, ball: int, occupied: Iterable[int]
                       ) -> Condition:
    """The condition a rule learned in this situation is stored with (see the module doc)."""
    occ = set(occupied)
    if kb_field.adjacent(robot, ball):
        candidates = set(kb_field.neighbours(ball)) - {robot}
    else:
        candidates = set(kb_field.neighbours(robot))
    return Condition(robot, (ball,), tuple(sorted(occ & candidates)))


def learned_count(trace: Trace) -> Count:
    """The paper's count column for a learned one-ball rule (``2×1=2``, ``1`` ...)."""
    from ..lang.counting import canonical_count

    return canonical_count(trace, 1)


@dataclass
class LearningDecider:
    """Decide from a knowledge base; on a miss, learn, check, store, and decide again.

    ``learn`` defaults to :func:`etkb.learner.synthesis.solve.learn_rule` (exact values on the known
    model); any callable with its signature and result type will do. ``rewards`` is
    passed through to it.

    ``misses`` and ``learned`` count every miss and every rule stored;
    ``loop_misses`` and ``loops_learned`` count the part of them that were loops
    (only a caller that passes ``history`` to :meth:`decide` has any);
    ``remembered`` the misses answered from the memory of unlearnable situations.

    ``defer`` (ticks, 0 by default: learning inside the decision) moves the learning
    off the tick (see the module doc): ``waits`` counts the results not ready at
    their tick, ``deferred`` the misses met again (and answered with the safe move)
    while their situation's learning ran. :meth:`close` ends the background thread.
    """

    kb: KnowledgeBase
    rewards: Any = None
    learn: Callable[..., Any] | None = None
    hits: int = 0
    misses: int = 0
    learned: int = 0
    unlearnable: int = 0
    loop_misses: int = 0
    loops_learned: int = 0
    events: list[LearnEvent] = field(default_factory=list)
    remembered: int = 0
    defer: int = 0
    waits: int = 0
    deferred: int = 0
    clock: int = 0
    """ticks told by :meth:`advance` (learning off the tick only)"""
    durable: bool = False
    """Wait for the disk on every learned rule. By default a rule learned on a
    knowledge base in WAL mode (every file etkb creates) is committed without waiting
    for the disk (SQLite's ``synchronous = NORMAL``): it survives the process ending at
    any moment, and only the operating system failing or the power going can lose the
    last rules learned, never the file's consistency; the wait is most of the cost of a
    tick that learns (about 10 ms against 0.3 ms, docs/benchmarks.md). Rollback-journal
    files always wait."""
    _engine: Engine | None = field(default=None, repr=False)
    _unlearnable: dict[_Key, str] = field(default_factory=dict, repr=False)
    _pending: dict[_Key, _Job] = field(default_factory=dict, repr=False)
    _pool: ThreadPoolExecutor | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        whole(self.defer, "defer", low=0, unit="of ticks")

    @property
    def field(self) -> Any:
        return self.kb.field

    @property
    def engine(self) -> Engine:
        if self._engine is None:
            self._engine = Engine.from_kb(self.kb)
        return self._engine

    def refresh(self) -> None:
        """Re-read the KB (after another process or the caller changed it)."""
        self._engine = Engine.from_kb(self.kb)

    def counters(self) -> dict[str, int]:
        return {"hits": self.hits, "misses": self.misses, "learned": self.learned,
                "unlearnable": self.unlearnable}

    @property
    def pending(self) -> int:
        """Situations whose learning runs off the tick and is not stored yet."""
        return len(self._pending)

    def advance(self) -> None:
        """A tick begins: store the results due now (learning off the tick).

        A result not ready at its tick is waited for (counted in ``waits``), so the
        rules stored before each tick's decisions are the same on any machine.
        """
        self.clock += 1
        if not self._pending:
            return
        due = [job for job in self._pending.values() if job.due <= self.clock]
        for job in due:
            self._apply(job)

    def settle(self) -> None:
        """Store every pending result now (a match ends: its misses are learned before the next)."""
        for job in list(self._pending.values()):
            self._apply(job, count_wait=False)

    def close(self) -> None:
        """Store what is pending and end the background thread (learning off the tick)."""
        self.settle()
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def decide(self, robot: int, ball: int, occupied: Iterable[int] = (), *,
               history: AttackHistory | None = None, contested: bool = False,
               teammates: Iterable[int] = ()) -> Decision:
        """The engine's decision, learning a rule first when the KB has none that applies.

        With ``history`` (the robot's :class:`AttackHistory` for this attack, which
        this call updates): back in a situation it reached earlier in the attack by
        following its decisions, under the same occupancy, the KB's answer would go
        round the loop again, and is a miss as well (reason ``loop``). The robot on the
        ball's home (``robot == ball``) is never a miss: its rule's move is followed (the
        situation it leads to, the robot beside the ball, goes on the chain), and
        without one nothing is learned.

        ``contested``: the ball is contested, so the KB's contested rules decide where
        they hold (:meth:`etkb.engine.core.Engine.decide`); a miss learns the plain
        rule of the situation, as without it. ``teammates``: where the robot's teammates
        stand (also among ``occupied``), so the KB's rules naming them decide where they
        hold; such a rule's move is a hit, and the ball passed to a teammate ends the
        robot's chain on the ball (its history is interrupted).
        """
        if history is not None and not isinstance(history, AttackHistory):
            raise ValueError(f"history must be an AttackHistory, actual value: {history!r}")
        if teammates:
            d = self.engine.decide(robot, ball, occupied, contested=contested,
                                   teammates=teammates)
            if d.rule is not None and d.rule.condition.teammates and d.legal:
                self.hits += 1
                if d.move == "pass":
                    if history is not None:
                        history.interrupt()
                    return d
                return _followed(d, history)
        d = self.engine.decide(robot, ball, occupied, contested=contested)  # validates input
        if d.on_ball:
            # The KB's rule for the robot on the ball's home, or a fact of the continuous
            # world, not a gap in the KB: nothing to learn. A rule's move is followed:
            # the situation it leads to, the robot beside the ball, goes on the chain.
            return _followed(d, history) if d.legal else d
        occ = tuple([h for h in occupied if h != robot and h != ball])
        if not d.legal:
            # Another process may have added rules since: reread (cheap if unchanged).
            self._engine = Engine.from_kb(self.kb)
            d = self._engine.decide(robot, ball, occ, contested=contested)
        loop: tuple[Situation, ...] | None = None
        if history is not None:
            occ_sorted = tuple(sorted(set(occ)))
            loop = history.observe(d.robot, d.ball, occ_sorted)
        if d.legal and loop is None:
            self.hits += 1
            return _followed(d, history)
        self.misses += 1
        reason: Reason = "no rule" if d.rule is None else "blocked"
        if d.legal:
            reason = "loop"
            self.loop_misses += 1
        cycle = loop if d.legal and loop is not None else ()
        key: _Key = (d.robot, d.ball, tuple(sorted(set(occ))))
        known = self._unlearnable.get(key)
        if known is None and self.defer:
            # Off the tick: the robot plays the safe move (what it plays where nothing
            # can be learned) until the result is stored, self.defer ticks on.
            if key in self._pending:
                self.deferred += 1
            else:
                self._submit(key, reason, cycle)
            return _followed(d, history)
        if known is not None:
            self.remembered += 1
            rule_id, detail = None, known
        else:
            rule_id, detail = self._learn(d.robot, d.ball, occ, cycle or None)
            if rule_id is None:
                self._unlearnable[key] = detail
        self._record(key, reason, cycle, rule_id, detail)
        if rule_id is None:
            return _followed(d, history)  # a loop that cannot be learned is still followed
        self._engine = Engine.from_kb(self.kb)
        return _followed(self._engine.decide(d.robot, d.ball, occ, contested=contested), history)

    def _record(self, key: _Key, reason: Reason, cycle: tuple[Situation, ...],
                rule_id: int | None, detail: str) -> None:
        if cycle:
            detail = f"the KB's traces go round a loop ({_loop_text(cycle)}); {detail}"
        robot, ball, occ = key
        self.events.append(LearnEvent(robot, ball, occ, reason,
                                      "unlearnable" if rule_id is None else "learned", rule_id,
                                      detail, cycle))
        if rule_id is None:
            self.unlearnable += 1
            return
        self.learned += 1
        if reason == "loop":
            self.loops_learned += 1

    def _submit(self, key: _Key, reason: Reason, cycle: tuple[Situation, ...]) -> None:
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="etkb-learn")
        learn = self.learn if self.learn is not None else _learn_exact
        robot, ball, occ = key
        future = self._pool.submit(learn, self.field, robot, ball, frozenset(occ),
                                   rewards=self.rewards)
        self._pending[key] = _Job(key, reason, cycle, self.clock + self.defer, future)

    def _apply(self, job: _Job, *, count_wait: bool = True) -> None:
        """Store one result of learning off the tick, in the main thread."""
        del self._pending[job.key]
        if count_wait and not job.future.done():
            self.waits += 1
        result = job.future.result()  # a learner's error surfaces here, in the match
        robot, ball, occ = job.key
        rule_id, detail = self._store(robot, ball, occ, result, job.cycle or None)
        if rule_id is None:
            self._unlearnable[job.key] = detail
        self._record(job.key, job.reason, job.cycle, rule_id, detail)
        if rule_id is not None:
            self._engine = Engine.from_kb(self.kb)

    def _learn(self, robot: int, ball: int, occupied: tuple[int, ...],
               loop: tuple[Situation, ...] | None = None) -> tuple[int | None, str]:
        learn = self.learn if self.learn is not None else _learn_exact
        result = learn(self.field, robot, ball, frozenset(occupied), rewards=self.rewards)
        return self._store(robot, ball, occupied, result, loop)

    def _store(self, robot: int, ball: int, occupied: tuple[int, ...], result: Any,
               loop: tuple[Situation, ...] | None) -> tuple[int | None, str]:
        """Store a learned trace as a rule if it reaches the goal; its id (None: nothing)."""
        if not result.trace.items:
            return None, "no move is possible: every candidate home is occupied"
        if not result.reaches_goal:
            return None, "the learned trace does not reach the goal; nothing stored"
        condition = learning_condition(self.field, robot, ball, occupied)
        if self.kb.has_condition(condition):
            condition = Condition(robot, (ball,), tuple(sorted(set(occupied))))
            if self.kb.has_condition(condition):
                return None, "a rule with this exact condition exists and is blocked"
        rule = Rule(condition, result.trace, None, learned_count(result.trace))
        params = dict(result.params)
        if loop is not None:
            # Why it was learned: the KB's own traces went round this loop.
            params["miss"] = "loop"
            params["loop"] = [list(s) for s in loop]
        try:
            with _commit_speed(self.kb, self.durable):
                rule_id = self.kb.add_rule(
                    rule, algorithm=result.algorithm, params=params,
                    seed=_int_or_none(params.get("seed")),
                    episodes=_int_or_none(params.get("episodes")), q_values=result.tier_values)
        except KnowledgeBaseError:
            # Another process sharing the KB stored a rule for this condition first:
            # the KB's rule stands (the engine reread below follows it).
            stored = self.kb.query(robot, ball, occupied)
            if not stored:
                raise
            return stored[0].id, "another writer stored a rule for this condition first"
        return rule_id, f"rollout reaches the goal in {len(result.rollout) - 1} moves"


@dataclass(frozen=True)
class _Job:
    """One situation's learning off the tick: stored at tick ``due``."""

    key: _Key
    reason: Reason
    cycle: tuple[Situation, ...]
    due: int
    future: Future[Any]


@lru_cache(maxsize=1024)
def _learn_exact(field: Any, robot: int, ball: int, occupied: frozenset[int], *,
                 rewards: Any = None) -> Any:
    """:func:`etkb.learner.synthesis.solve.learn_rule`, remembered.

    Its values are exact, so the same situation always learns the same trace: a
    situation met again (a loop that cannot reach the goal, a robot boxed in,
    attack after attack) is not solved again.
    """
    from ..learner.synthesis.solve import learn_rule  # the one place etkb needs the learner

    return learn_rule(field, robot, ball, occupied, rewards=rewards)


@contextmanager
def _commit_speed(kb: KnowledgeBase, durable: bool) -> Iterator[None]:
    """Commits without waiting for the disk inside (see :attr:`LearningDecider.durable`)."""
    conn = kb.db.conn
    if durable or conn.in_transaction:
        yield
        return
    mode = conn.execute("PRAGMA journal_mode").fetchone()[0]
    level = conn.execute("PRAGMA synchronous").fetchone()[0]
    if str(mode).lower() != "wal" or level < 2:  # not WAL, or already not waiting
        yield
        return
    conn.execute("PRAGMA synchronous = NORMAL")
    try:
        yield
    finally:
        conn.execute(f"PRAGMA synchronous = {int(level)}")


def _followed(d: Decision, history: AttackHistory | None) -> Decision:
    if history is not None:
        history.follow(d.robot_to, d.ball_to, d.ball)
    return d


def _loop_text(loop: tuple[Situation, ...]) -> str:
    return " -> ".join(f"robot {r} ball {b}" for r, b in loop)


def _int_or_none(value: object) -> int | None:
    return value if isinstance(value, int) and not isinstance(value, bool) else None

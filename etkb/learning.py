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
  occupied. The learner (:func:`learner.solve.learn_rule`, imported here and only
  here) computes a trace for the current situation; if its rollout reaches the goal
  the trace is stored as a new rule with its condition and provenance, and the move
  is taken from it.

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
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, Literal

from .engine import Decision, Engine
from .errors import KnowledgeBaseError
from .kb import KnowledgeBase
from .syntax import Condition, Count, Rule, Trace

__all__ = ["LearningDecider", "LearnEvent", "learning_condition", "learned_count"]

Outcome = Literal["hit", "learned", "unlearnable"]


@dataclass(frozen=True)
class LearnEvent:
    """One miss: the situation, why it missed, and what learning did about it."""

    robot: int
    ball: int
    occupied: tuple[int, ...]
    reason: Literal["no rule", "blocked"]
    outcome: Literal["learned", "unlearnable"]
    rule_id: int | None
    """the KB id of the rule stored (None when nothing was stored)"""
    detail: str = ""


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
    from .counting import canonical_count

    return canonical_count(trace, 1)


@dataclass
class LearningDecider:
    """Decide from a knowledge base; on a miss, learn, check, store, and decide again.

    ``learn`` defaults to :func:`learner.solve.learn_rule` (exact values on the known
    model); any callable with its signature and result type will do. ``rewards`` is
    passed through to it.
    """

    kb: KnowledgeBase
    rewards: Any = None
    learn: Callable[..., Any] | None = None
    hits: int = 0
    misses: int = 0
    learned: int = 0
    unlearnable: int = 0
    events: list[LearnEvent] = field(default_factory=list)
    _engine: Engine | None = field(default=None, repr=False)

    @property
    def field(self) -> Any:
        return self.kb.field

    @property
    def engine(self) -> Engine:
        if self._engine is None:
            self._engine = self.kb.engine()
        return self._engine

    def refresh(self) -> None:
        """Re-read the KB (after another process or the caller changed it)."""
        self._engine = self.kb.engine()

    def counters(self) -> dict[str, int]:
        return {"hits": self.hits, "misses": self.misses, "learned": self.learned,
                "unlearnable": self.unlearnable}

    def decide(self, robot: int, ball: int, occupied: Iterable[int] = ()) -> Decision:
        """The engine's decision, learning a rule first when the KB has none that applies."""
        occ = tuple(occupied)
        d = self.engine.decide(robot, ball, occ)  # validates the input
        if not d.legal:
            # Another process may have added rules since: reread (cheap if unchanged).
            self._engine = self.kb.engine()
            d = self._engine.decide(robot, ball, occ)
        if d.legal:
            self.hits += 1
            return d
        self.misses += 1
        reason: Literal["no rule", "blocked"] = "no rule" if d.rule is None else "blocked"
        rule_id, detail = self._learn(d.robot, d.ball, occ)
        if rule_id is None:
            self.unlearnable += 1
            self.events.append(LearnEvent(d.robot, d.ball, tuple(sorted(occ)), reason,
                                          "unlearnable", None, detail))
            return d
        self.learned += 1
        self.events.append(LearnEvent(d.robot, d.ball, tuple(sorted(occ)), reason, "learned",
                                      rule_id, detail))
        self._engine = self.kb.engine()
        return self._engine.decide(d.robot, d.ball, occ)

    def _learn(self, robot: int, ball: int, occupied: tuple[int, ...]
               ) -> tuple[int | None, str]:
        learn = self.learn
        if learn is None:
            from learner.solve import learn_rule  # the one place etkb needs the learner

            learn = learn_rule
        result = learn(self.field, robot, ball, frozenset(occupied), rewards=self.rewards)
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
        try:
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


def _int_or_none(value: object) -> int | None:
    return value if isinstance(value, int) and not isinstance(value, bool) else None

"""The deciders a simulator episode can use, built and warm before kick-off.

- ``kb``: the knowledge base (the paper's Tables 2-17 on the paper's field, the rules
  given or learned for the field on another; plus whatever it learns) with
  a :class:`BackgroundLearner`: a hit is answered at once; on a miss the learning
  runs in a worker thread while the robot makes a safe move (the straight line:
  at the ball, then at the goal), and the learned rule is stored and followed as
  soon as it is ready. A return, by the KB's own traces, to a situation of the same
  episode under the same obstacles is a loop (the paper's rows 72 and 27 send a
  robot from 5 to 2 and back for the ball in 11); the safe move breaks it. Each
  choice says which happened (``kb``: ``hit``, ``miss`` or ``loop``; ``note``).
- ``engine``: the rules only (the paper's, or those given), through
  :class:`~etkb.engine.core.Engine` (a miss is no legal move: the robot stays).
- ``straight``: :class:`~etkb.policy.StraightDecider`, the baseline, the same in every
  mode; ``heuristic``: the same runner carried out with the mode's levers.

:func:`build_decider` also warms the chosen decider: the engine's tables are built,
the ten conditions the paper's tables lack are learned and stored before the first
kick-off (with no obstacles), and one decision of every situation is taken once.

A knowledge base knows its field: :func:`play_field` finds the field a run plays on
from the rule files and the knowledge base given (the paper's 4 x 4 when neither
names one), and rules of different fields never mix (a ``ValueError`` naming both).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

from ..decide.learning import AttackHistory, LearningDecider
from ..engine.core import Engine
from ..field import DEFAULT_FIELD, Field
from ..kb.store import KnowledgeBase, field_text, same_field
from ..mapping.geometry import HalfField
from ..policy import Choice, DeciderBase, EngineDecider, HeuristicDecider, StraightDecider, View
from ..policy.rules import match_engine, open_match_kb, rule_file_field, rules_for

__all__ = ["DeciderKind", "DECIDERS", "BackgroundLearner", "build_decider", "Warmup",
           "play_field"]

DeciderKind = Literal["kb", "engine", "straight", "heuristic"]
DECIDERS: tuple[DeciderKind, ...] = ("kb", "engine", "straight", "heuristic")

Key = tuple[int, int, frozenset[int]]


class BackgroundLearner(DeciderBase):
    """A knowledge-base decider whose misses never stall a cycle (see the module doc)."""

    name = "kb"
    avoids_occupied = True

    def __init__(self, kb: KnowledgeBase, pitch: HalfField) -> None:
        self.kb = kb
        self._results: dict[Key, Any] = {}
        self.learning = LearningDecider(kb, learn=self._learned)
        self.fallback = StraightDecider(pitch.grid, pitch.goal_centre)
        self._engine_decider = EngineDecider(self.learning.engine, "kb")
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="etkb-learn")
        self._job: tuple[Key, Future[Any]] | None = None
        self._history = AttackHistory()
        self._loops: set[Key] = set()
        self.hits = self.misses = self.fallbacks = self.learned = self.unlearnable = 0
        self.loops = 0
        self.learn_seconds: list[float] = []

    def _learned(self, field: Any, robot: int, ball: int, occupied: frozenset[int], *,
                 rewards: Any = None) -> Any:
        """The learning decider's ``learn``: the worker's result (computed here if absent)."""
        key = (robot, ball, occupied)
        if key not in self._results:
            self._results[key] = _learn(field, robot, ball, occupied)
        return self._results[key]

    def choose(self, view: View) -> Choice:
        occ = frozenset(h for h in view.occupied if h not in (view.robot, view.ball))
        key = (view.robot, view.ball, occ)
        if key in self._loops:
            return self._safe(view, "loop", "a loop of the KB's traces in this episode: "
                              "broken with the straight line")
        d = self.learning.engine.decide(view.robot, view.ball, view.occupied)
        if d.legal:
            if self._history.observe(view.robot, view.ball, tuple(sorted(occ))) is not None:
                # Back where the KB's own traces brought the robot before, under the same
                # obstacles: following them again goes round the loop (a walk from 5 to 2
                # and from 2 to 5 for the ball in 11, say). A rule with the same condition
                # exists, so none can be stored; the straight line breaks the loop.
                self._loops.add(key)
                self.loops += 1
                return self._safe(view, "loop", "a loop of the KB's traces in this episode: "
                                  "broken with the straight line")
            self._history.follow(d.robot_to, d.ball_to, d.ball)
            self.hits += 1
            return self._engine_decider._carry_out(d, "hit")
        self._collect()
        if key in self._results:
            before = self.learning.learned
            d = self.learning.decide(view.robot, view.ball, tuple(sorted(occ)))
            self.misses += 1
            if self.learning.learned > before:
                self.learned += 1
                self._engine_decider = EngineDecider(self.learning.engine, "kb")
            if d.legal:
                c = EngineDecider._carry_out(d, "miss")
                return replace(c, note="learned in the background, then followed")
            self.unlearnable += 1
        elif self._job is None:
            self._job = (key, self._pool.submit(_timed, self.learning.field, *key))
        return self._safe(view, "miss", "a miss: learning in the background; meanwhile "
                          "the straight line")

    def _safe(self, view: View, kb: Literal["miss", "loop"], note: str) -> Choice:
        self.fallbacks += 1
        self._history.interrupt()
        c = self.fallback.choose(view)
        return Choice(c.kind, c.robot_to, c.ball_to, c.point, "fallback: straight", note, kb,
                      safe=True)

    def _collect(self) -> None:
        if self._job is not None and self._job[1].done():
            key, fut = self._job
            self._job = None
            result, seconds = fut.result()
            self._results[key] = result
            self.learn_seconds.append(seconds)

    def reset(self) -> None:
        """A new episode: forget its history and its loops (the KB keeps what it learned)."""
        self._history.clear()
        self._loops.clear()

    def close(self) -> None:
        """Wait for a learning job still running, and stop the worker."""
        self._pool.shutdown(wait=True)


def _learn(field: Any, robot: int, ball: int, occupied: frozenset[int]) -> Any:
    from ..learner.synthesis.solve import learn_rule

    return learn_rule(field, robot, ball, occupied)


def _timed(field: Any, robot: int, ball: int, occupied: frozenset[int]) -> tuple[Any, float]:
    t = time.perf_counter()
    result = _learn(field, robot, ball, occupied)
    return result, time.perf_counter() - t


class RulesOnly(DeciderBase):
    """The engine over the paper's rules; a miss is no legal move (the robot stays)."""

    name = "engine"
    avoids_occupied = True

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self.inner = EngineDecider(engine, "engine")
        self.hits = self.misses = self.fallbacks = 0

    def choose(self, view: View) -> Choice:
        c = self.inner.choose(view)
        if c.kind == "hold":
            self.misses += 1
        else:
            self.hits += 1
        return c



class Straight(DeciderBase):
    """The straight-line baseline (no knowledge base); ``heuristic``: the same runner,
    which the client carries out with the mode's levers (:class:`~etkb.policy.HeuristicDecider`)."""

    name = "straight"
    avoids_occupied = False

    def __init__(self, pitch: HalfField, *, heuristic: bool = False) -> None:
        runner = HeuristicDecider if heuristic else StraightDecider
        self.inner = runner(pitch.grid, pitch.goal_centre)
        self.name = self.inner.name
        self.hits = self.misses = self.fallbacks = 0

    def choose(self, view: View) -> Choice:
        return self.inner.choose(view)



@dataclass(frozen=True)
class Warmup:
    """What warming the decider took, before kick-off."""

    seconds: float
    learned: int
    """conditions learned and stored before kick-off"""
    kb_rules: int | None


def play_field(rules: Sequence[str | Path] = (), kb_path: Path | None = None) -> Field:
    """The field a run plays on: the rule files', else the knowledge base's, else 4 x 4.

    ``rules``: rule files, all written for one field (their ``field`` header; a file
    without one is the paper's 4 x 4). ``kb_path``: a knowledge base; an existing one
    has its field recorded. Rule files of different fields, or rule files of one field
    and an existing knowledge base of another, are a ``ValueError`` naming both:
    rules of different fields never mix.

    >>> from etkb.rules import RULES_DIR
    >>> f = play_field([RULES_DIR / "learned" / "8x6.etr"])
    >>> f.width, f.height, f.goals, play_field() == DEFAULT_FIELD
    (8, 6, (4, 5), True)
    """
    from ..lang.parser import load_rule_file

    field: Field | None = None
    if rules:
        first = load_rule_file(Path(rules[0]))
        field = rule_file_field(first)
        # Every file checked against the first one's field (a ValueError naming both).
        rules_for(field, (first, *(Path(r) for r in rules[1:])) if len(rules) > 1 else first)
    if kb_path is not None and Path(kb_path).exists():
        kb = KnowledgeBase(kb_path, readonly=True)
        try:
            theirs = kb.field
        finally:
            kb.close()
        if field is not None and not same_field(theirs, field):
            raise ValueError(f"kb: {kb_path} is written for the field {field_text(theirs)}, the "
                             f"rules {rules[0]} for {field_text(field)}: rules of different "
                             "fields never mix")
        field = theirs
    return field if field is not None else DEFAULT_FIELD


def build_decider(kind: str, pitch: HalfField, *, kb_path: Path | None = None,
                  rules: Sequence[str | Path] = ()
                  ) -> tuple[BackgroundLearner | RulesOnly | Straight, Warmup]:
    """The decider ``kind`` (:data:`DECIDERS`), built and warm (see the module doc).

    ``kb_path``: the knowledge base ``kb`` decides from and grows (a new file is
    filled with ``rules``); required for ``kb``. ``rules``: the rule files of
    ``kb`` (a new knowledge base) and ``engine``, in order, all written for the
    pitch's field; by default the paper's Tables 2-17 on the paper's field and the
    rules learned for the field on any other
    (:func:`etkb.policy.rules.rules_for`). An existing knowledge base keeps its
    rules and must be of the pitch's field. Raises ``ValueError`` (or
    :class:`~etkb.errors.KnowledgeBaseError`) naming both fields otherwise.
    """
    if kind not in DECIDERS:
        raise ValueError(f"decider must be one of {', '.join(DECIDERS)}, actual value: {kind!r}")
    t0 = time.perf_counter()
    field = pitch.grid
    source = _rules_source(rules)
    if kind in ("straight", "heuristic"):
        return (Straight(pitch, heuristic=kind == "heuristic"),
                Warmup(time.perf_counter() - t0, 0, None))
    if kind == "engine":
        engine = match_engine(field, source)
        _touch(engine, field)
        return RulesOnly(engine), Warmup(time.perf_counter() - t0, 0, len(engine.rules))
    if kb_path is None:
        raise ValueError("kb_path must be given for the kb decider, actual value: None")
    if source is not None:
        rules_for(field, source)  # rules of another field are refused, new kb or not
    kb = open_match_kb(kb_path, source, field)
    learner = BackgroundLearner(kb, pitch)
    engine = learner.learning.engine
    learned = 0
    for r in field.homes:
        for b in field.homes:
            if r != b and not engine.covers(r, b):
                d = learner.learning.decide(r, b, ())
                learned += d.legal
    learner._engine_decider = EngineDecider(learner.learning.engine, "kb")
    _touch(learner.learning.engine, field)
    return learner, Warmup(time.perf_counter() - t0, learned, len(learner.learning.engine.rules))


def _rules_source(rules: Sequence[str | Path]) -> Any:
    """``rules`` as :mod:`etkb.match.play` takes them: none, one file, or several."""
    if isinstance(rules, str | Path):
        raise ValueError(f"rules must be a sequence of rule files, actual value: {rules!r}")
    paths = tuple(Path(r) for r in rules)
    return None if not paths else paths[0] if len(paths) == 1 else paths


def _touch(engine: Engine, field: Any) -> None:
    # One query per situation: the first decision in play is then as fast as any other.
    for r in field.homes:
        for b in field.homes:
            engine.decide(r, b, ())

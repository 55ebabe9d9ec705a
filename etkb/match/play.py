"""Playing one match end to end: the deciders, the knowledge base, the log and the replay.

:func:`play_match` sets up our robots' deciders of one kind (:data:`KINDS`), plays
a seeded :class:`~etkb.match.sim.Match` and returns a :class:`MatchRun`: the
result, the log (header, summary and every tick) and, for the ``kb`` decider, how
the knowledge base grew. :func:`write_match` writes the log as JSON and the replay
page beside it.

The decider kinds:

``kb``
    the paper's third and fourth stages: a knowledge base (SQLite) holding the
    rules, answered by the inference engine, learning a new rule on a miss
    (:class:`etkb.decide.learning.LearningDecider`); a trace that brings the robot carrying
    the ball back to a situation it has been in during the attack, under the same
    occupancy, is a miss too (a loop);
``engine``
    the same rules straight from the rule file, without learning: a miss is a
    robot with no legal move, which holds;
``straight``
    straight to the ball, then straight at the goal, ignoring obstacles;
``random``
    a random legal move of the discrete model;
``heuristic``
    the straight runner carried out with the mode's levers (not in the paper's
    comparison: the baseline of ``docs/navigation.md``).
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..field import DEFAULT_FIELD, Field
from ..files import atomic_open
from ..lang.printer import format_rule
from ..mapping.grid import Mapper
from ..mapping.named import MAPPERS, named_mapper
from ..pages import write_replay
from ..policy import Decider, EngineDecider, HeuristicDecider, RandomDecider, StraightDecider
from ..policy.rules import (
    SITUATION_KINDS,
    RuleSource,
    Situations,
    default_rules,
    learned_rules,
    match_engine,
    match_pitch,
    open_match_kb,
    rule_file_field,
    rule_sources,
    rules_for,
    situation_rules_for,
)
from .rivals import Role
from .sim import Match, MatchConfig, MatchResult

__all__ = ["KINDS", "DECIDERS", "Kind", "SCENARIOS", "MAPPERS", "MatchRun", "RuleSource",
           "play_match", "write_match", "default_rules", "build_deciders", "open_match_kb",
           "make_mapper", "config_rules",
           "match_pitch", "learned_rules", "rules_for", "rule_file_field", "rule_sources",
           "match_engine", "situation_rules_for", "SITUATION_KINDS", "Situations"]

Kind = Literal["kb", "engine", "straight", "random", "heuristic"]
KINDS: tuple[Kind, ...] = ("kb", "engine", "straight", "random")
"""The decider kinds the paper's comparison plays, the paper's first."""
DECIDERS: tuple[Kind, ...] = (*KINDS, "heuristic")
"""Every decider kind: the paper's comparison's and the heuristic (the straight runner
with the mode's levers, :class:`etkb.policy.HeuristicDecider`)."""

SCENARIOS: dict[str, tuple[Role, ...]] = {
    "zones": ("keeper", "zone", "zone", "zone"),
    "press": ("keeper", "chaser", "marker"),
    "mixed": ("keeper", "chaser", "zone", "zone"),
}
"""Named rival line-ups: static zone defenders (the obstacles of the paper's second
stage), a pressing chaser with a marker, and a mix of both."""


def make_mapper(name: str, *, config: MatchConfig, seed: int = 0, sample: int = 1000) -> Mapper:
    """The mapper called ``name`` (:data:`MAPPERS`) for ``config``'s field
    (:func:`etkb.mapping.named.named_mapper`)."""
    return named_mapper(name, config.pitch, seed=seed, sample=sample)


def build_deciders(kind: str, *, config: MatchConfig, seed: int, source: Any = None,
                   loops: bool = True) -> list[Decider]:
    """One decider per robot of ours. ``source`` is the engine or learning decider behind
    ``kb``/``engine``; ``seed`` feeds the random baseline's own stream. ``loops``: a
    learning decider also counts a loop of its traces within an attack as a miss
    (each robot keeps its own history of the attack, while it carries the ball)."""
    robots = 1 + config.teammates
    pitch = config.pitch
    if kind in ("kb", "engine"):
        if source is None:
            raise ValueError(f"source must be given for the {kind!r} decider")
        learns = loops and hasattr(source, "loop_misses")
        nav = config.navigation
        offball = learns and "offball" in nav.levers
        engines: list[Decider] = [EngineDecider(source, kind, loops=learns, offball=offball)
                                  for _ in range(robots)]
        if not nav.decides:
            return engines
        from .navigation import NavigationDecider

        shots = _shot_model(pitch, config.physics)
        return [NavigationDecider(e, pitch, nav, shots, config.physics) for e in engines]
    if kind == "straight":
        return [StraightDecider(pitch.grid, pitch.goal_centre) for _ in range(robots)]
    if kind == "heuristic":
        runners = [HeuristicDecider(pitch.grid, pitch.goal_centre) for _ in range(robots)]
        if not config.navigation.decides:
            return list(runners)
        from .navigation import NavigationDecider

        shots = _shot_model(pitch, config.physics)
        return [NavigationDecider(r, pitch, config.navigation, shots, config.physics)
                for r in runners]
    if kind == "random":
        # Child 2 of the match's seed sequence: the match itself uses children 0 and 1.
        ss = np.random.SeedSequence(seed).spawn(3)[2]
        return [RandomDecider(pitch.grid, np.random.default_rng(s)) for s in ss.spawn(robots)]
    raise ValueError(f"decider must be one of {', '.join(DECIDERS)}, actual value: {kind!r}")


_SHOT_MODELS: dict[tuple[Any, Any], Any] = {}


def _shot_model(pitch: Any, physics: Any) -> Any:
    """One shot model per pitch and physics in a process: its estimates are kept."""
    from .navigation import ShotModel

    key = (pitch, physics)
    if key not in _SHOT_MODELS:
        _SHOT_MODELS[key] = ShotModel(pitch, physics)
    return _SHOT_MODELS[key]


@dataclass(frozen=True)
class MatchRun:
    """One match played: its result, its log, and what the knowledge base learned."""

    result: MatchResult
    log: dict[str, Any] | None
    """``{"header", "summary", "ticks"}``, or ``None`` when not recorded"""
    kb_rules_before: int | None = None
    kb_rules_after: int | None = None
    learned: tuple[dict[str, Any], ...] = field(default=())
    """each miss: the situation, why it missed, and the rule stored (plain text)"""
    tick_seconds: tuple[float, ...] = field(default=())
    """with ``timing``: each tick's wall time, seconds (:attr:`Match.tick_seconds`)"""
    tick_cpu: tuple[float, ...] = field(default=())
    """with ``timing``: each tick's CPU time of the playing thread, seconds"""

    def _repr_html_(self) -> str:
        """In a notebook: the replay page inline (an ``iframe`` of its own document, so
        its script and styles stay apart from the notebook's)."""
        from html import escape

        from .replay import replay_html

        if self.log is None:
            return f"<pre>{escape(str(self.summary()))}</pre>"
        page = replay_html(self.log, title="etkb match")
        return (f'<iframe srcdoc="{escape(page, quote=True)}" width="100%" height="680" '
                'style="border:0" title="etkb match replay"></iframe>')

    def summary(self) -> dict[str, Any]:
        """The result and the knowledge base's growth, JSON-ready."""
        out = self.result.as_dict()
        if self.kb_rules_before is not None:
            out["kb_rules_before"] = self.kb_rules_before
            out["kb_rules_after"] = self.kb_rules_after
            out["learned"] = list(self.learned)
        return out


def config_rules(config: MatchConfig, rules: RuleSource | None = None) -> RuleSource | None:
    """The rules a match of ``config`` decides with: ``rules`` when given; without, on a
    field other than the paper's with the ``metric-rules`` lever, those learned in the
    world's metric (:func:`etkb.match.metric.world_rules`); else ``None`` (the field's
    default: :func:`rules_for`)."""
    if rules is not None or "metric-rules" not in config.navigation.levers:
        return rules
    if config.pitch.grid == DEFAULT_FIELD:
        return None
    from .metric import world_rules

    return world_rules(config.pitch)


def play_match(seed: int = 0, *, decider: str = "kb", config: MatchConfig | None = None,
               rules: RuleSource | None = None, kb: Any = None, kb_path: Path | None = None,
               record: bool = True, source: Any = None, mapper: Mapper | None = None,
               progress: Callable[[int], None] | None = None, loops: bool = True,
               timing: bool = False) -> MatchRun:
    """Play one seeded match with our robots all deciding with ``decider``.

    For ``kb``: ``kb`` is an open knowledge base to decide from and grow, or else
    ``kb_path`` names its file (created from ``rules`` when missing), or else a
    temporary knowledge base is filled from ``rules`` (the paper's by default).
    For ``engine``: the rules come from ``rules``. ``source`` overrides both with a
    ready engine or learning decider (what a series of matches passes on).
    ``mapper`` maps positions to homes (default: the grid; see :func:`make_mapper`).
    ``loops=False`` turns off learning on a loop (the knowledge base then misses only
    where it has no rule or every tier is occupied). ``timing`` keeps each tick's wall
    and CPU time (:attr:`MatchRun.tick_seconds`).

    A learning decider that learns off the tick (``defer``; the ``background`` lever
    makes one) is told of every tick, and stores what is still pending when the
    match ends, so the next match starts from every rule this one learned.
    """
    from ..decide.learning import LearningDecider

    config = config or MatchConfig()
    rules = config_rules(config, rules)
    if decider not in DECIDERS:
        raise ValueError(f"decider must be one of {', '.join(DECIDERS)}, actual value: "
                         f"{decider!r}")
    grid = config.pitch.grid
    if decider == "kb" and source is None:
        from ..learner.algorithm.mdp import check_learnable

        check_learnable(grid)  # a miss learns on the field: refuse one it cannot, up front
    with ExitStack() as stack:
        if source is None and decider == "kb":
            if kb is None:
                if kb_path is None:
                    tmp = Path(stack.enter_context(tempfile.TemporaryDirectory()))
                    kb_path = tmp / "kb.sqlite"
                kb = open_match_kb(kb_path, rules, grid, situations=config.situations)
                stack.callback(kb.close)
            _same_field(kb.field, grid, "kb")
            source = LearningDecider(kb, defer=config.navigation.learn_defer)
            stack.callback(source.close)
        elif source is None and decider == "engine":
            source = match_engine(grid, rules, situations=config.situations)
        if getattr(source, "field", None) is not None:
            _same_field(source.field, grid, "source")
        learning = source if isinstance(source, LearningDecider) else None
        before = _kb_size(learning)
        events_before = len(learning.events) if learning is not None else 0
        deciders = build_deciders(decider, config=config, seed=seed, source=source,
                                  loops=loops)
        deferred = learning is not None and learning.defer > 0
        match = Match(deciders, seed=seed, config=config, record=record, mapper=mapper,
                      on_tick=learning.advance if learning is not None and deferred else None,
                      timing=timing)
        result = match.play(progress)
        if learning is not None and deferred:
            learning.settle()
        learned: tuple[dict[str, Any], ...] = ()
        if learning is not None:
            learned = tuple(_learn_event(learning, e) for e in learning.events[events_before:])
        times = (tuple(match.tick_seconds), tuple(match.tick_cpu))
        run = MatchRun(result, None, before, _kb_size(learning), learned, *times)
        if record:
            run = MatchRun(result, {"header": match.header(), "summary": run.summary(),
                                    "ticks": match.log},
                           run.kb_rules_before, run.kb_rules_after, learned, *times)
        return run


def _same_field(theirs: Field, grid: Field, name: str) -> None:
    from ..kb.store import field_text, same_field

    if not same_field(theirs, grid):
        raise ValueError(f"{name} is for the field {field_text(theirs)}, the match is played on "
                         f"{field_text(grid)}")


def _kb_size(learning: Any) -> int | None:
    return None if learning is None else len(learning.kb)


def _learn_event(learning: Any, event: Any) -> dict[str, Any]:
    text = None
    if event.rule_id is not None:
        text = format_rule(learning.kb.get(event.rule_id).rule, "plain")
    out = {"robot": event.robot, "ball": event.ball, "occupied": list(event.occupied),
           "reason": event.reason, "outcome": event.outcome, "rule_id": event.rule_id,
           "rule": text, "detail": event.detail}
    if event.loop:
        out["loop"] = [list(s) for s in event.loop]
    return out


def write_match(out: Path, run: MatchRun, *, title: str = "etkb match") -> dict[str, Path]:
    """Write ``match.json`` (the log) and ``replay.html`` (the page) under ``out``."""
    if run.log is None:
        raise ValueError("run must be recorded (play_match(record=True)) to be written")
    out.mkdir(parents=True, exist_ok=True)
    log_path = out / "match.json"
    with atomic_open(log_path, "w") as handle:  # streamed: no second copy of the log in memory
        json.dump(run.log, handle, separators=(",", ":"))
        handle.write("\n")
    page = write_replay(out / "replay.html", run.log, title=title)
    return {"log": log_path, "replay": page}

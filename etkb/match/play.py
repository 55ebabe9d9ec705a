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
    a random legal move of the discrete model.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import tempfile
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..engine.core import Engine
from ..field import DEFAULT_FIELD, Field
from ..files import atomic_open
from ..lang.printer import format_rule
from ..lang.syntax import Rule, RuleFile
from ..mapping.geometry import RCSS, HalfField
from ..mapping.grid import GridMapper, Mapper
from .deciders import Decider, EngineDecider, RandomDecider, StraightDecider
from .replay import write_replay
from .rivals import Role
from .sim import Match, MatchConfig, MatchResult

__all__ = ["KINDS", "Kind", "SCENARIOS", "MAPPERS", "MatchRun", "RuleSource", "play_match",
           "write_match", "default_rules", "build_deciders", "open_match_kb", "make_mapper",
           "match_pitch", "learned_rules", "rules_for", "rule_file_field", "rule_sources",
           "match_engine", "situation_rules_for", "SITUATION_KINDS", "Situations"]

Kind = Literal["kb", "engine", "straight", "random"]
KINDS: tuple[Kind, ...] = ("kb", "engine", "straight", "random")
"""Every decider kind, the paper's first."""

SCENARIOS: dict[str, tuple[Role, ...]] = {
    "zones": ("keeper", "zone", "zone", "zone"),
    "press": ("keeper", "chaser", "marker"),
    "mixed": ("keeper", "chaser", "zone", "zone"),
}
"""Named rival line-ups: static zone defenders (the obstacles of the paper's second
stage), a pressing chaser with a marker, and a mix of both."""

RuleSource = str | Path | RuleFile | tuple[str | Path | RuleFile, ...]
"""One rule file (a path or a parsed file), or several of one field, in order."""

MAPPERS = ("grid", "mkfc", "fcm", "kmeans", "ward")
"""How positions become place homes: the fixed grid (the run-time default) or a
clustering method fitted on a synthetic sample of field positions (the paper's own
method is ``mkfc``, multiple-kernel fuzzy c-means)."""


def make_mapper(name: str, *, config: MatchConfig, seed: int = 0, sample: int = 1000) -> Mapper:
    """The mapper called ``name`` (:data:`MAPPERS`) for ``config``'s field.

    A clustering mapper is fitted on ``sample`` positions drawn around the home
    centres (:func:`etkb.mapping.synthetic.field_sample`, seeded), its clusters matched
    to the place homes; the grid needs no fitting.
    """
    if name == "grid":
        return GridMapper(config.pitch)
    if name not in MAPPERS:
        raise ValueError(f"mapper must be one of {', '.join(MAPPERS)}, actual value: {name!r}")
    from ..mapping.clustering import ClusterMapper, method
    from ..mapping.synthetic import field_sample

    data = field_sample(sample, seed=seed, geometry=config.pitch)
    return ClusterMapper(method(name, seed=seed), geometry=config.pitch).fit(data.points)


def default_rules() -> Path:
    """The paper's Tables 2-17 as shipped with etkb."""
    from ..lang.paper import paper_rules_path

    return paper_rules_path()


def match_pitch(field: Field = DEFAULT_FIELD) -> HalfField:
    """The simulator's half field (:data:`~etkb.mapping.geometry.RCSS`) with ``field``'s homes.

    The paper's 4 x 4 field is :data:`RCSS` itself. On another grid the goal homes
    may cover less of the goal line than the simulator's 14.02 m mouth (two of ten
    columns of 6.8 m on 10 x 7); the goal mouth is then narrowed to the span of the
    goal homes, so that a ball that scores always enters a goal home, as the rules
    assume. Raises ``ValueError`` for goal homes that are not adjacent cells.
    """
    if not isinstance(field, Field):
        raise ValueError(f"field must be an etkb Field, actual value: {field!r}")
    if field == DEFAULT_FIELD:
        return RCSS
    cols = sorted(field.cell(g)[1] for g in field.goals)
    span = (cols[-1] - cols[0] + 1) * RCSS.width / field.width
    goal_width = min(RCSS.goal_width, span)
    try:
        return HalfField(grid=field, goal_width=goal_width)
    except ValueError as err:
        raise ValueError(f"field {field.width}x{field.height} cannot be played: {err}") from None


@functools.lru_cache(maxsize=4)
def learned_rules(field: Field) -> RuleFile:
    """The rules learned exactly for ``field`` (what ``etkb learn rules --field`` writes).

    Value iteration on the field's MDP, every condition's ranked trace, compressed
    into rows; remembered per field in this process (10 x 7: a few seconds). Raises
    ``ValueError`` for a field the learner cannot use (more than
    :data:`etkb.learner.algorithm.mdp.MAX_HOMES` homes).
    """
    from ..learner.algorithm.compress import compress, learned_traces, rule_file
    from ..learner.algorithm.mdp import HalfFieldMDP, check_learnable
    from ..learner.synthesis.solve import solve

    check_learnable(field)
    mdp = HalfFieldMDP(field)
    return rule_file(compress(learned_traces(mdp, solve(mdp))), field, (
        f"Rules learned on the {field.width}x{field.height} half field: exact values "
        "(value iteration, undiscounted).",))


def rule_file_field(rf: RuleFile) -> Field:
    """The field a rule file is written for: its ``field`` header, else the paper's 4 x 4."""
    header = rf.header
    if header is None:
        return DEFAULT_FIELD
    return Field(header.width, header.height, header.goals or None)


def rule_sources(rules: RuleSource) -> tuple[str | Path | RuleFile, ...]:
    """The rule files of a :data:`RuleSource`, one or several, in order."""
    return rules if isinstance(rules, tuple) else (rules,)


def rules_for(field: Field, rules: RuleSource | None = None) -> RuleSource:
    """The rules a match on ``field`` decides with: ``rules``, checked to be for ``field``.

    Without ``rules``: the paper's Tables 2-17 on the paper's field, the rules learned
    for the field (:func:`learned_rules`) on any other. Rules of one field never
    play on another: a rule file written for a different field is a ``ValueError``
    naming both. Several rule files (a tuple) must all be written for one field
    (a ``ValueError`` names the first two that are not), and are read in order.
    """
    from ..kb.store import field_text, same_field
    from ..lang.parser import load_rule_file

    if isinstance(rules, tuple):
        if not rules:
            raise ValueError("rules: an empty list of rule files; give at least one")
        files = [r if isinstance(r, RuleFile) else load_rule_file(r) for r in rules]
        first = rule_file_field(files[0])
        for rf, given in zip(files[1:], rules[1:], strict=True):
            theirs = rule_file_field(rf)
            if not same_field(theirs, first):
                raise ValueError(
                    f"rules: {rf.path or given} is written for the field {field_text(theirs)}"
                    f", {files[0].path or rules[0]} for {field_text(first)}: rule files of "
                    "different fields never mix")
        for rf in files:
            rules_for(field, rf)  # each checked against the match's field
        return rules
    if rules is None:
        if field == DEFAULT_FIELD:
            return default_rules()
        try:
            return learned_rules(field)
        except ValueError as err:
            raise ValueError(f"rules: none given, and the learner cannot learn them for this "
                             f"field ({err}); give a rule file written for "
                             f"{field.width}x{field.height}") from None
    rf = rules if isinstance(rules, RuleFile) else load_rule_file(rules)
    theirs = rule_file_field(rf)
    if not same_field(theirs, field):
        name = rf.path or (str(rules) if not isinstance(rules, RuleFile) else "the rule file")
        raise ValueError(f"rules: {name} is written for the field {field_text(theirs)}, the "
                         f"match is played on {field_text(field)} (give --field "
                         f"{theirs.width}x{theirs.height}, or rules for this field)")
    return rules


SITUATION_KINDS: tuple[str, ...] = ("contested", "on-ball")
"""The kinds of :func:`situation_rules_for`: the contested rules (the ``contested-rules``
lever) and the rules of the robot on the ball's home (the ``on-ball`` lever)."""

Situations = bool | frozenset[str]
"""Which situation rules a match's knowledge base starts with: ``True`` every kind of
:data:`SITUATION_KINDS`, ``False`` none, or a set of kinds."""


def _situation_kinds(situations: Situations) -> frozenset[str]:
    if situations is True:
        return frozenset(SITUATION_KINDS)
    if situations is False:
        return frozenset()
    kinds = frozenset(situations)
    unknown = sorted(kinds - set(SITUATION_KINDS))
    if unknown:
        raise ValueError(f"situations must be kinds among {', '.join(SITUATION_KINDS)}, "
                         f"actual value: {', '.join(unknown)}")
    return kinds


def situation_rules_for(field: Field, rules: RuleSource | None = None, *,
                        kinds: Situations = True) -> RuleFile:
    """The contested rules and the rules of the robot on the ball's home for a match on
    ``field`` deciding with ``rules`` (:func:`rules_for`): learned against them by
    :func:`etkb.learner.synthesis.situations.situation_rules`, remembered per field and rules.
    ``kinds`` keeps only some of them (:data:`SITUATION_KINDS`; all by default)."""
    from ..lang.parser import load_rule_file

    wanted = _situation_kinds(kinds)
    files = tuple(r if isinstance(r, RuleFile) else load_rule_file(r)
                  for r in rule_sources(rules_for(field, rules)))
    rf = _situations(field, files)
    if wanted == frozenset(SITUATION_KINDS):
        return rf
    return dataclasses.replace(rf, entries=tuple(
        e for e in rf.entries if not isinstance(e, Rule) or _situation_kind(e) in wanted))


def _situation_kind(rule: Rule) -> str:
    return "on-ball" if rule.condition.on_ball else "contested" if rule.condition.contested \
        else ""


@functools.lru_cache(maxsize=8)
def _situations(field: Field, files: tuple[RuleFile, ...]) -> RuleFile:
    from ..learner.synthesis.situations import situation_rules

    name = " and ".join(Path(rf.path).name if rf.path else "the rules given" for rf in files)
    return situation_rules(field, match_engine(field, files), base_name=name)


def open_match_kb(path: Path, rules: RuleSource | None = None,
                  field: Field = DEFAULT_FIELD, *, situations: Situations = False) -> Any:
    """The knowledge base at ``path`` for ``field``; a new file is filled from ``rules``.

    ``rules`` defaults to :func:`rules_for` the field (the paper's on the paper's
    field); with ``situations`` a new file also gets :func:`situation_rules_for` them, of
    those kinds (the ``contested-rules`` and ``on-ball`` levers). An existing knowledge
    base written for another field is refused (:class:`~etkb.errors.KnowledgeBaseError`
    naming both fields).
    """
    from ..kb.store import KnowledgeBase

    fresh = not path.exists()
    kb = KnowledgeBase(path, field=field)
    if fresh:
        try:
            for source in rule_sources(rules_for(field, rules)):
                kb.import_file(source)
            if situations:
                kb.import_file(situation_rules_for(field, rules, kinds=situations))
        except BaseException:
            kb.close()
            raise
    return kb


def match_engine(field: Field, rules: RuleSource | None = None, *,
                 situations: Situations = False) -> Any:
    """The engine of the ``engine`` decider: :func:`rules_for` the field, and with
    ``situations`` the :func:`situation_rules_for` them (of those kinds) after."""
    from ..engine.core import EngineRule
    from ..lang.parser import load_rule_file

    first, *rest = rule_sources(rules_for(field, rules))
    engine = Engine.from_rule_file(first, field)
    for source in rest:
        rf = source if isinstance(source, RuleFile) else load_rule_file(source)
        engine = engine.extended(EngineRule(r, rf.path, r.span.line if r.span else None)
                                 for r in rf.rules)
    if situations:
        engine = engine.extended(EngineRule(r) for r in situation_rules_for(
            field, rules, kinds=situations).rules)
    return engine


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
    if kind == "random":
        # Child 2 of the match's seed sequence: the match itself uses children 0 and 1.
        ss = np.random.SeedSequence(seed).spawn(3)[2]
        return [RandomDecider(pitch.grid, np.random.default_rng(s)) for s in ss.spawn(robots)]
    raise ValueError(f"decider must be one of {', '.join(KINDS)}, actual value: {kind!r}")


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

    def summary(self) -> dict[str, Any]:
        """The result and the knowledge base's growth, JSON-ready."""
        out = self.result.as_dict()
        if self.kb_rules_before is not None:
            out["kb_rules_before"] = self.kb_rules_before
            out["kb_rules_after"] = self.kb_rules_after
            out["learned"] = list(self.learned)
        return out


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
    if decider not in KINDS:
        raise ValueError(f"decider must be one of {', '.join(KINDS)}, actual value: {decider!r}")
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

"""Who plays our player: the game's own AI, or a decider carried out with the game's actions.

The deciders of :data:`DECIDERS`:

- ``kb``: the knowledge base (the paper's Tables 2-17 on the paper's field, the rules
  given, or the rules learned for the field on another; plus what it learns): a
  :class:`~etkb.decide.learning.LearningDecider` that learns and stores a rule on a
  miss, with its loops within an episode found and broken
  (:class:`~etkb.policy.EngineDecider` with ``loops``). The conditions the rules lack
  are learned (with no obstacle) before the first kick-off;
- ``engine``: the rules alone (a miss is no legal move: the player stands);
- ``heuristic``: straight at the ball, then straight at the goal, shooting from a goal
  home (:class:`~etkb.policy.StraightDecider`), with the same levers as the kb;
- ``scripted``: the scripted runner (:mod:`etkb.football.scripted`);
- ``random``: a uniformly random legal move of the discrete model
  (:class:`~etkb.policy.RandomDecider`), seeded by the run;
- ``builtin``: the game's own AI plays our player (the ``builtin_ai`` action).

A :class:`DeciderPlayer` turns a decider's choices into the game's actions: it reads
each frame (:class:`~etkb.football.adapter.Adapter`), keeps a choice as a
:class:`~etkb.policy.Commitment` (:data:`COMMITMENT`) and carries it out
(:mod:`etkb.football.act`, :mod:`etkb.football.actions`).
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..decide.learning import LearningDecider
from ..mapping.geometry import HalfField
from ..policy import (
    Choice,
    Commitment,
    CommitmentRules,
    Decider,
    EngineDecider,
    RandomDecider,
    StraightDecider,
)
from .act import command_for
from .actions import ACTIONS, action, index
from .adapter import Adapter, Situation
from .navigation import MODES, Levers, navigate, read, taking
from .observation import Frame, pitch_for
from .scripted import ScriptedDecider

__all__ = ["DECIDERS", "MODES", "COMMITMENT", "KICK_WAIT", "BuiltinPlayer", "DeciderPlayer",
           "build_player"]

DECIDERS: tuple[str, ...] = ("kb", "engine", "heuristic", "scripted", "random", "builtin")

COMMITMENT = CommitmentRules(max_age=30, lost_at=None, keeps_point_dribble=False)
"""How long the game keeps a decision: possession is the game's own, exactly known (as in
the own match); 30 steps are 3 s of play."""

_BUILTIN = index("builtin_ai")

KICK_WAIT = 8
"""steps a kick is pressed once for: the game kicks three steps or more after the press,
and a kick pressed again meanwhile is held, which only delays it (the ball leaves a step
or two after the last press)"""


class BuiltinPlayer:
    """The game's own AI playing our player: every step is ``builtin_ai``."""

    name = "builtin"
    warmup_s = 0.0
    learned = 0

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.decisions = self.collisions = self.hits = self.misses = 0
        self.decide_s = 0.0

    def act(self, frame: Frame, step: int) -> int:
        return _BUILTIN

    def record(self, frame: Frame, act: int) -> dict[str, Any]:
        return _record(frame, None, None, ACTIONS[act], "the game's AI plays")

    def close(self) -> None:
        pass


class DeciderPlayer:
    """A decider's choices carried out with the game's actions (see the module doc)."""

    def __init__(self, decider: Decider, pitch: HalfField, *, levers: Levers,
                 commit: bool = True, warmup_s: float = 0.0) -> None:
        self.decider = decider
        self.name = str(decider.name)
        self.pitch = pitch
        self.levers = levers
        self.adapter = Adapter(pitch, sticky=levers.reading)
        self.centres = self.adapter.centres
        self.commit = commit
        self.warmup_s = warmup_s
        self.avoids = decider.avoids_occupied
        # The rules behind a decider that carries out an engine's decisions (an engine,
        # or a knowledge base that learns on a miss).
        self._source = decider.source if isinstance(decider, EngineDecider) else None
        self.reset()

    @property
    def engine(self) -> Any:
        """The rules the decider asks now (the smoothed way follows them on), if any: a
        knowledge base's engine grows with every rule it learns."""
        source = self._source
        return source.engine if isinstance(source, LearningDecider) else source

    @property
    def learned(self) -> int:
        source = self._source
        return source.learned if isinstance(source, LearningDecider) else 0

    def reset(self) -> None:
        """A new episode."""
        self.adapter.reset()
        self.decider.reset()
        self._plan: Commitment | None = None
        self._before: tuple[int, frozenset[int]] | None = None
        self._active: int | None = None
        self._last: tuple[Situation, Choice, str] | None = None
        self._kicked = -KICK_WAIT
        self.decisions = self.collisions = self.hits = self.misses = 0
        self.decide_s = 0.0

    def act(self, frame: Frame, step: int) -> int:
        """The step's action."""
        s = read(self.adapter.read(frame, step), self.levers)
        if self._before is not None and s.robot_home != self._before[0] \
                and s.robot_home in self._before[1]:
            self.collisions += 1
        self._before = (s.robot_home, s.taken - {s.view.ball})
        if frame.active != self._active:
            self._active = frame.active
            self._plan = None  # the game switched our player: what it was doing is over
        plan = self._plan
        why = "start" if plan is None else plan.over(
            step, COMMITMENT, robot=s.view.robot, robot_home=s.robot_home, ball=s.view.ball,
            has_ball=s.view.has_ball, taken=s.taken, ball_dist=s.ball_dist)
        if why is not None:
            t0 = time.perf_counter()
            choice = self.decider.choose(s.view)
            self.decide_s += time.perf_counter() - t0
            self.decisions += 1
            if choice.kb == "hit":
                self.hits += 1
            elif choice.kb in ("miss", "loop"):
                self.misses += 1
            keep = self.commit and choice.kind in ("move", "dribble", "shoot") \
                and not choice.safe
            self._plan = Commitment(choice, step, s.view.robot, s.view.ball, s.view.occupied,
                                    s.view.has_ball) if keep else None
        else:
            assert plan is not None
            choice = plan.choice
        choice = navigate(choice, s, self.pitch, self.levers, self.engine)
        command, doing = command_for(choice, s, self.pitch, self.centres,
                                     avoids_occupied=self.avoids,
                                     taker="set-piece" in self.levers.on and taking(s))
        if command.kick == "shot" and self._plan is not None and s.view.has_ball:
            self._plan.kicked = True
        self._last = (s, choice, doing)
        if command.kick is not None and step - self._kicked < KICK_WAIT:
            command = replace(command, kick=None, sprint=False, dribble=False)
        act = action(command, frame.sticky)
        if command.kick is not None and ACTIONS[act] == command.kick:
            self._kicked = step
        return act

    def record(self, frame: Frame, act: int) -> dict[str, Any]:
        assert self._last is not None
        s, choice, doing = self._last
        return _record(frame, s, choice, ACTIONS[act], doing)

    def close(self) -> None:
        self.decider.close()
        if isinstance(self._source, LearningDecider):
            self._source.kb.close()


def _record(frame: Frame, s: Situation | None, c: Choice | None, act: str,
            doing: str) -> dict[str, Any]:
    r: dict[str, Any] = {
        "me": [round(v, 3) for v in frame.me], "ball": [round(v, 3) for v in frame.ball],
        "theirs": [[round(v, 3) for v in p] for p in frame.theirs],
        "mates": [[round(v, 3) for v in p] for i, p in enumerate(frame.ours)
                  if i != frame.active],
        "roles": list(frame.their_roles), "has_ball": frame.we_have_ball,
        "mode": frame.game_mode, "action": act, "doing": doing,
    }
    if s is not None and c is not None:
        r["homes"] = {"robot": s.robot_home, "read": s.view.robot, "ball": s.view.ball,
                      "occupied": list(s.view.occupied)}
        r["choice"] = {"kind": c.kind, "robot_to": c.robot_to, "ball_to": c.ball_to,
                       "rule": c.rule, "kb": c.kb, "explanation": c.explanation}
    return r


def build_player(run: Any, *, kb_path: Path | None = None) -> BuiltinPlayer | DeciderPlayer:
    """The player of ``run`` (a :class:`~etkb.football.play.Run`), built and warm."""
    from ..policy.rules import match_engine, open_match_kb

    if run.decider == "builtin":
        return BuiltinPlayer()
    t0 = time.perf_counter()
    levers = MODES[run.mode] if run.levers is None else Levers.of(run.levers)
    rules = _rules(run)
    pitch = run_pitch(run)
    field_ = pitch.grid
    decider: Any
    if run.decider == "kb":
        if kb_path is None:
            raise ValueError("kb_path must be given for the kb decider, actual value: None")
        kb = open_match_kb(Path(kb_path), rules, field_)
        learning = LearningDecider(kb)
        for r in field_.homes:
            for b in field_.homes:
                if r != b and not learning.engine.covers(r, b):
                    learning.decide(r, b, ())
        decider = EngineDecider(learning, "kb", loops=True, offball=True)
    elif run.decider == "engine":
        decider = EngineDecider(match_engine(field_, rules), "engine")
    elif run.decider == "heuristic":
        decider = StraightDecider(field_, pitch.goal_centre)
        decider.name = "heuristic"
    elif run.decider == "scripted":
        decider = ScriptedDecider(pitch.goal_centre)
        return DeciderPlayer(decider, pitch, levers=MODES["paper"], commit=False,
                             warmup_s=time.perf_counter() - t0)
    elif run.decider == "random":
        decider = RandomDecider(field_, np.random.default_rng(run.seed))
    else:
        raise ValueError(f"decider must be one of {', '.join(DECIDERS)}, "
                         f"actual value: {run.decider!r}")
    return DeciderPlayer(decider, pitch, levers=levers, warmup_s=time.perf_counter() - t0)



def _rules(run: Any) -> Any:
    """The run's rule files as :mod:`etkb.policy.rules` takes them: none, one, or several."""
    paths = tuple(Path(r) for r in run.rules)
    return None if not paths else paths[0] if len(paths) == 1 else paths


def run_pitch(run: Any) -> HalfField:
    """The attacked half of ``run`` with the place homes of its rules' field (4 x 4 without
    rule files); rule files of different fields are a ``ValueError`` naming both."""
    from ..lang.parser import load_rule_file
    from ..policy.rules import rule_file_field, rules_for

    if not run.rules:
        return pitch_for()
    first = load_rule_file(Path(run.rules[0]))
    field_ = rule_file_field(first)
    if len(run.rules) > 1:
        rules_for(field_, (first, *(Path(r) for r in run.rules[1:])))
    return pitch_for(field_)

"""Learning from play: SARSA(λ) in the own match, its values compressed into a rule file.

The rules of the match's knowledge base come from the grid MDP (the paper's Tables
2-17, or value iteration on the field with the rivals standing). Here the knowledge
base learns from experience instead, with the paper's own method (Section 4): SARSA(λ)
with replacing eligibility traces, over the discrete states the rules name and the
actions they have, with the transitions the match really makes against its moving
rivals.

- **States** are the rules' conditions: the robot's home, the ball's home, and which of
  the candidate homes (the homes the trace ranks: the robot's neighbours apart from the
  ball, the ball's neighbours next to it) hold a rival. That is what a rule's
  ``occupied``/``free`` words can say about a decision, so every state learned is a
  condition a rule can name.
- **Actions** are the candidate homes (a walk, a dribble, the joint swap); ``Goal`` where
  the ball lies in a goal home next to the robot (the trace language allows nothing
  else there, E205/W206). Occupied candidates are not allowed, as in the engine.
- **Transitions** are the match's own: the striker plays the navigation mode's levers
  (the evasive carry, the smoothed way, the shot from range ...) with the learner's
  choice as the rules' decision, against the line-up's rivals, and a new decision is
  made when the discrete state changes (a semi-Markov step of some ticks).
- **Reward**: a cost for every tick (so a faster way is worth more), a reward for a
  goal, a penalty for an attack that ends any other way (a lost ball, a shot saved or
  wide, the ball out). With the goal's reward 1 and the tick's cost 0.01, the return of
  an attack is its goal less a hundredth of its ticks: about what goals per match weigh.

Play starts from the base rules (the paper's Tables 2-17 by default): their move in a
state is valued from the grid's steps to the goal (Q* of the half-field MDP with the
state's occupied candidates blocked, at :data:`TICKS_PER_STEP` ticks a step), every
other move a little below the base's move's value as play has learned it
(:meth:`PlayValues.prior`). So the striker plays as the knowledge base plays, and leaves
it only where exploration (epsilon-greedy) finds better.

:func:`play_rules` compresses the values as stage 2 does
(:func:`etkb.learner.algorithm.compress.compress` and the printer): where play learned
a better move than the base's (both tried often enough, the difference more than
:attr:`PlaySettings.confidence` standard errors), the condition's candidates ranked by
value into a trace; elsewhere the base's trace. The state with no occupied candidate
gives the row; a state with some gives an occupancy rule where the rows, read by the
engine, would not take its move. :func:`learn_from_play` does it all.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from ..engine.decision import Decision
from ..field import DEFAULT_FIELD, Field
from ..lang.counting import canonical_count
from ..lang.printer import format_rule_file
from ..lang.syntax import Block, Condition, Joint, Rule, RuleFile, Tie
from ..learner.algorithm.compress import compress, learned_traces, rule_file
from ..learner.algorithm.extract import Tier, rank, trace_from_tiers
from ..learner.algorithm.mdp import HalfFieldMDP
from ..learner.algorithm.values import value_iteration
from ..validate import number, whole
from .navigation import navigation_mode
from .sim import ENDINGS, Match, MatchConfig

__all__ = ["PlayRewards", "PlaySettings", "PlayValues", "PlayLearner", "PlayLearned",
           "learn_from_play", "play_rules", "play_episode", "base_rule_file", "PLAY_MARK",
           "MAX_EPISODES", "TICKS_PER_STEP"]

PLAY_MARK = "# Rules learned from play in the own match"
"""The first line of every file ``etkb learn play`` writes (it replaces only those)."""

MAX_EPISODES = 100_000
"""The most matches one run learns from (about two hours on one core, at 70-90 ms a match)."""

TICKS_PER_STEP = 12.0
"""Ticks a home step takes in the match, for the grid's values as a start (a 4 x 4 home
is 13 m deep; a dribble goes 0.75 m a tick, the smoothed way cuts corners)."""

START_CHANCE = 0.5
"""An action not learned yet is valued as if an attack that reaches a goal home scored
this often (the knowledge base scores 0.55-0.68 of its attacks in the match) ..."""

GAP = 0.05
"""... and any move but the base rules' this far below the base's move's value (and the
ticks of its extra steps): play starts as the base rules play and leaves them only
where exploration finds better, and bootstrapping on a move never tried is off by about
this much, not by a guess of the scale. A pair's first update replaces its start (the
step size is max(alpha, 1 / tries))."""

MAX_PRIOR_STEPS = 8
"""... a move away from the ball, or into a dead end, as this many extra steps."""

GOAL = 0
"""The action of a ``Goal`` condition (home numbers start at 1)."""

State = tuple[int, int, tuple[int, ...]]
"""``(robot, ball, occupied candidates)``"""


@dataclass(frozen=True)
class PlayRewards:
    """What an attack is worth: a goal, each tick, and any other ending."""

    goal: float = 1.0
    tick: float = -0.01
    """every tick of an attack (time matters: a faster way is worth more)"""
    lost: float = -0.1
    """an attack that ends with no goal (a tackle, a save, a shot wide, out, back, a
    timeout); an attack the match's end cuts is not learned from"""

    def __post_init__(self) -> None:
        for name in ("goal", "tick", "lost"):
            number(getattr(self, name), name, low=-1e6, high=1e6)
        if self.goal <= self.lost:
            raise ValueError(f"goal must be worth more than lost, actual values: goal "
                             f"{self.goal!r}, lost {self.lost!r}")


@dataclass(frozen=True)
class PlaySettings:
    """SARSA(λ)'s parameters, and how often a state must be met to be written."""

    alpha: float = 0.1
    """the step size"""
    lam: float = 0.8
    """λ, the eligibility traces' decay per decision (undiscounted: γ = 1)"""
    epsilon: float = 0.1
    """the chance of a random allowed action (epsilon-greedy)"""
    min_visits: int = 30
    """a learned move is written only where it and the base rules' move were each tried
    this many times or more ..."""
    confidence: float = 2.0
    """... and its value is higher by more than this many standard errors"""
    ticks: int = 200
    """ticks of each match played"""
    rewards: PlayRewards = field(default_factory=PlayRewards)

    def __post_init__(self) -> None:
        number(self.alpha, "alpha", low=0, high=1, low_open=True)
        number(self.lam, "lam", low=0, high=1)
        number(self.epsilon, "epsilon", low=0, high=1)
        whole(self.min_visits, "min_visits", low=2, high=1_000_000)
        number(self.confidence, "confidence", low=0, high=100)
        whole(self.ticks, "ticks", low=1, high=36_000)
        if not isinstance(self.rewards, PlayRewards):
            raise ValueError(f"rewards must be a PlayRewards, actual value: {self.rewards!r}")


class PlayValues:
    """The learned action values ``Q(state, action)`` and how often each was tried.

    A value not learned yet is its start (:meth:`prior`)."""

    def __init__(self, field_: Field, rewards: PlayRewards, base: Any = None) -> None:
        self.field = field_
        self.rewards = rewards
        self.base = base
        """the engine of the base rules (their reading is preferred among untried actions)"""
        self.mdp = HalfFieldMDP(field_)
        self.q: dict[tuple[State, int], float] = {}
        self.visits: dict[tuple[State, int], int] = {}
        self.targets: dict[tuple[State, int], tuple[int, float, float]] = {}
        """per pair: how many updates it had for itself, the sum and the sum of squares of
        the returns they aimed at"""
        self._candidates = lru_cache(maxsize=None)(self._candidates_of)
        self._grid = lru_cache(maxsize=4096)(self._grid_values)
        self._steps: dict[tuple[State, int], float] = {}
        self._base_picks: dict[State, int | None] = {}

    def _candidates_of(self, robot: int, ball: int) -> tuple[int, ...]:
        if self.mdp.terminal(robot, ball):
            return (GOAL,)
        return tuple(sorted(self.mdp.candidates(robot, ball)))

    def candidates(self, robot: int, ball: int) -> tuple[int, ...]:
        """The homes a trace of ``(robot, ball)`` ranks (``(GOAL,)`` for a ``Goal``)."""
        return self._candidates(robot, ball)

    def state(self, robot: int, ball: int, occupied: tuple[int, ...]) -> State:
        """The learner's state of a situation: its occupied candidates only."""
        c = self._candidates(robot, ball)
        return (robot, ball, tuple(h for h in c if h in occupied) if occupied else ())

    def allowed(self, s: State) -> tuple[int, ...]:
        return tuple(h for h in self._candidates(s[0], s[1]) if h not in s[2])

    def _grid_values(self, occupied: tuple[int, ...]) -> np.ndarray:
        return value_iteration(HalfFieldMDP(self.field, occupied=frozenset(occupied)))

    def steps(self, s: State, action: int) -> float:
        """The grid's steps to the goal after ``action`` (Q* of the half-field MDP with the
        state's occupied candidates blocked); ``inf`` for a move away from the ball or
        into a dead end."""
        v = self._steps.get((s, action))
        if v is None:
            robot, ball, occ = s
            q = self._grid(occ)
            best = -math.inf
            for t in self.mdp.transitions(robot, ball):
                if t.target == action:
                    best = float(q[self.mdp.index(robot, ball), t.action])
                    break
            v = self._steps[(s, action)] = -best if math.isfinite(best) and best > -50 \
                else math.inf
        return v

    def prior(self, s: State, action: int) -> float:
        """The value of an action not yet learned: the base rules' move from the grid's
        steps (:meth:`steps`, at :data:`TICKS_PER_STEP` ticks a step, an attack that
        reaches a goal home scoring :data:`START_CHANCE` of the time); any other move
        :data:`GAP` below the base's move's value now, and the ticks of its extra steps."""
        rw = self.rewards
        end = START_CHANCE * rw.goal + (1 - START_CHANCE) * rw.lost
        if action == GOAL:
            return end
        base = self.base_pick(s)
        if base is None or base == action or base == GOAL:
            steps = self.steps(s, action)
            return end + rw.tick * TICKS_PER_STEP * (steps if math.isfinite(steps)
                                                     else MAX_PRIOR_STEPS)
        extra = self.steps(s, action) - self.steps(s, base)
        extra = MAX_PRIOR_STEPS if not math.isfinite(extra) else max(0.0, extra)
        return self.value(s, base) - GAP + rw.tick * TICKS_PER_STEP * extra

    def base_pick(self, s: State) -> int | None:
        """The action the base rules' reading takes in ``s`` (``None``: none, or no base)."""
        if self.base is None:
            return None
        pick = self._base_picks.get(s, -1)
        if pick == -1:
            r, b, occ = s
            d = self.base.decide(r, b, occ)
            pick = None if not d.legal else GOAL if d.goal else \
                d.ball_to if d.ball_to is not None else d.robot_to
            self._base_picks[s] = pick
        return pick

    def value(self, s: State, action: int) -> float:
        v = self.q.get((s, action))
        return self.prior(s, action) if v is None else v

    def greedy(self, s: State) -> int | None:
        """The best allowed action (the first of equal ones in home order), ``None`` if none."""
        best, pick = -math.inf, None
        for a in self.allowed(s):
            v = self.value(s, a)
            if v > best:
                best, pick = v, a
        return pick

    def tried(self, s: State) -> int:
        """How many decisions were made in ``s``."""
        return sum(self.visits.get((s, a), 0) for a in self._candidates(s[0], s[1]))

    def spread(self, pair: tuple[State, int]) -> tuple[int, float]:
        """How often ``pair`` was updated for itself, and the variance of those returns."""
        n, total, squares = self.targets.get(pair, (0, 0.0, 0.0))
        if n < 2:
            return n, math.inf
        mean = total / n
        return n, max(0.0, squares / n - mean * mean) * n / (n - 1)

    def better(self, s: State, min_visits: int, z: float) -> int | None:
        """The learned best action of ``s`` where it beats the base rules' move: both tried
        ``min_visits`` times or more, the difference of their values more than ``z``
        standard errors (of the returns their updates aimed at); else ``None``."""
        best, base = self.greedy(s), self.base_pick(s)
        if best is None or best == base:
            return None
        nb, vb = self.spread((s, best))
        if nb < min_visits:
            return None
        if base is None:
            return best
        no, vo = self.spread((s, base))
        if no < min_visits:
            return None
        se = math.sqrt(vb / nb + vo / no)
        return best if self.value(s, best) - self.value(s, base) > z * se else None

    def states(self) -> list[State]:
        """Every state decided in, in a stable order."""
        return sorted({s for s, _ in self.visits})


class _Decisions:
    """One :class:`~etkb.engine.decision.Decision` per move, made once (the engine decider
    keeps a choice per decision object)."""

    def __init__(self, values: PlayValues) -> None:
        self.values = values
        self._made: dict[tuple[int, int, int | None], Decision] = {}

    def __call__(self, robot: int, ball: int, action: int | None) -> Decision:
        key = (robot, ball, action)
        d = self._made.get(key)
        if d is None:
            d = self._made[key] = self._make(robot, ball, action)
        return d

    def _make(self, robot: int, ball: int, action: int | None) -> Decision:
        goals = self.values.field.goals
        common: dict[str, Any] = {"robot": robot, "ball": ball, "rule": None,
                                  "source": ("learning from play", None), "tier": None,
                                  "skipped": ()}
        if action is None:
            return Decision(legal=False, robot_to=None, ball_to=None, goal=False, scores=False,
                            move="none", **common)
        if action == GOAL:
            return Decision(legal=True, robot_to=robot, ball_to=None, goal=True, scores=True,
                            move="goal", **common)
        if self.values.mdp.adjacent(robot, ball):
            return Decision(legal=True, robot_to=ball, ball_to=action, goal=False,
                            scores=action in goals,
                            move="joint" if action == robot else "dribble", **common)
        return Decision(legal=True, robot_to=action, ball_to=None, goal=False, scores=False,
                        move="walk", **common)


class _Greedy:
    """The greedy rules of the values, for a lever that looks ahead along the rules' way
    (``smooth``): asking it changes nothing."""

    def __init__(self, values: PlayValues, decisions: _Decisions) -> None:
        self.values = values
        self._decisions = decisions

    def decide(self, robot: int, ball: int, occupied: Any = (), **_: Any) -> Decision:
        s = self.values.state(robot, ball, tuple(occupied))
        return self._decisions(robot, ball, self.values.greedy(s))


class PlayLearner:
    """SARSA(λ) as the source of the striker's decisions in the match.

    ``decide`` is asked by the engine decider as an engine would be: while our striker
    carries the ball (``carrying``) a new state gets an epsilon-greedy action and the
    step before it its update; the same state keeps its action. :meth:`tick`,
    :meth:`end` and :meth:`cut` are told of every tick, every attack's ending and the
    match's end. ``engine`` answers greedily, for the levers that look ahead.
    """

    def __init__(self, values: PlayValues, settings: PlaySettings, rng: np.random.Generator,
                 carrying: Callable[[], bool]) -> None:
        self.values = values
        self.settings = settings
        self.rng = rng
        self.carrying = carrying
        self._decisions = _Decisions(values)
        self.engine = _Greedy(values, self._decisions)
        self.field = values.field
        self._pair: tuple[State, int] | None = None
        self._return = 0.0
        self._traces: dict[tuple[State, int], float] = {}
        self.updates = 0

    def decide(self, robot: int, ball: int, occupied: Any = (), **_: Any) -> Decision:
        v = self.values
        s = v.state(robot, ball, tuple(occupied))
        if not self.carrying():
            return self._decisions(robot, ball, v.greedy(s))
        if self._pair is not None and self._pair[0] == s:
            return self._decisions(robot, ball, self._pair[1])
        allowed = v.allowed(s)
        if not allowed:
            return self._decisions(robot, ball, None)  # it holds; the step goes on
        if len(allowed) > 1 and float(self.rng.random()) < self.settings.epsilon:
            a = allowed[int(self.rng.integers(len(allowed)))]
        else:
            best = v.greedy(s)
            assert best is not None
            a = best
        if self._pair is not None:
            self._update(self._return + v.value(s, a))
        pair = (s, a)
        self._traces[pair] = 1.0
        v.visits[pair] = v.visits.get(pair, 0) + 1
        self._pair, self._return = pair, 0.0
        return self._decisions(robot, ball, a)

    def tick(self) -> None:
        """A tick of the attack went by."""
        if self._pair is not None:
            self._return += self.values.rewards.tick

    def end(self, ending: str) -> None:
        """The attack ended (``goal`` or another of :data:`etkb.match.sim.ENDINGS`)."""
        if self._pair is not None:
            rw = self.values.rewards
            self._update(self._return + (rw.goal if ending == "goal" else rw.lost))
        self.cut()

    def cut(self) -> None:
        """The attack was cut (the match ended): forget it, learn nothing from its end."""
        self._pair, self._return = None, 0.0
        self._traces.clear()

    def _update(self, target: float) -> None:
        assert self._pair is not None
        v, st = self.values, self.settings
        n, total, squares = v.targets.get(self._pair, (0, 0.0, 0.0))
        v.targets[self._pair] = (n + 1, total + target, squares + target * target)
        delta = target - v.value(*self._pair)
        keep: dict[tuple[State, int], float] = {}
        for pair, e in self._traces.items():
            step = max(st.alpha, 1.0 / v.visits.get(pair, 1))
            v.q[pair] = v.value(*pair) + step * delta * e
            e *= st.lam
            if e > 1e-3:
                keep[pair] = e
        self._traces = keep
        self.updates += 1


def _carrying(match: Match) -> Callable[[], bool]:
    return lambda: match.ball.owner == 0


def play_episode(learner_for: Callable[[Match], PlayLearner], config: MatchConfig,
                 seed: int) -> tuple[int, int]:
    """Play one seeded match learning from it; ``(goals, attacks)``."""
    from .play import build_deciders

    holder: list[PlayLearner] = []

    class _Late:
        # The learner needs the match (who carries the ball) and the match its deciders.
        def decide(self, *args: Any, **kw: Any) -> Decision:
            return holder[0].decide(*args, **kw)

        @property
        def engine(self) -> Any:
            return holder[0].engine

    deciders = build_deciders("engine", config=config, seed=seed, source=_Late(), loops=False)
    match = Match(deciders, seed=seed, config=config, record=False)
    learner = learner_for(match)
    holder.append(learner)
    endings = dict(match.endings)
    for _ in range(config.ticks):
        attacks = match.attack
        match.step()
        learner.tick()
        if match.attack != attacks:
            ending = next(e for e in ENDINGS if match.endings[e] != endings[e])
            endings = dict(match.endings)
            learner.end(ending)
    learner.cut()
    return match.goals, match.attack


@dataclass(frozen=True)
class PlayLearned:
    """What :func:`learn_from_play` learned: the values, the rule file, and how it went."""

    rules: RuleFile
    values: PlayValues = field(repr=False)
    rivals: str
    episodes: int
    seed: int
    settings: PlaySettings
    goals: tuple[int, ...]
    """goals of each match played while learning"""
    attacks: tuple[int, ...]
    updates: int
    stats: Mapping[str, int]

    @property
    def text(self) -> str:
        """The rule file as etkb prints it."""
        return format_rule_file(self.rules)

    def summary(self) -> dict[str, Any]:
        n = max(1, len(self.goals))
        tenth = max(1, n // 10)
        return {"rivals": self.rivals, "episodes": self.episodes, "seed": self.seed,
                "settings": asdict(self.settings), "updates": self.updates,
                "goals_per_match": sum(self.goals) / n,
                "goals_per_match_first_tenth": sum(self.goals[:tenth]) / tenth,
                "goals_per_match_last_tenth": sum(self.goals[-tenth:]) / tenth,
                **self.stats}


def learn_from_play(rivals: str = "press", episodes: int = 300, seed: int = 100_000, *,
                    base: Any = None, settings: PlaySettings | None = None,
                    levers: Any = None, field_: Field | None = None,
                    progress: Callable[[int], None] | None = None) -> PlayLearned:
    """Learn the striker's rules from ``episodes`` matches against ``rivals`` with SARSA(λ).

    ``rivals`` names a line-up of :data:`etkb.match.play.SCENARIOS` (``zones``,
    ``mixed``, ``press``); the matches are seeded ``seed``, ``seed + 1``, ... (the
    default keeps them apart from the seeds the docs compare on), and the exploration
    is drawn from ``seed`` too, so the same arguments learn the same rules. The
    striker plays the navigation mode (or exactly ``levers``) on ``field_``'s half field
    (default: the paper's 4 x 4; :func:`etkb.policy.rules.match_pitch`). ``base`` is the
    rule source play starts from and whose traces every condition keeps where play did
    not learn better (default: the rules the match's knowledge base plays on the field,
    :func:`etkb.match.play.config_rules`: the paper's Tables 2-17 on 4 x 4, the rules
    learned in the world's metric on another field with the ``metric-rules`` lever).
    ``progress(n)`` is told of every finished match. Returns the values and the rule
    file (:func:`play_rules`), which lints clean and loads into a knowledge base
    (``etkb match compare --rules FILE``).

    >>> learned = learn_from_play("press", episodes=2, seed=7)
    >>> learned.rules.rules[0].condition.robot, learned.summary()["episodes"]
    (1, 2)
    """
    from ..policy.rules import match_pitch
    from .play import SCENARIOS, config_rules

    if rivals not in SCENARIOS:
        raise ValueError(f"rivals must be one of {', '.join(SCENARIOS)}, actual value: "
                         f"{rivals!r}")
    whole(episodes, "episodes", low=1, high=MAX_EPISODES)
    whole(seed, "seed", low=0, high=2**32 - 1 - MAX_EPISODES)
    settings = settings or PlaySettings()
    if not isinstance(settings, PlaySettings):
        raise ValueError(f"settings must be a PlaySettings, actual value: {settings!r}")
    if field_ is not None and not isinstance(field_, Field):
        raise ValueError(f"field_ must be an etkb Field, actual value: {field_!r}")
    nav = navigation_mode("navigation", levers)
    config = MatchConfig(ticks=settings.ticks, rivals=SCENARIOS[rivals], navigation=nav,
                         pitch=match_pitch(field_ or DEFAULT_FIELD))
    f = config.pitch.grid
    base_file = base_rule_file(f, config_rules(config, base))
    values = PlayValues(f, settings.rewards, _engine(base_file, f))
    rng = np.random.default_rng(seed)
    learners: list[PlayLearner] = []

    def learner_for(match: Match) -> PlayLearner:
        if not learners:
            learners.append(PlayLearner(values, settings, rng, _carrying(match)))
        else:
            learners[0].carrying = _carrying(match)
        return learners[0]

    goals: list[int] = []
    attacks: list[int] = []
    for k in range(episodes):
        g, a = play_episode(learner_for, config, seed + k)
        goals.append(g)
        attacks.append(a)
        if progress is not None:
            progress(1)
    rf, stats = play_rules(values, base_file, min_visits=settings.min_visits,
                           confidence=settings.confidence,
                           header=_header(rivals, episodes, seed, settings, nav.levers, f,
                                          base if isinstance(base, str) else None))
    return PlayLearned(rf, values, rivals, episodes, seed, settings, tuple(goals),
                       tuple(attacks), learners[0].updates if learners else 0, stats)


def _header(rivals: str, episodes: int, seed: int, settings: PlaySettings,
            levers: frozenset[str], field_: Field, base: str | None) -> tuple[str, ...]:
    rw = settings.rewards
    return (
        PLAY_MARK[2:],
        f"against the {rivals} line-up: {episodes} matches of {settings.ticks} ticks, seeds "
        f"{seed} to {seed + episodes - 1},",
        f"the levers {', '.join(sorted(levers))}.",
        f"SARSA(lambda) with replacing traces: alpha {settings.alpha}, lambda {settings.lam}, "
        f"epsilon {settings.epsilon}, undiscounted;",
        f"reward: goal {rw.goal}, each tick {rw.tick}, an attack lost {rw.lost}.",
        "A learned move is written where it and the base rules' move were each tried "
        f"{settings.min_visits} times or more",
        f"and its value is higher by more than {settings.confidence} standard errors: in "
        "the rows (no occupied",
        "candidate) or as an occupancy rule; every other condition keeps the base rules' "
        "trace.",
        f"Regenerate: etkb learn play{field_.option_words()} --rivals {rivals} "
        f"--episodes {episodes} --seed {seed}" + (f" --base {base}" if base else ""),
    )



def base_rule_file(field_: Field, base: Any = None) -> RuleFile:
    """The base rules as one :class:`RuleFile` (the paper's Tables 2-17 by default)."""
    from ..lang.parser import load_rule_file
    from ..policy.rules import rule_sources, rules_for

    first = rule_sources(rules_for(field_, base))[0]
    return first if isinstance(first, RuleFile) else load_rule_file(first)


def _engine(rf: RuleFile, field_: Field) -> Any:
    from ..engine.core import Engine

    return Engine.from_rule_file(rf, field_)


def play_rules(values: PlayValues, base: RuleFile, *, min_visits: int = 30,
               confidence: float = 2.0, header: tuple[str, ...] = ()
               ) -> tuple[RuleFile, dict[str, int]]:
    """The learned values as a rule file, compressed as stage 2 compresses the grid's.

    Every condition ``(robot, ball)`` of the field gets a trace: where play learned a
    better move than the ``base`` rules' with no occupied candidate
    (:meth:`PlayValues.better`), its candidates ranked by learned value
    (:func:`etkb.learner.algorithm.extract.rank`); elsewhere the base's trace, made
    lint-clean (:func:`_clean`). :func:`etkb.learner.algorithm.compress.compress`
    merges them into rows. A state with occupied candidates whose move (the learned
    better one, else the base's) the rows, read by the engine, would not make gets a
    rule of its own: ``occupied`` its occupied candidates, ``free`` the others.
    Returns the rule file and counts of what was written.
    """
    whole(min_visits, "min_visits", low=2, high=1_000_000)
    number(confidence, "confidence", low=0, high=100)
    f, mdp = values.field, values.mdp
    base_engine = values.base if values.base is not None else _engine(base, f)
    exact = learned_traces(mdp, value_iteration(mdp))
    traces = {}
    learned_rows = 0
    for r, b in mdp.states():
        if mdp.terminal(r, b):
            traces[(r, b)] = exact[(r, b)]
            continue
        if not mdp.transitions(r, b):
            continue
        s: State = (r, b, ())
        if values.better(s, min_visits, confidence) is not None:
            traces[(r, b)] = _trace(values, s)
            learned_rows += 1
            continue
        rule = base_engine.decide(r, b, ()).rule
        general = (rule is not None and not rule.condition.occupied and not rule.condition.free
                   and not rule.condition.contested)
        traces[(r, b)] = _clean(values, rule.trace, r, b) if general and rule is not None \
            else exact[(r, b)]
    rows = compress(traces)
    rows_engine = _engine(rule_file(rows, f), f)
    extra: list[Rule] = []
    learned_rules = 0
    for s in values.states():
        r, b, occ = s
        if not occ or mdp.terminal(r, b):
            continue
        better = values.better(s, min_visits, confidence)
        want = better if better is not None else values.base_pick(s)
        if want is None:
            continue
        d = rows_engine.decide(r, b, occ)
        took = d.ball_to if d.ball_to is not None else d.robot_to
        if d.legal and took == want:
            continue
        free = tuple(h for h in values.candidates(r, b) if h not in occ and h != r)
        if better is not None:
            trace = _trace(values, s)
            learned_rules += 1
        else:
            trace = _first(values, s, want)
        extra.append(Rule(Condition(r, (b,), tuple(sorted(occ)), free), trace, None,
                          canonical_count(trace, 1)))
    ordered = sorted((*rows, *extra), key=lambda x: (x.condition.robot,
                                                     x.condition.specificity > 0,
                                                     x.condition.balls, x.condition.occupied))
    stats = {"rows": len(rows), "learned_conditions": learned_rows,
             "occupancy_rules": len(extra), "learned_occupancy_rules": learned_rules,
             "states": len(values.states())}
    return rule_file(tuple(ordered), f, header), stats


def _trace(values: PlayValues, s: State) -> Any:
    """``s``'s candidates ranked by learned value, in the trace language."""
    r, b, _ = s
    vals = {a: values.value(s, a) for a in values.candidates(r, b)}
    tiers = rank(values.mdp, vals, r, b)
    return trace_from_tiers(tiers, r, b, values.mdp.adjacent(r, b))


def _first(values: PlayValues, s: State, first: int) -> Any:
    """``s``'s candidates with ``first`` first, then by learned value."""
    r, b, _ = s
    vals = {a: values.value(s, a) for a in values.candidates(r, b)}
    vals[first] = 1e9  # first: above every value (rank puts infinities last)
    tiers = rank(values.mdp, vals, r, b)
    return trace_from_tiers(tiers, r, b, values.mdp.adjacent(r, b))


def _clean(values: PlayValues, trace: Any, r: int, b: int) -> Any:
    """A base trace as the engine reads it, written lint-clean: its steps in their order
    and ties, less any home that is not a candidate (W207), then the candidates it
    leaves out (W202), last."""
    if trace.is_goal:
        return trace
    dribble = values.mdp.adjacent(r, b)
    cands = set(values.candidates(r, b))
    tiers: list[Tier] = []
    seen: set[int] = set()

    def target(step: Any) -> int | None:
        h = r if isinstance(step, Joint) else getattr(step, "number", None)
        return h if h in cands and h not in seen else None

    def add(steps: Any) -> None:
        homes = [h for h in (target(x) for x in steps) if h is not None]
        homes = list(dict.fromkeys(homes))
        if homes:
            seen.update(homes)
            tiers.append(Tier(-float(len(tiers)), tuple(homes)))

    for item in trace.items:
        for part in (item.items if isinstance(item, Block) else (item,)):
            add(part.members if isinstance(part, Tie) else (part,))
    rest = sorted(cands - seen)
    if rest:
        tiers.append(Tier(-float(len(tiers)), tuple(rest)))
    return trace_from_tiers(tiers, r, b, dribble)

"""Seeded episodes of a scenario of the game, played by one decider, and what they showed.

:func:`play` opens the game (:class:`~etkb.football.game.Game`) and plays
``episodes`` episodes, each seeded (:func:`~etkb.football.game.episode_seed`). Every
step:

1. the observation is read into a frame (:func:`~etkb.football.observation.read_frame`)
   and the frame into a situation in homes (:class:`~etkb.football.adapter.Adapter`);
2. the player picks the step's action: the game's own AI (``builtin``), or a decider's
   choice (:mod:`etkb.football.deciders`), kept as a
   :class:`~etkb.policy.Commitment` until carried out or no longer valid and carried
   out with the game's actions (:mod:`etkb.football.act`);
3. the game steps; the episode ends when the game says so, and
   :func:`~etkb.football.endings.ending` names how.

Counted as the other worlds count them: goals, the steps to a goal, collisions (the
robot entering a home that held another player the step before and not the ball),
decisions (a kept commitment is one decision) and the time they took, and the time
of etkb's share of a step (reading, mapping, deciding, acting) beside the game's.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..progress import SILENT, Reporter
from ..validate import choice, whole
from .endings import ENDINGS, ending
from .game import SCENARIOS, Game, episode_seed
from .observation import read_frame

__all__ = ["Run", "EpisodeResult", "RunResult", "play", "interval", "MAX_STEPS", "steady_heap"]

MAX_STEPS = 3100
"""no episode runs longer than this many steps (a full game is 3000)"""


@dataclass(frozen=True)
class Run:
    """What to play: a scenario, how many episodes, which decider, in which mode."""

    scenario: str = "academy_empty_goal_close"
    episodes: int = 10
    decider: str = "kb"
    mode: str = "paper"
    levers: tuple[str, ...] | None = None
    """the navigation levers, when not those of ``mode``"""
    seed: int = 0
    rules: tuple[str, ...] = ()
    """rule files of the kb and engine deciders (the paper's Tables 2-17 by default)"""

    def __post_init__(self) -> None:
        from ..policy.levers import lever_names
        from .deciders import DECIDERS, MODES

        choice(self.scenario, "scenario", SCENARIOS)
        whole(self.episodes, "episodes", low=1)
        whole(self.seed, "seed", low=0)
        choice(self.decider, "decider", DECIDERS)
        choice(self.mode, "mode", MODES)
        for lever in self.levers or ():  # the registry's now: a lever of one's own too
            choice(lever, "levers", lever_names("football"))


@dataclass(frozen=True)
class EpisodeResult:
    """One episode: how it ended, after how many steps, what the decider did."""

    episode: int
    seed: int
    ending: str
    steps: int
    goals: int
    conceded: int
    decisions: int
    collisions: int
    hits: int = 0
    misses: int = 0
    decide_s: float = 0.0
    """wall time of the decider's ``choose`` calls, seconds"""
    etkb_s: float = 0.0
    """wall time of etkb's share of every step (read, map, decide, act), seconds"""
    game_s: float = 0.0
    """wall time of the game's steps, seconds"""

    @property
    def goal(self) -> bool:
        return self.goals > 0


@dataclass
class RunResult:
    """Every episode of a run, and its table row."""

    run: Run
    episodes: list[EpisodeResult] = field(default_factory=list)
    warmup_s: float = 0.0
    learned: int = 0

    def summary(self) -> dict[str, Any]:
        """Goals per episode with a 95% interval, endings, steps to goal, timings."""
        eps = self.episodes
        n = len(eps)
        goals = [e.goals - e.conceded if _full(self.run.scenario) else e.goals for e in eps]
        mean, lo, hi = interval(goals)
        to_goal = sorted(e.steps for e in eps if e.goal)
        steps = sum(e.steps for e in eps)
        decisions = sum(e.decisions for e in eps)
        return {
            "scenario": self.run.scenario, "decider": self.run.decider, "mode": self.run.mode,
            "seed": self.run.seed, "episodes": n, "goals": sum(e.goals for e in eps),
            "conceded": sum(e.conceded for e in eps),
            "measure": "goal difference per game" if _full(self.run.scenario)
            else "goals per episode",
            "goals_per_episode": round(mean, 4), "goals_95ci": [round(lo, 4), round(hi, 4)],
            "endings": {k: sum(e.ending == k for e in eps) for k in ENDINGS},
            "median_steps_to_goal": _median(to_goal), "steps": steps,
            "collisions": sum(e.collisions for e in eps), "decisions": decisions,
            "decisions_per_step": round(decisions / steps, 4) if steps else 0.0,
            "hits": sum(e.hits for e in eps), "misses": sum(e.misses for e in eps),
            "learned": self.learned,
            "decide_us_per_decision": _per(sum(e.decide_s for e in eps), decisions),
            "etkb_us_per_step": _per(sum(e.etkb_s for e in eps), steps),
            "game_us_per_step": _per(sum(e.game_s for e in eps), steps),
            "warmup_s": round(self.warmup_s, 3),
        }


def _full(scenario: str) -> bool:
    return not scenario.startswith("academy_")


def _per(seconds: float, n: int) -> float | None:
    return round(seconds * 1e6 / n, 1) if n else None


def _median(xs: list[int]) -> float | None:
    if not xs:
        return None
    m = len(xs) // 2
    return float(xs[m]) if len(xs) % 2 else (xs[m - 1] + xs[m]) / 2


def interval(values: list[int]) -> tuple[float, float, float]:
    """The mean of ``values`` and its 95% interval: Wilson's for 0/1 values (goals per
    academy episode), the normal one otherwise (goal difference per game).

    >>> [round(v, 3) for v in interval([1] * 28 + [0] * 2)]
    [0.933, 0.787, 0.982]
    >>> interval([])
    (0.0, 0.0, 0.0)
    """
    n = len(values)
    if n == 0:
        return (0.0, 0.0, 0.0)
    mean = sum(values) / n
    z = 1.959964
    if all(v in (0, 1) for v in values):
        d = 1 + z * z / n
        c = (mean + z * z / (2 * n)) / d
        h = z * math.sqrt(mean * (1 - mean) / n + z * z / (4 * n * n)) / d
        return (mean, max(0.0, c - h), min(1.0, c + h))
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else 0.0
    return (mean, mean - z * sd / math.sqrt(n), mean + z * sd / math.sqrt(n))


@contextmanager
def steady_heap() -> Iterator[None]:
    """While a run plays: what is alive at its start (the game's engine, the knowledge
    base, the modules) is left out of the cyclic collector's full passes, which would
    otherwise walk all of it and stall whichever step they fall in by tens of
    milliseconds. Back to the collector at the end."""
    gc.collect()
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def play(run: Run, *, kb_path: Path | None = None, reporter: Reporter = SILENT,
         record: Callable[[int], bool] = lambda i: False,
         on_episode: Callable[[EpisodeResult, list[dict[str, Any]] | None], None] | None = None,
         dumps: int = 0, on_dump: Callable[[EpisodeResult, bytes], None] | None = None
         ) -> RunResult:
    """Play ``run`` (see the module doc).

    ``kb_path``: the knowledge base of the ``kb`` decider (it learns there on a miss).
    ``record(i)``: whether to keep episode ``i``'s per-step records, which
    ``on_episode(result, records)`` is then given (``None`` otherwise).
    ``dumps``: the game writes its own dump of each of the first ``dumps`` episodes,
    which ``on_dump(result, data)`` is given (the game's dump of an episode is its
    pickled trace, gfootball's replay tools' format).
    """
    whole(dumps, "dumps", low=0)
    from .deciders import build_player

    player = build_player(run, kb_path=kb_path)
    result = RunResult(run, warmup_s=player.warmup_s)
    try:
        with Game(run.scenario, dumps=dumps > 0) as game, steady_heap(), \
                reporter.bar(run.episodes, f"{run.scenario} · {run.decider}") as update:
            for i in range(run.episodes):
                records: list[dict[str, Any]] | None = [] if record(i) else None
                ep = _episode(game, player, i, episode_seed(run.seed, i), records)
                result.episodes.append(ep)
                data = game.take_dump() if game.dumps else None
                if data is not None and i < dumps and on_dump is not None:
                    on_dump(ep, data)
                if on_episode is not None:
                    on_episode(ep, records)
                update(1)
    finally:
        player.close()
        result.learned = player.learned
    return result


def _episode(game: Game, player: Any, i: int, seed: int,
             records: list[dict[str, Any]] | None) -> EpisodeResult:
    obs = game.reset(seed)
    player.reset()
    frame = read_frame(obs)
    first = frame
    etkb = game_s = 0.0
    end = "time"
    done = False
    while not done and game.steps < MAX_STEPS:
        t0 = time.perf_counter()
        act = player.act(frame, game.steps)
        t1 = time.perf_counter()
        obs, _, done = game.step(act)
        t2 = time.perf_counter()
        after = read_frame(obs)
        if done:
            end = ending(frame, after, done=True) or "time"
        etkb += t1 - t0 + (time.perf_counter() - t2)
        game_s += t2 - t1
        if records is not None:  # a replay's records are not play: not timed
            records.append(player.record(frame, act))
        frame = after
    goals = frame.score[0] - first.score[0]
    return EpisodeResult(i, seed, end, game.steps, goals, frame.score[1] - first.score[1],
                         player.decisions, player.collisions, player.hits, player.misses,
                         player.decide_s, etkb, game_s)


def run_dict(run: Run) -> dict[str, Any]:
    """The run as JSON."""
    return asdict(run)

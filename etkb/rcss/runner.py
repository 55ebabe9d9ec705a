"""Episodes against a running rcssserver: the trainer places, the player plays, rivals run.

:func:`play_episodes` connects the rival processes (each its own player on the
``Rivals`` team; none with ``external``, where whatever team is connected plays),
then the trainer, then our player, and plays ``episodes`` episodes in synch mode.
The side is the server's (``init``): on the right, every position is read and
placed turned half a turn (:mod:`etkb.rcss.frame`), so the player always attacks
``x = +52.5``. Each episode:

1. the trainer puts the ball and our player at seeded random places on the
   attacked half (ball ``x`` in [10, 45] m, player ``x`` in [5, 45] m, both ``y``
   within 25 m of the centre line; the player faces a random way), the rivals in
   their places (static rivals on the centres of distinct random homes of the
   paper's 4 x 4 grid, :data:`PLACES`, that hold neither the ball nor the player,
   whatever the field the knowledge base plays on; a wall of three standing rivals on the line from
   the ball to the goal, :func:`wall_places`; chasers in front of the goal; an outside
   team at its ``rival_places`` or where it stands, never within :data:`KICK_OFF_GAP`
   of the ball), restores stamina and sets ``play_on``;
2. every cycle the adapter reads the trainer's ``see_global``, the decider chooses
   (a choice is kept as a :class:`~etkb.rcss.adapter.Plan` until carried out or no
   longer valid), and one command goes to the server;
3. the episode ends on the referee's first call that stops play, with that call's
   ending (:mod:`etkb.rcss.referee`: a goal of our side, the keeper's catch, a
   kick-in, a foul...), else the ball seen past a line (**goal** inside the mouth,
   **out**), **back** over the halfway line, a **tackle** (a player of the other
   team within the kickable distance of the ball), or a **timeout** after ``cycles``
   cycles; no new world for :data:`STALE_STEPS` steps, or none by the wall-clock
   bound, is **stalled**, and stops the run (:attr:`RunResult.failure`), as do more
   than :data:`MAX_DROPPED` malformed datagrams.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..control.keeper import ShotPhysics
from ..mapping.geometry import RCSS, HalfField
from ..mapping.grid import GridMapper, Mapper
from ..policy import COMMITMENTS, Choice
from ..policy.levers import MODES, levers_for
from ..validate import choice, whole
from .act import SHOT_SPEED, Act
from .adapter import KICKABLE, Adapter, Plan, Situation
from .deciders import DECIDERS, build_decider
from .frame import mirrored, to_server
from .navigation import navigate, read
from .player import Player
from .protocol import GlobalPlayer, SeeGlobal
from .referee import REFEREE_ENDINGS
from .referee import ending as referee_ending
from .rivals import RivalProcess
from .trainer import Trainer
from .transport import ServerGone

__all__ = ["Scenario", "EpisodeResult", "RunResult", "play_episodes", "RIVALS", "ENDINGS",
           "TEAM", "RIVAL_TEAM", "wall_places", "PLACES", "MAX_EPISODES", "MAX_CYCLES",
           "MAX_EPISODE_SECONDS", "FAIR_PLACES", "GOALIE_PLACE", "MAX_DROPPED", "REPORTED"]

RivalsKind = Literal["none", "static", "wall", "chasers", "external"]
RIVALS: tuple[RivalsKind, ...] = ("none", "static", "wall", "chasers", "external")
ENDINGS = (*REFEREE_ENDINGS, "out", "back", "tackle", "timeout", "stalled")
"""How an episode ends: a referee's call (:mod:`etkb.rcss.referee`), else the ball seen
beyond a line with no call yet (``out``), back over the halfway line, a rival at the
ball (``tackle``), the cycle bound (``timeout``) or no world (``stalled``)"""
TEAM = "ETKB"
RIVAL_TEAM = "Rivals"
_RIVAL_COUNT = {"none": 0, "static": 3, "wall": 3, "chasers": 2, "external": 0}
MAX_DROPPED = 5
"""A run that drops more malformed datagrams than this stops: its world is not the
server's any more (one booked player once made a parser drop every later world)"""
STALE_STEPS = 20
"""Steps in a row without a new world after which an episode is ``stalled``"""
KICK_OFF_GAP = 2.0
"""At kick-off no rival stands within this many metres of the ball (kickable 1.085 m
of the default player type plus a step): the ball is the attacker's"""
WALL_FRACTIONS = (0.3, 0.55, 0.8)
"""where the wall's rivals stand on the line from the ball to the goal centre, as
fractions of its length (each moved by up to :data:`WALL_JITTER` along it)"""
WALL_JITTER = 0.08
WALL_SIDE = 2.0
"""... and by up to this many metres across it, either way"""
WALL_GAP = 3.0
"""no wall rival stands nearer the ball than this, metres"""
MAX_EPISODES = 10_000
"""The most episodes one run plays (each writes a log and a replay page; a longer study
is several runs with their own seeds)"""
MAX_CYCLES = 6000
"""The longest episode, in server cycles (ten minutes of game time)"""
MAX_EPISODE_SECONDS = 3600.0
"""The longest wall-clock bound of one episode"""
PLACES = RCSS
"""The grid the ``static`` line-up's rivals are placed on: the paper's 4 x 4 homes on
every field, so that a run on a finer field meets the same starts as one on 4 x 4
(and the straight line's goals do not depend on the field)"""


@dataclass(frozen=True)
class Scenario:
    """What to play: how many episodes, against whom, with which decider."""

    episodes: int = 30
    rivals: RivalsKind = "none"
    decider: str = "kb"
    seed: int = 0
    cycles: int = 300
    """an episode not over after this many cycles is a timeout"""
    episode_seconds: float = 60.0
    """wall-clock bound of one episode (a stalled server or client ends it)"""
    max_plan_cycles: int = COMMITMENTS["rcss"].max_age
    """a kept decision older than this is decided again"""
    mode: str = "paper"
    """a named mode of :data:`etkb.policy.levers.MODES` (``paper``, ``navigation``; its
    levers play for kb and engine only, the straight line is the same in every mode)"""
    levers: tuple[str, ...] | None = None
    """exactly these levers instead of the mode's (:mod:`etkb.rcss.navigation`)"""
    rival_places: tuple[tuple[int, float, float], ...] | None = None
    """``external`` rivals: ``(unum, x, y)`` places in the attacked goal's frame (the
    rivals defend ``x = 52.5``) the trainer puts them at each episode (a goalie without
    a place of its own goes to :data:`GOALIE_PLACE`, any other player stays where it
    stands); ``None`` leaves them all where they stand"""

    def __post_init__(self) -> None:
        whole(self.episodes, "episodes", low=1, high=MAX_EPISODES)
        whole(self.cycles, "cycles", low=1, high=MAX_CYCLES)
        for name in ("seed", "max_plan_cycles"):
            whole(getattr(self, name), name, low=0 if name == "seed" else 1)
        choice(self.rivals, "rivals", RIVALS)
        choice(self.mode, "mode", MODES)
        if self.levers is not None:
            object.__setattr__(self, "levers", tuple(sorted(levers_for("rcss", self.mode,
                                                                     self.levers))))
        choice(self.decider, "decider", DECIDERS)
        if self.rival_places is not None:
            for place in self.rival_places:
                if len(place) != 3 or not all(isinstance(v, int | float) and math.isfinite(v)
                                              for v in place):
                    raise ValueError(f"rival_places must hold (unum, x, y) numbers, "
                                     f"actual value: {place!r}")
        if isinstance(self.episode_seconds, bool) \
                or not isinstance(self.episode_seconds, int | float) \
                or not 0 < self.episode_seconds <= MAX_EPISODE_SECONDS:
            raise ValueError(f"episode_seconds must be a number in (0, {MAX_EPISODE_SECONDS:g}], "
                             f"actual value: {self.episode_seconds!r}")


@dataclass(frozen=True, kw_only=True)
class EpisodeResult:
    """One episode: how it ended, after how many cycles, and what the decider did (built
    by keyword)."""

    episode: int
    ending: str
    cycles: int
    start: dict[str, Any]
    decisions: int
    """decisions taken (a kept plan is one decision, however many cycles it lasts)"""
    hits: int
    misses: int
    fallbacks: int
    """cycles the robot made the safe move while a miss was learned in the background"""
    tackles: int
    wall_seconds: float
    loops: int = 0
    """decisions where the KB's traces had come round a loop (broken with the safe move)"""
    collisions: int = 0
    """cycles our robot entered a home that held a rival the cycle before and not the ball
    (the own match's count, :mod:`etkb.match.sim`)"""
    guarded: int = 0
    """cycles the navigation mode's guard replaced a command that would have coasted the
    robot into an occupied home (:mod:`etkb.rcss.guard`)"""

    @property
    def goal(self) -> bool:
        return self.ending == "goal"


@dataclass
class RunResult:
    """Every episode of a run, with the server's refusals and the client's timings."""

    scenario: Scenario
    episodes: list[EpisodeResult] = field(default_factory=list)
    server_errors: list[tuple[str, str, str]] = field(default_factory=list)
    """``(connection, commands, error)`` of every ``error`` reply"""
    warnings: list[tuple[str, str, str]] = field(default_factory=list)
    malformed: int = 0
    warmup_seconds: float = 0.0
    first_decision_ms: float | None = None
    cycle_us: list[float] = field(default_factory=list, repr=False)
    """per-cycle client work (read, map, decide, command), microseconds"""
    learned_before_kickoff: int = 0
    learned: int = 0
    learn_ms: list[float] = field(default_factory=list)
    rival_pids: list[int] = field(default_factory=list)
    rivals_ended: bool = True
    grid: str = "4x4"
    """the place homes the player read the pitch as, ``WxH`` (the knowledge base's field)"""
    side: str = "l"
    """the side the server gave our player (``init``); on ``r`` the world is mirrored"""
    server: dict[str, Any] = field(default_factory=dict)
    """what the server reported of the parameters that change the game (noise, offside,
    halves, the goal, the ball, the keeper)"""
    failure: str | None = None
    """why the run stopped before its last episode, or failed (a stall, dropped datagrams)"""

    def summary(self) -> dict[str, Any]:
        """The run's table row: goals per episode, cycles to goal, endings, timings."""
        eps = self.episodes
        n = len(eps)
        goals = sum(e.goal for e in eps)
        to_goal = sorted(e.cycles for e in eps if e.goal)
        endings = {k: sum(e.ending == k for e in eps) for k in ENDINGS}
        cyc = sorted(self.cycle_us)
        lo, hi = wilson(goals, n)
        return {
            "rivals": self.scenario.rivals, "decider": self.scenario.decider,
            "field": self.grid, "episodes": n, "goals": goals,
            "goals_per_episode": round(goals / n, 4) if n else 0,
            "goals_95ci": [round(lo, 4), round(hi, 4)],
            "median_cycles_to_goal": _median(to_goal), "endings": endings,
            "timeouts": endings["timeout"], "tackles": endings["tackle"],
            "decisions": sum(e.decisions for e in eps), "hits": sum(e.hits for e in eps),
            "misses": sum(e.misses for e in eps), "loops": sum(e.loops for e in eps),
            "collisions": sum(e.collisions for e in eps),
            "guarded_cycles": sum(e.guarded for e in eps),
            "fallback_cycles": sum(e.fallbacks for e in eps),
            "learned_before_kickoff": self.learned_before_kickoff, "learned": self.learned,
            "learn_ms_median": _median(sorted(self.learn_ms)),
            "server_errors": len(self.server_errors), "malformed_datagrams": self.malformed,
            "warmup_s": round(self.warmup_seconds, 3),
            "first_decision_ms": (None if self.first_decision_ms is None
                                  else round(self.first_decision_ms, 3)),
            "cycle_us_median": _round(_median(cyc)), "cycle_us_p99": _pct(cyc, 0.99),
            "rivals_ended": self.rivals_ended, "side": self.side, "server": self.server,
            "failure": self.failure,
        }


def wall_places(rng: np.random.Generator, ball: tuple[float, float], pitch: HalfField,
                n: int = 3) -> list[tuple[float, float]]:
    """Where the ``wall`` line-up's ``n`` standing rivals stand: in the straight line's way.

    On the line from the ball to the goal centre at the fractions
    :data:`WALL_FRACTIONS` of its length, each moved by up to :data:`WALL_JITTER` of
    the length along it and :data:`WALL_SIDE` metres across it (uniform, from
    ``rng``), never nearer the ball than :data:`WALL_GAP`, and kept on the field (a
    metre inside its lines). The starts are not picked: every seeded ball gets its
    wall, whether the knowledge base finds a way round it or not.

    >>> places = wall_places(np.random.default_rng(0), (20.0, 0.0), RCSS)
    >>> [20.0 < x < 52.5 and abs(y) < 4.0 for x, y in places]
    [True, True, True]
    """
    whole(n, "n", low=1, high=len(WALL_FRACTIONS))
    bx, by = ball
    gx, gy = pitch.goal_centre
    length = math.hypot(gx - bx, gy - by)
    ux, uy = ((gx - bx) / length, (gy - by) / length) if length > 1e-9 else (1.0, 0.0)
    out = []
    for f in WALL_FRACTIONS[:n]:
        along = max((f + float(rng.uniform(-WALL_JITTER, WALL_JITTER))) * length, WALL_GAP)
        side = float(rng.uniform(-WALL_SIDE, WALL_SIDE))
        x = bx + along * ux - side * uy
        y = by + along * uy + side * ux
        out.append((min(max(x, 1.0), pitch.length - 1.0),
                    min(max(y, -pitch.width / 2 + 1.0), pitch.width / 2 - 1.0)))
    return out


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score 95% interval of a proportion ``k / n``.

    >>> [round(v, 3) for v in wilson(28, 30)]
    [0.787, 0.982]
    """
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def _median(xs: list[float] | list[int]) -> float | None:
    if not xs:
        return None
    m = len(xs) // 2
    return float(xs[m]) if len(xs) % 2 else (xs[m - 1] + xs[m]) / 2


def _round(x: float | None) -> float | None:
    return None if x is None else round(x, 1)


def _pct(xs: list[float], q: float) -> float | None:
    if not xs:
        return None
    return round(xs[min(len(xs) - 1, int(q * len(xs)))], 1)


# -- one run -------------------------------------------------------------------------


def play_episodes(scenario: Scenario, *, host: str = "127.0.0.1", port: int = 6000,
                  kb_path: Path | None = None, mapper: Mapper | None = None,
                  pitch: HalfField = RCSS, record: bool = False,
                  on_episode: Callable[[EpisodeResult, list[dict[str, Any]] | None], None]
                  | None = None, version: int = 15,
                  rules: tuple[str | Path, ...] = ()) -> RunResult:
    """Play the scenario against the server at ``host:port`` (trainer at ``port + 1``).

    ``pitch`` carries the place homes the knowledge base reads (its grid is the
    field of ``rules`` and of the knowledge base at ``kb_path``, which must agree:
    :func:`etkb.rcss.deciders.play_field` finds it, :func:`etkb.match.play.match_pitch`
    makes the pitch); ``rules``: the rule files of the kb and engine deciders
    (:func:`etkb.rcss.deciders.build_decider`).

    ``on_episode(result, log)`` is told of each episode as it ends (``log``, the
    episode's per-cycle records, only with ``record``). Every rival process is ended
    before this returns, whatever happens.
    """
    decider, warm = build_decider(scenario.decider, pitch, kb_path=kb_path, rules=rules)
    run = RunResult(scenario, warmup_seconds=warm.seconds, learned_before_kickoff=warm.learned,
                    grid=f"{pitch.grid.width}x{pitch.grid.height}")
    rivals = [RivalProcess("chaser" if scenario.rivals == "chasers" else "static", team=RIVAL_TEAM,
                           host=host, port=port, version=version)
              for _ in range(_RIVAL_COUNT[scenario.rivals])]
    trainer: Trainer | None = None
    player: Player | None = None
    try:
        for r in rivals:
            r.start()
            assert r.pid is not None
            run.rival_pids.append(r.pid)
        trainer = Trainer(host=host, port=port + 1, version=version)
        trainer.connect()
        # The world comes from the trainer's see_global: the player's own see and
        # sense_body are checked for their shape only, not read.
        player = Player(TEAM, host=host, port=port, version=version,
                        skip=frozenset({"see", "sense_body"}))
        player.connect()
        game = _Game(scenario, trainer, player, [r.unum or 0 for r in rivals], decider,
                     mapper or GridMapper(pitch, outside="clip"), pitch, run, record)
        for episode in range(scenario.episodes):
            result, log = game.episode(episode)
            run.episodes.append(result)
            if on_episode is not None:
                on_episode(result, log)
            run.failure = game.failure(result)
            if run.failure is not None:
                break
    finally:
        decider.close()
        run.learned = decider.learned
        run.learn_ms = [s * 1000 for s in decider.learn_seconds]
        for name, conn in (("trainer", trainer.conn if trainer else None),
                           ("player", player.conn if player else None)):
            if conn is not None:
                run.server_errors += [(name, c, e) for c, e in conn.errors]
                run.warnings += [(name, c, e) for c, e in conn.warnings]
                run.malformed += conn.malformed
        if player is not None:
            player.bye()
        if trainer is not None:
            trainer.bye()
        for r in rivals:
            r.stop()
        run.rivals_ended = all(r.ended for r in rivals)
    return run


class _Game:
    """The loop of one connection set: episodes, cycles, plans."""

    def __init__(self, scenario: Scenario, trainer: Trainer, player: Player,
                 rival_unums: list[int], decider: Any, mapper: Mapper, pitch: HalfField,
                 run: RunResult, record: bool) -> None:
        self.s = scenario
        self.trainer = trainer
        self.player = player
        self.rival_unums = rival_unums
        self.decider = decider
        self.pitch = pitch
        # The server gives the side (init): the first team to connect plays on the left.
        # On the right the world is turned half a turn (etkb.rcss.frame), so that the
        # player always attacks x = +52.5 and only its own side's goals count.
        self.side = player.state.side or "l"
        run.side = self.side
        # The levers play for the deciders that reason in homes; the straight baseline
        # is the same in every mode.
        self.levers = frozenset() if scenario.decider == "straight" else levers_for(
            "rcss", scenario.mode, scenario.levers)
        self.navigates = bool(self.levers - {"reading", "guard"})
        self.adapter = Adapter(TEAM, player.state.unum or 1, mapper=mapper, pitch=pitch,
                               sticky="reading" in self.levers)
        self.act = Act(pitch, self.adapter.centres,
                       avoids_occupied=decider.avoids_occupied,
                       race="race" in self.levers, guarded="guard" in self.levers)
        self.run = run
        self.record = record
        self.mapper = mapper
        self.kickable = KICKABLE
        self.shot = ShotPhysics()
        """the ball's roll and the keeper's reach a shot is judged by (the server's)"""
        self.stall = ""

    def _step(self, timeout: float) -> SeeGlobal:
        """Wait for both thinks of this step; the trainer's world of this step (the
        server's frame: :meth:`_ours` turns it for a player on the right)."""
        if not (self.player.pump(timeout) and self.trainer.pump(timeout)):
            raise ServerGone(f"the server sent no think within {timeout:g} s")
        world = self.trainer.world
        if world is None:
            raise ServerGone("the trainer has no see_global (is (eye on) refused?)")
        return world

    def _ours(self, world: SeeGlobal) -> SeeGlobal:
        return mirrored(world) if self.side == "r" else world

    def _done(self) -> None:
        self.trainer.done()
        self.player.done()

    def _move(self, team: str, unum: int, x: float, y: float, body: float) -> None:
        if self.side == "r":
            x, y, body = to_server(x, y, body)
        self.trainer.move_player(team, unum, x, y, body)

    def _rivals(self, world: SeeGlobal) -> list[GlobalPlayer]:
        """Every player of the other team, whatever its name (a nameless slot is no one)."""
        return [p for p in world.players if p.team and p.team != TEAM]

    def _place(self, episode: int, world: SeeGlobal) -> dict[str, Any]:
        rng = np.random.default_rng([self.s.seed, episode])
        bx, by = float(rng.uniform(10, 45)), float(rng.uniform(-25, 25))
        px, py = float(rng.uniform(5, 45)), float(rng.uniform(-25, 25))
        body = float(rng.uniform(-180, 180))
        moves: list[tuple[str, int, float, float]] = []  # the rivals' places, ours
        rivals: list[dict[str, Any]] = []
        if self.s.rivals == "static":
            taken = {PLACES.home_of(bx, by), PLACES.home_of(px, py)}
            free = [h for h in PLACES.grid.homes if h not in taken]
            homes = rng.choice(free, size=len(self.rival_unums), replace=False).tolist()
            for unum, h in zip(self.rival_unums, homes, strict=True):
                x, y = PLACES.centre(h)
                moves.append((RIVAL_TEAM, unum, x, y))
                rivals.append({"unum": unum, "home": h, "x": round(x, 3), "y": round(y, 3)})
        elif self.s.rivals == "wall":
            places = wall_places(rng, (bx, by), self.pitch, len(self.rival_unums))
            for unum, (x, y) in zip(self.rival_unums, places, strict=True):
                moves.append((RIVAL_TEAM, unum, x, y))
                rivals.append({"unum": unum, "x": round(x, 3), "y": round(y, 3)})
        elif self.s.rivals == "chasers":
            for unum in self.rival_unums:
                x, y = float(rng.uniform(38, 50)), float(rng.uniform(-15, 15))
                while math.hypot(x - bx, y - by) < KICK_OFF_GAP:  # never on the ball
                    x, y = float(rng.uniform(38, 50)), float(rng.uniform(-15, 15))
                moves.append((RIVAL_TEAM, unum, x, y))
                rivals.append({"unum": unum, "x": round(x, 3), "y": round(y, 3)})
        elif self.s.rivals == "external":
            moves, rivals = self._external(world)
            # The ball is the attacker's: redrawn until no rival stands within reach.
            stands = [(r["x"], r["y"]) for r in rivals]
            for _ in range(1000):
                if all(math.hypot(x - bx, y - by) >= KICK_OFF_GAP for x, y in stands):
                    break
                bx, by = float(rng.uniform(10, 45)), float(rng.uniform(-25, 25))
            else:
                raise ValueError("rival_places leave no room for the ball: every draw fell "
                                 f"within {KICK_OFF_GAP:g} m of a rival")
        t = self.trainer
        if self.side == "r":
            sx, sy, _ = to_server(bx, by)
            t.move_ball(sx, sy)
        else:
            t.move_ball(bx, by)
        self._move(TEAM, self.player.state.unum or 1, px, py, body)
        for team, unum, x, y in moves:
            self._move(team, unum, x, y, 180.0)
        t.recover()
        t.change_mode("play_on")
        return {"ball": [round(bx, 3), round(by, 3)], "player": [round(px, 3), round(py, 3)],
                "body": round(body, 1), "rivals": rivals}

    def _external(self, world: SeeGlobal) -> tuple[list[tuple[str, int, float, float]],
                                                   list[dict[str, Any]]]:
        """An outside team's places this episode: its given place, the goalie's on its
        goal line, or (with no place, or ``rival_places`` None) where it stands."""
        given = {int(u): (float(x), float(y)) for u, x, y in self.s.rival_places or ()}
        moves = []
        out = []
        for p in self._rivals(world):
            place = given.get(p.unum)
            if place is None and p.goalie and self.s.rival_places is not None:
                place = GOALIE_PLACE
            if place is None:
                out.append({"team": p.team, "unum": p.unum, "x": round(p.x, 3),
                            "y": round(p.y, 3), "placed": False})
                continue
            moves.append((p.team, p.unum, place[0], place[1]))
            out.append({"team": p.team, "unum": p.unum, "x": round(place[0], 3),
                        "y": round(place[1], 3), "placed": True})
        return moves, out

    def failure(self, result: EpisodeResult) -> str | None:
        """Why the run must stop after ``result``: its world stalled, or too many datagrams
        were dropped; None to go on."""
        conns = (self.trainer.conn, self.player.conn)
        dropped = sum(c.malformed for c in conns)
        if dropped > MAX_DROPPED:
            last = next((c.last_malformed for c in conns if c.last_malformed), "")
            return (f"{dropped} malformed datagrams were dropped (more than {MAX_DROPPED}); "
                    f"the last: {last}")
        if result.ending == "stalled":
            return f"episode {result.episode + 1} stalled: {self.stall}"
        return None

    def _server(self) -> None:
        """Read what the server reports (its parameters came right after init)."""
        params = self.player.state.server_param
        self.act.noise = _player_rand(params)
        self.kickable = _kickable(params, self.player.state.player_types.get(0, {}))
        self.adapter.kickable = self.kickable
        self.shot = ShotPhysics.from_server(params, self.player.state.player_types.get(0),
                                            ball_speed=SHOT_SPEED)
        self.run.server = {k: params[k] for k in REPORTED if k in params}

    def episode(self, episode: int) -> tuple[EpisodeResult, list[dict[str, Any]] | None]:
        wall0 = time.monotonic()
        deadline = wall0 + self.s.episode_seconds
        world = self._step(10.0)
        self._server()
        start = self._place(episode, self._ours(world))
        self._done()
        self.adapter.reset()
        self.decider.reset()
        guards = self.act.guards
        log: list[dict[str, Any]] | None = [] if self.record else None
        plan: Plan | None = None
        t0: int | None = None
        decisions = hits = misses = fallbacks = loops = collisions = 0
        before: tuple[int, frozenset[int]] | None = None  # last cycle: robot, obstacle homes
        ending = "stalled"
        self.stall = f"no world within {self.s.episode_seconds:g} s"
        cycles = 0
        last: SeeGlobal | None = world
        stale = 0
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                ending = "stalled"
                break
            try:
                raw = self._step(min(left, 5.0))
            except ServerGone:
                if time.monotonic() >= deadline:
                    break
                raise
            # In play a world that does not change from step to step is a world the
            # client no longer reads (a dropped see_global keeps the last one).
            stale = stale + 1 if raw is last and t0 is not None else 0
            last = raw
            if stale >= STALE_STEPS:
                ending = "stalled"
                self.stall = (f"no new world for {stale} steps ({self.trainer.conn.malformed} "
                              f"of the trainer's datagrams dropped)")
                self._done()
                break
            world = self._ours(raw)
            if t0 is None:
                if self.trainer.play_mode != "play_on":
                    self._done()
                    continue
                t0 = world.time
            cycles = world.time - t0
            tick0 = time.perf_counter_ns()
            end = self._ending(world, cycles)
            if end is not None:
                ending = end
                self._done()
                break
            s = read(self.adapter.read(world), self.levers)
            if before is not None and s.robot_home != before[0] and s.robot_home in before[1]:
                collisions += 1
            before = (s.robot_home, frozenset(h for h in s.rival_homes if h != s.view.ball))
            why = plan.finished(s, self.s.max_plan_cycles) if plan is not None else "start"
            if why is not None:
                first = self.run.first_decision_ms is None
                t_dec = time.perf_counter_ns()
                choice = self.decider.choose(s.view)
                if first:
                    self.run.first_decision_ms = (time.perf_counter_ns() - t_dec) / 1e6
                plan = Plan(choice, s.time, s.view.robot, s.view.ball, s.view.occupied)
                decisions += 1
                if choice.kb == "hit":
                    hits += 1
                elif choice.kb in ("miss", "loop"):
                    misses += 1
                    loops += choice.kb == "loop"
                if choice.safe:
                    fallbacks += 1
                    plan = None  # the safe move is re-aimed every cycle until learned
            choice = plan.choice if plan is not None else choice
            if self.navigates:
                steered = navigate(choice, s, self.pitch, self.levers, physics=self.shot)
                if steered.kind == "shoot" and choice.kind != "shoot":
                    plan = Plan(steered, s.time, s.view.robot, s.view.ball, s.view.occupied)
                    decisions += 1
                choice = steered
            command, action = self.act.command(choice, s)
            if plan is not None and self.act.shoots(choice, command):
                plan.kicked = True
            self.player.command(command)
            self.run.cycle_us.append((time.perf_counter_ns() - tick0) / 1000)
            if log is not None:
                log.append(self._record(s, choice, command, action, why))
            self._done()
        result = EpisodeResult(episode=episode, ending=ending, cycles=cycles, start=start,
                               decisions=decisions, hits=hits, misses=misses,
                               fallbacks=fallbacks, tackles=int(ending == "tackle"),
                               wall_seconds=time.monotonic() - wall0, loops=loops,
                               collisions=collisions, guarded=self.act.guards - guards)
        return result, log

    def _mouth(self) -> float:
        """The server's goal mouth, metres: its ``goal_width`` parameter, else the pitch's.

        The pitch's may be narrower (on 10 x 7 the goal homes span 13.6 m of the
        14.02 m mouth, :func:`etkb.match.play.match_pitch`); a ball the server lets
        into its goal is a goal whatever the homes say."""
        width = self.player.state.server_param.get("goal_width")
        if isinstance(width, int | float) and not isinstance(width, bool) and width > 0:
            return float(width)
        return self.pitch.goal_width

    def _ending(self, world: SeeGlobal, cycles: int) -> str | None:
        calls = [h.mode for h in self.trainer.hears if h.mode is not None]
        called = referee_ending(calls, self.side)
        if called is not None:
            return called
        b = world.ball
        if b is None:
            return None
        ball = _ball_size(self.player.state.server_param)
        if b.x > self.pitch.length + ball:
            return "goal" if abs(b.y) < self._mouth() / 2 else "out"
        if abs(b.y) > self.pitch.width / 2 + ball:
            return "out"
        if b.x < -ball:
            return "back"
        for p in self._rivals(world):
            if math.hypot(p.x - b.x, p.y - b.y) <= self.kickable:
                return "tackle"
        if cycles >= self.s.cycles:
            return "timeout"
        return None

    def _record(self, s: Situation, choice: Choice, command: str, action: str,
                why: str | None) -> dict[str, Any]:
        return {
            "t": s.time, "me": [round(s.me.x, 3), round(s.me.y, 3), round(s.me.body, 1)],
            "ball": [round(v, 3) for v in s.ball],
            "rivals": [[round(r.x, 3), round(r.y, 3)] for r in s.rivals],
            "homes": {"robot": s.robot_home, "read": s.view.robot, "ball": s.view.ball,
                      "rivals": list(s.rival_homes), "occupied": list(s.view.occupied)},
            "has_ball": s.view.has_ball,
            "choice": {"kind": choice.kind, "robot_to": choice.robot_to,
                       "ball_to": choice.ball_to, "rule": choice.rule, "kb": choice.kb,
                       "explanation": choice.explanation},
            "decided": why is not None, "why": why, "command": command, "action": action,
        }


REPORTED = ("synch_mode", "use_offside", "half_time", "nr_normal_halfs", "player_rand",
            "ball_rand", "kick_rand", "wind_none", "goal_width", "ball_size", "ball_decay",
            "ball_speed_max", "kickable_margin", "catchable_area_l", "catchable_area_w",
            "player_speed_max", "coach_w_referee", "free_kick_faults", "back_passes",
            "foul_detect_probability")
"""The server's parameters a run reports as the server gave them"""

GOALIE_PLACE = (51.0, 0.0)
"""An outside team's goalie, placed: a metre and a half off the centre of its goal line"""

FAIR_PLACES: tuple[tuple[int, float, float], ...] = (
    (1, 51.0, 0.0), (2, 42.0, -14.0), (3, 42.0, 14.0), (4, 44.0, -5.0), (5, 44.0, 5.0),
    (6, 32.0, -22.0), (7, 32.0, 22.0), (8, 34.0, -8.0), (9, 34.0, 8.0), (10, 24.0, -12.0),
    (11, 24.0, 12.0))
"""Defensive places of a whole outside team (the goalie at its goal, a back four, a
midfield four, two forwards), in the frame where it defends ``x = 52.5``"""


def _number(params: dict[str, int | float | str], name: str, default: float) -> float:
    v = params.get(name, default)
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
        return default
    return float(v)


def _ball_size(params: dict[str, int | float | str]) -> float:
    """The ball's radius the server reports (0.085 m, its default, when it did not say)."""
    return _number(params, "ball_size", 0.085)


def _kickable(params: dict[str, int | float | str],
              player_type: dict[str, int | float | str]) -> float:
    """The kickable distance: ``player_size + ball_size + kickable_margin`` of the player's
    type as the server reports them (its default type, 1.085 m, when it did not say)."""
    size = _number(player_type, "player_size", _number(params, "player_size", 0.3))
    margin = _number(player_type, "kickable_margin", _number(params, "kickable_margin", 0.7))
    return size + _ball_size(params) + margin


def _player_rand(params: dict[str, int | float | str]) -> float:
    """The server's movement noise (``player_rand``; rcssserver's default 0.1 when the
    server did not say), in the guard's range."""
    try:
        rand = float(params.get("player_rand", 0.1))
    except ValueError:
        rand = 0.1
    return min(max(rand, 0.0), 0.5) if math.isfinite(rand) else 0.1


def scenario_dict(s: Scenario) -> dict[str, Any]:
    """The scenario as JSON."""
    return asdict(s)

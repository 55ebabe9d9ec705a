"""A small match on the half field, in ticks (paper: Section 4, fourth stage, Figure 5).

Each tick:

1. every agent and the ball are mapped to place homes (the grid mapper by default,
   the paper's "mapping the coordinates of environmental factors");
2. each robot of ours builds its :class:`~etkb.match.deciders.View` (its home, the
   ball's home, every other agent's home as occupied) and its decider chooses;
3. our robots act (run toward the chosen home's centre, dribble, shoot), the
   rivals follow their behaviours (:mod:`etkb.match.rivals`), the ball rolls or is
   carried (:mod:`etkb.match.physics`);
4. the ball is won, lost, saved, scored or sent out, and an attack that ended is
   restarted on the next tick from a fresh seeded layout.

A match is a sequence of **attacks**. Each starts from a kick-off layout (our
striker on the ball in our part of the half, teammates near it, the keeper on its
line, the defenders in front of the goal) and ends with a goal, a shot wide, the ball out,
back over the halfway line, a tackle or save by a rival, or a timeout.

Reading the continuous world as the discrete model: when a robot stands in the
ball's own home (the discrete model never has that), the carrier is read as
standing in the ball's previous home (a dribble of the discrete model leaves the
robot in the ball's old home) and any other robot in the neighbour of the ball's
home nearest to it. Either way it is next to the ball, as a robot about to
dribble is.

Randomness comes from three streams spawned from the seed, so that every decider
meets the same kick-off layouts (common random numbers): layouts, play (tackles,
saves, shot errors) and the deciders' own (the random baseline).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Literal

import numpy as np

from ..control import (
    BallTrack,
    StickyReading,
    carried_in,
    carry_position,
    cell_of,
    read_robot_home,
    shot_aim,
    steer,
)
from ..control import target_point as _target
from ..mapping.geometry import RCSS, HalfField
from ..mapping.grid import GridMapper, Mapper, mapped_homes
from ..policy import Choice, Decider, View
from ..validate import whole
from .navigation import Navigation
from .physics import Ball, BallOutcome, Physics, crossing, roll, segment_distance, step_toward
from .rivals import BEHAVIOURS, Role

__all__ = ["MatchConfig", "Agent", "Match", "MatchResult", "Ending", "ENDINGS"]

Ending = Literal["goal", "wide", "out", "back", "tackle", "save", "timeout"]
ENDINGS: tuple[Ending, ...] = ("goal", "wide", "out", "back", "tackle", "save", "timeout")
"""How an attack can end, in the order the results list them."""


MAX_TICKS = 36_000
"""The longest match: an hour of play at 100 ms a tick. A recorded match keeps every
tick in memory for its replay page (about 4 KB a tick with four rivals), so the
bound keeps a match under a few hundred MB."""


@dataclass(frozen=True)
class MatchConfig:
    """The shape of a match."""

    ticks: int = 600
    """length of the match in ticks (one tick is a 100 ms simulator cycle)"""
    attack_ticks: int = 200
    """an attack that has not ended after this many ticks ends as a timeout"""
    teammates: int = 0
    """robots of ours besides the striker; they decide with the same decider kind"""
    rivals: tuple[Role, ...] = ("keeper", "chaser", "zone", "zone")
    """the rivals' roles (:mod:`etkb.match.rivals`); the default is the ``mixed`` line-up"""
    keeper_occupies: bool = False
    """whether the goalkeeper counts as an obstacle in its place home. It stands on the
    goal line, which the goal homes share; counted, it would close its half of the
    goal mouth to every move of the discrete model for the whole match, so by
    default it does not, and the shot has to beat it instead"""
    physics: Physics = field(default_factory=Physics)
    """speeds, radii and probabilities of play"""
    pitch: HalfField = field(default=RCSS)
    """the half field and its place-home grid"""
    navigation: Navigation = field(default_factory=Navigation)
    """the levers of the navigation mode (:mod:`etkb.match.navigation`); none, the
    paper-faithful reading, by default"""

    def __post_init__(self) -> None:
        for name in ("ticks", "attack_ticks"):
            whole(getattr(self, name), name, low=1)
        if self.ticks > MAX_TICKS:
            raise ValueError(f"ticks must be at most {MAX_TICKS:,} (an hour of play), "
                             f"actual value: {self.ticks!r}")
        whole(self.teammates, "teammates", low=0, high=4)
        if not isinstance(self.navigation, Navigation):
            raise ValueError(f"navigation must be a Navigation, actual value: "
                             f"{self.navigation!r}")
        object.__setattr__(self, "rivals", tuple(self.rivals))
        for role in self.rivals:
            if role not in BEHAVIOURS:
                raise ValueError(f"rivals must be roles {sorted(BEHAVIOURS)}, "
                                 f"actual value: {role!r}")
        if len(self.rivals) > 6:
            raise ValueError(f"rivals must name at most 6 rivals, actual value: {self.rivals!r}")

    @property
    def situations(self) -> frozenset[str]:
        """The kinds of situation rules the knowledge base starts with
        (:data:`etkb.match.play.SITUATION_KINDS`): the contested rules and those of the
        robot on the ball's home with the ``contested-rules`` lever, those of the robot
        on the ball's home with the ``on-ball`` lever; none without either."""
        levers = self.navigation.levers
        if "contested-rules" in levers:
            return frozenset({"contested", "on-ball"})
        return frozenset({"on-ball"}) if "on-ball" in levers else frozenset()

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready description (for the log's header)."""
        p = self.pitch
        return {
            "ticks": self.ticks, "attack_ticks": self.attack_ticks, "teammates": self.teammates,
            "rivals": list(self.rivals), "keeper_occupies": self.keeper_occupies,
            "physics": asdict(self.physics),
            "pitch": p.log_dict(),
        } | ({"navigation": self.navigation.as_dict()} if self.navigation.on else {})


@dataclass(slots=True)
class Agent:
    """A player on the field: ours (deciding) or a rival (following a behaviour)."""

    name: str
    team: Literal["us", "them"]
    role: str
    x: float = 0.0
    y: float = 0.0
    station: tuple[float, float] = (0.0, 0.0)
    """where the agent stood at the attack's kick-off"""


@dataclass(frozen=True)
class MatchResult:
    """What a match did: its attacks, how they ended, and what the deciders knew."""

    seed: int
    decider: str
    ticks: int
    attacks: int
    goals: int
    endings: dict[str, int]
    """attacks by how they ended (``ENDINGS``); an attack cut by the match's end is not counted"""
    ticks_to_goal: tuple[int, ...]
    """for each goal, the ticks from its kick-off"""
    collisions: int
    """times a robot of ours entered a home another agent occupied"""
    decisions: int
    hits: int
    """decisions answered from the knowledge base"""
    misses: int
    """decisions that missed the knowledge base (and were learned, for a learning decider)"""
    holds: int
    """decisions with no legal move"""
    loops: int = 0
    """the misses that were loops: the KB's traces had brought the robot back to a
    situation of the same attack, under the same occupancy"""
    offball_loops: int = 0
    """loops closed off the ball: a robot without it back, by its own walks, in a
    situation of the same attack under the same occupancy (no miss; see
    :class:`~etkb.match.deciders.EngineDecider`)"""
    offball_waits: int = 0
    """decisions that waited to break such a loop (the ``offball`` lever)"""
    passes: int = 0
    """passes kicked to a teammate (a rule's pass step)"""

    @property
    def goal_rate(self) -> float:
        """Goals per finished attack."""
        return self.goals / self.attacks if self.attacks else 0.0

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["ticks_to_goal"] = list(self.ticks_to_goal)
        d["goal_rate"] = round(self.goal_rate, 6)
        return d


Record = dict[str, Any]


class Match:
    """One seeded match: our robots with their deciders against the rivals.

    ``deciders`` holds one decider per robot of ours (the striker first, then
    ``config.teammates`` teammates). ``record`` keeps a JSON-ready record of every
    tick (:attr:`log`), memberships included; without it the match maps with the
    grid's homes only, which is what long comparisons want.
    """

    def __init__(self, deciders: Sequence[Decider], *, seed: int,
                 config: MatchConfig | None = None, mapper: Mapper | None = None,
                 record: bool = True, on_tick: Callable[[], None] | None = None,
                 timing: bool = False) -> None:
        whole(seed, "seed", low=0)
        self.config = config = config or MatchConfig()
        if len(deciders) != 1 + config.teammates:
            raise ValueError(f"deciders must hold one decider per robot of ours "
                             f"({1 + config.teammates}), actual count: {len(deciders)}")
        self.seed = seed
        self.deciders = list(deciders)
        self.pitch = pitch = config.pitch
        self.mapper: Mapper = mapper if mapper is not None else GridMapper(pitch)
        # A tick's few positions go to the grid's homes in plain Python (mapped_homes'
        # own path for the grid, without its checks of the mapper every tick).
        self._home_list = (self.mapper.home_list if type(self.mapper) is GridMapper
                           else None)
        self.record = record
        self.on_tick = on_tick
        """called at the start of every tick, before anything is read (a knowledge base
        that learns off the tick stores the rules due then: ``LearningDecider.advance``)"""
        self.timing = timing
        self.tick_seconds: list[float] = []
        """with ``timing``: each tick's wall time (``on_tick`` included), seconds"""
        self.tick_cpu: list[float] = []
        """with ``timing``: each tick's CPU time of the thread playing it, seconds"""
        self.field = pitch.grid
        layout_ss, play_ss = np.random.SeedSequence(seed).spawn(2)
        self.layout_rng = np.random.default_rng(layout_ss)
        self.play_rng = np.random.default_rng(play_ss)

        self.ours = [Agent("striker", "us", "striker")]
        self.ours += [Agent(f"mate {i + 1}", "us", "mate") for i in range(config.teammates)]
        self.rivals = [Agent(f"{role} {i + 1}", "them", role)
                       for i, role in enumerate(config.rivals)]
        self.agents = self.ours + self.rivals
        sp = config.physics
        # Per rival, what its run and its challenge read every tick: its behaviour and
        # speed; its reach, its chance and whether it saves (the keeper) or tackles.
        self._runs = [(a, BEHAVIOURS[a.role],
                       sp.keeper_speed if a.role == "keeper" else sp.defender_speed)
                      for a in self.rivals]
        self._challenges = [(a, sp.catch_radius, sp.catch_probability, True)
                            if a.role == "keeper"
                            else (a, sp.tackle_radius, sp.tackle_probability, False)
                            for a in self.rivals]
        self._avoids = [bool(d.avoids_occupied) for d in self.deciders]
        # Indices of the agents that occupy their homes (all but, by default, the keeper).
        self._obstacles = [j for j, a in enumerate(self.agents)
                           if config.keeper_occupies or a.role != "keeper"]
        self.ball = Ball(0.0, 0.0)
        self.centres = [pitch.centre(h) for h in self.field.homes]
        self._track = BallTrack()
        nav = config.navigation
        # The navigation mode's levers (etkb.match.navigation): a sticky reading of a
        # robot on the ball's home, and the positions behind the view for the deciders.
        self._sticky = ([StickyReading() for _ in self.ours] if "reading" in nav.levers
                        else None)
        self._positions = nav.decides
        self._on_ball = "on-ball" in nav.levers

        self.tick = 0
        self.attack = 0
        self.attack_start = 0
        self.goals = 0
        self._restart = True
        self._prev_homes: list[int] | None = None
        # Per robot of ours: the homes holding an obstacle this tick (the ball's aside);
        # what it steers around now and what counts as a collision on the next tick.
        self._obstacle_homes: list[frozenset[int]] = []
        self.endings: dict[str, int] = dict.fromkeys(ENDINGS, 0)
        self.ticks_to_goal: list[int] = []
        self.collisions = 0
        self.decisions = self.hits = self.misses = self.holds = self.loops = 0
        self.passes = 0
        self.log: list[Record] = []

    # -- one tick ----------------------------------------------------------------

    def step(self) -> Record | None:
        """Play one tick; return its record (``None`` when not recording)."""
        if not self.timing:
            return self._step()
        wall, cpu = time.perf_counter(), time.thread_time()
        record = self._step()
        self.tick_cpu.append(time.thread_time() - cpu)
        self.tick_seconds.append(time.perf_counter() - wall)
        return record

    def _step(self) -> Record | None:
        if self.on_tick is not None:
            self.on_tick()
        events: list[str] = []
        if self._restart:
            self._kickoff()
            events.append("kickoff")
        points = [(a.x, a.y) for a in self.agents]
        points.append((self.ball.x, self.ball.y))
        owner = self.ball.owner
        if self.record:
            homes_a, memberships = self.mapper.map(np.array(points))
            homes = homes_a.tolist()
        else:
            plain = self._home_list(points) if self._home_list is not None else None
            homes = plain if plain is not None else mapped_homes(self.mapper, points)
        ball_home = homes[-1]
        self._track.update(ball_home)
        self._count_collisions(homes)

        views: list[View] = []
        choices: list[Choice] = []
        for i, decider in enumerate(self.deciders):
            view = self._view(i, homes, ball_home)
            choice = decider.choose(view)
            views.append(view)
            choices.append(choice)
            self.decisions += 1
            if choice.kb == "hit":
                self.hits += 1
            elif choice.kb == "miss":
                self.misses += 1
            elif choice.kb == "loop":
                self.misses += 1
                self.loops += 1
            if choice.kind == "hold":
                self.holds += 1

        bx0, by0 = self.ball.x, self.ball.y
        actions = [self._act(i, choice, views[i], events) for i, choice in enumerate(choices)]
        ours_xy = [(a.x, a.y) for a in self.ours]
        ball_xy = (self.ball.x, self.ball.y)
        carrier = self.ball.owner
        pitch = self.pitch
        for agent, behaviour, speed in self._runs:
            tx, ty = behaviour(ball_xy, ours_xy, carrier, pitch, agent.station)
            # Targets lie on the field and the field is convex: no clipping needed.
            agent.x, agent.y = step_toward(agent.x, agent.y, tx, ty, speed)

        ending = self._ball(bx0, by0, events)
        record = None
        if self.record:
            record = self._record(points, owner, homes, memberships, views, choices, actions,
                                  events)
            self.log.append(record)
        self.tick += 1
        if ending is None and self.tick - self.attack_start >= self.config.attack_ticks:
            ending = "timeout"
        if ending is not None:
            self._end(ending)
            if record is not None:
                record["events"].append(ending)
        return record

    def _view(self, i: int, homes: list[int], ball_home: int) -> View:
        me = self.ours[i]
        robot = homes[i]
        on_ball: tuple[int, ...] | None = None
        if robot == ball_home:
            if self._on_ball and self.ball.owner == i and not carried_in(
                    self.field, ball_home, carrier=True, ball_from=self._track.came_from):
                # The reading on the ball (the on-ball lever), for the carrier that did
                # not bring the ball from a neighbour (it has just taken it): every other
                # agent's home but the ball's is occupied, the one beside the ball read
                # below too. A robot off the ball runs at it whatever its reading.
                on_ball = tuple(sorted({homes[j] for j in self._obstacles
                                        if j != i and homes[j] != ball_home}))
            robot = self._beside(i, ball_home)
        elif self._sticky is not None:
            self._sticky[i].reset()  # off the ball's home: the next reading is a fresh one
        occupied = tuple(sorted({homes[j] for j in self._obstacles
                                 if j != i and homes[j] != robot and homes[j] != ball_home}))
        mates = () if len(self.ours) == 1 else tuple(sorted(
            {homes[j] for j in range(len(self.ours))
             if j != i and homes[j] != robot and homes[j] != ball_home}))
        if not self._positions:
            return View(robot, ball_home, occupied, (me.x, me.y), (self.ball.x, self.ball.y),
                        self.ball.owner == i, teammates=mates)
        agents = self.agents
        return View(robot, ball_home, occupied, (me.x, me.y), (self.ball.x, self.ball.y),
                    self.ball.owner == i,
                    tuple((agents[j].x, agents[j].y) for j in self._obstacles if j != i),
                    tuple((a.x, a.y) for a in self.rivals if a.role != "keeper"),
                    self._keeper_xy(), on_ball=on_ball, teammates=mates)

    def _keeper_xy(self) -> tuple[float, float] | None:
        for a in self.rivals:
            if a.role == "keeper":
                return (a.x, a.y)
        return None

    def _beside(self, i: int, ball_home: int) -> int:
        """The home a robot standing in the ball's home is read as standing in
        (:func:`etkb.control.read_robot_home`)."""
        me = self.ours[i]
        if self._sticky is not None:
            return self._sticky[i].read(self.field, self.centres, ball_home, x=me.x, y=me.y,
                                        carrier=self.ball.owner == i,
                                        ball_from=self._track.came_from)
        return read_robot_home(self.field, self.centres, ball_home, x=me.x, y=me.y,
                               carrier=self.ball.owner == i, ball_from=self._track.came_from)

    def _act(self, i: int, choice: Choice, view: View, events: list[str]) -> str:
        """Carry out one robot's choice; return what it did, in a few words (for the
        log: not written out when the match is not recorded)."""
        me, ball, sp = self.ours[i], self.ball, self.config.physics
        has_ball = ball.owner == i
        kind = choice.kind
        # Steer around the homes that really hold an obstacle (not the view's, which
        # leaves out the home the robot is read as standing in).
        blocked = self._obstacle_homes[i] if self._avoids[i] else frozenset()
        if kind == "hold":
            return "stays: no legal move"
        if kind == "move" and choice.robot_to is not None:
            cx, cy = _target(self.centres, choice.robot_to)
            self._run(me, cx, cy, sp.robot_speed, blocked)
            if has_ball:
                self._carry(me, cx, cy)
            return f"runs toward the centre of home {choice.robot_to}" if self.record else ""
        if kind == "chase" or not has_ball:
            if ball.owner is not None and ball.owner != i:
                return "waits: a teammate has the ball"
            self._run(me, ball.x, ball.y, sp.robot_speed, blocked)
            return "runs at the ball"
        if kind == "shoot":
            self._shoot(me, events)
            return "shoots"
        if kind == "pass":
            mate = self._mate_on(i, choice.ball_to)
            if mate is not None:
                self._pass(mate, events)
                return f"passes to {mate.name} on home {choice.ball_to}" if self.record else ""
            choice = replace(choice, kind="dribble")  # nobody there now: carry it on
        # dribble with the ball
        tx, ty = _target(self.centres, choice.ball_to, choice.point)
        self._run(me, tx, ty, sp.dribble_speed, blocked)
        self._carry(me, tx, ty)
        if not self.record:
            return ""
        where = (f"home {choice.ball_to}, around a rival"
                 if choice.point is not None and choice.ball_to is not None
                 else "the goal centre" if choice.point is not None
                 else f"the centre of home {choice.ball_to}")
        return f"carries the ball toward {where}"

    def _run(self, me: Agent, tx: float, ty: float, speed: float, blocked: frozenset[int]
             ) -> None:
        """Step toward a target; with ``blocked`` homes, turn aside rather than enter one."""
        x, y = step_toward(me.x, me.y, tx, ty, speed)  # on the field: targets are
        if blocked:
            here = cell_of(self.pitch, me.x, me.y)
            there = cell_of(self.pitch, x, y)
            if there != here and there in blocked:
                x, y = steer(self.pitch, me.x, me.y, tx, ty, speed, here, blocked)
        me.x, me.y = x, y

    def _carry(self, me: Agent, tx: float, ty: float) -> None:
        # The ball sits just in front of its carrier, on the way to the target.
        at = carry_position(me.x, me.y, tx, ty, self.config.physics.carry_offset)
        if at is not None:
            self.ball.x, self.ball.y = at
        self.ball.vx = self.ball.vy = 0.0

    def _mate_on(self, i: int, home: int | None) -> Agent | None:
        """The teammate of robot ``i`` standing on ``home`` (the nearest its centre)."""
        if home is None:
            return None
        cx, cy = self.centres[home - 1]
        on = [a for j, a in enumerate(self.ours)
              if j != i and cell_of(self.pitch, a.x, a.y) == home]
        return min(on, key=lambda a: math.hypot(a.x - cx, a.y - cy), default=None)

    def _pass(self, mate: Agent, events: list[str]) -> None:
        """Kick the ball at ``mate``: fast enough to reach it, slow enough there
        (``pass_arrival`` m/tick, under the speed a robot can trap) to be taken."""
        sp, ball = self.config.physics, self.ball
        dx, dy = mate.x - ball.x, mate.y - ball.y
        d = math.hypot(dx, dy)
        if d <= 0:
            return
        # A free ball loses (1 - ball_decay) of its speed each tick, so it covers
        # distance d when it starts (1 - ball_decay) * d faster than it arrives.
        speed = min(sp.shot_speed, (1 - sp.ball_decay) * d + sp.pass_arrival)
        ball.vx, ball.vy = speed * dx / d, speed * dy / d
        ball.owner = None
        self.passes += 1
        events.append(f"pass to {mate.name}")

    def _shoot(self, me: Agent, events: list[str]) -> None:
        sp, ball = self.config.physics, self.ball
        # Aim inside the far post from the keeper: the open side of the goal.
        keepers = [a for a in self.rivals if a.role == "keeper"]
        gx, gy = shot_aim(self.pitch, keepers[0].y if keepers else None)
        error = float(self.play_rng.normal(0.0, sp.shot_error))
        angle = math.atan2(gy - ball.y, gx - ball.x) + error
        ball.vx, ball.vy = sp.shot_speed * math.cos(angle), sp.shot_speed * math.sin(angle)
        ball.owner = None
        events.append("shot")

    def _ball(self, bx0: float, by0: float, events: list[str]) -> Ending | None:
        """Roll or carry the ball, then let robots and rivals win it."""
        ball, sp = self.ball, self.config.physics
        outcome: BallOutcome
        if ball.owner is None and (ball.vx or ball.vy):
            outcome = roll(ball, self.pitch, sp)
        else:
            outcome = crossing(bx0, by0, ball.x, ball.y, self.pitch)
        if outcome != "rolling":
            return outcome
        # Rivals challenge first: a ball within reach of a rival's run this tick.
        moved = abs(ball.x - bx0) + abs(ball.y - by0)
        for agent, reach, p, keeper in self._challenges:
            # Cheap rejection first: too far from the ball's end point to touch its path.
            if abs(agent.x - ball.x) + abs(agent.y - ball.y) > 2 * reach + moved:
                continue
            if segment_distance(agent.x, agent.y, bx0, by0, ball.x, ball.y) <= reach:
                if float(self.play_rng.random()) < p:
                    events.append(f"{'save' if keeper else 'tackle'} by {agent.name}")
                    return "save" if keeper else "tackle"
        if ball.owner is None and ball.speed <= sp.control_max_ball_speed:
            near = [(math.hypot(a.x - ball.x, a.y - ball.y), i) for i, a in enumerate(self.ours)]
            d, i = min(near)
            if d <= sp.control_radius:
                ball.owner = i
                ball.vx = ball.vy = 0.0
                events.append(f"{self.ours[i].name} has the ball")
        return None

    def _count_collisions(self, homes: list[int]) -> None:
        # A collision: a robot of ours enters a home that, on the tick before, held
        # another agent counted as an obstacle and not the ball (going into the ball's
        # home is going for the ball, which the discrete model allows; the engine's
        # ``occupied`` excludes it too).
        prev = self._prev_homes
        if prev is not None:
            for i in range(len(self.ours)):
                if homes[i] != prev[i] and homes[i] in self._obstacle_homes[i]:
                    self.collisions += 1
        self._prev_homes = homes
        ball_home = homes[-1]
        around = [(j, homes[j]) for j in self._obstacles if homes[j] != ball_home]
        self._obstacle_homes = [frozenset([h for j, h in around if j != i])
                                for i in range(len(self.ours))]

    # -- attacks -----------------------------------------------------------------

    def _kickoff(self) -> None:
        """Place everyone for a new attack from the layout stream (same draws every attack).

        The striker starts with the ball between 5% and 30% of the way from the
        halfway line, anywhere across the middle 80% of the width; teammates start
        in the same band, the keeper on its line, the defenders between 50% and 80%.
        """
        rng, length, half = self.layout_rng, self.pitch.length, self.pitch.width / 2
        u = rng.random((len(self.agents), 2)).tolist()
        for agent, (a, b) in zip(self.agents, u, strict=True):
            if agent.team == "us":
                agent.x, agent.y = (0.05 + 0.25 * a) * length, (b * 2 - 1) * 0.8 * half
            elif agent.role == "keeper":
                agent.x, agent.y = length - 1.0, 0.0
            else:
                agent.x, agent.y = (0.5 + 0.3 * a) * length, (b * 2 - 1) * 0.6 * half
        for agent in self.agents:
            agent.station = (agent.x, agent.y)
        striker = self.ours[0]
        off = self.config.physics.carry_offset
        self.ball = Ball(striker.x + off, striker.y, owner=0)
        self._restart = False
        self._prev_homes = None
        self._track.reset()
        if self._sticky is not None:
            for reading in self._sticky:
                reading.reset()
        self.attack_start = self.tick
        for decider in self.deciders:
            decider.reset()  # a loop is a return within one attack

    def _end(self, ending: Ending) -> None:
        self.endings[ending] += 1
        self.attack += 1
        if ending == "goal":
            self.goals += 1
            self.ticks_to_goal.append(self.tick - self.attack_start)
        self._restart = True

    # -- the whole match ---------------------------------------------------------

    def play(self, progress: Callable[[int], None] | None = None) -> MatchResult:
        """Play the configured number of ticks; ``progress(n)`` is told of every 100."""
        for _ in range(self.config.ticks):
            self.step()
            if progress is not None and self.tick % 100 == 0:
                progress(100)
        if progress is not None and self.tick % 100:
            progress(self.tick % 100)
        return self.result()

    def result(self) -> MatchResult:
        """The match so far, as a :class:`MatchResult`."""
        return MatchResult(
            seed=self.seed, decider=self.deciders[0].name, ticks=self.tick, attacks=self.attack,
            goals=self.goals, endings=dict(self.endings), ticks_to_goal=tuple(self.ticks_to_goal),
            collisions=self.collisions, decisions=self.decisions, hits=self.hits,
            misses=self.misses, holds=self.holds, loops=self.loops,
            offball_loops=sum(d.offball_loops for d in self.deciders),
            offball_waits=sum(d.offball_waits for d in self.deciders), passes=self.passes,
        )

    # -- the log -----------------------------------------------------------------

    def header(self) -> Record:
        """The log's header: what was played, on which field, by whom."""
        return {
            "format": "etkb-match-log", "version": 1, "seed": self.seed,
            "config": self.config.as_dict(),
            "centres": [[round(x, 4), round(y, 4)] for x, y in self.centres],
            "roster": [{"name": a.name, "team": a.team, "role": a.role} for a in self.agents],
            "deciders": [d.name for d in self.deciders],
            "mapper": _mapper_name(self.mapper),
        }

    def _record(self, points: list[tuple[float, float]], owner: int | None, homes: list[int],
                memberships: Any, views: list[View], choices: list[Choice],
                actions: list[str], events: list[str]) -> Record:
        """The tick as the log keeps it: positions at its start, homes, decisions, events.

        Positions are the mapped ones (the start of the tick, agents then the ball),
        so that they agree with the homes and memberships beside them.
        """
        return {
            "t": self.tick, "attack": self.attack, "score": self.goals,
            "positions": [[round(x, 3), round(y, 3)] for x, y in points], "homes": homes,
            "memberships": np.round(memberships, 3).tolist(),
            "owner": owner,
            "decisions": [{
                "robot": i,
                "view": {"robot": v.robot, "ball": v.ball, "occupied": list(v.occupied)},
                "kind": c.kind, "robot_to": c.robot_to, "ball_to": c.ball_to,
                "rule": c.rule, "explanation": c.explanation, "kb": c.kb, "action": a,
            } for i, (v, c, a) in enumerate(zip(views, choices, actions, strict=True))],
            "events": events,
        }


def _mapper_name(mapper: Mapper) -> str:
    """``grid``, or the clustering method's class name behind a cluster mapper."""
    if isinstance(mapper, GridMapper):
        return "grid"
    inner = getattr(mapper, "clusterer", None)
    return type(inner if inner is not None else mapper).__name__

"""The own match's navigation mode: its parameters, its shot model, and the levers carried out.

The paper's fourth stage reads the continuous world as its 16 place homes and
carries out the knowledge base's decisions one home at a time (the ``paper``
mode, which ``etkb reproduce`` and every table of ``docs/match.md`` play). The
``navigation`` mode keeps the knowledge base and its rules, and changes how the
continuous world is read and how decisions are carried out, one *lever* at a time.
The levers and the modes are declared once, in :mod:`etkb.policy.levers` (and listed
in ``docs/levers.md``); here are the own match's parameters of them
(:class:`Navigation`, with named presets in :data:`PRESETS`), the chance that a shot
scores on the match's physics (:class:`ShotModel`) and :class:`NavigationDecider`,
which carries out every lever of the match but ``reading`` (the match's reading),
``offball`` (:class:`etkb.policy.EngineDecider`) and ``background``
(:class:`etkb.decide.learning.LearningDecider`), and calls the hooks of the levers
of one's own.

The straight baseline is played as it is in every mode; the heuristic decider
(:class:`etkb.policy.HeuristicDecider`) is the straight runner with the same levers.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any

import numpy as np

from ..control import (
    cell_of,
    contested,
    evasive_point,
    geometric_blocked,
    line_clear,
    onto,
    shot_aim,
)
from ..mapping.geometry import HalfField
from ..policy import COMMITMENTS, Choice, Commitment, Decider, View
from ..policy.levers import MODES as POLICY_MODES
from ..policy.levers import check_levers, lever_names, levers_for, mode_levers, mode_of, own_hooks
from ..policy.way import ball_way, gate, hits_box
from ..validate import number, probability, whole
from .physics import Physics

__all__ = ["LEVERS", "MODES", "PRESETS", "Navigation", "ShotModel", "NavigationDecider",
           "navigation_mode"]

LEVERS: tuple[str, ...] = lever_names("match")
"""Every lever the own match plays (:data:`etkb.policy.levers.LEVERS`), in their order."""

MODES: dict[str, frozenset[str]] = {name: mode_levers(name, "match") for name in POLICY_MODES}
"""The named modes (:data:`etkb.policy.levers.MODES`) as the own match plays them."""

STUCK_TICKS = 10
STUCK_METRES = 2.0
"""``unstick``: a ball carried this many ticks that went less than this far is stuck"""

SMOOTH_MARGIN = 0.3
"""metres the ``smooth`` lever's straight ways keep off an occupied home"""

CHASE_STEP = 0.3
CHASE_COS = 0.9
"""``foresight``: an obstacle whose last step was longer than ``CHASE_STEP`` metres and
within about 25 degrees of the line to the ball (cosine above ``CHASE_COS``) runs at it"""

_WORLD_SIDE = frozenset({"reading", "offball", "background", "metric-rules"})
"""levers the match itself carries out (its reading, the engine decider, the learning,
the rules the knowledge base starts from);
every other lever is carried out by :class:`NavigationDecider`"""


@dataclass(frozen=True)
class Navigation:
    """Which levers are on, and their parameters (see the module doc)."""

    levers: frozenset[str] = frozenset()
    shot_chance: float = 0.7
    """the carrier shoots from range when a goal is at least this likely"""
    contest_chance: float = 0.3
    """... and from this chance on when the ball is contested"""
    clearance: float = 1.5
    """no obstacle within this distance of the shot's path, metres (the tackle radius
    of the match is 1.2 m)"""
    contest_radius: float = 3.0
    """a rival this close to the ball contests it, metres"""
    centre_radius: float = 4.0
    """an obstacle this close to a home's centre blocks it, metres"""
    path_radius: float = 2.0
    """an obstacle this close to the line to a home's centre blocks it, metres"""
    commit_ticks: int = COMMITMENTS["match"].max_age
    """a kept decision older than this is taken again"""
    evade_radius: float = 8.0
    """a carrier evades the rivals this close to the ball, metres"""
    evade_safe: float = 2.0
    """... keeping them this far from the ball, metres (the tackle radius is 1.2 m)"""
    evade_horizon: int = 10
    """... over this many ticks ahead"""
    learn_ticks: int = 2
    """``background``: a rule learned on a miss is stored this many ticks after it"""
    foresight_ticks: int = 20
    """``foresight``: an obstacle's last step is continued for at most this many ticks"""

    def __post_init__(self) -> None:
        object.__setattr__(self, "levers", frozenset(self.levers))
        check_levers(self.levers, "match")
        for name in ("shot_chance", "contest_chance"):
            probability(getattr(self, name), name)
        for name in ("clearance", "contest_radius", "centre_radius", "path_radius",
                     "evade_radius", "evade_safe"):
            number(getattr(self, name), name, low=0)
        for name in ("commit_ticks", "evade_horizon", "learn_ticks", "foresight_ticks"):
            whole(getattr(self, name), name, low=1)

    @property
    def mode(self) -> str:
        """The named mode these levers are, or ``custom``."""
        return mode_of(self.levers, "match")

    @property
    def on(self) -> bool:
        """Whether any lever is on."""
        return bool(self.levers)

    @property
    def decides(self) -> bool:
        """Whether a lever changes how a decider's choice is made (not only the reading)."""
        return bool(self.levers - _WORLD_SIDE)

    def as_dict(self) -> dict[str, Any]:
        return {"mode": self.mode, "levers": sorted(self.levers),
                "shot_chance": self.shot_chance, "contest_chance": self.contest_chance,
                "clearance": self.clearance, "contest_radius": self.contest_radius,
                "centre_radius": self.centre_radius, "path_radius": self.path_radius,
                "commit_ticks": self.commit_ticks, "evade_radius": self.evade_radius,
                "evade_safe": self.evade_safe, "evade_horizon": self.evade_horizon,
                "learn_ticks": self.learn_ticks, "foresight_ticks": self.foresight_ticks}

    @property
    def learn_defer(self) -> int:
        """Ticks from a miss to its rule stored (``background``), 0: learned in the tick."""
        return self.learn_ticks if "background" in self.levers else 0


PRESETS: dict[str, Navigation] = {"default": Navigation()}
"""Named parameter sets of the match's levers (``default``: those measured in
docs/navigation.md); a preset's levers are set by the mode."""


def navigation_mode(mode: str, levers: Iterable[str] | None = None, *,
                    preset: str = "default") -> Navigation:
    """The :class:`Navigation` of a named mode, or of exactly ``levers`` when given, with
    the parameters of ``preset`` (:data:`PRESETS`)."""
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {', '.join(PRESETS)}, actual value: "
                         f"{preset!r}")
    return replace(PRESETS[preset], levers=levers_for("match", mode, levers))


class ShotModel:
    """The chance that a shot from a place scores, on the match's own physics.

    Estimated by simulation, ``samples`` shots from the centre of each 2 m cell of
    the ball's place
    (seeded by the cell, so the estimate does not depend on the order of the
    questions), each exactly as the match plays a shot: the keeper on its line
    following the ball, the aim inside the far post from it
    (:func:`etkb.control.shot_aim`), the direction error, the ball's decay, the
    keeper's catch on every tick the ball passes within its reach, and the goal
    line checked on the ball's path. Obstacles other than the keeper are not in
    the model: the shot is taken only when its line is clear of them.
    """

    CELL = 2.0
    """metres: the ball's place is rounded to a lattice this fine"""

    def __init__(self, pitch: HalfField, physics: Physics, *, samples: int = 300) -> None:
        whole(samples, "samples", low=1)
        self.pitch = pitch
        self.physics = physics
        self.samples = samples
        self._chance = lru_cache(maxsize=8192)(self._estimate)

    def chance(self, x: float, y: float) -> float:
        """The chance of a goal from the ball at ``(x, y)``."""
        return float(self._chance(round(x / self.CELL), round(y / self.CELL)))

    def _estimate(self, ix: int, iy: int) -> float:
        p, sp = self.pitch, self.physics
        x0, y0 = ix * self.CELL, iy * self.CELL
        if math.hypot(p.length - x0, y0) > sp.shot_speed / (1.0 - sp.ball_decay):
            return 0.0  # farther than a shot rolls
        n = self.samples
        rng = np.random.default_rng([ix + 1000, iy + 1000])
        reach = max(p.goal_width / 2 - 0.5, 0.0)
        half, gw = p.width / 2, p.goal_width / 2
        ky0 = min(max(y0, -reach), reach)
        gx, gy = shot_aim(p, ky0)
        angle = math.atan2(gy - y0, gx - x0) + rng.normal(0.0, sp.shot_error, n)
        bx, by = np.full(n, x0), np.full(n, y0)
        vx, vy = sp.shot_speed * np.cos(angle), sp.shot_speed * np.sin(angle)
        kx, ky = np.full(n, p.length - 1.0), np.full(n, ky0)
        live = np.ones(n, dtype=bool)
        goals = np.zeros(n, dtype=bool)
        for _ in range(80):
            # The keeper steps toward the ball's y, then the ball rolls, then the goal
            # line, then the catch (the order of Match.step).
            ty = np.clip(by, -reach, reach)
            dx, dy = (p.length - 1.0) - kx, ty - ky
            d = np.hypot(dx, dy)
            k = np.where(d <= sp.keeper_speed, 1.0, sp.keeper_speed / np.maximum(d, 1e-12))
            kx, ky = kx + dx * k, ky + dy * k
            ax, ay = bx, by
            bx, by = bx + vx, by + vy
            vx, vy = vx * sp.ball_decay, vy * sp.ball_decay
            slow = vx * vx + vy * vy < sp.ball_stop * sp.ball_stop
            vx, vy = np.where(slow, 0.0, vx), np.where(slow, 0.0, vy)
            over = (bx >= p.length) & (bx > ax)
            with np.errstate(divide="ignore", invalid="ignore"):
                yc = ay + (p.length - ax) / (bx - ax) * (by - ay)
            goals |= live & over & (np.abs(yc) < gw) & (np.abs(yc) <= half)
            live &= ~over & (np.abs(by) <= half) & ~((vx == 0) & (vy == 0))
            # the keeper's reach of this tick's path
            sx, sy = bx - ax, by - ay
            ss = sx * sx + sy * sy
            t = np.clip(np.where(ss > 0, ((kx - ax) * sx + (ky - ay) * sy)
                                 / np.maximum(ss, 1e-12), 0.0), 0.0, 1.0)
            near = np.hypot(kx - (ax + t * sx), ky - (ay + t * sy)) <= sp.catch_radius
            caught = live & near & (rng.random(n) < sp.catch_probability)
            live &= ~caught
            if not live.any():
                break
        return float(goals.mean())


@dataclass
class NavigationDecider:
    """A home-reasoning decider (``inner``) carried out with the levers of ``navigation``.

    One per robot (it keeps the robot's plan). ``reset`` starts a new attack.
    """

    inner: Decider
    pitch: HalfField
    navigation: Navigation
    shots: ShotModel
    physics: Physics = field(default_factory=Physics)
    centres: list[tuple[float, float]] = field(default_factory=list)
    _plan: Commitment | None = field(default=None, repr=False)
    _tick: int = field(default=0, repr=False)
    _carried: list[tuple[float, float]] = field(default_factory=list, repr=False)
    _seen: tuple[tuple[float, float], ...] | None = field(default=None, repr=False)
    _steps: tuple[tuple[float, float], ...] = field(default=(), repr=False)
    shots_taken: int = 0
    kept: int = 0
    on_ball: int = 0
    """decisions made by a rule of the robot on the ball's home (the ``on-ball`` lever)"""

    def __post_init__(self) -> None:
        self.name = self.inner.name
        self.avoids_occupied = self.inner.avoids_occupied
        if not self.centres:
            self.centres = [self.pitch.centre(h) for h in self.pitch.grid.homes]
        self._bounds = [self.pitch.bounds(h) for h in self.pitch.grid.homes]
        self._levers = self.navigation.levers
        self._commit = replace(COMMITMENTS["match"], max_age=self.navigation.commit_ticks)
        self._reads = own_hooks(self._levers, "read")
        self._decides = own_hooks(self._levers, "decide")
        self._carries = own_hooks(self._levers, "carry")

    @property
    def offball_loops(self) -> int:
        """The inner decider's loops off the ball (:class:`~etkb.match.deciders.EngineDecider`)."""
        return self.inner.offball_loops

    @property
    def offball_waits(self) -> int:
        """The inner decider's ticks waited to break a loop off the ball."""
        return self.inner.offball_waits

    @property
    def learned(self) -> int:
        """The inner decider's rules learned in play."""
        return self.inner.learned

    @property
    def learn_seconds(self) -> Sequence[float]:
        """The inner decider's learning times, seconds."""
        return self.inner.learn_seconds

    def close(self) -> None:
        """Close the inner decider."""
        self.inner.close()

    def reset(self) -> None:
        """A new attack: no plan, and the inner decider's history forgotten."""
        self._plan = None
        self._carried.clear()
        self._seen, self._steps = None, ()
        self.inner.reset()

    def choose(self, view: View) -> Choice:
        nav, lv = self.navigation, self._levers
        self._tick += 1
        if "unstick" in lv:
            self._track(view)
        if "foresight" in lv:
            self._follow(view)
        if view.has_ball and "shoot" in lv:
            shot = self._shot(view)
            if shot is not None:
                self._plan = None
                self.shots_taken += 1
                return shot
        if "geometry" in lv:
            view = self._geometric(view)
        if "foresight" in lv:
            view = self._foreseen(view)
        if "contested-rules" in lv and contested(view.ball_position, view.rivals,
                                                 nav.contest_radius):
            view = replace(view, contested=True)
        if "free-run" in lv:
            run = self._free_run(view)
            if run is not None:
                self._plan = None
                return self._carry(view, run)
        for read in self._reads:
            view = read(view)
        for decide in self._decides:
            own = decide(view)
            if own is not None:
                self._plan = None
                return self._carry(view, own)
        if "commit" in lv and self._plan is not None:
            plan = self._plan
            if self._holds(plan, view):
                self.kept += 1
                return self._carry(view, replace(plan.choice, kb=""))
            self._plan = None
        choice = None
        if view.on_ball is not None and "on-ball" in lv:
            choice, view = self._on_ball(view)
        if choice is None:
            choice = self.inner.choose(view)
        if "commit" in lv and choice.kind in ("move", "dribble"):
            self._plan = Commitment(choice, self._tick, view.robot, view.ball,
                                    has_ball=view.has_ball)
        return self._carry(view, choice)

    def _carry(self, view: View, choice: Choice) -> Choice:
        """The choice as the carry levers carry it out (``smooth``, ``evade``, then one's
        own)."""
        if "smooth" in self._levers:
            choice = self._smooth(view, choice)
        if "evade" in self._levers:
            choice = self._evade(view, choice)
        for carry in self._carries:
            choice = carry(view, choice)
        return choice

    def _evade(self, view: View, choice: Choice) -> Choice:
        if not view.has_ball or choice.kind != "dribble":
            return choice
        nav, sp = self.navigation, self.physics
        bx, by = view.ball_position
        near = [r for r in view.rivals
                if math.hypot(r[0] - bx, r[1] - by) <= nav.evade_radius]
        if not near:
            return choice
        target = choice.point if choice.point is not None else self.centres[choice.ball_to - 1] \
            if choice.ball_to is not None else self.pitch.goal_centre
        point = evasive_point(view.ball_position, target, near, speed=sp.dribble_speed,
                              rival_speed=sp.defender_speed, safe=nav.evade_safe,
                              horizon=nav.evade_horizon, length=self.pitch.length,
                              half_width=self.pitch.width / 2,
                              ahead=self.pitch.goal_centre if "ahead" in self._levers else None)
        return replace(choice, point=point,
                       note=f"carries the ball around a rival toward home {choice.ball_to}")

    # -- the levers ----------------------------------------------------------------

    def _engine(self) -> Any:
        """The rules the inner decider asks (a learning decider's engine), or ``None``."""
        source = getattr(self.inner, "source", None)
        engine = getattr(source, "engine", source)
        return engine if callable(getattr(engine, "decide", None)) else None

    def _blocked_way(self, view: View) -> Any:
        """``clear(start, end)``: whether neither the ball's nor the robot's straight way
        to ``end`` enters a home an obstacle stands in (kept ``SMOOTH_MARGIN`` off)."""
        m = SMOOTH_MARGIN
        boxes = [(x0 - m, x1 + m, y0 - m, y1 + m) for x0, x1, y0, y1 in
                 (self.pitch.bounds(h) for h in set(view.occupied) - {view.ball})]

        def clear(start: tuple[float, float], end: tuple[float, float]) -> bool:
            return not any(hits_box(start, end, b) or hits_box(view.position, end, b)
                           for b in boxes)

        return clear

    def _smooth(self, view: View, choice: Choice) -> Choice:
        """A dribble of the rules carried along the shortest way through the homes of the
        rules' way from here: straight at the farthest of them, or of the edges between
        them, that neither the ball nor the robot enters an occupied home to reach."""
        if not view.has_ball or choice.kind != "dribble" or choice.ball_to is None:
            return choice
        engine = self._engine()
        if engine is None:
            return choice
        way: tuple[int, ...] = (choice.ball_to,)
        goal = False
        for home in ball_way(engine, view.ball, choice.ball_to, view.occupied):
            if home is None:
                goal = True
                break
            if home == view.ball:  # a way back to here
                break
            way += (home,)
        clear = self._blocked_way(view)
        ball = view.ball_position
        final = self.centres[way[-1] - 1]
        described = "-".join(str(h) for h in way) + ("-goal" if goal else "")
        if clear(ball, final):
            if len(way) == 1 and final == self.centres[way[0] - 1]:
                return choice
            return replace(choice, point=final,
                           note=f"the rules' way {described}, carried straight at its end")
        homes = (view.ball, *way)
        bounds = self.pitch.bounds
        for j in range(len(way), 0, -1):
            seen = [p for p in gate(bounds(homes[j - 1]), bounds(homes[j])) if clear(ball, p)]
            if not seen:
                continue
            after = final if j == len(way) else self.centres[homes[j + 1] - 1]
            point = min(seen, key=lambda p: math.dist(ball, p) + math.dist(p, after))
            return replace(choice, point=point,
                           note=f"the rules' way {described}, carried straight into home "
                                f"{homes[j]}")
        return choice

    def _free_run(self, view: View) -> Choice | None:
        """The straight run where its way enters no home an obstacle stands in."""
        start = view.ball_position if view.has_ball else view.position
        end = shot_aim(self.pitch, view.keeper[1] if view.keeper is not None else None) \
            if view.has_ball else view.ball_position
        here = cell_of(self.pitch, *view.position)
        taken = {cell_of(self.pitch, *onto(self.pitch, *p)) for p in view.obstacles} - {here}
        if not _way_clear(self.pitch, start, end, taken):
            return None
        if view.has_ball:
            return Choice("dribble", point=end, rule="navigation: free run",
                          note="no obstacle's home on the way to the goal: carry it straight")
        return Choice("chase", point=end, rule="navigation: free run",
                      note="no obstacle's home on the way to the ball: run straight at it")

    def _on_ball(self, view: View) -> tuple[Choice | None, View]:
        """The choice of the reading on the ball and its view, or ``None`` and the view of
        the reading beside it where no rule of the robot on the ball's home gives a move."""
        assert view.on_ball is not None
        on = replace(view, robot=view.ball, occupied=view.on_ball, on_ball=None)
        choice = self.inner.choose(on)
        if choice.kind == "hold":
            return None, replace(view, on_ball=None)
        self.on_ball += 1
        return choice, on

    def _shot(self, view: View) -> Choice | None:
        nav = self.navigation
        bx, by = view.ball_position
        chance = self.shots.chance(bx, by)
        need = nav.shot_chance
        if "contested" in self._levers and contested(view.ball_position, view.rivals,
                                                     nav.contest_radius):
            need = min(need, nav.contest_chance)
        if "unstick" in self._levers and self._stuck():
            need = min(need, nav.contest_chance)
        if chance < need:
            return None
        aim = shot_aim(self.pitch, view.keeper[1] if view.keeper is not None else None)
        if not line_clear(view.ball_position, aim, view.obstacles, nav.clearance):
            return None
        return Choice("shoot", rule="navigation: shoot",
                      note=f"the line to the goal is clear and a shot from here scores "
                           f"{chance:.0%} of the time: shoot")

    def _track(self, view: View) -> None:
        """Keep the ball's places while this robot carries it (``unstick``)."""
        if not view.has_ball:
            self._carried.clear()
            return
        self._carried.append(view.ball_position)
        del self._carried[:-STUCK_TICKS - 1]

    def _stuck(self) -> bool:
        """Whether the ball, carried for ``STUCK_TICKS`` ticks, has gone less than
        ``STUCK_METRES`` in them: the carry goes back and forth at a home's border."""
        c = self._carried
        return len(c) > STUCK_TICKS and math.dist(c[0], c[-1]) < STUCK_METRES

    def _follow(self, view: View) -> None:
        """Keep each obstacle's last step (``foresight``): where it stood a tick ago to
        where it stands now; none on an attack's first tick."""
        now, seen = view.obstacles, self._seen
        if seen is not None and len(seen) == len(now):
            self._steps = tuple((p[0] - q[0], p[1] - q[1]) for p, q in zip(now, seen,
                                                                             strict=True))
        else:
            self._steps = tuple((0.0, 0.0) for _ in now)
        self._seen = now

    def _foreseen(self, view: View) -> View:
        """``foresight``: the occupied homes with each chaser read where it will be when
        the robot gets there. An obstacle whose last step ran at the ball
        (:func:`_runs_at`) occupies each home its step, continued for the ticks the robot
        needs to reach the home's nearest point at its speed (at most
        ``foresight_ticks``), ends in, and not the home it is leaving; every other
        obstacle occupies the home it stands in."""
        if not view.obstacles:
            return view
        pitch, sp, horizon = self.pitch, self.physics, self.navigation.foresight_ticks
        ball = view.ball_position
        skip = {view.robot, view.ball}
        chasers = []
        taken = set()
        for p, step in zip(view.obstacles, self._steps, strict=True):
            if _runs_at(p, step, ball):
                chasers.append((p, step))
            else:
                taken.add(cell_of(pitch, *onto(pitch, *p)))
        if chasers:
            px, py = view.position
            speed = sp.dribble_speed if view.has_ball else sp.robot_speed
            for h, (x0, x1, y0, y1) in enumerate(self._bounds, 1):
                if h in skip or h in taken:
                    continue
                gap = math.hypot(max(x0 - px, 0.0, px - x1), max(y0 - py, 0.0, py - y1))
                t = min(gap / speed, horizon)
                if any(cell_of(pitch, *onto(pitch, x + dx * t, y + dy * t)) == h
                       for (x, y), (dx, dy) in chasers):
                    taken.add(h)
        occupied = tuple(sorted(taken - skip))
        return view if occupied == view.occupied else replace(view, occupied=occupied)

    def _geometric(self, view: View) -> View:
        nav, field_ = self.navigation, self.pitch.grid
        if view.robot == view.ball or not view.obstacles:
            return view
        if field_.adjacent(view.robot, view.ball):
            candidates = set(field_.neighbours(view.ball)) - {view.robot}
            start = view.ball_position
        else:
            candidates = set(field_.neighbours(view.robot)) - {view.ball}
            start = view.position
        extra = geometric_blocked(self.centres, sorted(candidates - set(view.occupied)), start,
                                  view.obstacles, centre_radius=nav.centre_radius,
                                  path_radius=nav.path_radius)
        if not extra:
            return view
        return replace(view, occupied=tuple(sorted(set(view.occupied) | extra)))

    def _holds(self, plan: Commitment, view: View) -> bool:
        """Whether the kept decision is still to be carried out (not done, still valid)."""
        if "passed" in self._levers and self._passed(plan, view):
            return False
        return plan.over(self._tick, self._commit, robot=view.robot,
                         robot_home=cell_of(self.pitch, *view.position), ball=view.ball,
                         has_ball=view.has_ball, taken=view.occupied, ball_dist=0.0) is None

    def _passed(self, plan: Commitment, view: View) -> bool:
        """``passed``: whether the ball of a kept dribble is in a home of the rules' way
        beyond the dribble's own: a smoothed line cut past that home, which the ball will
        then never enter (kept, the dribble would be carried back to it)."""
        c = plan.choice
        if c.kind != "dribble" or c.ball_to is None or view.ball in (plan.ball, c.ball_to):
            return False
        engine = self._engine()
        if engine is None:
            return False
        return view.ball in ball_way(engine, plan.ball, c.ball_to, view.occupied)


def _runs_at(at: tuple[float, float], step: tuple[float, float],
             ball: tuple[float, float]) -> bool:
    """Whether an obstacle at ``at`` whose last step was ``step`` runs at the ``ball``
    (``foresight``: a chaser, whose place a tick ahead follows the ball)."""
    n = math.hypot(*step)
    dx, dy = ball[0] - at[0], ball[1] - at[1]
    d = math.hypot(dx, dy)
    return n > CHASE_STEP and d > 0.0 and (dx * step[0] + dy * step[1]) / (d * n) > CHASE_COS


def _way_clear(pitch: HalfField, start: tuple[float, float], end: tuple[float, float],
               taken: set[int], step: float = 0.5) -> bool:
    """Whether the straight way from ``start`` to ``end`` enters none of the ``taken`` homes
    (looked at every ``step`` metres)."""
    if not taken:
        return True
    d = math.dist(start, end)
    n = max(1, int(d / step))
    for k in range(1, n + 1):
        x = start[0] + (end[0] - start[0]) * k / n
        y = start[1] + (end[1] - start[1]) * k / n
        if cell_of(pitch, *onto(pitch, x, y)) in taken:
            return False
    return True

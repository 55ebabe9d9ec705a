"""The navigation mode in the simulator: its parameters and the levers :func:`navigate` plays.

The levers and the modes are declared once, in :mod:`etkb.policy.levers` (listed in
``docs/levers.md``). The simulator client plays ``reading`` (the adapter's sticky
reading), ``guard`` (:mod:`etkb.rcss.guard`, last on every command) and, each cycle on
top of the kept plan (:class:`etkb.rcss.adapter.Plan`, which the client has in every
mode), in :func:`navigate`:

- ``race``: off the ball, with a rival near it, a walk toward a home beside the ball
  becomes a run straight at where it meets the ball (:func:`etkb.rcss.act.intercept_point`)
  when that way crosses no occupied home but the ball's;
- ``blocked-shot``: the rules' own shot on a line a rival stands near becomes a carry at
  the goal's most open point; on a clear line it is aimed there;
- ``shoot``: on the ball, a shot when the ball is within ``shot_range`` of the most open
  point of the goal mouth (:func:`open_aim`) and no other player stands within
  ``clearance`` of its line. The success model is a range, not a simulation: with noise
  off a kick at 2.7 m/cycle (``ball_accel_max``) slows by ``ball_decay`` 0.94 a cycle
  and rolls 45 m, so from 25 m it reaches the line at about 1.2 m/cycle even from a
  weak kick. **Against a keeper** (a rival the server marks ``goalie``) range and
  clearance do not decide: the robot shoots only where the ball reaches the goal
  line before the keeper can reach its path (:mod:`etkb.control.keeper`, with the
  ball's decay and the keeper's speed and catchable area the server reports), at the
  aim with the largest such margin among those clear of the other rivals
  (:func:`keeper_aim`); with none, the rules' shot is carried on toward the best;
- ``evade``: a dribble with a rival within ``evade_radius`` of the ball is carried
  around it (:func:`etkb.control.evasive_point`), each rival assumed to run at the
  ball at the speed it has now;
- the hooks of the levers of one's own: ``read`` on each cycle's view before the
  decider reads it (:func:`read`), ``decide`` before the rules' choice is carried,
  ``carry`` after.

The parameters are one record, :class:`RcssNavigation`, with named presets
(:data:`PRESETS`). The straight baseline plays the same in every mode.
"""

from __future__ import annotations

import math
from collections.abc import Set
from dataclasses import dataclass, replace

from ..control import evasive_point, point_segment_distance
from ..control.keeper import ShotOutlook, ShotPhysics, best_shot
from ..mapping.geometry import HalfField
from ..policy import Choice
from ..policy.levers import own_hooks
from ..validate import number, whole
from .act import DRIBBLE_SPEED, clear_way
from .adapter import Situation

__all__ = ["SHOT_RANGE", "CLEARANCE", "CONTEST_RADIUS", "CONTEST_MARGIN", "EVADE_RADIUS",
           "EVADE_SAFE", "EVADE_HORIZON", "AIMS", "AIM_INSIDE", "open_aim", "read", "navigate",
           "RcssNavigation", "PRESETS", "NAVIGATE_LEVERS", "keeper_aim", "aim_points"]

SHOT_RANGE = 25.0
"""metres from the goal centre within which the robot on the ball shoots on a clear line"""
CLEARANCE = 2.0
"""no other player within this distance of the shot's line, metres (kickable 1.085 m
plus a metre for a rival that steps in)"""
CONTEST_RADIUS = 10.0
"""a rival this close to a ball no one of ours has makes it a race, metres"""
CONTEST_MARGIN = 10.0
"""... and so does a rival no farther from the ball than the robot is plus this, metres
(a chaser runs as fast as the robot: one about as near as the robot wins a walk)"""
EVADE_RADIUS = 8.0
"""a dribble evades the rivals this close to the ball, metres"""
EVADE_SAFE = 2.5
"""... keeping them this far from the ball, metres"""
EVADE_HORIZON = 10
"""... over this many cycles ahead"""
AIMS = 13
"""points of the goal mouth a shot may aim at, from post to post (:func:`open_aim`)"""
AIM_INSIDE = 1.0
"""... each at least this far inside the posts, metres"""


@dataclass(frozen=True)
class RcssNavigation:
    """The simulator's parameters of the navigation levers (see the module doc)."""

    shot_range: float = SHOT_RANGE
    clearance: float = CLEARANCE
    contest_radius: float = CONTEST_RADIUS
    contest_margin: float = CONTEST_MARGIN
    evade_radius: float = EVADE_RADIUS
    evade_safe: float = EVADE_SAFE
    evade_horizon: int = EVADE_HORIZON

    def __post_init__(self) -> None:
        for name in ("shot_range", "clearance", "contest_radius", "contest_margin",
                     "evade_radius", "evade_safe"):
            number(getattr(self, name), name, low=0)
        whole(self.evade_horizon, "evade_horizon", low=1)


PRESETS: dict[str, RcssNavigation] = {"default": RcssNavigation()}
"""Named parameter sets of the simulator's levers (``default``: the measured ones of
docs/rcss.md)."""

NAVIGATE_LEVERS = frozenset({"race", "blocked-shot", "shoot", "evade"})
"""The levers :func:`navigate` carries out (the navigation mode's, in the simulator)."""


def aim_points(pitch: HalfField) -> list[tuple[float, float]]:
    """The :data:`AIMS` points of the goal mouth a shot may aim at, the centre first."""
    half = pitch.goal_width / 2 - AIM_INSIDE
    mid = (AIMS - 1) / 2
    return [(pitch.length, half * (k - mid) / mid)
            for k in sorted(range(AIMS), key=lambda k: abs(2 * k - (AIMS - 1)))]


def keeper_aim(ball: tuple[float, float], others: list[tuple[float, float]],
               keepers: list[tuple[float, float]], pitch: HalfField, physics: ShotPhysics,
               clearance: float = CLEARANCE
               ) -> tuple[tuple[float, float], ShotOutlook | None]:
    """The aim whose shot beats the keepers by the most, among those whose line passes
    ``clearance`` from every player of ``others``; with none clear, the most open aim
    (:func:`open_aim`) and ``None``.

    >>> from etkb.mapping.geometry import RCSS
    >>> aim, outlook = keeper_aim((45.0, -5.0), [], [(51.5, 3.0)], RCSS, ShotPhysics())
    >>> aim[1] < 0 and outlook.beats_keeper
    True
    >>> keeper_aim((30.0, 0.0), [], [(51.5, 0.0)], RCSS, ShotPhysics())[1].beats_keeper
    False
    """
    clear = [a for a in aim_points(pitch)
             if min((point_segment_distance(p, ball, a) for p in others), default=math.inf)
             > clearance]
    found = best_shot(ball, clear, keepers, physics)
    if found is None:
        return open_aim(ball, others + keepers, pitch)[0], None
    return found


def open_aim(ball: tuple[float, float], others: list[tuple[float, float]],
             pitch: HalfField) -> tuple[tuple[float, float], float]:
    """The point of the goal mouth whose line from ``ball`` passes farthest from every
    player of ``others`` (:data:`AIMS` of them, the centre first on a tie), and that
    distance in metres (infinite with no one on the field).

    >>> from etkb.mapping.geometry import RCSS
    >>> open_aim((40.0, 0.0), [], RCSS)
    ((52.5, 0.0), inf)
    >>> (x, y), room = open_aim((40.0, 0.0), [(50.0, 0.0)], RCSS)
    >>> abs(y) > 4.0 and room > 2.0
    True
    """
    best: tuple[tuple[float, float], float] | None = None
    for aim in aim_points(pitch):
        room = min((point_segment_distance(p, ball, aim) for p in others), default=math.inf)
        if best is None or room > best[1]:
            best = (aim, room)
    assert best is not None
    return best


def read(s: Situation, levers: Set[str]) -> Situation:
    """``s`` with its view as the read hooks of the levers of one's own among ``levers``
    change it (``s`` itself when there are none)."""
    for hook in own_hooks(levers, "read"):
        s = replace(s, view=hook(s.view))
    return s


def navigate(choice: Choice, s: Situation, pitch: HalfField,
             levers: Set[str] = NAVIGATE_LEVERS,
             params: RcssNavigation = PRESETS["default"],
             physics: ShotPhysics | None = None) -> Choice:
    """The choice to carry out this cycle with ``levers``: a shot, ``choice`` around a
    rival, or ``choice``; then the carry hooks of the levers of one's own.

    ``physics``: the ball's and the keeper's numbers a shot against a keeper is judged
    by, as the server reports them (:meth:`ShotPhysics.from_server`; rcssserver's
    defaults when None)."""
    for decide in own_hooks(levers, "decide"):
        own = decide(s.view)
        if own is not None:
            choice = own
            break
    else:
        choice = _navigate(choice, s, pitch, levers, params,
                           physics if physics is not None else ShotPhysics())
    for carry in own_hooks(levers, "carry"):
        choice = carry(s.view, choice)
    return choice


def _navigate(choice: Choice, s: Situation, pitch: HalfField, levers: Set[str],
              p: RcssNavigation, physics: ShotPhysics) -> Choice:
    v = s.view
    bx, by = s.ball[0], s.ball[1]
    if not v.has_ball:
        if "race" not in levers:
            return choice
        reach = max(p.contest_radius, s.ball_dist + p.contest_margin)
        nearest = min((math.hypot(r.x - bx, r.y - by) for r in s.rivals), default=math.inf)
        if choice.kind == "move" and nearest <= reach \
                and clear_way(pitch, (s.me.x, s.me.y), (bx, by),
                              frozenset(s.rival_homes) - {v.ball}):
            # Said in metres: "near" is as near as this robot is, which may be rows away.
            return Choice("chase", point=(bx, by), rule="navigation: contested ball",
                          note=f"a rival is {nearest:.0f} m from the ball and this robot "
                               f"{s.ball_dist:.0f} m: the race is on, run straight at it")
        return choice
    keepers = [(r.x, r.y) for r in s.rivals if r.goalie]
    if keepers:
        # A keeper: the shot is decided by whether the ball beats it to the line.
        outfield = [(r.x, r.y) for r in s.rivals if not r.goalie]
        goal, outlook = keeper_aim((bx, by), outfield, keepers, pitch, physics, p.clearance)
        clear = in_range = outlook is not None and outlook.beats_keeper
    else:
        goal, room = open_aim((bx, by), [(r.x, r.y) for r in s.rivals], pitch)
        clear = room > p.clearance
        in_range = math.hypot(goal[0] - bx, goal[1] - by) <= p.shot_range
    if choice.kind == "shoot" and "blocked-shot" in levers:
        if clear:
            return replace(choice, point=goal)
        # The rules' shot (from a goal home) through a rival is the rival's ball: carry
        # it at the goal around the rival instead, and shoot once a line is clear.
        choice = Choice("dribble", point=goal, rule=choice.rule, kb=choice.kb,
                        note="the keeper would reach the shot: carry the ball on" if keepers
                        else "the shot's line is blocked: carry the ball round the rival")
    elif choice.kind != "shoot" and "shoot" in levers and in_range and clear:
        return Choice("shoot", point=goal, rule="navigation: shoot",
                      note="the ball beats the keeper to the line: shoot" if keepers else
                      f"a line to the goal is clear within {p.shot_range:g} m: shoot")
    if choice.kind != "dribble" or "evade" not in levers:
        return choice
    near = [r for r in s.rivals if math.hypot(r.x - bx, r.y - by) <= p.evade_radius]
    if not near:
        return choice
    target = choice.point if choice.point is not None else (
        pitch.centre(choice.ball_to) if choice.ball_to is not None else goal)
    speed = max(math.hypot(r.vx, r.vy) for r in near)
    point = evasive_point((bx, by), target, [(r.x, r.y) for r in near], speed=DRIBBLE_SPEED,
                          rival_speed=speed, safe=p.evade_safe, horizon=p.evade_horizon,
                          length=pitch.length, half_width=pitch.width / 2)
    return replace(choice, point=point,
                   note=f"carries the ball around a rival toward home {choice.ball_to}")

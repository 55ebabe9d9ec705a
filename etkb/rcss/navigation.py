"""The navigation mode in the simulator: a sticky reading, a shot from range, an evasive carry.

The own match's levers (:mod:`etkb.match.navigation`) carried over to rcssserver,
each cycle, on top of the kept plan (:class:`etkb.rcss.adapter.Plan`, which the
client has in every mode):

- **reading**: the adapter keeps the reading of the robot on the ball's home
  (:class:`etkb.control.StickyReading`);
- **shoot**: on the ball, the robot shoots when the ball is within
  :data:`SHOT_RANGE` of a point of the goal mouth and no other player stands within
  :data:`CLEARANCE` of the line from the ball to it (the point is the most open of
  :data:`AIMS` from post to post, :func:`open_aim`). The success model is a range,
  not a simulation: with noise off a kick at 2.7 m/cycle (``ball_accel_max``)
  slows by ``ball_decay`` 0.94 a cycle and rolls 45 m, so from 25 m it reaches the
  line at about 1.2 m/cycle even from a weak kick, and the rivals of
  ``etkb rcss play`` keep no goal. **Against a keeper** (a rival the server marks
  ``goalie``) range and clearance do not decide: the robot shoots only where the
  ball reaches the goal line before the keeper can reach its path
  (:mod:`etkb.control.keeper`, with the ball's decay and the keeper's speed and
  catchable area the server reports), at the aim of the mouth with the largest
  such margin among those clear of the other rivals (:func:`keeper_aim`); with
  none, a rules' shot is carried on toward the best of them;
- **contested**: off the ball, with a rival within :data:`CONTEST_RADIUS` of it, or
  no farther from it than the robot is plus :data:`CONTEST_MARGIN`, the ball is
  contested, and a walk toward a home beside the ball becomes a run straight at the
  ball when that way crosses no occupied home but the ball's (else the rules' walk
  home by home goes round them): the race for it is lost walking home by home. The
  run goes to where it meets the ball (:func:`etkb.rcss.act.intercept_point`);
- **blocked shot**: the rules' own shot (the ``Shoot`` of a goal home) on a line a
  rival stands within :data:`CLEARANCE` of becomes a carry at the goal's most open
  point (evading as below) until a line is clear; on a clear line it is aimed there;
- **evade**: a dribble with a rival within :data:`EVADE_RADIUS` of the ball is
  carried around it (:func:`etkb.control.evasive_point`), each rival assumed to run
  at the ball at the speed it has now (a standing rival is an obstacle to pass
  :data:`EVADE_SAFE` from; a chaser is one to outrun).

The straight baseline plays the same in every mode.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ..control import evasive_point, point_segment_distance
from ..control.keeper import ShotOutlook, ShotPhysics, best_shot
from ..mapping.geometry import HalfField
from ..policy import Choice
from .act import DRIBBLE_SPEED, clear_way
from .adapter import Situation

__all__ = ["SHOT_RANGE", "CLEARANCE", "CONTEST_RADIUS", "CONTEST_MARGIN", "EVADE_RADIUS",
           "EVADE_SAFE", "EVADE_HORIZON", "AIMS", "AIM_INSIDE", "open_aim", "navigate", "MODES",
           "keeper_aim", "aim_points"]

MODES = ("paper", "navigation")
"""``paper``: the decisions carried out as the paper's homes say; ``navigation``: with
the levers above."""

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


def aim_points(pitch: HalfField) -> list[tuple[float, float]]:
    """The :data:`AIMS` points of the goal mouth a shot may aim at, the centre first."""
    half = pitch.goal_width / 2 - AIM_INSIDE
    mid = (AIMS - 1) / 2
    return [(pitch.length, half * (k - mid) / mid)
            for k in sorted(range(AIMS), key=lambda k: abs(2 * k - (AIMS - 1)))]


def keeper_aim(ball: tuple[float, float], others: list[tuple[float, float]],
               keepers: list[tuple[float, float]], pitch: HalfField, physics: ShotPhysics
               ) -> tuple[tuple[float, float], ShotOutlook | None]:
    """The aim whose shot beats the keepers by the most, among those whose line passes
    :data:`CLEARANCE` from every player of ``others``; with none clear, the most open
    aim (:func:`open_aim`) and ``None``.

    >>> from etkb.mapping.geometry import RCSS
    >>> aim, outlook = keeper_aim((45.0, -5.0), [], [(51.5, 3.0)], RCSS, ShotPhysics())
    >>> aim[1] < 0 and outlook.beats_keeper
    True
    >>> keeper_aim((30.0, 0.0), [], [(51.5, 0.0)], RCSS, ShotPhysics())[1].beats_keeper
    False
    """
    clear = [a for a in aim_points(pitch)
             if min((point_segment_distance(p, ball, a) for p in others), default=math.inf)
             > CLEARANCE]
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


def navigate(choice: Choice, s: Situation, pitch: HalfField,
             physics: ShotPhysics | None = None) -> Choice:
    """The choice to carry out this cycle: a shot, ``choice`` around a rival, or ``choice``.

    ``physics``: the ball's and the keeper's numbers as the server reports them
    (:meth:`ShotPhysics.from_server`; rcssserver's defaults when None).
    """
    v = s.view
    bx, by = s.ball[0], s.ball[1]
    if not v.has_ball:
        reach = max(CONTEST_RADIUS, s.ball_dist + CONTEST_MARGIN)
        if choice.kind == "move" and any(math.hypot(r.x - bx, r.y - by) <= reach
                                         for r in s.rivals) \
                and clear_way(pitch, (s.me.x, s.me.y), (bx, by),
                              frozenset(s.rival_homes) - {v.ball}):
            return Choice("chase", point=(bx, by), rule="navigation: contested ball",
                          note="a rival is near the ball: run straight at it")
        return choice
    keepers = [(r.x, r.y) for r in s.rivals if r.goalie]
    if keepers:
        # A keeper: the shot is decided by whether the ball beats it to the line.
        outfield = [(r.x, r.y) for r in s.rivals if not r.goalie]
        goal, outlook = keeper_aim((bx, by), outfield, keepers, pitch,
                                   physics if physics is not None else ShotPhysics())
        clear = in_range = outlook is not None and outlook.beats_keeper
    else:
        goal, room = open_aim((bx, by), [(r.x, r.y) for r in s.rivals], pitch)
        clear = room > CLEARANCE
        in_range = math.hypot(goal[0] - bx, goal[1] - by) <= SHOT_RANGE
    if choice.kind == "shoot":
        if clear:
            return replace(choice, point=goal)
        # The rules' shot (from a goal home) through a rival is the rival's ball: carry
        # it at the goal around the rival instead, and shoot once a line is clear.
        choice = Choice("dribble", point=goal, rule=choice.rule, kb=choice.kb,
                        note="the keeper would reach the shot: carry the ball on" if keepers
                        else "the shot's line is blocked: carry the ball round the rival")
    elif in_range and clear:
        return Choice("shoot", point=goal, rule="navigation: shoot",
                      note="the ball beats the keeper to the line: shoot" if keepers else
                      f"a line to the goal is clear within {SHOT_RANGE:g} m: shoot")
    if choice.kind != "dribble":
        return choice
    near = [r for r in s.rivals if math.hypot(r.x - bx, r.y - by) <= EVADE_RADIUS]
    if not near:
        return choice
    target = choice.point if choice.point is not None else (
        pitch.centre(choice.ball_to) if choice.ball_to is not None else goal)
    speed = max(math.hypot(r.vx, r.vy) for r in near)
    point = evasive_point((bx, by), target, [(r.x, r.y) for r in near], speed=DRIBBLE_SPEED,
                          rival_speed=speed, safe=EVADE_SAFE, horizon=EVADE_HORIZON,
                          length=pitch.length, half_width=pitch.width / 2)
    return replace(choice, point=point,
                   note=f"carries the ball around a rival toward home {choice.ball_to}")

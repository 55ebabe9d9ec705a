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
  ``etkb rcss play`` keep no goal;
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
from ..mapping.geometry import HalfField
from ..policy import Choice
from .act import DRIBBLE_SPEED, clear_way
from .adapter import Situation

__all__ = ["SHOT_RANGE", "CLEARANCE", "CONTEST_RADIUS", "CONTEST_MARGIN", "EVADE_RADIUS",
           "EVADE_SAFE", "EVADE_HORIZON", "AIMS", "AIM_INSIDE", "open_aim", "navigate", "MODES"]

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
    half = pitch.goal_width / 2 - AIM_INSIDE
    best: tuple[tuple[float, float], float] | None = None
    for k in sorted(range(AIMS), key=lambda k: abs(2 * k - (AIMS - 1))):
        mid = (AIMS - 1) / 2
        aim = (pitch.length, half * (k - mid) / mid)
        room = min((point_segment_distance(p, ball, aim) for p in others), default=math.inf)
        if best is None or room > best[1]:
            best = (aim, room)
    assert best is not None
    return best


def navigate(choice: Choice, s: Situation, pitch: HalfField) -> Choice:
    """The choice to carry out this cycle: a shot, ``choice`` around a rival, or ``choice``."""
    v = s.view
    bx, by = s.ball[0], s.ball[1]
    if not v.has_ball:
        reach = max(CONTEST_RADIUS, s.ball_dist + CONTEST_MARGIN)
        nearest = min((math.hypot(r.x - bx, r.y - by) for r in s.rivals), default=math.inf)
        if choice.kind == "move" and nearest <= reach \
                and clear_way(pitch, (s.me.x, s.me.y), (bx, by),
                              frozenset(s.rival_homes) - {v.ball}):
            # Said in metres: "near" is as near as this robot is, which may be rows away.
            return Choice("chase", point=(bx, by), rule="navigation: contested ball",
                          note=f"a rival is {nearest:.0f} m from the ball and this robot "
                               f"{s.ball_dist:.0f} m: the race is on, run straight at it")
        return choice
    others = [(r.x, r.y) for r in s.rivals]
    goal, room = open_aim((bx, by), others, pitch)
    clear = room > CLEARANCE
    if choice.kind == "shoot":
        if clear:
            return replace(choice, point=goal)
        # The rules' shot (from a goal home) through a rival is the rival's ball: carry
        # it at the goal around the rival instead, and shoot once a line is clear.
        choice = Choice("dribble", point=goal, rule=choice.rule, kb=choice.kb,
                        note="the shot's line is blocked: carry the ball round the rival")
    elif math.hypot(goal[0] - bx, goal[1] - by) <= SHOT_RANGE and clear:
        return Choice("shoot", point=goal, rule="navigation: shoot",
                      note=f"a line to the goal is clear within {SHOT_RANGE:g} m: shoot")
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

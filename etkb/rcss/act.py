"""A choice carried out as the server's commands: ``turn``, ``dash`` and ``kick``.

The same continuous-world rules as the own match (:mod:`etkb.control`): walk to the
chosen home's centre, stepping around occupied homes; dribble the ball toward the
target home's centre; shoot at the goal. In the simulator they become one command
per cycle, computed from the trainer's ground truth and rcssserver's default
player type:

- to go somewhere the player turns to face it (the turn is divided by
  ``1 + inertia_moment * speed``, so the command asks for more) and otherwise dashes;
- a kick gives the ball the velocity it should have: the wanted velocity less the
  ball's own, divided by the kick's effectiveness, which falls with the ball's
  distance and direction from the body (rcssserver's ``kick_power_rate`` rule).
"""

from __future__ import annotations

import math
from collections.abc import Set

from ..control import TURNS, cell_of, onto, steer, target_point
from ..mapping.geometry import HalfField
from ..policy import Choice
from .adapter import KICKABLE, Situation
from .guard import INERTIA_MOMENT, PLAYER_DECAY, guard, intrusion

__all__ = ["Act", "command_for", "go_to", "kick_to", "intercept_point", "rolled", "clear_way",
           "BALL_DECAY", "PLAYER_SPEED"]

KICK_POWER_RATE = 0.027
KICKABLE_MARGIN = 0.7
PLAYER_SIZE = 0.3
BALL_SIZE = 0.085
MAX_POWER = 100.0
DRIBBLE_SPEED = 0.75
"""m/cycle the ball is given on a dribble kick (it runs about 4 m in 6 cycles)"""
SHOT_SPEED = 2.7
"""m/cycle for a shot (ball_accel_max; ball_speed_max is 3)"""
BALL_DECAY = 0.94
"""the ball's speed is multiplied by this every cycle (``ball_decay``)"""
PLAYER_SPEED = 1.0
"""m/cycle a player runs at full dash, about (``player_speed_max`` 1.05 less the turns)"""


def _norm(angle: float) -> float:
    a = (angle + 180.0) % 360.0 - 180.0
    return 180.0 if a == -180.0 else a


def go_to(s: Situation, tx: float, ty: float, *, power: float = MAX_POWER,
          tolerance: float = 10.0) -> str:
    """Turn toward ``(tx, ty)`` when off by more than ``tolerance`` degrees, else dash."""
    me = s.me
    dx, dy = tx - me.x, ty - me.y
    if math.hypot(dx, dy) < 0.3:
        return "(turn 0)"
    off = _norm(math.degrees(math.atan2(dy, dx)) - me.body)
    if abs(off) > tolerance:
        speed = math.hypot(me.vx, me.vy)
        moment = max(-180.0, min(180.0, off * (1.0 + INERTIA_MOMENT * speed)))
        return f"(turn {moment:.1f})"
    return f"(dash {power:.0f})"


def kick_to(s: Situation, tx: float, ty: float, speed: float) -> str:
    """The kick that sends the ball toward ``(tx, ty)`` at ``speed`` m/cycle (capped at 100)."""
    me = s.me
    bx, by, bvx, bvy = s.ball
    heading = math.atan2(ty - by, tx - bx)
    ax = speed * math.cos(heading) - bvx
    ay = speed * math.sin(heading) - bvy
    # Effectiveness of a kick for the ball's distance and its direction from the body.
    rel = abs(_norm(math.degrees(math.atan2(by - me.y, bx - me.x)) - me.body))
    gap = max(s.ball_dist - PLAYER_SIZE - BALL_SIZE, 0.0)
    eff = KICK_POWER_RATE * max(1.0 - 0.25 * rel / 180.0 - 0.25 * gap / KICKABLE_MARGIN, 0.05)
    power = min(math.hypot(ax, ay) / eff, MAX_POWER)
    direction = _norm(math.degrees(math.atan2(ay, ax)) - me.body)
    return f"(kick {power:.1f} {direction:.1f})"


def intercept_point(s: Situation, *, speed: float = PLAYER_SPEED, decay: float = BALL_DECAY,
                    horizon: int = 60) -> tuple[float, float]:
    """Where the robot running at ``speed`` meets the rolling ball first.

    The ball's way with no noise: ``t`` cycles on it is ``v (1 - decay^t) / (1 - decay)``
    from where it is. The first ``t`` at which the robot, running straight, is within
    kicking distance of that point is the meeting; a ball it cannot catch within
    ``horizon`` cycles is met where it stops.

    >>> from etkb.rcss.protocol import GlobalPlayer
    >>> me = GlobalPlayer("ETKB", 1, False, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    >>> def at(vx): return Situation(0, me, (20.0, 0.0, vx, 0.0), (), None, 0, (), 10.0)
    >>> intercept_point(at(0.0))
    (20.0, 0.0)
    >>> x, y = intercept_point(at(1.0))
    >>> 30.0 < x < 36.7 and y == 0.0
    True
    """
    x, y = s.me.x, s.me.y
    px, py = s.ball[0], s.ball[1]
    for t in range(1, horizon + 1):
        px, py = rolled(s.ball, t, decay)
        if math.hypot(px - x, py - y) - KICKABLE <= speed * t:
            return (px, py)
    return (px, py)


def rolled(ball: tuple[float, float, float, float], t: int, decay: float = BALL_DECAY
           ) -> tuple[float, float]:
    """Where the ball ``(x, y, vx, vy)`` is ``t`` cycles on, rolling with no noise:
    ``v (1 - decay^t) / (1 - decay)`` from where it is."""
    bx, by, vx, vy = ball
    roll = (1.0 - decay ** t) / (1.0 - decay)
    return (bx + vx * roll, by + vy * roll)


class Act:
    """Turns a choice into one command per cycle, for one player on one pitch.

    ``race`` (the navigation mode): the run at a ball the robot does not have goes
    to where it meets the ball (:func:`intercept_point`) instead of one cycle ahead
    of it, and the ball's own home is not an obstacle on the way (it is where the
    robot is going; entering it is no collision).

    ``guarded`` (the navigation mode): every command passes :func:`etkb.rcss.guard.guard`
    last, so the robot never coasts into a home a rival holds (the ball's aside).
    """

    def __init__(self, pitch: HalfField, centres: list[tuple[float, float]], *,
                 avoids_occupied: bool = True, race: bool = False,
                 guarded: bool = False, noise: float = 0.0) -> None:
        self.pitch = pitch
        self.centres = centres
        self.avoids = avoids_occupied
        self.race = race
        self.guarded = guarded
        self.noise = noise
        """the server's ``player_rand``, which the guard allows for"""
        self.guards = 0
        """commands the guard has replaced"""

    def command(self, choice: Choice, s: Situation) -> tuple[str, str]:
        """``(command, what it does in words)`` for ``choice`` in ``s``."""
        command, what = command_for(choice, s, self.pitch, self.centres,
                                    frozenset(s.rival_homes) if self.avoids else frozenset(),
                                    race=self.race)
        if self.guarded:
            blocked = frozenset(s.rival_homes) - _ball_stays(s, self.pitch)
            command, replaced = guard(command, s, self.pitch, blocked, noise=self.noise)
            if replaced:
                self.guards += 1
                what = f"holds off an occupied home ({what} would coast into it)"
        return command, what

    def shoots(self, choice: Choice, command: str) -> bool:
        """True when ``command``, this cycle's for ``choice``, is the shot's kick (a shot
        is a kick only with the ball within reach, and not one the guard replaced)."""
        return choice.kind == "shoot" and command.startswith("(kick")


def _ball_stays(s: Situation, pitch: HalfField, cycles: int = 3) -> frozenset[int]:
    """The ball's home, when the ball's noise-free roll keeps it there ``cycles`` more
    cycles (a robot entering it is going for the ball); else nothing: a rival's home the
    ball is leaving is the rival's again before the robot could stop in it."""
    home = cell_of(pitch, *onto(pitch, s.ball[0], s.ball[1]))
    for t in range(1, cycles + 1):
        if cell_of(pitch, *onto(pitch, *rolled(s.ball, t))) != home:
            return frozenset()
    return frozenset({home})


def command_for(choice: Choice, s: Situation, pitch: HalfField,
                centres: list[tuple[float, float]], blocked: Set[int], *,
                race: bool = False) -> tuple[str, str]:
    """The command carrying out ``choice`` now (see the module doc; ``race``: :class:`Act`)."""
    bx, by, bvx, bvy = s.ball
    kind = choice.kind
    if kind == "hold":
        return "(turn 0)", "stays: no legal move"
    if kind == "move" and choice.robot_to is not None:
        tx, ty = target_point(centres, choice.robot_to)
        what = f"walks toward the centre of home {choice.robot_to}"
        return _walk(s, tx, ty, pitch, blocked, coast=race), what
    if s.ball_dist > KICKABLE:
        # Not on the ball (chase, or a dribble or shot before the touch): run at where
        # the ball will be, around occupied homes when the decider reasons in homes.
        if race:
            ix, iy = intercept_point(s)
            return (_walk(s, ix, iy, pitch, frozenset(blocked) - {s.view.ball}, coast=True),
                    "runs to meet the ball")
        return _walk(s, bx + bvx, by + bvy, pitch, blocked), "runs at the ball"
    if kind == "shoot":
        # At the goal centre, or at the point of the goal mouth the choice names.
        gx, gy = choice.point if choice.point is not None else pitch.goal_centre
        return kick_to(s, gx, gy, SHOT_SPEED), "shoots at the goal"
    tx, ty = target_point(centres, choice.ball_to, choice.point)
    where = "the goal" if choice.point is not None else f"the centre of home {choice.ball_to}"
    return kick_to(s, tx, ty, DRIBBLE_SPEED), f"dribbles the ball toward {where}"


def _walk(s: Situation, tx: float, ty: float, pitch: HalfField, blocked: Set[int], *,
          coast: bool = False) -> str:
    me = s.me
    if blocked:
        x, y = min(max(me.x, 0.0), pitch.length), min(max(me.y, -pitch.width / 2),
                                                       pitch.width / 2)
        here = cell_of(pitch, x, y)
        if coast:
            return _coast_walk(s, x, y, here, tx, ty, pitch, blocked)
        d = math.hypot(tx - x, ty - y)
        if d > 1e-9:
            step = min(1.0, d)
            nx, ny = x + step * (tx - x) / d, y + step * (ty - y) / d
            there = cell_of(pitch, min(max(nx, 0.0), pitch.length),
                            min(max(ny, -pitch.width / 2), pitch.width / 2))
            if there != here and there in blocked:
                wx, wy = steer(pitch, x, y, tx, ty, 2.0, here, blocked)
                if (wx, wy) == (x, y):
                    return "(turn 0)"  # boxed in: wait
                tx, ty = wx, wy
    return go_to(s, tx, ty)


def _coast_walk(s: Situation, x: float, y: float, here: int, tx: float, ty: float,
                pitch: HalfField, blocked: Set[int]) -> str:
    # The navigation mode's walk: the way ahead is checked as far as the robot's own
    # speed carries it while it turns (decaying by player_decay a cycle), point by
    # point along it, not at one point a metre on: a turn at the border of an
    # occupied home would otherwise coast into it, and a step past the corner of one
    # would cut through it. The heading nearest the target's whose way stays clear
    # is taken (the straight one first, then 20, 40 ... 100 degrees either way).
    d = math.hypot(tx - x, ty - y)
    if d < 1e-9:
        return go_to(s, tx, ty)
    ahead = 1.0 + math.hypot(s.me.vx, s.me.vy) / (1.0 - PLAYER_DECAY)
    heading = math.atan2(ty - y, tx - x)
    for turn in (0.0, *TURNS):
        a = heading + turn
        reach = min(ahead, d) if turn == 0.0 else ahead
        if _clear(pitch, x, y, a, reach, here, blocked):
            wx, wy = (tx, ty) if turn == 0.0 else (x + max(2.0, ahead) * math.cos(a),
                                                   y + max(2.0, ahead) * math.sin(a))
            command = go_to(s, wx, wy)
            if command.startswith("(dash") and not _clear(pitch, x, y, math.radians(s.me.body),
                                                          min(ahead, d), here, blocked):
                # The dash goes the way the body faces, up to go_to's tolerance off the
                # heading checked: face the heading exactly first.
                return go_to(s, wx, wy, tolerance=0.5)
            return command
    # Boxed in (every way checked clips an occupied home, as a diagonal between two
    # occupied homes does): the paper mode's walk, which looks a metre ahead only.
    return _walk(s, tx, ty, pitch, blocked)


def clear_way(pitch: HalfField, start: tuple[float, float], end: tuple[float, float],
              blocked: Set[int]) -> bool:
    """True when the straight way from ``start`` to ``end`` enters no ``blocked`` home
    (the home it starts in aside), looked at every quarter metre.

    >>> from etkb.mapping.geometry import RCSS
    >>> a, b = (5.0, -25.0), (30.0, -25.0)  # from home 13 through 9 into 5
    >>> clear_way(RCSS, a, b, {1}), clear_way(RCSS, a, b, {9})
    (True, False)
    """
    x, y = onto(pitch, *start)
    d = math.hypot(end[0] - x, end[1] - y)
    if d < 1e-9:
        return True
    return _clear(pitch, x, y, math.atan2(end[1] - y, end[0] - x), d, cell_of(pitch, x, y),
                  blocked)


def _clear(pitch: HalfField, x: float, y: float, a: float, reach: float, here: int,
           blocked: Set[int]) -> bool:
    """True when the way ``reach`` metres along heading ``a`` enters no blocked home."""
    end = (x + reach * math.cos(a), y + reach * math.sin(a))
    return intrusion(pitch, (x, y), end, here, blocked, step=0.25) == 0.0

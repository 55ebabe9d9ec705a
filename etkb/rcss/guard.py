"""The navigation mode's last word on a command: the robot never coasts into an occupied home.

The walk steers round occupied homes (:mod:`etkb.rcss.act`), but a command's effect
outlives its cycle: a player keeps ``player_decay`` (0.4) of its speed each cycle, so
a robot that turns at a home's border drifts over it, and a run after a rolling ball
cuts a corner. The guard looks at where the command leaves the robot once it stops
dashing: with ``u`` the velocity the command gives (the speed the robot has plus the
dash's push, capped at ``player_speed_max``) it moves ``u``, then ``0.4 u``, then
``0.16 u`` ..., along the straight way from where it is to ``u / (1 - 0.4)`` on.
A command whose way enters an occupied home (not the robot's own, not the ball's) is
replaced by the dash, in any direction (rcssserver's dash takes a direction), that
keeps the way clear and goes most the way the command meant; when none does (a rival
stepped into the home ahead) by the one that enters least, a brake.

Why this holds the line: a robot whose coasting way was clear last cycle can always
coast on (the way from where it is now ends where the old one did), so with the
rivals where they were the guard always finds a clear command, and a robot that
takes only such commands enters no occupied home. Only a rival that moves into the
robot's way (or a ball that rolls out of a rival's home) can break it, and a brake
then stops the robot within a cycle: a dash backwards pushes 0.42 m/cycle (full
power at ``back_dash_rate``), and a robot keeps at most 0.42 of its top speed of
1.05 after decay. (The server clamps a dash's power to 0-100, ``min_dash_power``
0: a brake is a dash at 180 degrees, not one of negative power.)

The model is rcssserver 19's, for the default player type at full effort (a tired
robot pushes less, which the guard checks at half the push too). With the server's
movement noise on (``player_rand`` r > 0: each cycle the velocity is moved by up to r
times the speed on each axis) the robot stops anywhere within r times the way's
length of its end on each axis, so the guard checks the ways to the four corners of
that square too. Positions are read in grid homes (:func:`etkb.control.cell_of`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Set

from ..control import cell_of, onto
from ..mapping.geometry import HalfField
from ..validate import number
from .adapter import Situation

__all__ = ["guard", "coasting_way", "intrusion", "dash_push", "PLAYER_SPEED_MAX",
           "DASH_POWER_RATE", "SIDE_DASH_RATE", "BACK_DASH_RATE", "PLAYER_DECAY"]

PLAYER_DECAY = 0.4
"""``player_decay``: the share of its speed a player keeps each cycle"""
PLAYER_SPEED_MAX = 1.05
"""``player_speed_max`` of the default player type, m/cycle"""
DASH_POWER_RATE = 0.006
"""``dash_power_rate``: m/cycle² of push per unit of dash power"""
SIDE_DASH_RATE = 0.4
"""``side_dash_rate``: the push's share for a dash at 90 degrees off the body"""
BACK_DASH_RATE = 0.7
"""``back_dash_rate``: the push's share for a dash at 180 degrees off the body"""
INERTIA_MOMENT = 5.0
"""``inertia_moment``: a turn is divided by ``1 + inertia_moment * speed``"""
STEP = 0.1
"""metres between the points of a way that are looked at"""
EFFORTS = (1.0, 0.5)
"""the shares of a dash's full push the check assumes (a tired robot pushes less)"""
POWERS = (100.0, 50.0)
DIRECTIONS = tuple(range(-180, 180, 15))
_COMMAND = re.compile(r"\((dash|turn|kick)((?: [-+0-9.e]+)*)\)")


def _dir_rate(direction: float) -> float:
    """rcssserver's share of a dash's push at ``direction`` degrees off the body."""
    d = abs(direction)
    if d > 90.0:
        return BACK_DASH_RATE - (BACK_DASH_RATE - SIDE_DASH_RATE) * (1.0 - (d - 90.0) / 90.0)
    return SIDE_DASH_RATE + (1.0 - SIDE_DASH_RATE) * (1.0 - d / 90.0)


def dash_push(power: float, direction: float, body: float) -> tuple[float, float]:
    """The acceleration of ``(dash power direction)`` for a body facing ``body`` degrees.

    >>> x, y = dash_push(100.0, 0.0, 0.0); round(x, 3), round(y, 3)
    (0.6, 0.0)
    >>> x, y = dash_push(100.0, 180.0, 90.0); round(x, 3) + 0.0, round(y, 3)
    (0.0, -0.42)
    >>> dash_push(-100.0, 0.0, 0.0)  # min_dash_power is 0: a negative power does nothing
    (0.0, 0.0)
    """
    power = max(0.0, min(100.0, power))
    direction = max(-180.0, min(180.0, direction))
    size = abs(power) * _dir_rate(direction) * DASH_POWER_RATE
    a = math.radians(body + direction)
    return (size * math.cos(a), size * math.sin(a))


def _velocity(s: Situation, push: tuple[float, float]) -> tuple[float, float]:
    ux, uy = s.me.vx + push[0], s.me.vy + push[1]
    speed = math.hypot(ux, uy)
    if speed > PLAYER_SPEED_MAX:
        ux, uy = ux * PLAYER_SPEED_MAX / speed, uy * PLAYER_SPEED_MAX / speed
    return ux, uy


def coasting_way(s: Situation, push: tuple[float, float] = (0.0, 0.0)
                 ) -> tuple[tuple[float, float], tuple[float, float]]:
    """Where the robot is, and where it stops if it is pushed by ``push`` now and never again."""
    ux, uy = _velocity(s, push)
    reach = 1.0 / (1.0 - PLAYER_DECAY)
    return (s.me.x, s.me.y), (s.me.x + ux * reach, s.me.y + uy * reach)


def intrusion(pitch: HalfField, start: tuple[float, float], end: tuple[float, float],
              here: int, blocked: Set[int], *, step: float = STEP) -> float:
    """Metres of the straight way from ``start`` to ``end`` inside ``blocked`` homes other
    than ``here``, looked at every ``step`` metres (the end included).

    >>> from etkb.mapping.geometry import RCSS
    >>> intrusion(RCSS, (5.0, -25.0), (30.0, -25.0), 13, {9}) > 12.0
    True
    >>> intrusion(RCSS, (5.0, -25.0), (30.0, -25.0), 13, {1})
    0.0
    """
    first = cell_of(pitch, *onto(pitch, *start))
    if first == cell_of(pitch, *onto(pitch, *end)) and (first == here or first not in blocked):
        return 0.0  # a home is a rectangle: a way that ends in the home it starts in stays there
    d = math.hypot(end[0] - start[0], end[1] - start[1])
    n = max(1, math.ceil(d / step))
    inside = 0
    for k in range(1, n + 1):
        x, y = onto(pitch, start[0] + (end[0] - start[0]) * k / n,
                    start[1] + (end[1] - start[1]) * k / n)
        cell = cell_of(pitch, x, y)
        inside += cell != here and cell in blocked
    return inside * d / n


def _parse(command: str) -> tuple[str, list[float]] | None:
    m = _COMMAND.fullmatch(command)
    if m is None:
        return None
    return m.group(1), [float(v) for v in m.group(2).split()]


def _meant(s: Situation, kind: str, args: list[float]) -> float:
    """The heading, in radians, the command means to go."""
    if kind == "dash":
        px, py = dash_push(args[0], args[1] if len(args) > 1 else 0.0, s.me.body)
        return math.atan2(py, px)
    if kind == "turn":
        speed = math.hypot(s.me.vx, s.me.vy)
        return math.radians(s.me.body + (args[0] if args else 0.0)
                            / (1.0 + INERTIA_MOMENT * speed))
    return math.atan2(s.ball[1] - s.me.y, s.ball[0] - s.me.x)  # a kick: keep with the ball


def _push_of(s: Situation, kind: str, args: list[float]) -> tuple[float, float]:
    if kind == "dash":
        return dash_push(args[0], args[1] if len(args) > 1 else 0.0, s.me.body)
    return (0.0, 0.0)


def _worst(s: Situation, push: tuple[float, float], pitch: HalfField, here: int,
           blocked: Set[int], noise: float) -> float:
    worst = 0.0
    for e in EFFORTS:
        start, end = coasting_way(s, (push[0] * e, push[1] * e))
        ends = [end]
        if noise > 0.0:
            r = noise * math.hypot(end[0] - start[0], end[1] - start[1])
            ends += [(end[0] + dx, end[1] + dy) for dx in (-r, r) for dy in (-r, r)]
        worst = max(worst, *(intrusion(pitch, start, e_, here, blocked) for e_ in ends))
    return worst


def guard(command: str, s: Situation, pitch: HalfField, blocked: Set[int], *,
          noise: float = 0.0) -> tuple[str, bool]:
    """``command``, or the dash that replaces it (see the module doc); True when replaced.

    ``blocked``: the homes the robot must not enter (the rivals' homes but the ball's).
    ``noise``: the server's ``player_rand`` (0 with noise off). A command that is not a
    dash, a turn or a kick is left alone.
    """
    number(noise, "noise", low=0, high=1, high_open=True)
    parsed = _parse(command)
    if parsed is None:
        return command, False
    kind, args = parsed
    x, y = onto(pitch, s.me.x, s.me.y)
    here = cell_of(pitch, x, y)
    push = _push_of(s, kind, args)
    if _worst(s, push, pitch, here, blocked, noise) == 0.0:
        return command, False
    meant = _meant(s, kind, args)
    mx, my = math.cos(meant), math.sin(meant)
    # Coasting on while the body turns the way meant, then every dash, in that order
    # on a tie: the least way into an occupied home first, then the most way meant.
    off = (math.degrees(meant) - s.me.body + 180.0) % 360.0 - 180.0
    moment = max(-180.0, min(180.0, off * (1.0 + INERTIA_MOMENT * math.hypot(s.me.vx, s.me.vy))))
    candidates = [(f"(turn {moment:.1f})", (0.0, 0.0))] + [
        (f"(dash {power:.0f} {direction:d})", dash_push(power, direction, s.me.body))
        for power in POWERS for direction in DIRECTIONS]
    best: tuple[float, float] | None = None
    chosen = command
    for candidate, p in candidates:
        ux, uy = _velocity(s, p)
        key = (_worst(s, p, pitch, here, blocked, noise), -(ux * mx + uy * my))
        if best is None or key < best:
            best, chosen = key, candidate
    return chosen, True

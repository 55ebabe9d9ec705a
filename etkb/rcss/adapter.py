"""The simulator's world as the knowledge base reads it, and its decisions kept until done.

Each cycle :meth:`Adapter.read` turns the trainer's ground truth (``see_global``, the
left team's frame, which is the half field's frame: see :mod:`etkb.mapping.geometry`)
into a :class:`~etkb.match.deciders.View`: the place homes of the robot, the ball
and the rivals through the project's mapper (the grid by default), possession
(the ball within the robot's kickable distance), and the robot read as beside the
ball when it stands on the ball's home (:func:`etkb.control.read_robot_home`).

:class:`Plan` keeps a decision until it is carried out or no longer valid. Deciding
afresh every cycle loops in the continuous world: a diagonal walk clips a third
home, the walk from 9 toward 6 passes through 10, and each clipped home brings a
new decision that sends the robot back. A plan ends when

- a walk reaches its home (or the robot gets next to the ball, when it was walking
  to reach it), a dribble brings the ball into its home, a shot is kicked;
- its target home fills with a rival, the ball leaves the home it was in when the
  plan was made (a walk), the robot loses the ball (a dribble), or it has run for
  ``max_age`` cycles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control import BallTrack, StickyReading, read_robot_home
from ..mapping.geometry import RCSS, HalfField
from ..mapping.grid import GridMapper, Mapper
from ..match.deciders import Choice, View
from .protocol import GlobalPlayer, SeeGlobal

__all__ = ["Adapter", "Plan", "Situation", "KICKABLE"]

KICKABLE = 0.3 + 0.085 + 0.7
"""player_size + ball_size + kickable_margin of rcssserver's default player type, metres"""


@dataclass(frozen=True, slots=True)
class Situation:
    """One cycle of the world, in metres and in place homes."""

    time: int
    me: GlobalPlayer
    ball: tuple[float, float, float, float]
    """x, y, vx, vy"""
    rivals: tuple[GlobalPlayer, ...]
    """every other player on the field"""
    view: View
    robot_home: int
    """the robot's own mapped home (the view's ``robot`` is the read one)"""
    rival_homes: tuple[int, ...]
    ball_dist: float


class Adapter:
    """Maps the trainer's ``see_global`` for our player (``team``, ``unum``)."""

    def __init__(self, team: str, unum: int = 1, *, mapper: Mapper | None = None,
                 pitch: HalfField = RCSS, kickable: float = KICKABLE,
                 sticky: bool = False) -> None:
        self.team = team
        self.unum = unum
        self.pitch = pitch
        self.field = pitch.grid
        self.mapper: Mapper = mapper if mapper is not None else GridMapper(pitch, outside="clip")
        self.centres = [pitch.centre(h) for h in self.field.homes]
        self.kickable = kickable
        self.track = BallTrack()
        self.sticky = StickyReading() if sticky else None
        """the navigation mode's reading of the robot on the ball's home, kept while it
        stays there (:class:`etkb.control.StickyReading`); ``None`` in the paper mode"""

    def reset(self) -> None:
        """A new episode: forget the ball's way."""
        self.track.reset()
        if self.sticky is not None:
            self.sticky.reset()

    def read(self, world: SeeGlobal) -> Situation:
        """The cycle's situation; ``ValueError`` if our player or the ball is missing."""
        me = world.player(self.team, self.unum)
        if me is None:
            raise ValueError(f"world must show player {self.team} {self.unum}, "
                             f"actual players: {[(p.team, p.unum) for p in world.players]}")
        if world.ball is None:
            raise ValueError("world must show the ball, actual value: no ball")
        b = world.ball
        # Every other player is an obstacle (rivals, and teammates if any), as in the
        # own match; a nameless slot (a bare reconnect) is no one.
        rivals = tuple(p for p in world.players
                       if p.team and not (p.team == self.team and p.unum == self.unum))
        points = [(me.x, me.y), (b.x, b.y), *((r.x, r.y) for r in rivals)]
        homes = _homes(self.mapper, self._onto(points))
        robot_home, ball_home = homes[0], homes[1]
        rival_homes = tuple(homes[2:])
        self.track.update(ball_home)
        dist = math.hypot(me.x - b.x, me.y - b.y)
        has_ball = dist <= self.kickable
        robot = robot_home
        if robot == ball_home and self.sticky is not None:
            robot = self.sticky.read(self.field, self.centres, ball_home, x=me.x, y=me.y,
                                     carrier=has_ball, ball_from=self.track.came_from)
        elif robot == ball_home:
            robot = read_robot_home(self.field, self.centres, ball_home, x=me.x, y=me.y,
                                    carrier=has_ball, ball_from=self.track.came_from)
        elif self.sticky is not None:
            self.sticky.reset()
        occupied = tuple(sorted({h for h in rival_homes if h != robot and h != ball_home}))
        view = View(robot, ball_home, occupied, (me.x, me.y), (b.x, b.y), has_ball)
        return Situation(world.time, me, (b.x, b.y, b.vx, b.vy), rivals, view, robot_home,
                         rival_homes, dist)

    def _onto(self, points: list[tuple[float, float]]) -> np.ndarray:
        # The own half and beyond the lines map onto the half field's border homes.
        xy = np.asarray(points, dtype=np.float64)
        half = self.pitch.width / 2
        np.clip(xy[:, 0], 0.0, self.pitch.length, out=xy[:, 0])
        np.clip(xy[:, 1], -half, half, out=xy[:, 1])
        return xy


def _homes(mapper: Mapper, xy: np.ndarray) -> list[int]:
    fast = getattr(mapper, "homes", None)
    if fast is not None:
        out: list[int] = fast(xy).tolist()
        return out
    return [int(h) for h in mapper.map(xy)[0]]


@dataclass
class Plan:
    """A decision being carried out (see the module doc)."""

    choice: Choice
    made: int
    """the cycle it was made"""
    robot: int
    ball: int
    occupied: tuple[int, ...]
    kicked: bool = False
    """a shot: the kick has been sent"""

    def finished(self, s: Situation, max_age: int) -> str | None:
        """Why the plan is over in situation ``s`` (``None``: keep carrying it out)."""
        c, v = self.choice, s.view
        if s.time - self.made >= max_age:
            return "too old"
        if c.kind == "move":
            if c.robot_to is None or v.robot == c.robot_to or s.robot_home == c.robot_to:
                return "reached"
            if v.ball != self.ball:
                return "the ball moved"
            if c.robot_to in s.rival_homes:
                return "target taken"
            if v.has_ball:
                return "on the ball"
            return None
        if c.kind == "dribble":
            if c.ball_to is not None and v.ball == c.ball_to:
                return "reached"
            if c.ball_to is not None and c.ball_to in s.rival_homes:
                return "target taken"
            if s.ball_dist > 4.0:
                return "lost the ball"
            return None
        if c.kind == "shoot":
            return "kicked" if self.kicked and s.ball_dist > 2.0 else None
        if c.kind == "chase":
            return "re-aim"  # the straight line re-aims every cycle
        return "hold"  # no legal move: decide again next cycle

"""The simulator's world as the knowledge base reads it, and its decisions kept until done.

Each cycle :meth:`Adapter.read` turns the trainer's ground truth (``see_global``, the
left team's frame, which is the half field's frame: see :mod:`etkb.mapping.geometry`)
into a :class:`~etkb.policy.View`: the place homes of the robot, the ball
and the rivals through the project's mapper (the grid by default), possession
(the ball within the robot's kickable distance), and the robot read as beside the
ball when it stands on the ball's home (:func:`etkb.control.read_robot_home`).

:class:`Plan` keeps a decision until it is carried out or no longer valid: the
policy's :class:`~etkb.policy.Commitment` under the simulator's rules
(``COMMITMENTS["rcss"]``: a dribble ends with the ball more than 4 m away, a
decision is taken again after ``max_age`` cycles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..control import BallTrack, StickyReading, read_robot_home
from ..mapping.geometry import RCSS, HalfField
from ..mapping.grid import GridMapper, Mapper, mapped_homes
from ..policy import COMMITMENTS, Commitment, View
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
        homes = mapped_homes(self.mapper, self.pitch.onto(points))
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


class Plan(Commitment):
    """A decision being carried out: a :class:`~etkb.policy.Commitment` read off a
    :class:`Situation` (see the module doc)."""

    def finished(self, s: Situation, max_age: int = COMMITMENTS["rcss"].max_age) -> str | None:
        """Why the plan is over in situation ``s`` (``None``: keep carrying it out)."""
        rules = COMMITMENTS["rcss"]
        if max_age != rules.max_age:
            rules = replace(rules, max_age=max_age)
        v = s.view
        return self.over(s.time, rules, robot=v.robot, robot_home=s.robot_home, ball=v.ball,
                         has_ball=v.has_ball, taken=s.rival_homes, ball_dist=s.ball_dist)

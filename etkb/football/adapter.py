"""The game as the knowledge base reads it: a frame in metres turned into a view in homes.

Each step :meth:`Adapter.read` maps the frame (:mod:`etkb.football.observation`)
onto the place homes of the attacked half through the project's mapper (the grid by
default, or a clustering mapper fitted on any field the rules name):

- the robot is the player we control (the game switches it, off the ball, to the
  player nearest the ball; a switch starts its reading afresh), read beside the
  ball when it stands on the ball's home (:func:`etkb.control.read_robot_home`, or
  the sticky reading of the navigation mode, :class:`etkb.control.StickyReading`);
- the ball's home; a ball or a robot in our own half is read on the halfway line's
  homes (the rules know only the attacked half);
- every other player standing on the attacked half occupies its home (their players
  and ours alike, as in the other worlds); players in our own half occupy nothing;
- possession is the game's: our controlled player owns the ball.

The view's ``rivals`` are their players but the keeper, ``keeper`` is theirs, and
``obstacles`` every other player on the attacked half but the keeper.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..control import BallTrack, StickyReading, cell_of, onto, read_robot_home
from ..mapping.geometry import HalfField
from ..mapping.grid import GridMapper, Mapper, mapped_homes
from ..policy import View
from .observation import FOOTBALL, KEEPER_ROLE, Frame

__all__ = ["Adapter", "Situation"]


@dataclass(frozen=True, slots=True)
class Situation:
    """One step of the game, in metres and in place homes."""

    step: int
    frame: Frame
    view: View
    robot_home: int
    """the robot's own mapped home (the view's ``robot`` is the read one)"""
    rival_homes: tuple[int, ...]
    """the homes of their players on the attacked half (the keeper's too)"""
    mate_homes: tuple[int, ...]
    """the homes of our other players on the attacked half"""
    ball_dist: float

    @property
    def taken(self) -> frozenset[int]:
        """Every home another player stands in."""
        return frozenset(self.rival_homes) | frozenset(self.mate_homes)


class Adapter:
    """Reads frames of the game for the knowledge base (see the module doc)."""

    def __init__(self, pitch: HalfField = FOOTBALL, *, mapper: Mapper | None = None,
                 sticky: bool = False) -> None:
        self.pitch = pitch
        self.field = pitch.grid
        self.mapper: Mapper = mapper if mapper is not None else GridMapper(pitch, outside="clip")
        # The grid's own homes, a handful of points a step: cell_of on the clipped point
        # is the grid mapper's rule in floats, without an array's overhead.
        self._grid = mapper is None
        self.centres = [pitch.centre(h) for h in self.field.homes]
        self.track = BallTrack()
        self.sticky = StickyReading() if sticky else None
        self._active: int | None = None

    def reset(self) -> None:
        """A new episode: forget the ball's way and the robot's reading."""
        self.track.reset()
        if self.sticky is not None:
            self.sticky.reset()
        self._active = None

    def read(self, frame: Frame, step: int = 0) -> Situation:
        """The step's situation."""
        if frame.active != self._active:
            self._active = frame.active
            if self.sticky is not None:
                self.sticky.reset()
        me, ball = frame.me, frame.ball_xy
        # Players on the attacked half only: one in our own half stands on no home.
        theirs = [(p, r) for p, r in zip(frame.theirs, frame.their_roles, strict=True)
                  if p[0] >= 0.0]
        mates = [p for i, p in enumerate(frame.ours) if i != frame.active and p[0] >= 0.0]
        points = [me, ball, *(p for p, _ in theirs), *mates]
        if self._grid:
            homes = [cell_of(self.pitch, *onto(self.pitch, x, y)) for x, y in points]
        else:
            homes = mapped_homes(self.mapper, self.pitch.onto(points))
        robot_home, ball_home = homes[0], homes[1]
        rival_homes = tuple(homes[2:2 + len(theirs)])
        mate_homes = tuple(homes[2 + len(theirs):])
        self.track.update(ball_home)
        has_ball = frame.we_have_ball
        robot = robot_home
        if robot == ball_home and self.sticky is not None:
            robot = self.sticky.read(self.field, self.centres, ball_home, x=me[0], y=me[1],
                                     carrier=has_ball, ball_from=self.track.came_from)
        elif robot == ball_home:
            robot = read_robot_home(self.field, self.centres, ball_home, x=me[0], y=me[1],
                                    carrier=has_ball, ball_from=self.track.came_from)
        elif self.sticky is not None:
            self.sticky.reset()
        others = set(rival_homes) | set(mate_homes)
        occupied = tuple(sorted(h for h in others if h != robot and h != ball_home))
        keeper = next((p for p, r in theirs if r == KEEPER_ROLE), None)
        rivals = tuple(p for p, r in theirs if r != KEEPER_ROLE)
        view = View(robot, ball_home, occupied, me, ball, has_ball,
                    obstacles=rivals + tuple(mates), rivals=rivals, keeper=keeper)
        return Situation(step, frame, view, robot_home, rival_homes, mate_homes,
                         frame.ball_distance)

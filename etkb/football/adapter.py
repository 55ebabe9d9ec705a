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

import math
from collections.abc import Callable
from dataclasses import dataclass

from ..control import BallTrack, StickyReading, read_robot_home
from ..mapping.geometry import HalfField
from ..mapping.grid import GridMapper, Mapper, mapped_homes
from ..policy import View
from .observation import FOOTBALL, KEEPER_ROLE, Frame

__all__ = ["Adapter", "Situation", "grid_home"]


@dataclass(slots=True)
class Situation:
    """One step of the game, in metres and in place homes (built afresh every step and not
    changed after; not frozen, as :class:`~etkb.football.observation.Frame`)."""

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
    taken: frozenset[int]
    """every home another player stands in (the rivals' and the mates')"""


class Adapter:
    """Reads frames of the game for the knowledge base (see the module doc)."""

    def __init__(self, pitch: HalfField = FOOTBALL, *, mapper: Mapper | None = None,
                 sticky: bool = False) -> None:
        self.pitch = pitch
        self.field = pitch.grid
        self.mapper: Mapper = mapper if mapper is not None else GridMapper(pitch, outside="clip")
        # The grid's own homes, a handful of points a step: the grid mapper's rule in
        # floats (cell_of on the clipped point), without an array's overhead.
        self._grid = mapper is None
        self._home = grid_home(pitch)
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
        keeper = None
        rivals: list[tuple[float, float]] = []
        rival_homes: list[int] = []
        mates: list[tuple[float, float]] = []
        mate_homes: list[int] = []
        if self._grid:
            home = self._home
            robot_home, ball_home = home(*me), home(*ball)
            for p, r in zip(frame.theirs, frame.their_roles, strict=True):
                if p[0] >= 0.0:
                    rival_homes.append(home(*p))
                    if r == KEEPER_ROLE and keeper is None:
                        keeper = p
                    elif r != KEEPER_ROLE:
                        rivals.append(p)
            for i, p in enumerate(frame.ours):
                if i != frame.active and p[0] >= 0.0:
                    mates.append(p)
                    mate_homes.append(home(*p))
        else:
            theirs = [(p, r) for p, r in zip(frame.theirs, frame.their_roles, strict=True)
                      if p[0] >= 0.0]
            mates = [p for i, p in enumerate(frame.ours) if i != frame.active and p[0] >= 0.0]
            homes = mapped_homes(self.mapper, self.pitch.onto(
                [me, ball, *(p for p, _ in theirs), *mates]))
            robot_home, ball_home = homes[0], homes[1]
            rival_homes = homes[2:2 + len(theirs)]
            mate_homes = homes[2 + len(theirs):]
            keeper = next((p for p, r in theirs if r == KEEPER_ROLE), None)
            rivals = [p for p, r in theirs if r != KEEPER_ROLE]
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
        taken = frozenset(rival_homes).union(mate_homes)
        occupied = tuple(sorted(h for h in taken if h != robot and h != ball_home))
        them = tuple(rivals)
        mates_on = tuple(sorted({h for h in mate_homes if h != robot and h != ball_home}))
        view = View(robot, ball_home, occupied, me, ball, has_ball,
                    obstacles=them + tuple(mates), rivals=them, keeper=keeper,
                    teammates=mates_on)
        return Situation(step, frame, view, robot_home, tuple(rival_homes), tuple(mate_homes),
                         math.hypot(me[0] - ball[0], me[1] - ball[1]), taken)


def grid_home(pitch: HalfField) -> Callable[[float, float], int]:
    """The home of ``pitch``'s grid a point stands in, clipped onto the half field first:
    :func:`etkb.control.cell_of` of :func:`etkb.control.onto`, the pitch's numbers read
    once (it runs for every player every step).

    >>> home = grid_home(FOOTBALL)
    >>> from etkb.control import cell_of, onto
    >>> [home(x, y) for x, y in ((54.0, 0.0), (-3.0, 40.0), (20.0, -10.0))] == [
    ...     cell_of(FOOTBALL, *onto(FOOTBALL, x, y)) for x, y in ((54.0, 0.0), (-3.0, 40.0),
    ...                                                           (20.0, -10.0))]
    True
    """
    length, half = pitch.length, pitch.width / 2
    cl, cw = pitch.cell_length, pitch.cell_width
    width, last_row, last_col = pitch.grid.width, pitch.grid.height - 1, pitch.grid.width - 1

    def home(x: float, y: float) -> int:
        x = 0.0 if x < 0.0 else length if x > length else x
        y = -half if y < -half else half if y > half else y
        row, col = int((length - x) / cl), int((y + half) / cw)
        return (last_row if row > last_row else row) * width + (
            last_col if col > last_col else col) + 1

    return home

"""Where a robot standing on the ball's place home is read as standing.

The discrete model never has a robot and the ball in one home; the continuous
world often does (a robot on the ball is in the ball's home). The reading, shared
by the own match and the simulator client:

- the **carrier** stands in the ball's previous home, if that is a neighbour of
  the ball's home: in the discrete model a dribble puts the ball in a new home and
  leaves the robot in the ball's old one;
- any other robot (or the carrier before the ball has moved) stands in the
  neighbour of the ball's home whose centre is nearest to it.

Either way it is next to the ball, as a robot about to dribble is. The own match's
``on-ball`` lever (:mod:`etkb.match.navigation`) reads a carrier of the second kind
(:func:`carried_in` false: it has just taken the ball) as on the ball first (``robot B
ball B``, a condition of the trace language with its own rules) and falls back to
this reading where no rule of the robot on the ball's home gives a move. The
carrier that brought the ball from a neighbour keeps the first reading: it is
where the discrete model's dribble (or joint) left it, and reading it on the ball
would undo the trace it follows.

>>> from etkb.mapping.geometry import RCSS
>>> centres = [RCSS.centre(h) for h in RCSS.grid.homes]
>>> read_robot_home(RCSS.grid, centres, 6, x=40.0, y=-9.0, carrier=True, ball_from=10)
10
>>> read_robot_home(RCSS.grid, centres, 6, x=40.0, y=-9.0, carrier=False, ball_from=10)
2
"""

from __future__ import annotations

from collections.abc import Sequence

from ..field import Field

__all__ = ["read_robot_home", "carried_in", "BallTrack", "StickyReading"]


def carried_in(field: Field, ball_home: int, *, carrier: bool, ball_from: int | None) -> bool:
    """Whether a robot on the ball's home ``ball_home`` is the carrier that brought the
    ball from a neighbour home ``ball_from`` (read there by :func:`read_robot_home`).

    >>> from etkb.field import Field
    >>> carried_in(Field(4, 4), 6, carrier=True, ball_from=7), carried_in(
    ...     Field(4, 4), 6, carrier=True, ball_from=None)
    (True, False)
    """
    return carrier and ball_from is not None and ball_from in field.neighbours(ball_home)


def read_robot_home(field: Field, centres: Sequence[tuple[float, float]], ball_home: int, *,
                    x: float, y: float, carrier: bool, ball_from: int | None) -> int:
    """The home a robot at ``(x, y)`` on the ball's home ``ball_home`` is read as standing in.

    ``centres[h - 1]`` is the centre of home ``h``; ``ball_from`` the ball's previous
    home (``None`` when unknown). Ties between equally near neighbours go to the
    lowest home number.
    """
    if carrier and ball_from is not None and ball_from in field.neighbours(ball_home):
        return ball_from  # carried in (carried_in, written out: it is asked every tick)
    # min(sorted neighbours, key=squared distance), written out: the first nearest
    best, nearest = 0, 0.0
    for h in field.neighbour_list(ball_home):
        cx, cy = centres[h - 1]
        d = (cx - x) ** 2 + (cy - y) ** 2
        if not best or d < nearest:
            best, nearest = h, d
    return best


class BallTrack:
    """The ball's home and the home it came from, updated once per tick or cycle."""

    __slots__ = ("home", "came_from")

    def __init__(self) -> None:
        self.home: int | None = None
        self.came_from: int | None = None

    def update(self, ball_home: int) -> None:
        """Note the ball's home now; a change keeps the old one as ``came_from``."""
        if ball_home != self.home:
            self.came_from, self.home = self.home, ball_home

    def reset(self) -> None:
        """A new attack or episode: nothing is known of the ball's way."""
        self.home = self.came_from = None


class StickyReading:
    """The reading of a robot on the ball's home, kept while nothing it rests on changes.

    :func:`read_robot_home` alone reads a robot afresh every tick, and in the
    continuous world the reading can flip while the robot stands still in the ball's
    home: the carrier creeping along the line where two neighbours' centres are
    equally near (seed 174 of the own match: read in 14, then in 11, then in 14 ...),
    each reading bringing a rule that sends the ball the other way. A sticky reading
    keeps the first reading while the robot stays on the ball's home, the ball stays
    in its home and the robot keeps (or keeps not having) the ball; then it reads
    afresh. One per robot; :meth:`reset` at a kick-off.

    >>> from etkb.mapping.geometry import RCSS
    >>> centres = [RCSS.centre(h) for h in RCSS.grid.homes]
    >>> s = StickyReading()
    >>> s.read(RCSS.grid, centres, 10, x=19.0, y=-5.2, carrier=True, ball_from=None)
    14
    >>> s.read(RCSS.grid, centres, 10, x=19.5, y=-4.8, carrier=True, ball_from=None)
    14
    >>> read_robot_home(RCSS.grid, centres, 10, x=19.5, y=-4.8, carrier=True, ball_from=None)
    11
    """

    __slots__ = ("_key", "_home")

    def __init__(self) -> None:
        self._key: tuple[int, bool] | None = None
        self._home = 0

    def reset(self) -> None:
        """Forget the reading (a new attack, or the robot left the ball's home)."""
        self._key = None

    def read(self, field: Field, centres: Sequence[tuple[float, float]], ball_home: int, *,
             x: float, y: float, carrier: bool, ball_from: int | None) -> int:
        """:func:`read_robot_home`, or the reading kept from the ticks before."""
        key = (ball_home, carrier)
        if key != self._key:
            self._key = key
            self._home = read_robot_home(field, centres, ball_home, x=x, y=y, carrier=carrier,
                                         ball_from=ball_from)
        return self._home

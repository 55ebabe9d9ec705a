"""Where a robot standing on the ball's place home is read as standing.

The discrete model never has a robot and the ball in one home; the continuous
world often does (a robot on the ball is in the ball's home). The reading, shared
by the own match and the simulator client:

- the **carrier** stands in the ball's previous home, if that is a neighbour of
  the ball's home: in the discrete model a dribble puts the ball in a new home and
  leaves the robot in the ball's old one;
- any other robot (or the carrier before the ball has moved) stands in the
  neighbour of the ball's home whose centre is nearest to it.

Either way it is next to the ball, as a robot about to dribble is.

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

__all__ = ["read_robot_home", "BallTrack"]


def read_robot_home(field: Field, centres: Sequence[tuple[float, float]], ball_home: int, *,
                    x: float, y: float, carrier: bool, ball_from: int | None) -> int:
    """The home a robot at ``(x, y)`` on the ball's home ``ball_home`` is read as standing in.

    ``centres[h - 1]`` is the centre of home ``h``; ``ball_from`` the ball's previous
    home (``None`` when unknown). Ties between equally near neighbours go to the
    lowest home number.
    """
    neighbours = field.neighbours(ball_home)
    if carrier and ball_from is not None and ball_from in neighbours:
        return ball_from
    return min(sorted(neighbours), key=lambda h: (centres[h - 1][0] - x) ** 2
               + (centres[h - 1][1] - y) ** 2)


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

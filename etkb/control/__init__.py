"""Continuous-world control shared by the own match and the simulator: reading and steering.

Both worlds carry out the engine's decisions the same way (:mod:`.reading`: where a
robot standing on the ball's home is read as standing; :mod:`.steering`: walking to
a home's centre around occupied homes; :mod:`.aims`: the point a dribble or a shot
goes for; :mod:`.geometry`: occupancy, a clear line and a contested ball from
positions, for the navigation mode).
"""

from .aims import carry_position, shot_aim, target_point
from .geometry import (
                       contested,
                       evasive_point,
                       geometric_blocked,
                       line_clear,
                       point_segment_distance,
)
from .reading import BallTrack, StickyReading, carried_in, read_robot_home
from .steering import TURNS, cell_of, onto, steer

__all__ = ["BallTrack", "StickyReading", "carried_in", "read_robot_home", "TURNS", "cell_of",
           "onto", "steer", "carry_position", "shot_aim", "target_point", "contested",
           "geometric_blocked", "line_clear", "point_segment_distance", "evasive_point"]

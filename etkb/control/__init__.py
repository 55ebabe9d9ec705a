"""Continuous-world control shared by the own match and the simulator: reading and steering.

Both worlds carry out the engine's decisions the same way (:mod:`.reading`: where a
robot standing on the ball's home is read as standing; :mod:`.steering`: walking to
a home's centre around occupied homes; :mod:`.aims`: the point a dribble or a shot
goes for).
"""

from .aims import carry_position, shot_aim, target_point
from .reading import BallTrack, read_robot_home
from .steering import TURNS, cell_of, onto, steer

__all__ = ["BallTrack", "read_robot_home", "TURNS", "cell_of", "onto", "steer",
           "carry_position", "shot_aim", "target_point"]

"""The scripted baseline: run at the ball, dribble at the goal, shoot inside 0.3 of it.

The simplest player anyone would write for the academy (the issue's "scripted
runner"): off the ball it runs at the ball; with it, it carries the ball straight at
the goal centre and shoots once the ball is within :data:`SHOT_RANGE` of the goal
centre in the game's own units (about 16 m straight in front of the goal). It reads
no home and avoids nobody.

>>> from etkb.policy import View
>>> s = ScriptedDecider()
>>> s.choose(View(9, 6, (), (20.0, 0.0), (30.0, 0.0), False)).kind
'chase'
>>> s.choose(View(9, 6, (), (30.0, 0.0), (30.0, 0.0), True)).kind
'dribble'
>>> s.choose(View(2, 3, (), (45.0, 0.0), (45.0, 0.0), True)).kind
'shoot'
"""

from __future__ import annotations

import math

from ..policy import Choice, DeciderBase, View
from .observation import FOOTBALL, X_METRES, Y_METRES

__all__ = ["ScriptedDecider", "SHOT_RANGE"]

SHOT_RANGE = 0.3
"""the ball this near the goal centre, in the game's units, is shot"""


class ScriptedDecider(DeciderBase):
    """See the module doc."""

    name = "scripted"
    avoids_occupied = False

    def __init__(self, goal: tuple[float, float] = FOOTBALL.goal_centre) -> None:
        self.goal = goal

    def choose(self, view: View) -> Choice:
        if not view.has_ball:
            return Choice("chase", rule="scripted", note="run at the ball")
        bx, by = view.ball_position
        gap = math.hypot((self.goal[0] - bx) / X_METRES, (self.goal[1] - by) / Y_METRES)
        if gap <= SHOT_RANGE:
            return Choice("shoot", point=self.goal, rule="scripted",
                          note=f"within {SHOT_RANGE:g} of the goal: shoot")
        return Choice("dribble", point=self.goal, rule="scripted",
                      note="carry the ball straight at the goal")

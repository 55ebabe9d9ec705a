"""The two sides of the pitch: the world as our team sees it, whichever side it plays on.

The trainer's ``see_global`` and its ``move`` commands are in the left team's frame.
A team on the right attacks the goal at ``x = -52.5``. etkb reads the pitch as the
left team does (it attacks ``x = +52.5``, :mod:`etkb.mapping.geometry`), so for a
player on the right every position is turned half a turn about the centre spot:
``(x, y)`` becomes ``(-x, -y)``, a velocity the same, a body angle ``+ 180`` degrees.
A half turn is a rotation, not a reflection: every angle the player measures from its
own body (its ``turn``, ``dash`` and ``kick`` directions) is the same in both frames.

>>> from etkb.rcss.protocol import parse
>>> w = mirrored(parse(b'(see_global 3 ((g l) -52.5 0) ((b) -40 5 1 0)'
...                    b' ((p "ETKB" 1) -30 2 0.5 0 170 10))'))
>>> w.ball, w.players[0].x, w.players[0].body, sorted(w.goals)
(GlobalObject(x=40.0, y=-5.0, vx=-1.0, vy=-0.0), 30.0, -10.0, ['r'])
>>> to_server(10.0, 4.0, 90.0)
(-10.0, -4.0, -90.0)
"""

from __future__ import annotations

from dataclasses import replace

from .protocol import GlobalObject, SeeGlobal

__all__ = ["mirrored", "to_server", "turned", "SIDES"]

SIDES = ("l", "r")


def turned(angle: float) -> float:
    """``angle + 180`` degrees, in the server's range (-180, 180]."""
    a = (angle + 180.0) % 360.0
    return a - 360.0 if a > 180.0 else a


def mirrored(world: SeeGlobal) -> SeeGlobal:
    """``world`` turned half a turn: the right team's view in the left team's frame."""
    ball = world.ball
    if ball is not None:
        ball = GlobalObject(-ball.x, -ball.y, -ball.vx, -ball.vy)
    players = tuple(replace(p, x=-p.x, y=-p.y, vx=-p.vx, vy=-p.vy, body=turned(p.body))
                    for p in world.players)
    goals = {("r" if side == "l" else "l"): GlobalObject(-g.x, -g.y)
             for side, g in world.goals.items()}
    return SeeGlobal(world.time, ball, players, goals)


def to_server(x: float, y: float, body: float = 0.0) -> tuple[float, float, float]:
    """A place and facing in our frame, for the right team, in the server's frame."""
    return (0.0 - x, 0.0 - y, turned(body))  # 0.0 - 0.0 is 0.0, where -0.0 would print "-0"

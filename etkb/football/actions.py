"""The game's actions, and a command turned into the one action a step takes.

The game takes one action per step from its ``full`` action set (:data:`ACTIONS`,
the order of ``gfootball.env.football_action_set.full_action_set``). The eight
directions, ``sprint`` and ``dribble`` are *sticky*: each stays on until replaced or
released, and the observation says which are on (``sticky_actions``, in the order of
:data:`STICKY`). A :class:`Command` says what the player should be doing (run in a
direction, sprinting or not, keeping the ball close or not, kicking); :func:`action`
picks the step's action that brings the sticky state nearer to it: first the
direction, then sprint, then dribble, and a kick once the player faces its way.

>>> direction_of(1.0, 0.0), direction_of(0.0, 1.0), direction_of(-1.0, -1.0)
('right', 'bottom', 'top_left')
>>> ACTIONS[action(Command("right", sprint=True), sticky=(0,) * 13)]
'right'
>>> ACTIONS[action(Command("right", sprint=True), sticky=(0, 0, 0, 0, 1) + (0,) * 8)]
'sprint'
>>> ACTIONS[action(Command("top_right", kick="shot"), sticky=(0, 0, 0, 1) + (0,) * 9)]
'shot'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

__all__ = ["ACTIONS", "DIRECTIONS", "STICKY", "KICKS", "Command", "action", "direction_of",
           "index", "Kick"]

ACTIONS: tuple[str, ...] = (
    "idle", "left", "top_left", "top", "top_right", "right", "bottom_right", "bottom",
    "bottom_left", "long_pass", "high_pass", "short_pass", "shot", "sprint",
    "release_direction", "release_sprint", "sliding", "dribble", "release_dribble",
    "builtin_ai", "keeper_rush", "pressure", "team_pressure", "switch", "release_long_pass",
    "release_high_pass", "release_short_pass", "release_shot", "release_keeper_rush",
    "release_sliding", "release_pressure", "release_team_pressure", "release_switch")
"""The game's ``full`` action set, by index."""

DIRECTIONS: tuple[str, ...] = ("right", "bottom_right", "bottom", "bottom_left", "left",
                               "top_left", "top", "top_right")
"""The eight directions by heading, from +x (toward the goal we attack) turning toward +y
(down the screen) in steps of 45 degrees."""

STICKY: tuple[str, ...] = ("left", "top_left", "top", "top_right", "right", "bottom_right",
                           "bottom", "bottom_left", "sprint", "dribble", "keeper_rush",
                           "pressure", "team_pressure")
"""The observation's ``sticky_actions`` of the ``full`` set, in order."""

Kick = Literal["shot", "short_pass", "long_pass", "high_pass"]
KICKS: tuple[str, ...] = ("shot", "short_pass", "long_pass", "high_pass")

_INDEX = {name: i for i, name in enumerate(ACTIONS)}
_FACING = tuple((STICKY.index(d), d) for d in DIRECTIONS)
"""each direction's flag in ``sticky_actions``, in the order of :data:`DIRECTIONS`"""
_SPRINT, _DRIBBLE = STICKY.index("sprint"), STICKY.index("dribble")


def index(name: str) -> int:
    """The action ``name``'s index in the ``full`` set."""
    try:
        return _INDEX[name]
    except KeyError:
        raise ValueError(f"action must be one of {', '.join(ACTIONS)}, "
                         f"actual value: {name!r}") from None


def direction_of(dx: float, dy: float) -> str:
    """The one of the eight directions nearest the heading ``(dx, dy)`` (metres, y down)."""
    if dx == 0 and dy == 0:
        raise ValueError("(dx, dy) must be a heading, actual value: (0, 0)")
    k = round(math.atan2(dy, dx) / (math.pi / 4)) % 8
    return DIRECTIONS[k]


@dataclass(frozen=True, slots=True)
class Command:
    """What the controlled player should be doing (``direction`` ``None``: stand)."""

    direction: str | None = None
    sprint: bool = False
    dribble: bool = False
    kick: Kick | None = None
    """kick the ball this way once facing ``direction``"""
    builtin: bool = False
    """let the game's own AI play the player this step"""

    def __post_init__(self) -> None:
        if self.direction is not None and self.direction not in DIRECTIONS:
            raise ValueError(f"direction must be one of {', '.join(DIRECTIONS)} or None, "
                             f"actual value: {self.direction!r}")
        if self.kick is not None and self.kick not in KICKS:
            raise ValueError(f"kick must be one of {', '.join(KICKS)} or None, "
                             f"actual value: {self.kick!r}")


def action(command: Command, sticky: tuple[int, ...]) -> int:
    """The step's action (an index of :data:`ACTIONS`) toward ``command`` from the sticky
    state ``sticky`` (the observation's ``sticky_actions``)."""
    if len(sticky) != len(STICKY):
        raise ValueError(f"sticky must hold {len(STICKY)} flags ({', '.join(STICKY)}), "
                         f"actual length: {len(sticky)}")
    if command.builtin:
        return _INDEX["builtin_ai"]
    facing = next((d for i, d in _FACING if sticky[i]), None)
    if command.direction is None:
        if command.kick is not None:
            return _INDEX[command.kick]
        return _INDEX["release_direction"] if facing is not None else _INDEX["idle"]
    if facing != command.direction:
        return _INDEX[command.direction]
    if command.kick is not None:
        return _INDEX[command.kick]
    if command.sprint != bool(sticky[_SPRINT]):
        return _INDEX["sprint" if command.sprint else "release_sprint"]
    if command.dribble != bool(sticky[_DRIBBLE]):
        return _INDEX["dribble" if command.dribble else "release_dribble"]
    return _INDEX[command.direction]

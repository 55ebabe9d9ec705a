"""The game's raw observation, read into one frame in metres on the attacked half.

Google Research Football reports positions in its own units: ``x`` from -1 (our
goal line) to 1 (the goal line we attack), ``y`` from -0.42 (the top touchline on
screen) to 0.42, the goal mouth at ``|y| < 0.044``. The engine keeps metres and
divides by 54.4 along ``x`` and by -83.6 along ``y`` (``X_FIELD_SCALE`` and
``Y_FIELD_SCALE`` of its ``defines.hpp``), so one unit is not the same length both
ways. :func:`metres` undoes that: the attacked half is then a
:class:`~etkb.mapping.geometry.HalfField` of 54.4 m by 70.2 m with a 7.36 m goal
(:data:`FOOTBALL`), in the frame the knowledge base's homes are laid on (``x`` from
the halfway line to the goal line, positive ``y`` on the right of a player facing
the goal, which is down the screen in both).

:func:`read_frame` checks the observation's shape (a ``ValueError`` naming the key)
and keeps what the world adapter needs: every player's place, the ball's, who owns
the ball, the player we control, the game mode, the score and the steps left.

>>> metres(1.0, 0.044)
(54.4, 3.6784)
>>> FOOTBALL.home_of(*metres(0.95, 0.0))
3
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..field import DEFAULT_FIELD, Field
from ..mapping.geometry import HalfField

__all__ = ["X_METRES", "Y_METRES", "FOOTBALL", "Frame", "read_frame", "metres", "pitch_for",
           "GAME_MODES", "KEEPER_ROLE", "OURS", "THEIRS", "NOBODY"]

X_METRES = 54.4
"""metres per unit of the game's ``x`` (the engine's ``X_FIELD_SCALE``)"""
Y_METRES = 83.6
"""metres per unit of the game's ``y`` (the engine's ``-Y_FIELD_SCALE``; both frames have
``y`` down the screen)"""
HALF_WIDTH = 0.42
GOAL_HALF_WIDTH = 0.044


def pitch_for(grid: Field = DEFAULT_FIELD) -> HalfField:
    """The attacked half of the game in metres, with ``grid``'s place homes laid on it."""
    return HalfField(length=X_METRES, width=round(2 * HALF_WIDTH * Y_METRES, 4),
                     goal_width=round(2 * GOAL_HALF_WIDTH * Y_METRES, 4), grid=grid,
                     margin=X_METRES)


FOOTBALL = pitch_for()
"""The game's attacked half on the paper's 4 x 4 homes."""

GAME_MODES = ("normal", "kickoff", "goal_kick", "free_kick", "corner", "throw_in", "penalty")
"""The game's ``game_mode`` values, in order (its ``e_GameMode``)."""
KEEPER_ROLE = 0
"""``e_PlayerRole_GK`` in the observation's ``*_team_roles``"""
OURS, THEIRS, NOBODY = 0, 1, -1
"""``ball_owned_team``: the left team (ours), the right team, no one"""


def metres(x: float, y: float) -> tuple[float, float]:
    """A point of the game's frame in metres on the attacked half's frame."""
    return (round(x * X_METRES, 6), round(y * Y_METRES, 6))


@dataclass(slots=True)
class Frame:
    """One step of the game as our controlled player sees it, positions in metres.

    Read afresh every step and not changed after; not a frozen dataclass, whose every
    field costs a call to set (a fifth of reading the observation)."""

    ours: tuple[tuple[float, float], ...]
    """our team's players, the game's order (index 0 is usually our keeper)"""
    theirs: tuple[tuple[float, float], ...]
    their_roles: tuple[int, ...]
    ball: tuple[float, float, float]
    """x, y in metres and the height z (the game's unit, metres)"""
    ball_direction: tuple[float, float]
    """the ball's move this step, metres"""
    owner_team: int
    """:data:`OURS`, :data:`THEIRS` or :data:`NOBODY`"""
    owner_player: int
    active: int
    """the index in ``ours`` of the player we control"""
    game_mode: int
    score: tuple[int, int]
    steps_left: int
    sticky: tuple[int, ...]
    """the game's sticky actions of our player (:data:`etkb.football.actions.STICKY`)"""

    @property
    def me(self) -> tuple[float, float]:
        """Our controlled player's place."""
        return self.ours[self.active]

    @property
    def ball_xy(self) -> tuple[float, float]:
        return (self.ball[0], self.ball[1])

    @property
    def we_have_ball(self) -> bool:
        """Our controlled player owns the ball."""
        return self.owner_team == OURS and self.owner_player == self.active

    @property
    def keeper(self) -> tuple[float, float] | None:
        """Their keeper's place, if they have one."""
        for p, r in zip(self.theirs, self.their_roles, strict=True):
            if r == KEEPER_ROLE:
                return p
        return None

    @property
    def teammates(self) -> tuple[tuple[float, float], ...]:
        """Our other players but the keeper at index 0 when it is ours."""
        return tuple(p for i, p in enumerate(self.ours) if i != self.active)

    @property
    def ball_distance(self) -> float:
        """Metres from our controlled player to the ball, along the ground."""
        m = self.me
        return math.hypot(m[0] - self.ball[0], m[1] - self.ball[1])

    @property
    def mode(self) -> str:
        return GAME_MODES[self.game_mode] if 0 <= self.game_mode < len(GAME_MODES) else "?"


def _points(obs: Mapping[str, Any], key: str) -> tuple[tuple[float, float], ...]:
    a = _array(obs, key)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"observation[{key!r}] must be an (n, 2) array of finite positions, "
                         f"actual shape: {a.shape}")
    # One pass over the numbers as floats: metres, and a sum that is finite only when
    # every number is (an overflow of finite ones is looked at again, number by number).
    points = tuple([(x * X_METRES, y * Y_METRES) for x, y in a.tolist()])
    if not math.isfinite(sum([x + y for x, y in points])) and not all(
            math.isfinite(v) for p in points for v in p):
        raise ValueError(f"observation[{key!r}] must be an (n, 2) array of finite positions, "
                         f"actual value: {obs[key]!r:.60}")
    return points


def _array(obs: Mapping[str, Any], key: str) -> np.ndarray:
    if key not in obs:
        raise ValueError(f"observation must have {key!r}, actual keys: {sorted(obs)}")
    v = obs[key]
    if type(v) is np.ndarray and v.dtype.kind in "iuf":  # the game's own: read as it is
        return v
    try:
        return np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"observation[{key!r}] must hold numbers, "
                         f"actual value: {obs[key]!r:.60}") from None


def _numbers(obs: Mapping[str, Any], key: str, n: int) -> list[float]:
    """``n`` finite numbers as floats."""
    a = _array(obs, key)
    xs = a.tolist() if a.shape == (n,) else []
    if len(xs) != n or not math.isfinite(sum(xs)) and not all(map(math.isfinite, xs)):
        raise ValueError(f"observation[{key!r}] must be {n} finite numbers, "
                         f"actual value: {obs[key]!r:.60}")
    return [float(x) for x in xs]


def _whole(obs: Mapping[str, Any], key: str) -> tuple[int, ...]:
    """A row of whole numbers (the game's roles and sticky flags)."""
    a = _array(obs, key)
    if a.ndim != 1:
        raise ValueError(f"observation[{key!r}] must be a row of whole numbers, "
                         f"actual shape: {a.shape}")
    return tuple(a.tolist() if a.dtype.kind in "iu" else a.astype(np.int64).tolist())


def _int(obs: Mapping[str, Any], key: str) -> int:
    v = obs.get(key)
    if type(v) is int or isinstance(v, np.integer):  # the game's own: no array to build
        return int(v)
    a = _array(obs, key)
    if a.shape != () or not float(a).is_integer():
        raise ValueError(f"observation[{key!r}] must be a whole number, actual value: "
                         f"{obs[key]!r:.60}")
    return int(a)


def read_frame(obs: Mapping[str, Any]) -> Frame:
    """The frame of one raw observation (the game's per-player dictionary)."""
    if not isinstance(obs, Mapping):
        raise ValueError(f"observation must be a mapping, actual value: {obs!r:.60}")
    ours, theirs = _points(obs, "left_team"), _points(obs, "right_team")
    roles = _whole(obs, "right_team_roles")
    if len(roles) != len(theirs):
        raise ValueError(f"observation['right_team_roles'] must hold one role per player of "
                         f"'right_team' ({len(theirs)}), actual length: {len(roles)}")
    bx, by, bz = _numbers(obs, "ball", 3)
    dx, dy, _ = _numbers(obs, "ball_direction", 3)
    active = _int(obs, "active")
    if not 0 <= active < len(ours):
        raise ValueError(f"observation['active'] must index 'left_team' (0..{len(ours) - 1}), "
                         f"actual value: {active}")
    owner = _int(obs, "ball_owned_team")
    if owner not in (NOBODY, OURS, THEIRS):
        raise ValueError(f"observation['ball_owned_team'] must be -1, 0 or 1, "
                         f"actual value: {owner}")
    score = obs.get("score")
    if not (type(score) is list and len(score) == 2 and type(score[0]) is int
            and type(score[1]) is int):  # the game's own is a list of two ints
        a = _array(obs, "score")
        if a.shape != (2,):
            raise ValueError(f"observation['score'] must be two numbers, "
                             f"actual shape: {a.shape}")
        score = [int(a[0]), int(a[1])]
    return Frame(ours, theirs, roles, (*metres(bx, by), bz), metres(dx, dy), owner,
                 _int(obs, "ball_owned_player"), active, _int(obs, "game_mode"),
                 (score[0], score[1]), _int(obs, "steps_left"),
                 _whole(obs, "sticky_actions"))

"""The game as a Gymnasium environment, for users who train their own agents.

:class:`FootballGym` is a real ``gymnasium.Env`` (not the game's ``gym`` one) over a
scenario of the game, passing ``gymnasium.utils.env_checker.check_env``:

- **actions**: ``Discrete(19)``, the game's default action set (:data:`ACTIONS`
  ``[:19]``: idle, the eight directions, the three passes, shot, sprint, the
  releases, sliding, dribble);
- **observations**: a ``Box`` of :data:`FEATURES` floats read from the frame, in the
  game's own units: our player and the ball, the ball's motion, who owns it, and
  the nearest :data:`NEAREST` of their players relative to ours, their keeper last;
- **reward**: the score's change (a goal of ours +1, theirs -1);
- **terminated** when the scenario ends the episode (a goal, the ball out of play or
  lost); **truncated** when its steps run out.

``reset(seed=s)`` seeds the game's engine with ``s``: the same seed gives the same
episode for the same actions.

>>> len(FEATURES)
23
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from .actions import ACTIONS
from .endings import ending
from .game import Game
from .observation import THEIRS, X_METRES, Y_METRES, Frame, read_frame

__all__ = ["FootballGym", "FEATURES", "NEAREST"]

NEAREST = 3
"""their field players in the observation, nearest first"""
FEATURES: tuple[str, ...] = (
    "x", "y", "ball_x", "ball_y", "ball_z", "ball_dx", "ball_dy", "ours", "theirs", "nobody's",
    "has_ball", "steps_left",
    *(f"{k}{i}" for i in range(NEAREST) for k in ("rival_dx", "rival_dy", "rival_near")),
    "keeper_dx", "keeper_dy")


class FootballGym(gymnasium.Env[np.ndarray, np.int64]):
    """A scenario of the game as a Gymnasium environment (see the module doc)."""

    metadata = {"render_modes": []}

    def __init__(self, scenario: str = "academy_empty_goal_close") -> None:
        self.scenario = scenario
        self.action_space = spaces.Discrete(19)
        self.observation_space = spaces.Box(-2.0, 2.0, shape=(len(FEATURES),), dtype=np.float32)
        self._game: Game | None = None
        self._frame: Frame | None = None
        self._duration = 1

    def _open(self) -> Game:
        if self._game is None:
            self._game = Game(self.scenario)
        return self._game

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        game_seed = int(self.np_random.integers(1, 2_000_000_000)) if seed is None else seed
        frame = read_frame(self._open().reset(game_seed))
        self._frame = frame
        self._duration = max(frame.steps_left, 1)
        return self._features(frame), {"seed": game_seed}

    def step(self, action: np.int64) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._frame is None or self._game is None:
            raise RuntimeError("reset() must be called before step()")
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an index 0..18 of the game's default action set, "
                             f"actual value: {action!r}")
        obs, reward, done = self._game.step(int(action))
        frame = read_frame(obs)
        end = ending(self._frame, frame, done=done)
        self._frame = frame
        terminated = done and end != "time"
        truncated = done and end == "time"
        return (self._features(frame), float(reward), terminated, truncated,
                {"ending": end, "action": ACTIONS[int(action)], "score": frame.score})

    def _features(self, f: Frame) -> np.ndarray:
        mx, my = f.me[0] / X_METRES, f.me[1] / Y_METRES
        out = [mx, my, f.ball[0] / X_METRES, f.ball[1] / Y_METRES, min(f.ball[2] / 10.0, 2.0),
               f.ball_direction[0] / X_METRES * 10, f.ball_direction[1] / Y_METRES * 10,
               float(f.owner_team == 0), float(f.owner_team == THEIRS),
               float(f.owner_team == -1), float(f.we_have_ball),
               f.steps_left / self._duration]
        field = [(p[0] / X_METRES - mx, p[1] / Y_METRES - my)
                 for p, r in zip(f.theirs, f.their_roles, strict=True) if r != 0]
        field.sort(key=lambda d: math.hypot(*d))
        for i in range(NEAREST):
            dx, dy = field[i] if i < len(field) else (0.0, 0.0)
            out += [dx / 2, dy / 2, float(i < len(field))]
        keeper = f.keeper
        out += [0.0, 0.0] if keeper is None else [(keeper[0] / X_METRES - mx) / 2,
                                                  (keeper[1] / Y_METRES - my) / 2]
        return np.clip(np.asarray(out, dtype=np.float32), -2.0, 2.0)

    def close(self) -> None:
        if self._game is not None:
            self._game.close()
            self._game = None

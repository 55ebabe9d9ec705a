"""The half field as a real :class:`gymnasium.Env`, for off-the-shelf agents (``etkb[gym]``).

Importing this module registers the environment under :data:`ENV_ID`, so

>>> import gymnasium
>>> env = gymnasium.make("etkb.learner.algorithm.gym_env:etkb/HalfField-v0")  # imports, then makes
>>> env.observation_space, env.action_space
(Discrete(256), Discrete(8))
>>> obs, info = env.reset(seed=0, options={"robot": 1, "ball": 12})
>>> int(obs) == env.unwrapped.mdp.index(1, 12), int(info["action_mask"].sum())
(True, 3)

The spaces are ``Discrete``: an observation is the flat state index of
:meth:`etkb.learner.algorithm.mdp.HalfFieldMDP.index` (robot-major over every pair of homes,
so some indices never occur), an action one of the eight directions of
:data:`etkb.learner.algorithm.mdp.DIRECTIONS`. Rewards and episodes are the MDP's (the
paper's Section 4: -1 a step, -100 a move away from the ball, 0 the goal).

Gymnasium's agents may pick any action of the space, so an action the field does
not allow (off the field, into an occupied home) is not an error here, as it is
in :class:`etkb.learner.algorithm.env.HalfFieldEnv`: the robot stays where it is, the step
costs the step reward, and ``info["illegal_action"]`` is true. ``info`` also
carries ``robot``, ``ball`` and ``action_mask`` for agents that mask actions.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from .env import HalfFieldEnv
from .mdp import HalfFieldMDP

__all__ = ["HalfFieldGymEnv", "ENV_ID"]

ENV_ID = "etkb/HalfField-v0"


class HalfFieldGymEnv(gymnasium.Env[np.int64, np.int64]):
    """The half-field MDP (default: the paper's 4 x 4, no obstacles) as a Gymnasium env."""

    metadata: dict[str, Any] = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(self, mdp: HalfFieldMDP | None = None, *, max_episode_steps: int = 1000,
                 render_mode: str | None = None) -> None:
        if render_mode not in (None, "ansi"):
            raise ValueError(f"render_mode must be None or 'ansi', actual value: {render_mode!r}")
        self.inner = HalfFieldEnv(mdp, max_episode_steps=max_episode_steps)
        self.mdp = self.inner.mdp
        self.render_mode = render_mode
        self.observation_space = spaces.Discrete(self.mdp.n_states)
        self.action_space = spaces.Discrete(self.mdp.n_actions)
        self._state: tuple[int, int] | None = None

    def _info(self, **extra: Any) -> dict[str, Any]:
        assert self._state is not None
        return {"robot": self._state[0], "ball": self._state[1],
                "action_mask": self.inner.action_masks(), **extra}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.int64, dict[str, Any]]:
        """Start at ``options["robot"]``, ``options["ball"]``, or at a random start state."""
        super().reset(seed=seed)
        self.inner.np_random = self.np_random  # one seeded generator for every choice
        obs, info = self.inner.reset(options=options)
        self._state = (info["robot"], info["ball"])
        return np.int64(obs), self._info()

    def step(self, action: Any) -> tuple[np.int64, float, bool, bool, dict[str, Any]]:
        """Move; an action the field does not allow wastes the step (see the module)."""
        if self._state is None:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        if not self.action_space.contains(action):
            raise ValueError(f"action must be in {self.action_space}, actual value: {action!r}")
        action = int(action)
        if not self.inner.action_masks()[action]:
            # Gymnasium's agents may pick any action: a blocked one keeps the state,
            # costs a step and counts towards truncation, like any other step.
            self.inner._steps += 1
            truncated = self.inner._steps >= self.inner.max_episode_steps
            self.inner._done = truncated
            return (np.int64(self.mdp.index(*self._state)), float(self.mdp.rewards.step), False,
                    truncated, self._info(illegal_action=True))
        obs, reward, terminated, truncated, info = self.inner.step(action)
        self._state = (info["robot"], info["ball"])
        return (np.int64(obs), float(reward), bool(terminated), bool(truncated),
                self._info(illegal_action=False, away=info["away"], dribble=info["dribble"]))

    def _repr_svg_(self) -> str:
        """In a notebook: the episode so far (:meth:`HalfFieldEnv.picture`)."""
        return self.inner.picture().svg

    def render(self) -> str | None:
        """With ``render_mode="ansi"``: the field as text, R the robot, B the ball."""
        if self.render_mode != "ansi" or self._state is None:
            return None
        f = self.mdp.field
        rows = []
        for row in range(f.height):
            cells = []
            for col in range(f.width):
                home = f.home(row, col)
                cells.append("R" if home == self._state[0] else "B" if home == self._state[1]
                             else "#" if home in self.mdp.occupied else ".")
            rows.append(" ".join(cells))
        return "\n".join(rows) + "\n"


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point=f"{__name__}:HalfFieldGymEnv")

"""A Gymnasium-style environment over the half-field MDP, for agents of your own.

It follows Gymnasium's API without depending on it: ``reset(*, seed=None,
options=None) -> (obs, info)`` and ``step(action) -> (obs, reward, terminated,
truncated, info)``. The observation is the flat state index
(:meth:`HalfFieldMDP.index`); ``info`` carries ``robot``, ``ball`` and
``action_mask`` (bool, one entry per action of :data:`etkb.learner.algorithm.mdp.DIRECTIONS`),
which :meth:`HalfFieldEnv.action_masks` also returns.

>>> env = HalfFieldEnv()
>>> obs, info = env.reset(seed=0, options={"robot": 1, "ball": 12})
>>> (info["robot"], info["ball"]), int(info["action_mask"].sum())
((1, 12), 3)
>>> obs, reward, terminated, truncated, info = env.step(env.mdp.action_to(1, 6))
>>> info["robot"], reward, terminated
(6, -1.0, False)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...errors import EtkbError
from ...pictures import Picture, field_svg
from ...validate import whole
from .mdp import HalfFieldMDP

__all__ = ["HalfFieldEnv", "EpisodeOverError"]


class EpisodeOverError(EtkbError, RuntimeError):
    """``step`` called on an environment whose episode has ended; call ``reset``."""


class HalfFieldEnv:
    """The half-field MDP as an episodic environment with action masks."""

    def __init__(self, mdp: HalfFieldMDP | None = None, *, max_episode_steps: int = 1000) -> None:
        whole(max_episode_steps, "max_episode_steps", low=1)
        self.mdp = mdp or HalfFieldMDP()
        self.max_episode_steps = max_episode_steps
        self.n_actions = self.mdp.n_actions
        self.n_states = self.mdp.n_states
        self.np_random = np.random.default_rng()
        self._state: tuple[int, int] | None = None
        self._steps = 0
        self._done = True
        self._path: list[tuple[int, int]] = []

    def _info(self) -> dict[str, Any]:
        assert self._state is not None
        return {"robot": self._state[0], "ball": self._state[1],
                "action_mask": self.action_masks()}

    @property
    def episode(self) -> tuple[tuple[int, int], ...]:
        """The ``(robot, ball)`` states of the episode so far, the start first."""
        return tuple(self._path)

    def picture(self) -> Picture:
        """The episode so far on the field (a notebook shows it): the obstacles, where the
        robot and the ball went, and where they are now."""
        f = self.mdp.field
        robot, ball = self._state if self._state is not None else (None, None)
        steps = len(self._path) - 1
        if self._state is None:
            title = "no episode yet: call reset()"
        else:
            ending = (" (goal)" if self._done and self.mdp.terminal(*self._state) else
                      " (truncated)" if self._done else "")
            title = f"episode: {steps} step{'s' if steps != 1 else ''}{ending}"
        return Picture(field_svg(f.width, f.height, f.goals, robot=robot, ball=ball,
                                 occupied=self.mdp.occupied,
                                 robot_path=[r for r, _ in self._path],
                                 ball_path=[b for _, b in self._path], title=title))

    def _repr_svg_(self) -> str:
        return self.picture().svg

    def action_masks(self) -> np.ndarray:
        """bool [n_actions]: the actions allowed in the current state."""
        if self._state is None:
            raise EpisodeOverError("call reset() before asking for action masks")
        return self.mdp.tables.mask[self.mdp.index(*self._state)].copy()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[int, dict[str, Any]]:
        """Start an episode at ``options["robot"]``, ``options["ball"]``, or at random."""
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        options = options or {}
        if "robot" in options or "ball" in options:
            r, b = self.mdp.check_state(options.get("robot"), options.get("ball"))
            if self.mdp.terminal(r, b):
                raise ValueError(f"options must name a state that is not terminal, "
                                 f"actual value: robot {r}, ball {b}")
        else:
            starts = self.mdp.tables.starts
            if starts.size == 0:
                raise ValueError("mdp has no state to start from (every home is blocked)")
            r, b = self.mdp.state(int(starts[self.np_random.integers(starts.size)]))
        self._state, self._steps, self._done = (r, b), 0, False
        self._path = [(r, b)]
        return self.mdp.index(r, b), self._info()

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        """Apply ``action``; a masked action raises ``ValueError``."""
        if self._done or self._state is None:
            raise EpisodeOverError("the episode is over; call reset()")
        t = self.mdp.transition(*self._state, int(action))
        if t is None:
            raise ValueError(f"action must be allowed in robot {self._state[0]}, ball "
                             f"{self._state[1]} (see action_masks()), actual value: {action!r}")
        self._state = t.next_state
        self._path.append(t.next_state)
        self._steps += 1
        truncated = not t.terminal and self._steps >= self.max_episode_steps
        self._done = t.terminal or truncated
        info = self._info()
        info.update(away=t.away, dribble=t.dribble)
        return self.mdp.index(*t.next_state), t.reward, t.terminal, truncated, info

"""The game itself: Google Research Football, opened lazily, one episode at a time.

``gfootball`` is an optional extra (``pip install 'etkb[football]'``; its engine
compiles from the sdist, see ``docs/football.md``). Nothing here imports it until a
:class:`Game` is opened, so ``etkb --help`` and every other world stay light;
where it is missing, :func:`load` raises :class:`FootballMissing` with the one line
that says how to install it.

The game is driven through ``gfootball.env.football_env.FootballEnv`` with a
``gfootball.env.config.Config`` of our own (``create_environment`` wraps it in
``gym`` 0.26 wrappers whose ``reset`` breaks). Its action set is ``full`` (so the
game's own AI can play our player, ``builtin_ai``), nothing is rendered, and every
file the game would write (its dumps and logs) goes to a private temporary folder
removed on :meth:`Game.close`; with ``dumps=True`` the game writes its own dump of
every episode there, which :meth:`Game.take_dump` hands over. Each episode is seeded:
the engine's random seed of episode ``k`` of a run with seed ``s`` is
:func:`episode_seed` ``(s, k)``.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import shutil
import tempfile
from collections.abc import Mapping
from types import ModuleType
from typing import Any

from ..errors import EtkbError
from ..validate import choice, whole
from .actions import ACTIONS

__all__ = ["FootballMissing", "Game", "load", "SCENARIOS", "ACADEMY", "episode_seed",
           "INSTALL"]

INSTALL = ("the football extra is not installed: pip install 'etkb[football]' "
           "(the game compiles from source; docs/football.md lists the Debian packages)")

ACADEMY: tuple[str, ...] = (
    "academy_empty_goal_close", "academy_empty_goal", "academy_run_to_score",
    "academy_run_to_score_with_keeper", "academy_pass_and_shoot_with_keeper",
    "academy_run_pass_and_shoot_with_keeper", "academy_3_vs_1_with_keeper",
    "academy_corner", "academy_counterattack_easy", "academy_counterattack_hard",
    "academy_single_goal_versus_lazy")
"""The game's academy scenarios."""

SCENARIOS: tuple[str, ...] = ACADEMY + ("11_vs_11_easy_stochastic", "11_vs_11_stochastic",
                                        "11_vs_11_hard_stochastic", "1_vs_1_easy", "5_vs_5")
"""Every scenario ``etkb football`` plays."""


class FootballMissing(EtkbError, ImportError):
    """The ``football`` extra (the game) is not installed."""


def load() -> ModuleType:
    """The game's environment module (``gfootball.env.football_env``), or
    :class:`FootballMissing`."""
    try:
        # The game imports the old gym, which prints a notice on standard error.
        with contextlib.redirect_stderr(io.StringIO()):
            import gfootball.env.config  # noqa: F401
            import gfootball.env.football_env as football_env
            import gfootball_engine  # noqa: F401
    except ImportError as e:
        raise FootballMissing(f"{INSTALL} ({e})") from None
    # The game logs a line per episode through absl at INFO.
    logging.getLogger("absl").setLevel(logging.WARNING)
    return football_env


def episode_seed(seed: int, episode: int) -> int:
    """The engine's random seed of episode ``episode`` of a run seeded ``seed``.

    >>> episode_seed(0, 0), episode_seed(0, 1), episode_seed(1, 0)
    (1, 2, 100001)
    """
    whole(seed, "seed", low=0)
    whole(episode, "episode", low=0)
    return (seed * 100_000 + episode) % 2_000_000_000 + 1


class Game:
    """One scenario of the game, played an episode at a time (a context manager)."""

    def __init__(self, scenario: str, *, dumps: bool = False) -> None:
        choice(scenario, "scenario", SCENARIOS)
        self.scenario = scenario
        self.dumps = bool(dumps)
        football_env = load()
        from gfootball.env import config as cfg
        from gfootball.env import football_action_set

        names = tuple(a._name for a in football_action_set.full_action_set)
        if names != ACTIONS:
            raise FootballMissing(f"the installed game's actions are not the ones etkb knows "
                                  f"(gfootball 2.10): {names}")
        self._tmp = tempfile.mkdtemp(prefix="etkb-football-")
        self._config = cfg.Config({
            "level": scenario, "action_set": "full", "render": False,
            "players": ["agent:left_players=1"], "real_time": False,
            "tracesdir": self._tmp, "logdir": self._tmp, "write_video": False,
            "write_full_episode_dumps": self.dumps, "dump_full_episodes": self.dumps,
            "dump_scores": False,
            "game_engine_random_seed": 1,
        })
        try:
            self._env = football_env.FootballEnv(self._config)
        except BaseException:
            shutil.rmtree(self._tmp, ignore_errors=True)
            raise
        self.steps = 0
        self.done = True

    def reset(self, seed: int) -> Mapping[str, Any]:
        """A new episode with the engine seeded ``seed``; its first observation."""
        self._config["game_engine_random_seed"] = int(seed)
        self._config["reverse_team_processing"] = bool(seed % 2)
        obs = self._env.reset()
        self.steps = 0
        self.done = False
        return obs[0]  # type: ignore[no-any-return]

    def step(self, action: int) -> tuple[Mapping[str, Any], float, bool]:
        """One step with ``action`` (an index of the ``full`` set): observation, reward,
        whether the episode is over."""
        if self.done:
            raise RuntimeError("the episode is over: reset the game first")
        if isinstance(action, bool) or not isinstance(action, int) \
                or not 0 <= action < len(ACTIONS):
            raise ValueError(f"action must be an index 0..{len(ACTIONS) - 1}, "
                             f"actual value: {action!r}")
        obs, reward, done, _ = self._env.step([action])
        self.steps += 1
        self.done = bool(done)
        return obs[0], float(reward[0]), self.done

    def take_dump(self) -> bytes | None:
        """The game's own dump of the episode just played (``dumps=True``: its trace of
        every step, a pickle gfootball's replay tools read), removed from the game's
        folder; None when the game wrote none."""
        names = sorted(n for n in os.listdir(self._tmp)
                       if n.startswith("episode_done_") and n.endswith(".dump"))
        data = None
        for name in names:
            path = os.path.join(self._tmp, name)
            with open(path, "rb") as f:
                data = f.read()
            os.remove(path)
        return data

    def close(self) -> None:
        """Hand the engine back and remove every file the game wrote for us."""
        env = getattr(self, "_env", None)
        if env is not None:
            env.close()
            self._env = None
        shutil.rmtree(self._tmp, ignore_errors=True)

    def __enter__(self) -> Game:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

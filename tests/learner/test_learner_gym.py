"""The half field through Gymnasium: check_env passes, and an agent learns through the API."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from etkb.learner.algorithm.gym_env import ENV_ID, HalfFieldGymEnv  # noqa: E402
from etkb.learner.algorithm.mdp import HalfFieldMDP  # noqa: E402


def test_check_env_passes_without_a_warning():
    env = gymnasium.make(ENV_ID, render_mode="ansi")
    assert isinstance(env.unwrapped, HalfFieldGymEnv)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    obstacles = HalfFieldGymEnv(HalfFieldMDP(occupied=frozenset({6, 7})))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(obstacles, skip_render_check=True)


def test_an_illegal_action_wastes_a_step_and_says_so():
    env = HalfFieldGymEnv(max_episode_steps=2)
    obs, info = env.reset(seed=0, options={"robot": 1, "ball": 12})
    blocked = int(np.flatnonzero(~info["action_mask"])[0])
    again, reward, terminated, truncated, info = env.step(blocked)
    assert again == obs and reward == -1.0 and not terminated and not truncated
    assert info["illegal_action"] is True
    *_, truncated, _ = env.step(blocked)
    assert truncated  # a wasted step counts towards the time limit
    with pytest.raises(ValueError, match="action must be in Discrete"):
        env.step(99)


EPISODES = 4000


def test_tabular_q_learning_through_the_gymnasium_api_learns_to_score():
    env = gymnasium.make(ENV_ID, max_episode_steps=60)
    n_s, n_a = env.observation_space.n, env.action_space.n
    q = np.zeros((n_s, n_a))
    rng = np.random.default_rng(0)
    alpha, gamma, epsilon = 0.5, 0.95, 0.2
    obs, _ = env.reset(seed=0)
    for _ in range(EPISODES):
        obs, _ = env.reset()
        done = False
        while not done:
            action = int(rng.integers(n_a)) if rng.random() < epsilon else int(np.argmax(q[obs]))
            nxt, reward, terminated, truncated, _ = env.step(action)
            target = reward + (0.0 if terminated else gamma * q[nxt].max())
            q[obs, action] += alpha * (target - q[obs, action])
            obs, done = nxt, terminated or truncated

    def greedy_steps(robot: int, ball: int) -> int | None:
        obs, _ = env.reset(options={"robot": robot, "ball": ball})
        for step in range(1, 60):
            obs, _, terminated, truncated, _ = env.step(int(np.argmax(q[obs])))
            if terminated:
                return step
            if truncated:
                return None
        return None

    mdp = env.unwrapped.mdp
    starts = [(r, b) for r, b in mdp.states() if not mdp.terminal(r, b)]
    scored = [greedy_steps(r, b) for r, b in starts]
    # The greedy policy scores from nearly every start within the limit.
    assert sum(s is not None for s in scored) >= 0.9 * len(starts)
    env.close()


def test_the_gymnasium_env_shows_its_episode_in_a_notebook():
    env = HalfFieldGymEnv()
    env.reset(seed=0, options={"robot": 1, "ball": 12})
    env.step(env.mdp.action_to(1, 6))
    svg = env._repr_svg_()
    assert "<title>episode: 1 step</title>" in svg and svg.count("<polyline") == 1

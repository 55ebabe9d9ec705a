"""Record a few seeded episodes of the game into tests/data/football_episodes.json.gz.

The unit tests of ``tests/football`` read these observations (they need no game):
``python tests/football/record.py`` with the football extra installed writes them
again. Each episode keeps, for every step, the raw observation's keys the world
adapter reads, the action taken, the reward and whether the game ended it.
"""

from __future__ import annotations

import gzip
import json
import sys
from pathlib import Path

KEYS = ("left_team", "right_team", "right_team_roles", "ball", "ball_direction", "active",
        "ball_owned_team", "ball_owned_player", "game_mode", "score", "steps_left",
        "sticky_actions")
EPISODES = (("academy_empty_goal_close", "builtin", 0), ("academy_empty_goal_close", "scripted", 1),
            ("academy_run_to_score_with_keeper", "builtin", 2),
            ("academy_run_to_score_with_keeper", "scripted", 3),
            ("academy_3_vs_1_with_keeper", "builtin", 4))
OUT = Path(__file__).resolve().parent.parent / "data" / "football_episodes.json.gz"


def _plain(v):
    return v.tolist() if hasattr(v, "tolist") else v


def main() -> None:
    from etkb.files import atomic_write
    from etkb.football.deciders import DeciderPlayer
    from etkb.football.endings import ending
    from etkb.football.game import Game, episode_seed
    from etkb.football.navigation import MODES
    from etkb.football.observation import FOOTBALL, read_frame
    from etkb.football.scripted import ScriptedDecider

    episodes = []
    for scenario, who, k in EPISODES:
        seed = episode_seed(7, k)
        with Game(scenario) as game:
            obs = game.reset(seed)
            player = DeciderPlayer(ScriptedDecider(), FOOTBALL, levers=MODES["paper"],
                                   commit=False)
            steps = [{"obs": {key: _plain(obs[key]) for key in KEYS}}]
            done = False
            frame = read_frame(obs)
            end = None
            while not done:
                act = 19 if who == "builtin" else player.act(frame, game.steps)
                obs, reward, done = game.step(act)
                after = read_frame(obs)
                if done:
                    end = ending(frame, after, done=True)
                steps[-1]["action"] = act
                steps.append({"obs": {key: _plain(obs[key]) for key in KEYS},
                              "reward": reward, "done": done})
                frame = after
        episodes.append({"scenario": scenario, "decider": who, "seed": seed, "ending": end,
                         "steps": steps})
        print(f"{scenario} {who}: {end} after {len(steps) - 1} steps", file=sys.stderr)
    data = json.dumps({"format": "etkb-football-episodes", "version": 1,
                       "game": "gfootball 2.10.2", "episodes": episodes},
                      separators=(",", ":")).encode()
    atomic_write(OUT, gzip.compress(data, mtime=0))
    print(f"written {OUT} ({OUT.stat().st_size} bytes)", file=sys.stderr)


if __name__ == "__main__":
    main()

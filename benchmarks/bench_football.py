"""What etkb costs per step of Google Research Football, against the game's own step.

Run: ``python benchmarks/bench_football.py [--scenario NAME] [--episodes N]``. Plays
seeded episodes with the kb decider in the navigation mode and times, every step,
etkb's parts (reading the observation, mapping it to homes and the view, the
decider's ``choose`` where a decision is taken, the levers and the game's action)
and the game's ``step``, in the same run. Prints the mean and median of each per step and
etkb's share of a step (of the mean step, and of the median step, which a loaded
machine's pauses touch less); the goal is at most 5% of the mean step. Without the
football extra it says so and exits 0 (``make bench`` runs every benchmark).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

GOAL = 0.05


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="academy_run_to_score_with_keeper")
    parser.add_argument("--episodes", type=int, default=10)
    args = parser.parse_args()
    from etkb.football.game import FootballMissing, Game, episode_seed, load

    try:
        load()
    except FootballMissing as e:
        print(f"skipped: {e}")
        return
    from etkb.football.deciders import build_player
    from etkb.football.observation import read_frame
    from etkb.football.play import Run

    parts: dict[str, list[float]] = {"read": [], "adapter+decide+act": [], "game": []}
    decide: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        run = Run(scenario=args.scenario, episodes=args.episodes, decider="kb",
                  mode="navigation")
        player = build_player(run, kb_path=Path(tmp) / "kb.sqlite")
        with Game(run.scenario) as game:
            for i in range(args.episodes):
                obs = game.reset(episode_seed(900, i))
                player.reset()
                done = False
                while not done:
                    t0 = time.perf_counter()
                    frame = read_frame(obs)
                    t1 = time.perf_counter()
                    before = player.decide_s
                    act = player.act(frame, game.steps)
                    t2 = time.perf_counter()
                    obs, _, done = game.step(act)
                    t3 = time.perf_counter()
                    parts["read"].append(t1 - t0)
                    parts["adapter+decide+act"].append(t2 - t1)
                    parts["game"].append(t3 - t2)
                    if player.decide_s != before:
                        decide.append(player.decide_s - before)
        player.close()
    steps = len(parts["game"])
    load_avg = os.getloadavg()[0]
    print(f"{args.scenario}, kb decider, navigation mode: {args.episodes} episodes, {steps} "
          f"steps; {os.cpu_count()} cores, load {load_avg:.1f}")
    for name, xs in parts.items():
        print(f"  {name:22s} mean {statistics.fmean(xs) * 1e6:8.1f} µs/step   median "
              f"{statistics.median(xs) * 1e6:8.1f} µs")
    if decide:
        print(f"  {'decider choose':22s} mean {statistics.fmean(decide) * 1e6:8.1f} µs/decision "
              f"({len(decide)} decisions, {len(decide) / steps:.3f} a step)")
    etkb = statistics.fmean(parts["read"]) + statistics.fmean(parts["adapter+decide+act"])
    game = statistics.fmean(parts["game"])
    share = etkb / (etkb + game)
    typical = [r + a for r, a in zip(parts["read"], parts["adapter+decide+act"], strict=True)]
    median = statistics.median(typical) / (statistics.median(typical)
                                           + statistics.median(parts["game"]))
    print(f"etkb's share of a step: {share:.1%} of the mean step, {median:.1%} of the median "
          f"step (goal <= {GOAL:.0%}); etkb/game = {etkb / game:.3f}")
    sys.exit(0 if share <= GOAL else 1)


if __name__ == "__main__":
    main()

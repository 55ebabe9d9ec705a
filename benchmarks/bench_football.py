"""What etkb costs per step of Google Research Football, against the game's own step.

Run: ``python benchmarks/bench_football.py [--scenario NAME] [--episodes N]``. Plays
seeded episodes with the kb decider in the navigation mode and times, every step,
etkb's parts (reading the observation; mapping it to homes and the view, the
decider's ``choose`` where a decision is taken, the levers and the game's action)
and the game's ``step``, in the same run, by two clocks: the process's CPU time
(``time.process_time``: the game's engine runs in this process, so its step and
etkb's work are each charged what they computed, whatever else the machine runs) and
wall time (which a loaded machine's pauses stretch). Prints the mean and median of
each per step, etkb's time as a ratio of the game's step, and etkb's share of a step
(etkb over etkb plus the game). The goal: etkb's share of a step at most 5%, on CPU
time (the work itself); the exit status is 1 when it is over. Without the football
extra it says so and exits 0 (``make bench`` runs every benchmark).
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
PARTS = ("read", "adapter+decide+act", "game")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="academy_run_to_score_with_keeper")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=900)
    args = parser.parse_args()
    from etkb.football.game import FootballMissing, Game, episode_seed, load

    try:
        load()
    except FootballMissing as e:
        print(f"skipped: {e}")
        return
    from etkb.football.deciders import build_player
    from etkb.football.observation import read_frame
    from etkb.football.play import Run, steady_heap

    cpu: dict[str, list[float]] = {p: [] for p in PARTS}
    wall: dict[str, list[float]] = {p: [] for p in PARTS}
    decide: list[float] = []
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        run = Run(scenario=args.scenario, episodes=args.episodes, decider="kb",
                  mode="navigation")
        player = build_player(run, kb_path=Path(tmp) / "kb.sqlite")
        with Game(run.scenario) as game, steady_heap():  # as play() runs
            for i in range(args.episodes):
                obs = game.reset(episode_seed(args.seed, i))
                player.reset()
                done = False
                while not done:
                    c0, w0 = time.process_time(), time.perf_counter()
                    frame = read_frame(obs)
                    c1, w1 = time.process_time(), time.perf_counter()
                    before = player.decide_s
                    act = player.act(frame, game.steps)
                    c2, w2 = time.process_time(), time.perf_counter()
                    obs, _, done = game.step(act)
                    c3, w3 = time.process_time(), time.perf_counter()
                    for p, c, w in zip(PARTS, (c1 - c0, c2 - c1, c3 - c2),
                                       (w1 - w0, w2 - w1, w3 - w2), strict=True):
                        cpu[p].append(c)
                        wall[p].append(w)
                    if player.decide_s != before:
                        decide.append(player.decide_s - before)
        player.close()
    steps = len(cpu["game"])
    load_after = os.getloadavg()[0]
    print(f"{args.scenario}, kb decider, navigation mode: {args.episodes} episodes (seed "
          f"{args.seed}), {steps} steps; {os.cpu_count()} cores, load {load_before:.1f} at "
          f"the start, {load_after:.1f} at the end")
    for clock, parts in (("cpu", cpu), ("wall", wall)):
        for name, xs in parts.items():
            print(f"  {clock:4s} {name:20s} mean {statistics.fmean(xs) * 1e6:8.1f} µs/step   "
                  f"median {statistics.median(xs) * 1e6:8.1f} µs")
    if decide:
        print(f"  wall decider choose        mean {statistics.fmean(decide) * 1e6:8.1f} "
              f"µs/decision ({len(decide)} decisions, {len(decide) / steps:.3f} a step)")
    shares = {}
    for clock, parts in (("cpu", cpu), ("wall", wall)):
        etkb = sum(parts["read"]) + sum(parts["adapter+decide+act"])
        game = sum(parts["game"])
        shares[clock] = etkb / (etkb + game)
        print(f"{clock:4s}: etkb {etkb / steps * 1e6:.1f} µs/step against the game's "
              f"{game / steps * 1e6:.1f} µs/step: etkb/game = {etkb / game:.3f}, etkb's share "
              f"of a step {shares[clock]:.1%} (goal <= {GOAL:.0%} on cpu time)")
    sys.exit(0 if shares["cpu"] <= GOAL else 1)


if __name__ == "__main__":
    main()

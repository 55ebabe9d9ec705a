"""The simulator cells of docs/navigation.md: the kb decider's navigation mode against straight.

    python benchmarks/rcss_navigation.py --episodes 100 --runs 3 --out out/rcss-navigation
    python benchmarks/rcss_navigation.py --rules rules/learned/8x6.etr --paper-runs 0 ...

plays ``etkb rcss play --start-server`` (each run inside its own private network
namespace, noise off, synch mode) for the rivals ``static`` (3 standing in random
homes), ``wall`` (3 standing on the line from the ball to the goal) and ``chasers``
(2), with the straight baseline, the kb decider in the ``navigation`` mode and
(``--paper-runs`` times per cell) the kb decider in the ``paper`` mode. The server
has no seed (its random numbers come from the clock), so each cell is played
``--runs`` times with the same seeded starts and the spread of the runs is printed
with the pooled goals per episode, its Wilson 95% interval, the ratio to the
straight line's pooled rate, whether the two intervals overlap, and the collisions
(entries of our robot into a home a rival held, not the ball's).

``--rules FILE`` (repeatable) gives every run those rule files: the player reads the
pitch as the homes of their field (``rules/learned/8x6.etr``: 8 x 6), the knowledge
base is filled from them, and collisions are counted on those homes.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rcss_table import play  # noqa: E402  (one run of the server, as the other table plays it)

from etkb.errors import OutputConflictError  # noqa: E402
from etkb.files import OutputFolder, atomic_write  # noqa: E402
from etkb.rcss.runner import wilson  # noqa: E402

CELLS = ("static", "wall", "chasers")
PLAYERS = (("straight", "paper"), ("kb", "navigation"), ("kb", "paper"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=100, help="episodes per run")
    ap.add_argument("--runs", type=int, default=3, help="runs of each cell (the spread)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the episodes' starts")
    ap.add_argument("--paper-runs", type=int, default=1,
                    help="runs of the kb decider in the paper mode, for reference")
    ap.add_argument("--out", type=Path, default=Path("out/rcss-navigation"))
    ap.add_argument("--rivals", action="append", choices=CELLS, default=None,
                    help="the cells to play (repeatable; default: all three)")
    ap.add_argument("--rules", action="append", default=[],
                    help="a rule file for every run (repeatable; its field is the pitch's homes)")
    ap.add_argument("--player", action="append", default=None,
                    choices=[f"{d}-{m}" for d, m in PLAYERS],
                    help="the deciders to play (repeatable; default: all three)")
    a = ap.parse_args()
    try:  # a summary.json of the user's stops the run before its first episode
        OutputFolder(a.out).check(a.out / "summary.json")
    except OutputConflictError as err:
        raise SystemExit(f"error: {err}") from None
    t0 = time.monotonic()
    load = os.getloadavg()
    print(f"{os.cpu_count()} cores, load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}; "
          f"{a.episodes} episodes per run, seed {a.seed}, noise off, synch mode"
          + (f", rules {' '.join(a.rules)}" if a.rules else ""), flush=True)
    print("| rivals | decider (mode) | runs | goals per run | goals/episode pooled (95% CI) "
          "| kb / straight | intervals | tackles | timeouts | out/back | collisions |", flush=True)
    print("| --- | --- | ---: | --- | --- | ---: | --- | ---: | ---: | ---: | ---: |", flush=True)
    results: dict[str, list[dict]] = {}
    for rivals in a.rivals or CELLS:
        base: tuple[float, float, float] | None = None  # the straight line's rate and CI
        for decider, mode in PLAYERS:
            if a.player and f"{decider}-{mode}" not in a.player:
                continue
            runs = a.paper_runs if (decider, mode) == ("kb", "paper") else a.runs
            got = []
            for k in range(runs):
                where = a.out / f"{rivals}-{decider}-{mode}-{k + 1}"
                got.append(play(where, rivals, decider, mode, a.episodes, a.seed,
                                tuple(a.rules)))
            results[f"{rivals}/{decider}/{mode}"] = got
            if not got:
                continue
            goals = sum(s["goals"] for s in got)
            n = sum(s["episodes"] for s in got)
            lo, hi = wilson(goals, n)
            end = {k: sum(s["endings"][k] for s in got) for k in got[0]["endings"]}
            if decider == "straight":
                base = (goals / n, lo, hi)
                ratio, apart = "—", "—"
            elif base is not None and base[0] > 0:
                ratio = f"{goals / n / base[0]:.2f}"
                apart = "apart" if lo > base[2] or hi < base[1] else "overlap"
            else:
                ratio, apart = "-", "-"
            print(f"| {rivals} | {decider} ({mode}) | {runs} | "
                  f"{', '.join(str(s['goals']) for s in got)} of {a.episodes} | "
                  f"{goals / n:.3f} ({lo:.3f}-{hi:.3f}) | {ratio} | {apart} | {end['tackle']} | "
                  f"{end['timeout']} | {end['out'] + end['back']} | "
                  f"{sum(s.get('collisions', 0) for s in got)} |", flush=True)
    with OutputFolder(a.out):
        atomic_write(a.out / "summary.json", json.dumps(results, indent=1) + "\n")
    load = os.getloadavg()
    print(f"\nwall time {time.monotonic() - t0:.0f} s; load average {load[0]:.1f} / {load[1]:.1f}"
          f" / {load[2]:.1f} at the end", flush=True)


if __name__ == "__main__":
    main()

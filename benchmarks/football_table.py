"""The table of docs/football.md: goals per episode of every decider on the academy scenarios.

Run: ``python benchmarks/football_table.py --episodes 100 --seeds 2000 2001 2002
[--scenario NAME ...] [--decider NAME ...] [--mode navigation] --out out/football-table``.
Every decider plays the same seeded episodes (``episodes`` for each seed; the seeds of
the docs are 2000-2002, kept apart from the seeds levers were tried on, 0-99). Writes
``table.md`` and ``table.json`` into ``--out`` (an etkb output folder) and prints the
table: goals per episode over all seeds with a 95% interval, and each seed's own.
Needs the football extra.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

SCENARIOS = ("academy_empty_goal_close", "academy_run_to_score_with_keeper",
             "academy_pass_and_shoot_with_keeper", "academy_3_vs_1_with_keeper",
             "academy_counterattack_easy")
DECIDERS = ("kb", "heuristic", "scripted", "builtin", "engine", "random")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100, help="episodes per seed")
    parser.add_argument("--seeds", type=int, nargs="+", default=[2000, 2001, 2002])
    parser.add_argument("--scenario", action="append", dest="scenarios")
    parser.add_argument("--decider", action="append", dest="deciders")
    parser.add_argument("--mode", default="navigation")
    parser.add_argument("--out", type=Path, default=Path("out/football-table"))
    args = parser.parse_args()
    from etkb.files import OutputFolder
    from etkb.football.play import Run, interval, play

    rows = []
    t0 = time.monotonic()
    with OutputFolder(args.out) as out, tempfile.TemporaryDirectory() as tmp:
        for scenario in args.scenarios or SCENARIOS:
            for decider in args.deciders or DECIDERS:
                goals: list[int] = []
                per_seed = []
                for seed in args.seeds:
                    run = Run(scenario=scenario, episodes=args.episodes, decider=decider,
                              mode=args.mode, seed=seed)
                    r = play(run, kb_path=Path(tmp) / f"{scenario}-{seed}.sqlite")
                    g = [e.goals for e in r.episodes]
                    goals += g
                    per_seed.append(round(sum(g) / len(g), 3))
                mean, lo, hi = interval(goals)
                rows.append({"scenario": scenario, "decider": decider, "mode": args.mode,
                             "episodes": len(goals), "goals_per_episode": round(mean, 4),
                             "goals_95ci": [round(lo, 4), round(hi, 4)], "per_seed": per_seed})
                print(f"{scenario:36s} {decider:10s} {mean:.3f} ({lo:.3f}-{hi:.3f}) "
                      f"seeds {per_seed}", flush=True)
        lines = ["| scenario | decider | episodes | goals/episode (95%) | per seed |",
                 "|---|---|---|---|---|"]
        for r in rows:
            lo, hi = r["goals_95ci"]
            lines.append(f"| {r['scenario']} | {r['decider']} | {r['episodes']} | "
                         f"{r['goals_per_episode']:.3f} ({lo:.3f}–{hi:.3f}) | "
                         f"{', '.join(f'{v:.2f}' for v in r['per_seed'])} |")
        table = "\n".join(lines) + "\n"
        meta = {"seeds": args.seeds, "episodes_per_seed": args.episodes, "mode": args.mode,
                "cores": os.cpu_count(), "load": round(os.getloadavg()[0], 1),
                "wall_s": round(time.monotonic() - t0, 1)}
        out.write("table.md", table)
        out.write("table.json", json.dumps({**meta, "rows": rows}, indent=1) + "\n")
    print(table)
    print(meta)


if __name__ == "__main__":
    main()

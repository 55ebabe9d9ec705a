"""The table of docs/football.md: goals per episode of every decider on the game's scenarios.

Run: ``nice -n 5 python benchmarks/football_table.py --episodes 100 --seeds 2000 2001 2002
[--scenario NAME ...] [--decider NAME ...] [--mode navigation] --out out/football-table``.
Every decider plays the same seeded episodes (``episodes`` for each seed; the seeds of
the docs are 2000-2002, kept apart from the seeds levers were tried on, 0-99).

Each run of one decider on one seed is appended, the moment it ends, to the running log
``runs.jsonl`` in ``--out`` (an etkb output folder; rewritten atomically, so a killed
table loses at most the run it was playing), with its goals per episode, endings,
steps, wall and CPU time, cores and load. A table run again with the same ``--out``
skips the runs the log already holds, so an interrupted table resumes, and tables of
several invocations (other scenarios, other deciders, fewer episodes for a full game)
add up. ``table.md`` and ``table.json`` are the whole log's cells: per scenario and
decider, every run of the log (one mode), goals per episode over all seeds with a 95%
interval (in a full game: goal difference per game) and each seed's own. Needs the
football extra.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import time
from collections import defaultdict
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

SCENARIOS = ("academy_empty_goal_close", "academy_run_to_score_with_keeper",
             "academy_pass_and_shoot_with_keeper", "academy_3_vs_1_with_keeper",
             "academy_counterattack_easy")
DECIDERS = ("kb", "heuristic", "scripted", "builtin", "engine", "random")
LOG = "runs.jsonl"


def _commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, cwd=Path(__file__).parent, timeout=10, check=False)
    except OSError:
        return ""
    return out.stdout.strip()


def _key(r: dict[str, Any]) -> tuple[str, str, str, int, int, str]:
    return (r["scenario"], r["decider"], r["mode"], r["seed"], r["episodes"],
            ",".join(r.get("levers") or ()))


def _read_log(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()
            if line.strip()]


def cells(runs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The table's cells: the log's runs by scenario, decider, mode and levers."""
    from etkb.football.play import interval

    groups: dict[tuple[str, str, str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in runs:
        groups[(r["scenario"], r["decider"], r["mode"],
                ",".join(r.get("levers") or ()))].append(r)
    rows = []
    for (scenario, decider, mode, levers), rs in groups.items():
        rs = sorted(rs, key=lambda r: r["seed"])
        values = [v for r in rs for v in r["values"]]
        mean, lo, hi = interval(values)
        rows.append({"scenario": scenario, "decider": decider, "mode": mode, "levers": levers,
                     "measure": rs[0]["measure"], "episodes": len(values),
                     "goals_per_episode": round(mean, 4),
                     "goals_95ci": [round(lo, 4), round(hi, 4)],
                     "seeds": [r["seed"] for r in rs],
                     "per_seed": [round(sum(r["values"]) / len(r["values"]), 3) for r in rs],
                     "endings": {k: sum(r["endings"].get(k, 0) for r in rs)
                                 for k in rs[0]["endings"]},
                     "wall_s": round(sum(r["wall_s"] for r in rs), 1),
                     "cpu_s": round(sum(r["cpu_s"] for r in rs), 1),
                     "load": [min(r["load"] for r in rs), max(r["load"] for r in rs)],
                     "commits": sorted({r["commit"] for r in rs})})
    order = {s: i for i, s in enumerate(SCENARIOS)}
    dorder = {d: i for i, d in enumerate(DECIDERS)}
    rows.sort(key=lambda r: (order.get(r["scenario"], 99), r["scenario"],
                             dorder.get(r["decider"], 99), r["mode"], r["levers"]))
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    lines = ["| scenario | decider | mode | episodes | goals/episode (95%) | per seed | "
             "endings | load |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lo, hi = r["goals_95ci"]
        ends = ", ".join(f"{k} {v}" for k, v in r["endings"].items() if v)
        mode = r["mode"] + (f" ({r['levers']})" if r["levers"] else "")
        lines.append(f"| {r['scenario']} | {r['decider']} | {mode} | {r['episodes']} | "
                     f"{r['goals_per_episode']:.3f} ({lo:.3f}–{hi:.3f}) | "
                     f"{', '.join(f'{v:.3f}' for v in r['per_seed'])} | {ends} | "
                     f"{r['load'][0]:.1f}–{r['load'][1]:.1f} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100, help="episodes per seed")
    parser.add_argument("--seeds", type=int, nargs="+", default=[2000, 2001, 2002])
    parser.add_argument("--scenario", action="append", dest="scenarios")
    parser.add_argument("--decider", action="append", dest="deciders")
    parser.add_argument("--mode", default="navigation")
    parser.add_argument("--lever", action="append", dest="levers",
                        help="play exactly these levers (repeatable), not the mode's")
    parser.add_argument("--out", type=Path, default=Path("out/football-table"))
    args = parser.parse_args()
    import tempfile

    from etkb.files import OutputFolder
    from etkb.football.play import Run, play

    commit = _commit()
    with OutputFolder(args.out) as out, tempfile.TemporaryDirectory() as tmp:
        log = args.out / LOG
        runs = _read_log(log) if out.owns(log) else []
        done = {_key(r) for r in runs}
        for scenario in args.scenarios or SCENARIOS:
            for decider in args.deciders or DECIDERS:
                for seed in args.seeds:
                    run = Run(scenario=scenario, episodes=args.episodes, decider=decider,
                              mode=args.mode, seed=seed,
                              levers=tuple(args.levers) if args.levers else None)
                    levers = list(args.levers or ())
                    key = (scenario, decider, args.mode, seed, args.episodes, ",".join(levers))
                    if key in done:
                        continue
                    w0, c0 = time.monotonic(), time.process_time()
                    r = play(run, kb_path=Path(tmp) / f"{scenario}-{decider}-{seed}.sqlite")
                    s = r.summary()
                    full = not scenario.startswith("academy_")
                    row = {"scenario": scenario, "decider": decider, "mode": args.mode,
                           "levers": levers, "seed": seed, "episodes": args.episodes,
                           "measure": s["measure"],
                           "values": [e.goals - e.conceded if full else e.goals
                                      for e in r.episodes],
                           "goals": s["goals"], "conceded": s["conceded"],
                           "endings": s["endings"], "steps": s["steps"],
                           "median_steps_to_goal": s["median_steps_to_goal"],
                           "collisions": s["collisions"],
                           "etkb_us_per_step": s["etkb_us_per_step"],
                           "game_us_per_step": s["game_us_per_step"],
                           "wall_s": round(time.monotonic() - w0, 1),
                           "cpu_s": round(time.process_time() - c0, 1),
                           "cores": os.cpu_count(), "load": round(os.getloadavg()[0], 1),
                           "finished": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
                           "commit": commit}
                    runs.append(row)
                    done.add(key)
                    out.write(LOG, "".join(json.dumps(x) + "\n" for x in runs))
                    print(f"{scenario:36s} {decider:10s} seed {seed}: "
                          f"{sum(row['values']) / args.episodes:.3f} over {args.episodes} "
                          f"({row['wall_s']:.0f} s, load {row['load']})", flush=True)
        rows = cells(runs)
        table = markdown(rows)
        out.write("table.md", table)
        out.write("table.json", json.dumps({"rows": rows}, indent=1) + "\n")
    print(table)


if __name__ == "__main__":
    main()

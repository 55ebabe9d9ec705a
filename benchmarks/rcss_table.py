"""The simulator table of docs/rcss.md: rivals none/static/chasers x kb/engine/straight.

Runs ``etkb rcss play --start-server`` once per cell, each inside its own private
network namespace (``unshare -n``, loopback only), noise off, and prints the table
in Markdown. Needs an installed server (``ETKB_RCSSSERVER`` or ``PATH``,
docs/rcss.md) and root or user namespaces for ``unshare``.

    python benchmarks/rcss_table.py --episodes 100 --out out/rcss-table
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from etkb.rcss.server import ServerNotFound, find_server, private_network

RIVALS = ("none", "static", "chasers")
DECIDERS = ("kb", "engine", "straight")


def cell(out: Path, rivals: str, decider: str, episodes: int, seed: int) -> dict:
    return play(out / f"{rivals}-{decider}", rivals, decider, "paper", episodes, seed)


def play(where: Path, rivals: str, decider: str, mode: str, episodes: int, seed: int,
         rules: tuple[str, ...] = ()) -> dict:
    """One ``etkb rcss play --start-server`` run in a private network, its JSON summary.

    ``rules``: rule files given as ``--rules`` (their field is the pitch's homes)."""
    argv = [sys.executable, "-m", "etkb", "rcss", "play", "--start-server", "--json",
            "--quiet", "--no-replay", "--episodes", str(episodes), "--rivals", rivals,
            "--decider", decider, "--mode", mode, "--seed", str(seed), "--out", str(where),
            "--server", str(find_server())]
    for r in rules:
        argv += ["--rules", r]
    proc = subprocess.run(private_network(argv), capture_output=True, text=True,
                          stdin=subprocess.DEVNULL, timeout=7200)
    if proc.returncode != 0:
        raise SystemExit(f"{rivals}/{decider}/{mode} failed: {proc.stderr[-1500:]}")
    return json.loads(proc.stdout)


def row(s: dict) -> str:
    lo, hi = s["goals_95ci"]
    med = s["median_cycles_to_goal"]
    return (f"| {s['rivals']} | {s['decider']} | {s['episodes']} | "
            f"{s['goals_per_episode']:.2f} ({lo:.2f}-{hi:.2f}) | "
            f"{'-' if med is None else f'{med:g}'} | {s['timeouts']} | {s['tackles']} | "
            f"{s['endings']['out'] + s['endings']['back']} | {s['misses']} | "
            f"{s['learned']} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("out/rcss-table"))
    a = ap.parse_args()
    try:
        find_server()
    except ServerNotFound as exc:
        raise SystemExit(f"rcss_table: {exc}") from None
    t0 = time.monotonic()
    print(f"{os.cpu_count()} cores; {a.episodes} episodes per cell, seed {a.seed}, "
          f"noise off, synch mode", flush=True)
    print("| rivals | decider | episodes | goals/episode (95% CI) | median cycles to goal | "
          "timeouts | tackles | out/back | misses | learned |")
    print("| --- | --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |", flush=True)
    for rivals in RIVALS:
        for decider in DECIDERS:
            print(row(cell(a.out, rivals, decider, a.episodes, a.seed)), flush=True)
    print(f"\nwall time {time.monotonic() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    main()

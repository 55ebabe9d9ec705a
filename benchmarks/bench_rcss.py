"""The simulator client's work per cycle, over a recorded rcssserver 19.0.0 episode.

Replays ``../shared/rcss/episode_v15_nonoise.{player,trainer}.jsonl`` (beside the
repository) step by step, without a server: each cycle's datagrams are parsed
(the player's sense_body, see, hears and think; the trainer's see_global and
think), the world is mapped to place homes, the kb decider decides (or its kept
plan goes on) and the command is built, as ``etkb rcss play`` does every cycle.

Prints the median and 99th percentile per cycle (wall clock, and the CPU time
of the client's thread, which leaves out the time other processes hold the
cores), the first decision after connect (the decider built and warmed before
kick-off, as the client does), and the ratio to parsing every datagram in full,
measured in this run. The client reads its world from the trainer, so it parses
its player's ``see`` and ``sense_body`` for their shape only (``skip``).
Targets (issue 10): median <= 200 us, p99 <= 2 ms, first decision <= 10 ms.

    python benchmarks/bench_rcss.py [--repeat 20]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path

import harness

from etkb.mapping.geometry import RCSS
from etkb.rcss.act import Act
from etkb.rcss.adapter import Adapter, Plan
from etkb.rcss.deciders import build_decider
from etkb.rcss.protocol import SeeGlobal, Think, parse

SKIP = frozenset({"see", "sense_body"})
SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "rcss"


def steps() -> list[list[bytes]]:
    """The server's datagrams of each play_on step: both connections, in order."""
    recs = []
    for name in ("episode_v15_nonoise.player.jsonl", "episode_v15_nonoise.trainer.jsonl"):
        path = SHARED / name
        if not path.is_file():
            raise SystemExit(f"recorded transcript not found: {path}")
        recs += [json.loads(line) for line in path.open(encoding="utf-8")]
    recs = sorted((r for r in recs if r["dir"] == "recv" and "msg" in r), key=lambda r: r["seq"])
    out: dict[int, list[bytes]] = {}
    for r in recs:
        if 1 <= r["cycle"] <= 69:  # play_on, before the goal
            out.setdefault(r["cycle"], []).append(r["msg"].encode() + b"\0")
    return [out[c] for c in sorted(out)]


def parse_only(cycle: list[bytes]) -> None:
    for d in cycle:
        parse(d)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=20, help="replays of the episode")
    a = ap.parse_args()
    cycles = steps()
    with tempfile.TemporaryDirectory() as tmp:
        with harness.stopwatch() as warm_up:
            decider, warm = build_decider("kb", RCSS, kb_path=Path(tmp) / "kb.sqlite")
        adapter = Adapter("PyKB", 1)
        act = Act(RCSS, adapter.centres)
        client = harness.Latency()  # a cycle of the client: parse, map, decide, command
        baseline = harness.Latency()  # the same cycle's datagrams parsed in full
        first = harness.Latency()  # the first decision after connect
        decisions = 0
        for rep in range(a.repeat + 1):  # the first replay warms the caches; not counted
            if rep == 1:
                client.clear()
                baseline.clear()
            adapter.reset()
            decider.reset()
            plan: Plan | None = None
            for cycle in cycles:
                with client:
                    world = None
                    for d in cycle:
                        m = parse(d, SKIP)
                        if isinstance(m, SeeGlobal):
                            world = m
                        elif isinstance(m, Think):
                            pass
                    assert world is not None
                    s = adapter.read(world)
                    why = plan.finished(s, 60) if plan is not None else "start"
                    if why is not None:
                        if first.wall:
                            choice = decider.choose(s.view)
                        else:
                            with first:
                                choice = decider.choose(s.view)
                        plan = Plan(choice, s.time, s.view.robot, s.view.ball, s.view.occupied)
                        decisions += 1
                    assert plan is not None
                    act.command(plan.choice, s)
                with baseline:
                    parse_only(cycle)
        decider.close()
    us = 1e6
    warm_s = warm_up.wall
    first_ms = first.wall[0] * 1000 if first.wall else None
    cmed, cp99 = statistics.median(client.cpu) * us, client.quantile(0.99, "cpu") * us
    med, p99 = statistics.median(client.wall) * us, client.quantile(0.99, "wall") * us
    bmed, bp99 = statistics.median(baseline.wall) * us, baseline.quantile(0.99, "wall") * us
    print(f"bench_rcss: {len(client.wall)} cycles ({len(cycles)} per replay x {a.repeat}), "
          f"{decisions} decisions, {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    print(f"  warm-up before kick-off: {warm_s * 1000:.0f} ms ({warm.learned} conditions "
          f"learned, {warm.kb_rules} rules)")
    print(f"  first decision after connect: {first_ms:.3f} ms (target <= 10 ms)")
    print(f"  {'':34} {'median':>10} {'p99':>10} {'x parse':>8}")
    print(f"  {'parse all in full (baseline)':34} {bmed:8.1f}us {bp99:8.1f}us {1.0:8.2f}")
    print(f"  {'client: parse, map, decide, command':34} {med:8.1f}us {p99:8.1f}us "
          f"{med / bmed:8.2f}")
    print(f"  {'client, CPU time of its thread':34} {cmed:8.1f}us {cp99:8.1f}us")
    print(f"  load average {os.getloadavg()[0]:.1f} (wall times include waiting for a core)")
    first_ok = first_ms is not None and first_ms <= 10
    for what, m, p in (("wall clock", med, p99), ("CPU time", cmed, cp99)):
        ok = m <= 200 and p <= 2000 and first_ok
        print(f"  targets (median <= 200 us, p99 <= 2 ms, first <= 10 ms), {what}: "
              f"{'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()

"""Match speed: one tick, and a 1,000-match comparison.

    python benchmarks/bench_match.py            # ticks, then 1,000 matches per decider
    python benchmarks/bench_match.py --quick    # ticks, then 100 matches per decider

A tick is everything the match does in one cycle: map every agent and the ball to
place homes with the grid mapper, decide for every robot of ours (the knowledge
base with learning on a miss, a loop within an attack counting as one, through the
inference engine), move everyone, roll the ball, resolve tackles and saves; once
without the attack histories that find the loops, for their cost. Printed beside
it, measured in the same run: its parts alone (the grid mapping of the tick's
objects, one engine decision), so the ratios say where a tick's time goes. Aim: a tick under 100 us.

The comparison plays every decider kind (kb, engine, straight, random) over the
same seeded matches of 200 ticks against one line-up, one worker process per
decider kind (at most the CPUs), and prints the wall time. Aim: well under a
minute for 1,000 matches.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

import harness
import numpy as np

from etkb.decide.learning import LearningDecider
from etkb.mapping.grid import GridMapper
from etkb.match.compare import compare
from etkb.match.play import SCENARIOS, build_deciders, open_match_kb
from etkb.match.sim import Match, MatchConfig


def tick_times(scenario: str, teammates: int, record: bool, ticks: int = 3000,
               loops: bool = True) -> tuple[float, Match]:
    """Median seconds per tick over ``ticks`` ticks of one kb match (learning warmed up)."""
    config = MatchConfig(ticks=ticks, rivals=SCENARIOS[scenario], teammates=teammates)
    with tempfile.TemporaryDirectory() as tmp:
        kb = open_match_kb(Path(tmp) / "kb.sqlite")
        source = LearningDecider(kb)
        # Warm up: the first misses of a knowledge base learn (milliseconds each).
        Match(build_deciders("kb", config=config, seed=99, source=source, loops=loops),
              seed=99, config=config, record=False).play()
        match = Match(build_deciders("kb", config=config, seed=0, source=source, loops=loops),
                      seed=0, config=config, record=record)
        ticks_taken = harness.Latency()
        for _ in range(ticks):
            with ticks_taken:
                match.step()
        kb.close()
    return statistics.median(ticks_taken.wall), match


def parts(match: Match) -> tuple[float, float]:
    """Seconds for the tick's grid mapping alone and one engine decision alone."""
    grid = GridMapper(match.pitch)
    points = [(a.x, a.y) for a in match.agents] + [(match.ball.x, match.ball.y)]
    mapping = harness.measure(lambda: grid.homes(np.array(points)), rounds=5, number=5000,
                              warmup=0)
    engine = match.deciders[0].source.engine  # type: ignore[attr-defined]
    decide = harness.measure(lambda: engine.decide(14, 10, (6, 7)), rounds=5, number=20000,
                             warmup=0)
    return mapping.best, decide.best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100 matches instead of 1,000")
    ap.add_argument("--scenario", default="zones", choices=sorted(SCENARIOS))
    args = ap.parse_args()

    print("one tick (median of 3,000; kb decider with learning on a miss or a loop, grid mapper); "
          f"{harness.machine()}")
    base: float | None = None
    for teammates, record, loops in ((0, False, True), (0, False, False), (1, False, True),
                                     (3, False, True), (1, True, True)):
        t, match = tick_times(args.scenario, teammates, record, loops=loops)
        if base is None:
            mapping, decide = parts(match)
            base = t
            print(f"  parts alone: grid homes of {len(match.agents) + 1} objects "
                  f"{mapping * 1e6:.1f} us, one engine decide {decide * 1e6:.2f} us")
        what = f"{1 + teammates} of ours, {len(match.rivals)} rivals" + (
            ", recording the log" if record else "") + ("" if loops else ", no loop learning")
        print(f"  tick, {what:<35} {t * 1e6:6.1f} us  ({t / base:4.2f}x the 1-robot tick)")

    matches = 100 if args.quick else 1000
    config = MatchConfig(ticks=200, rivals=SCENARIOS[args.scenario])
    for workers in (None, 1):
        with harness.stopwatch() as sw:
            cmp = compare(matches, seed=0, config=config, workers=workers,
                          scenario=args.scenario)
        wall = sw.wall
        label = "one process per decider" if workers is None else "one process"
        per = ", ".join(f"{r.decider} {r.seconds:.1f} s" for r in cmp.rows)
        ticks = matches * 200 * len(cmp.rows)
        print(f"comparison, {matches} matches x {len(cmp.rows)} deciders x 200 ticks "
              f"({args.scenario}), {label}: {wall:.1f} s wall, {wall / ticks * 1e6:.1f} us "
              f"per tick\n    ({per})")


if __name__ == "__main__":
    main()

"""`decide` and `decide_batch` against an older tree of etkb, in the same run.

Two worker processes (``harness.TreeWorker``), one importing today's etkb and one the
tree of ``--baseline`` (default ``f6f7982``, etkb 0.2 as issue 21 reviewed it), each
build the same engine over :func:`etkb.engine.synthetic.occupancy_rules` on the 4 x 4
field (211 and 200,000 rules; ``--quick``: 211 and 20,000) and time, in turns that
alternate which tree goes first:

* **batch**: ``Engine.decide_batch`` over 1,000,000 random rows (a robot, a ball and 0-4
  occupied homes, int64 arrays and one uint64 mask a row), rows per second;
* **decide**: ``Engine.decide`` over 100,000 of the same situations (the occupied homes
  a tuple), seconds per call, after one pass that makes the decisions they reach.

Both trees answer the same rows first and the benchmark checks they agree. It prints the
machine's cores and load, each figure of both trees and their ratio. The goals of issue
26: ``decide_batch`` >= 12 M rows/s at 200,000 rules, ``decide`` <= 0.6 µs.

Run ``python benchmarks/bench_decide.py`` (``--clock cpu``: each worker's CPU time).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

import harness

ROWS = 1_000_000
CALLS = 100_000

_state: dict[str, Any] = {}


def setup(n_rules: int, seed: int, clock: str) -> int:
    """Build the engine and the rows in this worker (kept for the rounds); its rule count."""
    import numpy as np

    from etkb.engine.core import Engine, EngineRule
    from etkb.engine.synthetic import occupancy_rules
    from etkb.field import Field

    harness.set_clock(clock)
    field = Field(4, 4)
    engine = Engine([EngineRule(r) for r in occupancy_rules(field, n_rules, seed=seed)], field)
    rng = np.random.default_rng(seed)
    robots = rng.integers(1, field.size + 1, ROWS)
    balls = (robots - 1 + rng.integers(1, field.size, ROWS)) % field.size + 1  # never the robot
    masks = np.zeros(ROWS, dtype=np.uint64)
    for _ in range(4):  # up to four occupied homes, none the robot's or the ball's
        h = rng.integers(1, field.size + 1, ROWS)
        keep = (h != robots) & (h != balls) & (rng.random(ROWS) < 0.5)
        masks |= np.where(keep, np.uint64(1) << (h - 1).astype(np.uint64), np.uint64(0))
    calls = [(int(r), int(b), tuple(h for h in range(1, field.size + 1) if int(m) >> (h - 1) & 1))
             for r, b, m in zip(robots[:CALLS], balls[:CALLS], masks[:CALLS], strict=True)]
    engine.decide_batch(robots[:10], balls[:10], masks[:10])  # compiled, laid out
    for call in calls:  # every decision these calls reach made once
        engine.decide(*call)
    _state.update(engine=engine, robots=robots, balls=balls, masks=masks, calls=calls)
    return len(engine.rules)


def answers(n: int) -> list[list[int]]:
    """The first ``n`` rows' (robot_to, ball_to, tier), to check the trees agree."""
    out = _state["engine"].decide_batch(_state["robots"][:n], _state["balls"][:n],
                                        _state["masks"][:n])
    return [out.robot_to.tolist(), out.ball_to.tolist(), out.tier.tolist()]


def batch_round() -> dict[str, list[float]]:
    """One ``decide_batch`` over every row: seconds per row on both clocks."""
    s = _state
    t = harness.measure(lambda: s["engine"].decide_batch(s["robots"], s["balls"], s["masks"]),
                        rounds=1, warmup=0)
    return harness.Timing([w / ROWS for w in t.wall], [c / ROWS for c in t.cpu]).as_dict()


def decide_round() -> dict[str, list[float]]:
    """One ``decide`` per call: seconds per call on both clocks."""
    decide = _state["engine"].decide
    return harness.chunked(decide, _state["calls"], CALLS)().as_dict()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="211 and 20,000 rules")
    parser.add_argument("--baseline", default="f6f7982",
                        help="the git ref of the older tree ('' for none)")
    parser.add_argument("--rounds", type=int, default=7, help="rounds of each tree")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall")
    args = parser.parse_args(argv)
    harness.set_clock(args.clock)
    sizes = (211, 20_000) if args.quick else (211, 200_000)
    print(f"{harness.machine()} at the start; {args.clock} clock; median of {args.rounds} "
          f"rounds, the trees in turn")
    with harness.workers(args.baseline) as (today, older):
        if older is None and args.baseline:
            print(f"no older tree: git has no {args.baseline!r} here; today's figures only")
        trees = {"today": today, **({args.baseline: older} if older is not None else {})}
        print(f"| rules | call | {' | '.join(trees)} |" + (" ratio |" if older else ""))
        print("| ---: | --- |" + " ---: |" * (len(trees) + (1 if older else 0)))
        for n in sizes:
            for w in trees.values():
                w.call("bench_decide:setup", n, args.seed, args.clock)
            if older is not None:
                assert today.call("bench_decide:answers", 20_000) == \
                    older.call("bench_decide:answers", 20_000), "the trees disagree"
            for call, unit, scale in (("batch_round", "M rows/s", None),
                                      ("decide_round", "µs", 1e6)):
                got = harness.alternate({k: w.timing(f"bench_decide:{call}")
                                         for k, w in trees.items()}, args.rounds)
                med = {k: t.median for k, t in got.items()}
                cells = [f"{1 / v / 1e6:.1f} {unit}" if scale is None else
                         f"{v * scale:.3f} {unit}" for v in med.values()]
                ratio = ""
                if older is not None:
                    ratio = f" {med[args.baseline] / med['today']:.2f}x |"
                name = "decide_batch" if scale is None else "decide"
                print(f"| {n:,} | `{name}` | {' | '.join(cells)} |{ratio}", flush=True)
    print(f"{harness.machine()} at the end (ratio: the older tree's time / today's)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

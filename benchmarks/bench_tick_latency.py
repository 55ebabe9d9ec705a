"""The tick's worst case: learning on a miss inside the tick, or off it.

    python benchmarks/bench_tick_latency.py --matches 200      # per line-up, seed 0
    python benchmarks/bench_tick_latency.py --matches 1000 --mode paper

Plays, for each line-up of the own match (zones, mixed, press), the knowledge
base's series of ``--matches`` seeded matches of 200 ticks twice, match by match
interleaved (one knowledge base per series, as ``etkb match compare`` plays it):

- **in the tick**: a miss learns inside the decision (``LearningDecider(defer=0)``,
  every mode but the ``background`` lever);
- **off the tick**: the ``background`` lever, the solve in a background thread and
  the rule stored ``learn_ticks`` ticks later (``LearningDecider(defer=2)``).

Each tick (``Match.step``) is one :class:`harness.Latency` sample: its wall time
and the CPU time of the thread playing it (``time.thread_time``: the background
thread's work and the other processes of a loaded machine do not count in it).
What a process or a series computes once (the learner's imports, the shot model's
estimates, the engine over the knowledge base's first rules) is done before the
timing, and the learner's caches are emptied before every match of either series
(so each solves its own situations).

Printed per line-up and way: the median, the 99th percentile and the worst tick;
the worst of the ticks that solved a situation (in the tick) or stored a rule (off
it); the goal rate of each series (the two differ only by the ticks a learned rule
takes to arrive); the waits (results not ready at their tick). The figures that
matter are the CPU ones: under load a tick's wall time is mostly the scheduler's.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import harness  # noqa: E402

from etkb.decide.learning import LearningDecider, _learn_exact  # noqa: E402
from etkb.field import DEFAULT_FIELD  # noqa: E402
from etkb.learner.synthesis.solve import learn_rule, solve  # noqa: E402
from etkb.match.navigation import navigation_mode  # noqa: E402
from etkb.match.play import SCENARIOS, _shot_model, build_deciders, open_match_kb  # noqa: E402
from etkb.match.sim import Match, MatchConfig  # noqa: E402

LINE_UPS = ("zones", "mixed", "press")


class Series:
    """One knowledge base's series of matches, timed tick by tick."""

    def __init__(self, path: Path, config: MatchConfig, defer: int) -> None:
        self.config = config
        self.kb = open_match_kb(path)
        self.source = LearningDecider(self.kb, defer=defer)
        _ = self.source.engine  # built before the first tick (once a series, not a miss)
        self.ticks = harness.Latency()
        self.learning = harness.Timing()
        """the ticks that solved a situation (in the tick) or stored a rule (off it)"""
        self.goals = self.attacks = 0

    def play(self, seed: int) -> None:
        src, config = self.source, self.config
        # Each series solves its own situations: the learner's caches are the process's,
        # and the other series may have just solved the same ones.
        _learn_exact.cache_clear()
        solve.cache_clear()
        deciders = build_deciders("kb", config=config, seed=seed, source=src)
        match = Match(deciders, seed=seed, config=config, record=False,
                      on_tick=src.advance if src.defer else None)
        ticks = self.ticks
        for _ in range(config.ticks):
            # A tick that learned: it solved a situation (in the tick) or stored a rule.
            before = src.learned + src.unlearnable - src.remembered
            with ticks:
                match.step()
            if src.learned + src.unlearnable - src.remembered != before:
                self.learning.add(ticks.wall[-1], ticks.cpu[-1])
        src.settle()
        result = match.result()
        self.goals += result.goals
        self.attacks += result.attacks

    def close(self) -> None:
        self.source.close()
        self.kb.close()


def warm_up(config: MatchConfig) -> None:
    """What a tick computes once per process, done before the timing: the learner's
    imports and first model, and the shot model's every estimate (``shoot``)."""
    learn_rule(DEFAULT_FIELD, 1, 5, frozenset({2, 6}))
    if "shoot" in config.navigation.levers:
        shots, pitch = _shot_model(config.pitch, config.physics), config.pitch
        cell, half = shots.CELL, pitch.width / 2
        for ix in range(int(pitch.length / cell) + 2):
            for iy in range(-int(half / cell) - 1, int(half / cell) + 2):
                shots.chance(ix * cell, iy * cell)


def line(name: str, s: Series) -> str:
    us = 1e6

    def stats(values: list[float]) -> str:
        return (f"median {statistics.median(values) * us:6.0f}  "
                f"p99 {harness.quantile(values, 0.99) * us:6.0f}  worst {max(values) * us:7.0f}")

    learn = (f"{max(s.learning.cpu) * us:7.0f} cpu / {max(s.learning.wall) * us:7.0f} wall"
             if s.learning.cpu else "      —")
    rate = s.goals / s.attacks if s.attacks else 0.0
    return (f"  {name:13s} cpu us: {stats(s.ticks.cpu)} | wall us: {stats(s.ticks.wall)}\n"
            f"  {'':13s} worst learning tick ({len(s.learning.cpu)}): {learn};"
            f" goal rate {rate:.3f}; rules {len(s.kb)}; waits {s.source.waits},"
            f" safe-move answers {s.source.deferred}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--matches", type=int, default=200, help="seeded matches per line-up")
    ap.add_argument("--seed", type=int, default=0, help="match k plays seed SEED + k")
    ap.add_argument("--mode", choices=("navigation", "paper"), default="navigation",
                    help="the levers the matches are played with (besides the learning)")
    ap.add_argument("--learn-ticks", type=int, default=2,
                    help="off the tick: ticks from a miss to its rule stored")
    ap.add_argument("--rivals", choices=LINE_UPS, action="append", default=None,
                    help="line-up(s) to play (repeatable; default: all three)")
    args = ap.parse_args(argv)
    if args.matches < 1 or args.learn_ticks < 1:
        ap.error("--matches and --learn-ticks must be at least 1")
    with harness.stopwatch() as run:
        print(f"kb series, {args.matches} matches of 200 ticks per line-up, seed {args.seed}, "
              f"{args.mode} mode; in the tick and off it ({args.learn_ticks} ticks), interleaved")
        for line_up in args.rivals or LINE_UPS:
            config = MatchConfig(ticks=200, rivals=SCENARIOS[line_up],
                                 navigation=navigation_mode(args.mode))
            warm_up(config)
            with tempfile.TemporaryDirectory() as tmp:
                inside = Series(Path(tmp) / "a.sqlite", config, 0)
                off = Series(Path(tmp) / "b.sqlite", config, args.learn_ticks)
                for k in range(args.matches):
                    inside.play(args.seed + k)
                    off.play(args.seed + k)
                print(f"{line_up}:")
                print(line("in the tick", inside))
                print(line("off the tick", off))
                inside.close()
                off.close()
    print(f"({run.wall:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The tick's cost on finer fields: CPU time per tick of the knowledge base's matches.

    python benchmarks/field_ticks.py [--matches 20] [--rounds 5] [--field 8x6 ...]

For each line-up of the own match (zones, mixed, press) and each field (4 x 4, 8 x 6,
8 x 8, 10 x 7 by default), the knowledge base with the rules learned for the field
(``rules/learned/WxH.etr``) plays ``--matches`` seeded matches of 200 ticks in the
navigation mode, ``--rounds`` times, the fields taking turns within each round (so
that a change of the machine's load falls on every field alike). Each match is
timed by the CPU time of this process (``time.process_time``: other work on the
machine does not count), from the first tick to the last; the knowledge base is
built before the first round and kept (as a comparison's series keeps it), and the
round's matches are played once untimed first, so neither the rules' import, the
engine's tables nor the shot model's first estimates count as ticks. Prints, per
line-up and field, the median of the rounds' microseconds per tick and their range,
with the knowledge base's size.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import harness  # noqa: E402

from etkb.decide.learning import LearningDecider  # noqa: E402
from etkb.field import Field  # noqa: E402
from etkb.match.navigation import MODES, Navigation  # noqa: E402
from etkb.match.play import SCENARIOS, match_pitch, open_match_kb, play_match  # noqa: E402
from etkb.match.sim import MatchConfig  # noqa: E402
from etkb.rules import RULES_DIR  # noqa: E402

LINE_UPS = ("zones", "mixed", "press")
TICKS = 200


def _field(text: str) -> Field:
    w, _, h = text.partition("x")
    return Field(int(w), int(h))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--matches", type=int, default=20, help="matches per round")
    ap.add_argument("--rounds", type=int, default=5, help="rounds (the fields take turns)")
    ap.add_argument("--seed", type=int, default=0, help="match k plays seed SEED + k")
    ap.add_argument("--field", action="append", default=None,
                    help="a field WxH with rules/learned/WxH.etr (repeatable; default: "
                         "4x4, 8x6, 8x8, 10x7)")
    a = ap.parse_args(argv)
    fields = [_field(f) for f in (a.field or ["4x4", "8x6", "8x8", "10x7"])]
    load = os.getloadavg()
    print(f"{os.cpu_count()} cores, load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} "
          f"at the start; {a.matches} matches of {TICKS} ticks per round, {a.rounds} rounds, "
          "navigation mode, CPU time of the process", flush=True)
    print("| line-up | field | KB rules | µs per tick, median of the rounds | range |")
    print("| --- | --- | ---: | ---: | --- |")
    with tempfile.TemporaryDirectory() as tmp:
        for line_up in LINE_UPS:
            series = {}
            for f in fields:
                name = f"{f.width}x{f.height}"
                config = MatchConfig(ticks=TICKS, rivals=SCENARIOS[line_up],
                                     pitch=match_pitch(f),
                                     navigation=Navigation(MODES["navigation"]))
                kb = open_match_kb(Path(tmp) / f"{line_up}-{name}.sqlite",
                                   RULES_DIR / "learned" / f"{name}.etr", f)
                series[name] = (config, kb, LearningDecider(kb), [])
            for _name, (config, _kb, source, _rounds) in series.items():
                for k in range(a.matches):  # the warm-up, untimed
                    play_match(a.seed + k, decider="kb", config=config, source=source,
                               record=False)
            for _ in range(a.rounds):
                for config, _kb, source, rounds in series.values():
                    cpu = 0.0
                    for k in range(a.matches):
                        with harness.stopwatch() as sw:
                            play_match(a.seed + k, decider="kb", config=config, source=source,
                                       record=False)
                        cpu += sw.cpu
                    rounds.append(cpu / (a.matches * TICKS) * 1e6)
            for name, (_config, kb, _source, rounds) in series.items():
                print(f"| {line_up} | {name} | {len(kb)} | {statistics.median(rounds):.0f} | "
                      f"{min(rounds):.0f}-{max(rounds):.0f} |", flush=True)
                kb.close()
    load = os.getloadavg()
    print(f"\nload average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} at the end "
          f"({time.strftime('%H:%M:%S')})")
    return 0


if __name__ == "__main__":
    sys.exit(main())

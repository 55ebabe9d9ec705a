"""The exact obstacle-aware rules: what they cost a decision, and the precompute's time.

``Engine.decide`` over the base rules alone and over the base rules with the exact
rules of ``etkb learn exact`` (``rules/learned/4x4-exact-k3.etr`` by default) answer
the same random queries (a robot, a ball and ``--rivals`` occupied homes), taking
turns chunk by chunk so that a change of the machine's load hits both alike. It
prints the median time per query of each and their ratio, measured in this run,
and, with ``--precompute``, the seconds of ``build_exact`` for the base's field and
``--max-rivals``, serially and on a local Dask cluster of ``--workers`` processes.

Run ``python benchmarks/bench_exact.py`` (``--quick`` for a short run).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import sys
from pathlib import Path

import harness

from etkb.engine.core import Engine
from etkb.field import Field
from etkb.lang.parser import load_rule_file
from etkb.learner.synthesis.exact import build_exact, exact_engine, obstacle_free_rules

ROOT = Path(__file__).resolve().parent.parent


def queries(f: Field, rivals: int, n: int, seed: int) -> list[tuple[int, int, tuple[int, ...]]]:
    rnd = random.Random(seed)
    out = []
    homes = list(f.homes)
    while len(out) < n:
        robot, ball = rnd.sample(homes, 2)
        others = [h for h in homes if h not in (robot, ball)]
        out.append((robot, ball, tuple(sorted(rnd.sample(others, rivals)))))
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--base", default=str(ROOT / "rules/learned/4x4.etr"),
                   help="base rule file (default: rules/learned/4x4.etr)")
    p.add_argument("--exact", default=str(ROOT / "rules/learned/4x4-exact-k3.etr"),
                   help="exact rules (default: rules/learned/4x4-exact-k3.etr)")
    p.add_argument("--rivals", type=int, default=3, help="occupied homes per query")
    p.add_argument("--rounds", type=int, default=15, help="chunks per engine")
    p.add_argument("--chunk", type=int, default=20_000, help="queries per chunk")
    p.add_argument("--precompute", action="store_true", help="also time build_exact")
    p.add_argument("--max-rivals", type=int, default=3, help="k of the timed precompute")
    p.add_argument("--workers", type=int, default=2, help="processes of the timed cluster")
    p.add_argument("--quick", action="store_true", help="a short run")
    a = p.parse_args()
    if a.quick:
        a.rounds, a.chunk = 5, 5_000
    base = load_rule_file(a.base)
    h = base.header
    f = Field(h.width, h.height, h.goals or None) if h else Field(4, 4)
    exact = load_rule_file(a.exact)
    with harness.stopwatch() as build_plain:
        plain = Engine.from_rule_file(base, f)
    with harness.stopwatch() as build_both:
        both = exact_engine(base, exact, f)
    t_plain, t_both = build_plain.wall, build_both.wall
    qs = queries(f, a.rivals, a.chunk, 0)
    # One chunk of every query per round, the engines in turn (harness.alternate).
    times = harness.alternate({"base": harness.chunked(plain.decide, qs, len(qs)),
                               "base + exact": harness.chunked(both.decide, qs, len(qs))},
                              a.rounds)
    med = {k: v.median for k, v in times.items()}
    out = {
        "field": f"{f.width}x{f.height}", "rules_base": len(base.rules),
        "rules_exact": len(exact.rules), "exact_bytes": os.path.getsize(a.exact),
        "rivals_per_query": a.rivals,
        "decide_us": {k: round(v * 1e6, 3) for k, v in med.items()},
        "ratio": round(med["base + exact"] / med["base"], 3),
        "engine_build_ms": {"base": round(t_plain * 1e3, 1),
                            "base + exact": round(t_both * 1e3, 1)},
        "cores": os.cpu_count(), "load_average": os.getloadavg(),
    }
    if a.precompute:
        secs = {}
        for workers in (0, a.workers):
            with harness.stopwatch() as sw:
                build_exact(f, a.max_rivals, base if h else obstacle_free_rules(f),
                            workers=workers)
            secs[f"workers={workers}"] = round(sw.wall, 2)
        out["precompute_s"] = secs
        out["load_average_after"] = os.getloadavg()
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

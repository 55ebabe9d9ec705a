"""The engine at scale: 211 to 200,000 occupancy-conditioned rules on the 4 x 4 field.

For each size, :func:`etkb.engine.synthetic.occupancy_rules` makes the rules (a
general rule per robot and ball, then rules of growing specificity over the
layouts of the other homes), and the benchmark times

* **parse**: the rules' text through ``parse_rule_file`` (one run), and the memory
  the parse took (peak RSS growth of a forked child doing only that);
* **build**: ``Engine(rules)``;
* **decide**: ``Engine.decide`` on random situations (a robot, a ball and 0-4
  occupied homes), median per query over chunks of 1,000, in two passes over the
  same 100,000 situations: the first makes the decisions the queries reach (an
  engine makes each one on first use), the second finds them made;
* **batch**: ``Engine.decide_batch`` over 1,000,000 of them, median of 5 runs; its
  first call lays out the engine's arrays for the compiled loop ("arrays", timed
  once on 10 queries).

Then a match on a 10 x 7 field (70 homes): the rules learned exactly for it, in a
knowledge base, played by the learning decider for 2,000 ticks; it prints the cost
of a tick beside the same match on the 4 x 4 field with the paper's rules.

The ratios are against 211 rules in the same run. ``bench_decide.py`` times ``decide``
and ``decide_batch`` against an older tree of etkb in the same run.

Run ``python benchmarks/bench_scale.py`` (``--quick``: up to 20,000 rules).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import harness
import numpy as np

from etkb.engine.core import Engine, EngineRule, occupied_mask
from etkb.engine.synthetic import occupancy_rules
from etkb.field import Field
from etkb.lang.parser import parse_rule_file
from etkb.lang.printer import format_rule_file
from etkb.lang.syntax import RuleFile

FIELD = Field()
Query = tuple[int, int, tuple[int, ...]]

def make_queries(n: int, seed: int) -> list[Query]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        robot, ball = (int(h) for h in rng.choice(FIELD.size, 2, replace=False) + 1)
        others = [h for h in FIELD.homes if h not in (robot, ball)]
        k = int(rng.integers(0, 5))
        out.append((robot, ball, tuple(int(h) for h in rng.choice(others, k, replace=False))))
    return out


def decide_rounds(decide: Callable[..., object], queries: Sequence[Query]) -> harness.Timing:
    """Seconds per query of one pass over ``queries``, chunk by chunk (1,000 each)."""
    return harness.alternate({"decide": harness.chunked(decide, queries)},
                             -(-len(queries) // 1000))["decide"]


def _parse(text: str) -> None:
    parse_rule_file(text)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="up to 20,000 rules")
    parser.add_argument("--ticks", action="store_true",
                        help="only time the tick that learns a rule (default and durable)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                        help="time with the wall clock, or with this process's CPU time "
                             "(steadier on a machine shared with other work)")
    parser.add_argument("--parse-up-to", type=int, default=20_000,
                        help="parse only rule sets up to this size (the parser is not the "
                             "engine's; 200,000 rules take minutes)")
    args = parser.parse_args(argv)
    harness.set_clock(args.clock)
    if args.ticks:
        print(f"a tick that learns a rule, 211 paper rules, {harness.machine()} "
              f"(median of 3 x 20 misses each)")
        for name, (wall, cpu) in learned_ticks().items():
            print(f"  {name:8} wall {wall * 1e3:6.2f} ms   CPU {cpu * 1e3:6.2f} ms")
        return 0
    sizes = (211, 2_000, 20_000) if args.quick else (211, 2_000, 20_000, 200_000)
    queries = make_queries(100_000, args.seed)
    robots = np.array([q[0] for q in queries * 10])
    balls = np.array([q[1] for q in queries * 10])
    masks = np.array([occupied_mask(q[2]) for q in queries * 10], dtype=np.uint64)
    # Load the compiled kernels once, so that no row pays for it.
    warm = Engine([EngineRule(r) for r in occupancy_rules(FIELD, 2000, seed=args.seed)], FIELD)
    warm.decide_batch(robots[:10], balls[:10], masks[:10])
    del warm
    rows = []
    for n in sizes:
        rules = occupancy_rules(FIELD, n, seed=args.seed)
        ers = [EngineRule(r) for r in rules]
        per_pair = n / (FIELD.size * (FIELD.size - 1))
        parse_s, parse_mib = (None, None)
        if n <= args.parse_up_to:
            child = harness.in_child(_parse, format_rule_file(RuleFile(tuple(rules)), "paper"))
            parse_s = child.cpu if args.clock == "cpu" else child.wall
            parse_mib = child.peak_mib
        runs = 3 if n <= 20_000 else 1
        with harness.stopwatch() as first_build:  # the build kept, timed once
            engine = Engine(ers, FIELD)
        build = harness.Timing([first_build.wall], [first_build.cpu])
        if runs > 1:
            more = harness.measure(lambda ers=ers: Engine(ers, FIELD), rounds=runs - 1, warmup=0)
            build.wall += more.wall
            build.cpu += more.cpu
        build_s = build.median
        first = decide_rounds(engine.decide, queries)  # makes the decisions it reaches
        samples = decide_rounds(engine.decide, queries)
        arrays = harness.measure(lambda e=engine: e.decide_batch(robots[:10], balls[:10],
                                                                 masks[:10]), rounds=1, warmup=0)
        batch = harness.measure(lambda e=engine: e.decide_batch(robots, balls, masks), rounds=5)
        rows.append({
            "rules": n, "per_pair": per_pair, "parse": parse_s, "parse_mib": parse_mib,
            "build": build_s, "decide": samples.median, "first": first.median,
            "arrays": arrays.median, "batch": batch.median / len(robots),
        })
        del engine
        print(f"  {n:,} rules done", file=sys.stderr)

    def fmt(v: float | None, unit: str, scale: float, digits: int = 2) -> str:
        return "—" if v is None else f"{v * scale:,.{digits}f} {unit}"

    base = rows[0]
    print(f"{len(queries):,} queries, {len(robots):,} in each batch run; {harness.machine()}; "
          f"{args.clock} clock; ratios against 211 rules in this run")
    print("| rules | per (robot, ball) | parse | memory while parsing | build "
          "| `decide`, first pass | `decide` | ×211 | arrays | `decide_batch` | ×211 |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        print(f"| {r['rules']:,} | {r['per_pair']:.0f} | {fmt(r['parse'], 's', 1)} "
              f"| {fmt(r['parse_mib'], 'MiB', 1, 0)} | {fmt(r['build'], 's', 1)} "
              f"| {fmt(r['first'], 'µs', 1e6)} | {fmt(r['decide'], 'µs', 1e6)} "
              f"| {r['decide'] / base['decide']:.2f} | {fmt(r['arrays'], 's', 1)} "
              f"| {fmt(r['batch'], 'ns', 1e9, 0)} | {r['batch'] / base['batch']:.2f} |")
    top = rows[-1]
    print(f"at {top['rules']:,} rules: {1 / top['batch'] / 1e6:.1f} M decisions/s in batch")
    print(f"{harness.machine()} at the end")
    print()
    for label, tick in field_matches():
        print(f"match, {label}: {tick * 1e6:.0f} µs per tick (median of 3 matches of 2,000 ticks)")
    return 0


def field_matches() -> list[tuple[str, float]]:
    """Seconds per tick of a 2,000-tick match on the 4 x 4 and on a 10 x 7 field."""
    from etkb.decide.learning import LearningDecider
    from etkb.kb.store import KnowledgeBase
    from etkb.lang.paper import paper_rules_path
    from etkb.learner.algorithm.compress import compress, learned_traces, rule_file
    from etkb.learner.algorithm.mdp import HalfFieldMDP
    from etkb.learner.synthesis.solve import solve
    from etkb.mapping.geometry import HalfField
    from etkb.match.play import play_match
    from etkb.match.sim import MatchConfig

    out = []
    wide = Field(10, 7)
    mdp = HalfFieldMDP(wide)
    learned = rule_file(compress(learned_traces(mdp, solve(mdp))), wide, ("10 x 7",))
    cases = [("4 x 4, Tables 2-17", FIELD, paper_rules_path(), HalfField()),
             ("10 x 7, learned rules", wide, learned, HalfField(grid=wide, goal_width=12.0))]
    for label, field, rules, pitch in cases:
        with tempfile.TemporaryDirectory() as tmp:
            kb = KnowledgeBase(Path(tmp) / "kb.sqlite", field=field)
            kb.import_file(rules)
            decider = LearningDecider(kb)
            config = MatchConfig(pitch=pitch, ticks=2000)
            play_match(0, decider="kb", config=config, source=decider, record=False)
            seeds = iter((1, 2, 3))
            ticks = harness.measure(
                lambda s=seeds, c=config, d=decider: play_match(next(s), decider="kb", config=c,
                                                                source=d, record=False),
                rounds=3, warmup=0)
            times = [s / 2000 for s in ticks.samples()]
            kb.close()
        out.append((f"{label} ({len(kb_rules(rules))} rules)", statistics.median(times)))
    return out


def learned_ticks(rounds: int = 3, misses: int = 20) -> dict[str, tuple[float, float]]:
    """Median (wall, CPU) seconds of a tick that learns a rule, by default and ``durable``.

    The learning decider over the paper's 211 rules in a fresh knowledge base, on the
    conditions Tables 2-17 leave out, each under one occupied candidate home after
    another (each a new rule: solved, stored, the engine extended, decided); the two
    settings take turns, ``rounds`` times each, the learner's memory cleared before each.
    """
    from etkb.decide.learning import LearningDecider, _learn_exact
    from etkb.kb.store import KnowledgeBase
    from etkb.lang.paper import paper_rules_path

    found: dict[bool, list[tuple[float, float]]] = {False: [], True: []}
    for durable in (False, True) * rounds:
        _learn_exact.cache_clear()
        with tempfile.TemporaryDirectory() as tmp:
            kb = KnowledgeBase(Path(tmp) / "kb.sqlite")
            kb.import_file(paper_rules_path())
            decider = LearningDecider(kb, durable=durable)
            engine = decider.engine
            todo = []
            for r in FIELD.homes:
                for b in FIELD.homes:
                    if r != b and not engine.covers(r, b):
                        around = FIELD.neighbours(b) if FIELD.adjacent(r, b) \
                            else FIELD.neighbours(r)
                        todo += [(r, b, (c,)) for c in sorted(around - {r, b})]
            for r, b, occ in todo[:misses]:
                n = len(kb)
                with harness.stopwatch() as sw:
                    decider.decide(r, b, occ)
                if len(kb) == n + 1:
                    found[durable].append((sw.wall, sw.cpu))
            kb.close()
    return {("durable" if d else "default"): (statistics.median(w for w, _ in v),
                                               statistics.median(c for _, c in v))
            for d, v in found.items()}


def kb_rules(rules: object) -> tuple[object, ...]:
    from etkb.lang.parser import load_rule_file

    return (rules if isinstance(rules, RuleFile) else load_rule_file(rules)).rules  # type: ignore[arg-type]


if __name__ == "__main__":
    sys.exit(main())

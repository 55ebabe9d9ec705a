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

With ``--baseline REV`` (default ``0fc6915``, the engine that made every decision at build),
the engine of that commit is loaded from git and timed on the same rules in the
same run, interleaved chunk by chunk with today's, so the ratios hold under load.

Run ``python benchmarks/bench_scale.py`` (``--quick``: up to 20,000 rules).
"""

from __future__ import annotations

import argparse
import gc
import multiprocessing as mp
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from baseline import module_from_git, peak_rss_kib

from etkb.engine.core import Engine, EngineRule, occupied_mask
from etkb.engine.synthetic import occupancy_rules
from etkb.field import Field
from etkb.lang.parser import parse_rule_file
from etkb.lang.printer import format_rule_file
from etkb.lang.syntax import RuleFile

FIELD = Field()
Query = tuple[int, int, tuple[int, ...]]

clock = time.perf_counter
"""What the samples are timed with: wall clock, or this process's CPU time (``--clock cpu``,
which leaves out the time other processes on a shared machine held the core)."""


def baseline_engine(rev: str) -> ModuleType | None:
    """``etkb/engine/core.py`` of commit ``rev``, loaded beside today's (None: no git)."""
    return module_from_git(rev, "etkb/engine/core.py", "etkb.engine._baseline_core")


def make_queries(n: int, seed: int) -> list[Query]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        robot, ball = (int(h) for h in rng.choice(FIELD.size, 2, replace=False) + 1)
        others = [h for h in FIELD.homes if h not in (robot, ball)]
        k = int(rng.integers(0, 5))
        out.append((robot, ball, tuple(int(h) for h in rng.choice(others, k, replace=False))))
    return out


def interleaved(fns: dict[str, Callable[[int, int, tuple[int, ...]], object]],
                queries: Sequence[Query], chunk: int = 1000) -> dict[str, list[float]]:
    """Seconds per query of each function, chunk by chunk in turn (load hits all alike)."""
    samples: dict[str, list[float]] = {name: [] for name in fns}
    for start in range(0, len(queries), chunk):
        part = queries[start:start + chunk]
        for name, fn in fns.items():
            t = clock()
            for r, b, occ in part:
                fn(r, b, occ)
            samples[name].append((clock() - t) / len(part))
    return samples


def _parse_child(text: str, conn: Any) -> None:
    before = peak_rss_kib()
    t = clock()
    parse_rule_file(text)
    conn.send((clock() - t, (peak_rss_kib() - before) / 1024))


def parse_cost(text: str) -> tuple[float, float | None]:
    """Seconds to parse ``text`` and the MiB its parse added to the peak (forked child)."""
    if "fork" not in mp.get_all_start_methods() or not os.path.exists("/proc/self/status"):
        t = clock()
        parse_rule_file(text)
        return clock() - t, None
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe()
    p = ctx.Process(target=_parse_child, args=(text, child))
    p.start()
    seconds, mib = parent.recv()
    p.join()
    return seconds, mib


def timed(fn: Callable[[], object], runs: int) -> tuple[float, object]:
    best: list[float] = []
    out: object = None
    for _ in range(runs):
        gc.collect()
        t = clock()
        out = fn()
        best.append(clock() - t)
    return statistics.median(best), out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="up to 20,000 rules")
    parser.add_argument("--ticks", action="store_true",
                        help="only time the tick that learns a rule (default and durable)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                        help="time with the wall clock, or with this process's CPU time "
                             "(steadier on a machine shared with other work)")
    parser.add_argument("--baseline", default="0fc6915",
                        help="the commit whose engine to time beside today's ('' for none)")
    parser.add_argument("--parse-up-to", type=int, default=20_000,
                        help="parse only rule sets up to this size (the parser is not the "
                             "engine's; 200,000 rules take minutes)")
    args = parser.parse_args(argv)
    global clock
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    if args.ticks:
        print(f"a tick that learns a rule, 211 paper rules, {os.cpu_count()} cores, "
              f"load average {os.getloadavg()[0]:.1f} (median of 3 x 20 misses each)")
        for name, (wall, cpu) in learned_ticks().items():
            print(f"  {name:8} wall {wall * 1e3:6.2f} ms   CPU {cpu * 1e3:6.2f} ms")
        return 0
    sizes = (211, 2_000, 20_000) if args.quick else (211, 2_000, 20_000, 200_000)
    old = baseline_engine(args.baseline) if args.baseline else None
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
            parse_s, parse_mib = parse_cost(format_rule_file(RuleFile(tuple(rules)), "paper"))
        runs = 3 if n <= 20_000 else 1
        build_s, engine = timed(lambda ers=ers: Engine(ers, FIELD), runs)
        assert isinstance(engine, Engine)
        fns: dict[str, Callable[..., object]] = {"new": engine.decide}
        old_engine: Any = None
        old_build = None
        if old is not None:
            old_build, old_engine = timed(lambda ers=ers: old.Engine(ers, FIELD), runs)
            fns["old"] = old_engine.decide
            for r, b, occ in queries[:3000]:
                a, o = engine.decide(r, b, occ), old_engine.decide(r, b, occ)
                assert (a.rule, a.robot_to, a.ball_to) == (o.rule, o.robot_to, o.ball_to)
        first = interleaved(fns, queries)
        samples = interleaved(fns, queries)
        # Alone: no other engine's chunk in between to take the cache.
        alone = interleaved({"new": engine.decide}, queries)
        t = clock()
        engine.decide_batch(robots[:10], balls[:10], masks[:10])
        arrays_s = clock() - t
        if old_engine is not None:
            old_engine.decide_batch(robots[:10], balls[:10], masks[:10])
        batch: list[float] = []
        ob: list[float] = []
        for i in range(5):  # the two engines' runs in turn
            pair = [(engine, batch), (old_engine, ob)] if old_engine is not None else \
                [(engine, batch)]
            for e, out in pair[::1 if i % 2 == 0 else -1]:
                t = clock()
                e.decide_batch(robots, balls, masks)
                out.append((clock() - t) / len(robots))
        old_batch = statistics.median(ob) if ob else None
        rows.append({
            "rules": n, "per_pair": per_pair, "parse": parse_s, "parse_mib": parse_mib,
            "build": build_s, "decide": statistics.median(samples["new"]),
            "first": statistics.median(first["new"]), "arrays": arrays_s,
            "alone": statistics.median(alone["new"]),
            "batch": statistics.median(batch), "old_build": old_build,
            "old_decide": statistics.median(samples["old"]) if "old" in samples else None,
            "old_batch": old_batch,
        })
        del engine, old_engine
        print(f"  {n:,} rules done", file=sys.stderr)

    def fmt(v: float | None, unit: str, scale: float, digits: int = 2) -> str:
        return "—" if v is None else f"{v * scale:,.{digits}f} {unit}"

    base = rows[0]
    print(f"{len(queries):,} queries, {len(robots):,} in each batch run; {os.cpu_count()} cores; "
          f"{args.clock} clock; "
          f"ratios against 211 rules in this run" +
          (f", old = engine of {args.baseline} in this run" if old else ""))
    print("| rules | per (robot, ball) | parse | memory while parsing | build | build (old) "
          "| `decide`, first pass | `decide` | ×211 | `decide` (old) | `decide` alone | ×211 "
          "| arrays "
          "| `decide_batch` | ×211 | `decide_batch` (old) |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
          "| ---: | ---: | ---: | ---: |")
    for r in rows:
        print(f"| {r['rules']:,} | {r['per_pair']:.0f} | {fmt(r['parse'], 's', 1)} "
              f"| {fmt(r['parse_mib'], 'MiB', 1, 0)} | {fmt(r['build'], 's', 1)} "
              f"| {fmt(r['old_build'], 's', 1)} | {fmt(r['first'], 'µs', 1e6)} "
              f"| {fmt(r['decide'], 'µs', 1e6)} "
              f"| {r['decide'] / base['decide']:.2f} | {fmt(r['old_decide'], 'µs', 1e6)} "
              f"| {fmt(r['alone'], 'µs', 1e6)} | {r['alone'] / base['alone']:.2f} "
              f"| {fmt(r['arrays'], 's', 1)} "
              f"| {fmt(r['batch'], 'ns', 1e9, 0)} | {r['batch'] / base['batch']:.2f} "
              f"| {fmt(r['old_batch'], 'ns', 1e9, 0)} |")
    top = rows[-1]
    print(f"at {top['rules']:,} rules: {1 / top['batch'] / 1e6:.1f} M decisions/s in batch")
    print(f"load average {' / '.join(f'{v:.1f}' for v in os.getloadavg())} at the end")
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
            times = []
            for seed in (1, 2, 3):
                t = clock()
                play_match(seed, decider="kb", config=config, source=decider, record=False)
                times.append((clock() - t) / 2000)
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
                wall, cpu = time.perf_counter(), time.process_time()
                decider.decide(r, b, occ)
                wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
                if len(kb) == n + 1:
                    found[durable].append((wall, cpu))
            kb.close()
    return {("durable" if d else "default"): (statistics.median(w for w, _ in v),
                                               statistics.median(c for _, c in v))
            for d, v in found.items()}


def kb_rules(rules: object) -> tuple[object, ...]:
    from etkb.lang.parser import load_rule_file

    return (rules if isinstance(rules, RuleFile) else load_rule_file(rules)).rules  # type: ignore[arg-type]


if __name__ == "__main__":
    sys.exit(main())

"""The knowledge base at scale: import and list throughput, and the tick that learns a rule.

* **import**: what ``etkb kb import FILE`` does, ``KnowledgeBase.import_file`` of a rule
  file of N generated occupancy-conditioned rules
  (:func:`etkb.engine.synthetic.occupancy_rules`, printed as etkb prints them) into a
  fresh knowledge base, the file's parse included, without the linter and (up to
  ``--lint-up-to`` rules) with it: rules/s;
* **list**: what ``etkb kb list`` does, every stored rule read back and printed;
* **peak memory** of each step (the growth of the peak RSS of the forked child that ran it);
* **learn**: :class:`etkb.decide.learning.LearningDecider` on a miss over the paper's
  211 rules: the tick's cost split into the learner, the write to the KB and the
  engine's update, against rebuilding the engine from the KB as before.

Each step runs in a fresh child forked from a worker of the benchmark harness
(``benchmarks/harness.py``): one worker imports today's etkb, one the tree of
``--baseline`` (default ``f6f7982``, etkb 0.2) unpacked from git, and the two take turns
round by round, so both sides of a ratio are measured in the same run under the same
load. Figures are on each child's CPU time (``--clock wall`` for the wall clock), the
median of ``--rounds`` rounds.

Run ``python benchmarks/bench_kb.py`` (``--quick``: up to 20,000 rules).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import harness

GOAL = 25_000
"""Issue 26's goal: rules/s of ``kb import`` at 100,000 rules, on CPU time."""


def _import(rules: str, path: str, lint: bool) -> None:
    from etkb.kb.store import KnowledgeBase

    with KnowledgeBase(path) as kb:
        kb.import_file(rules, lint=lint)


def _list(path: str) -> None:
    from etkb.kb.store import KnowledgeBase

    with KnowledgeBase(path, create=False) as kb:
        for s in kb.rules():
            where = f"{s.source.file}:{s.line}" if s.source.kind == "file" else ""
            f"{s.id:>5}  {s.text}    [{where}]"  # noqa: B018 - what `etkb kb list` prints


_WARM: list[str] = []


def _warm_up(folder: str) -> None:
    """Import a small file once in this worker, so that every module an import loads
    (the parser, the grammar, the linter) is loaded before a child is forked: the
    steps time the import, not Python's start-up."""
    if _WARM:
        return
    small = Path(folder) / "warm.etr"
    write_rules(50, 1, small)
    for lint in (False, True):
        path = Path(folder) / f"warm-{lint}.sqlite"
        _import(str(small), str(path), lint)
        _list(str(path))
    _WARM.append(folder)


def step(name: str, rules: str, folder: str, lint: bool = False) -> dict[str, Any]:
    """One step (``import`` into a new KB in ``folder``, or ``list`` of that KB) in a
    child forked from this worker: its seconds on both clocks and its peak memory."""
    _warm_up(folder)
    path = str(Path(folder) / "kb.sqlite")
    if name == "import":
        for suffix in ("", "-wal", "-shm"):
            if os.path.exists(path + suffix):
                os.remove(path + suffix)
        child = harness.in_child(_import, rules, path, lint)
    else:
        child = harness.in_child(_list, path)
    return {"wall": [child.wall], "cpu": [child.cpu], "peak": child.peak_mib}


def write_rules(n: int, seed: int, path: Path) -> None:
    from etkb.engine.synthetic import occupancy_rules
    from etkb.field import Field
    from etkb.lang.printer import format_rule_file
    from etkb.lang.syntax import FieldHeader, RuleFile

    f = Field()
    rf = RuleFile((FieldHeader(f.width, f.height, f.goals), *occupancy_rules(f, n, seed=seed)))
    path.write_text(format_rule_file(rf), encoding="utf-8")


def learn_tick(runs: int) -> dict[str, float]:
    """Median ms of each part of a tick that learns a rule, over up to ``runs`` misses.

    The misses are the conditions Tables 2-17 leave out (no rule), each under one
    occupied candidate home after another: every one is a new condition, learned and
    stored. The learner's exact solve is timed on its own first (then forgotten, so
    the tick solves again).
    """
    from etkb.decide.learning import LearningDecider, _learn_exact
    from etkb.engine.core import Engine
    from etkb.field import Field
    from etkb.kb.store import KnowledgeBase
    from etkb.lang.paper import paper_rules_path

    FIELD = Field()  # noqa: N806 - the paper's field, as the rest of the benchmarks name it

    parts: dict[str, list[float]] = {"learner (exact solve)": [], "whole tick": [],
                                     "store": [], "engine update": [],
                                     "engine rebuild (before)": []}
    with tempfile.TemporaryDirectory() as tmp:
        kb = KnowledgeBase(Path(tmp) / "kb.sqlite")
        kb.import_file(paper_rules_path())
        decider = LearningDecider(kb)
        engine = decider.engine  # built once, as in a match
        misses = []
        for r in FIELD.homes:
            for b in FIELD.homes:
                if r == b or engine.covers(r, b):
                    continue
                around = FIELD.neighbours(b) if FIELD.adjacent(r, b) else FIELD.neighbours(r)
                misses += [(r, b, (c,)) for c in sorted(around - {r, b})]
        for r, b, occ in misses:
            if len(parts["whole tick"]) == runs:
                break
            with harness.stopwatch() as solving:
                result = _learn_exact(FIELD, r, b, frozenset(occ))
            solve = solving.wall
            _learn_exact.cache_clear()
            n = len(kb)
            with harness.stopwatch() as tick:
                decider.decide(r, b, occ)
            whole = tick.wall
            if len(kb) != n + 1 or not result.reaches_goal:
                continue
            parts["learner (exact solve)"].append(solve)
            parts["whole tick"].append(whole)
            rule = kb.get(decider.events[-1].rule_id).rule  # type: ignore[arg-type]
            # The tick's own work past the learner, on a copy of the KB as it was.
            with KnowledgeBase(Path(tmp) / f"copy{n}.sqlite") as other:
                other.import_file(paper_rules_path())
                before = Engine.from_kb(other)
                with harness.stopwatch() as store:
                    other.add_rule(rule, algorithm="exact")
                parts["store"].append(store.wall)
                with harness.stopwatch() as update:
                    after = Engine.from_kb(other)
                parts["engine update"].append(update.wall)
                assert after is not before and len(after.rules) == len(before.rules) + 1
                with harness.stopwatch() as rebuild:
                    Engine(after.rules, FIELD)
                parts["engine rebuild (before)"].append(rebuild.wall)
        kb.close()
    return {k: statistics.median(v) * 1e3 for k, v in parts.items() if v}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="up to 20,000 rules")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--lint-up-to", type=int, default=20_000)
    parser.add_argument("--baseline", default="f6f7982",
                        help="git ref of the older tree to time beside today's ('' none)")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--clock", choices=("wall", "cpu"), default="cpu",
                        help="report each child's CPU time (default) or the wall clock")
    args = parser.parse_args(argv)
    sizes = (2_000, 20_000) if args.quick else (2_000, 20_000, 100_000)
    print(f"{harness.machine()}; {args.clock} clock; every step in a child forked from a "
          f"worker of its tree, the trees taking turns; medians of {args.rounds} rounds")
    print("| rules | tree | import | rules/s | import + lint | rules/s | list | peak memory "
          "(import / list) |")
    print("| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    goal_line = ""
    with harness.workers(args.baseline or None) as (today, older), \
            tempfile.TemporaryDirectory() as tmp:
        trees = {"today": today}
        if older is not None:
            trees[args.baseline] = older
        for tree, worker in trees.items():
            print(f"{tree}: {worker.call('harness:origin', 'etkb.kb.store')}")
        for n in sizes:
            rules = Path(tmp) / f"rules-{n}.etr"
            write_rules(n, args.seed, rules)
            steps = [("import", False)] + ([("lint", True)] if n <= args.lint_up_to else [])
            steps.append(("list", False))
            got: dict[str, dict[str, list[Any]]] = {t: {} for t in trees}
            for _ in range(args.rounds):
                for name, lint in steps:
                    order = list(trees.items())
                    for tree, worker in order if _ % 2 == 0 else order[::-1]:
                        folder = Path(tmp) / tree / ("lint" if lint else "plain")
                        folder.mkdir(parents=True, exist_ok=True)
                        kind = "list" if name == "list" else "import"
                        r = worker.call("bench_kb:step", kind, str(rules), str(folder), lint)
                        got[tree].setdefault(name, []).append(r[args.clock][0])
                        got[tree].setdefault(name + " MiB", []).append(r["peak"] or 0.0)
            for tree in trees:
                t = {k: statistics.median(v) for k, v in got[tree].items()}
                lint_cell = (f"{t['lint']:.2f} s | {n / t['lint']:,.0f}" if "lint" in t
                             else "— | —")
                print(f"| {n:,} | {tree} | {t['import']:.2f} s | {n / t['import']:,.0f} | "
                      f"{lint_cell} | {t['list']:.2f} s | {t['import MiB']:.0f} / "
                      f"{t['list MiB']:.0f} MiB |")
            if len(trees) == 2:
                a = statistics.median(got["today"]["import"])
                b = statistics.median(got[args.baseline]["import"])
                print(f"| {n:,} | today against {args.baseline} | {b / a:.2f}x faster | | | | | |")
            if n == 100_000:
                rate = n / statistics.median(got["today"]["import"])
                goal_line = (f"kb import at 100,000 rules: {rate:,.0f} rules/s ({args.clock}); "
                             f"goal >= {GOAL:,}: {'met' if rate >= GOAL else 'NOT met'}")
        shutil.rmtree(Path(tmp), ignore_errors=True)
    if goal_line:
        print(goal_line)
    tick = learn_tick(5 if args.quick else 20)
    print()
    print(f"a tick that learns a rule, 211 paper rules (median ms of "
          f"{5 if args.quick else 20} misses):")
    for k, v in tick.items():
        print(f"  {k:28} {v:8.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())

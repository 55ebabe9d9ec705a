"""The knowledge base at scale: import and list throughput, and the tick that learns a rule.

* **import**: what ``etkb kb import FILE`` does, ``KnowledgeBase.import_file`` of a rule
  file of N generated occupancy-conditioned rules
  (:func:`etkb.engine.synthetic.occupancy_rules`, printed as etkb prints them) into a
  fresh knowledge base, the file's parse included, without the linter and (up to
  ``--lint-up-to`` rules) with it: rules/s;
* **list**: what ``etkb kb list`` does, every stored rule read back and printed;
* **peak memory** of each step (the process's peak RSS growth, each step in a forked
  child);
* **learn**: :class:`etkb.decide.learning.LearningDecider` on a miss over the paper's
  211 rules: the tick's cost split into the learner, the write to the KB and the
  engine's update, against rebuilding the engine from the KB as before.

With ``--baseline REV`` (default ``9a04cea``) the store of that commit is loaded from
git and timed the same way in the same run (up to ``--baseline-up-to`` rules: its
import slows with the square of the size), its files parsed as every file was before
canonical lines were read without the grammar (:mod:`etkb.lang.canonical`): by the
grammar alone.

``--clock cpu`` times each step with the child's CPU time instead of the wall clock
(on a machine other work loads).

The stores take turns step by step (so a change of the machine's load falls on
both), and up to 20,000 rules each figure is the median of ``--rounds`` rounds.

Run ``python benchmarks/bench_kb.py`` (``--quick``: up to 20,000 rules).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

import harness
from harness import module_from_git

from etkb.decide.learning import LearningDecider
from etkb.engine.core import Engine
from etkb.engine.synthetic import occupancy_rules
from etkb.field import Field
from etkb.kb.store import KnowledgeBase
from etkb.lang.paper import paper_rules_path
from etkb.lang.printer import format_rule, format_rule_file
from etkb.lang.syntax import FieldHeader, RuleFile

FIELD = Field()


def baseline_store(rev: str) -> ModuleType | None:
    """``etkb/kb/store.py`` of commit ``rev``, loaded beside today's (None: no git), its
    imports linting with the linter of the same commit."""
    store = module_from_git(rev, "etkb/kb/store.py", "etkb.kb._baseline_store")
    lint = module_from_git(rev, "etkb/lang/lint.py", "etkb.lang._baseline_lint")
    if store is None or lint is None:
        return store

    def old_lint(self: Any, rf: RuleFile) -> None:
        errors = store._lint_errors(lint, rf)
        if errors:
            raise ValueError("the linter reports errors:\n" + "\n".join(errors))

    store.KnowledgeBase._lint = old_lint
    return store


def in_child(fn: Callable[[], object]) -> tuple[float, float]:
    """Seconds ``fn`` took (on the chosen clock) and the MiB it added to the peak RSS, in a
    forked child (``harness.in_child``)."""
    child = harness.in_child(fn)
    return child.cpu if harness.clock is time.process_time else child.wall, child.peak_mib or 0.0


def list_all(kb_class: Any, path: Path) -> None:
    with kb_class(path, create=False) as kb:
        for s in kb.rules():
            where = f"{s.source.file}:{s.line}" if s.source.kind == "file" else ""
            # What `etkb kb list` prints (an older store's rules have no text: printed).
            text = s.text if hasattr(s, "text") else format_rule(s.rule)
            f"{s.id:>5}  {text}    [{where}]"  # noqa: B018 - what list prints


def import_all(kb_class: Any, path: Path, rules: Path, lint: bool, *, grammar_only: bool
               ) -> None:
    """Import the rule file ``rules`` into a new knowledge base at ``path``;
    ``grammar_only``: parse it as before :mod:`etkb.lang.canonical` (a forked child's
    patch)."""
    if grammar_only:
        import contextlib

        from etkb.lang import parser

        parser._entries = lambda text, path: tuple(  # type: ignore[assignment]
            parser._run("start", text, path))
        parser.paused_gc = contextlib.nullcontext  # type: ignore[assignment]
    with kb_class(path) as kb:
        kb.import_file(rules, lint=lint)


def learn_tick(runs: int) -> dict[str, float]:
    """Median ms of each part of a tick that learns a rule, over up to ``runs`` misses.

    The misses are the conditions Tables 2-17 leave out (no rule), each under one
    occupied candidate home after another: every one is a new condition, learned and
    stored. The learner's exact solve is timed on its own first (then forgotten, so
    the tick solves again).
    """
    from etkb.decide.learning import _learn_exact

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
            t = time.perf_counter()
            result = _learn_exact(FIELD, r, b, frozenset(occ))
            solve = time.perf_counter() - t
            _learn_exact.cache_clear()
            n = len(kb)
            t = time.perf_counter()
            decider.decide(r, b, occ)
            whole = time.perf_counter() - t
            if len(kb) != n + 1 or not result.reaches_goal:
                continue
            parts["learner (exact solve)"].append(solve)
            parts["whole tick"].append(whole)
            rule = kb.get(decider.events[-1].rule_id).rule  # type: ignore[arg-type]
            # The tick's own work past the learner, on a copy of the KB as it was.
            with KnowledgeBase(Path(tmp) / f"copy{n}.sqlite") as other:
                other.import_file(paper_rules_path())
                before = Engine.from_kb(other)
                t = time.perf_counter()
                other.add_rule(rule, algorithm="exact")
                parts["store"].append(time.perf_counter() - t)
                t = time.perf_counter()
                after = Engine.from_kb(other)
                parts["engine update"].append(time.perf_counter() - t)
                assert after is not before and len(after.rules) == len(before.rules) + 1
                t = time.perf_counter()
                Engine(after.rules, FIELD)
                parts["engine rebuild (before)"].append(time.perf_counter() - t)
        kb.close()
    return {k: statistics.median(v) * 1e3 for k, v in parts.items() if v}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="up to 20,000 rules")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--lint-up-to", type=int, default=20_000)
    parser.add_argument("--baseline", default="9a04cea")
    parser.add_argument("--baseline-up-to", type=int, default=20_000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                        help="time with the wall clock, or with each child's CPU time")
    args = parser.parse_args(argv)
    harness.set_clock(args.clock)
    sizes = (2_000, 20_000) if args.quick else (2_000, 20_000, 100_000)
    old = baseline_store(args.baseline) if args.baseline else None
    print(f"{harness.machine()}; {args.clock} clock; "
          f"every step in a forked child, the stores taking turns step by step; medians of "
          f"{args.rounds} rounds up to 20,000 rules, one round above")
    print("| rules | store | import | rules/s | import + lint | rules/s | list | peak memory "
          "(import / list) |")
    print("| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for n in sizes:
        rf = RuleFile((FieldHeader(FIELD.width, FIELD.height, FIELD.goals),
                       *occupancy_rules(FIELD, n, seed=args.seed)))
        stores: list[tuple[str, Any]] = [("new", KnowledgeBase)]
        if old is not None and n <= args.baseline_up_to:
            stores.append((f"{args.baseline}", old.KnowledgeBase))
        times: dict[str, dict[str, list[float]]] = {name: {} for name, _ in stores}
        for _ in range(args.rounds if n <= 20_000 else 1):
            with tempfile.TemporaryDirectory() as tmp:
                rules = Path(tmp) / f"rules-{n}.etr"
                rules.write_text(format_rule_file(rf), encoding="utf-8")
                steps: list[tuple[str, Callable[..., None]]] = [
                    ("import", lambda cls, d, r=rules: import_all(
                        cls, d / "kb.sqlite", r, False, grammar_only=cls is not KnowledgeBase))]
                if n <= args.lint_up_to:
                    steps.append(("lint", lambda cls, d, r=rules: import_all(
                        cls, d / "lint.sqlite", r, True, grammar_only=cls is not KnowledgeBase)))
                # Fork after the import: the child opens the file afresh.
                steps.append(("list", lambda cls, d: list_all(cls, d / "kb.sqlite")))
                for step, fn in steps:
                    for name, cls in stores:
                        folder = Path(tmp) / name
                        folder.mkdir(exist_ok=True)
                        secs, mib = in_child(lambda fn=fn, cls=cls, folder=folder: fn(cls, folder))
                        times[name].setdefault(step, []).append(secs)
                        times[name].setdefault(step + " MiB", []).append(mib)
        for name, _ in stores:
            t = {k: statistics.median(v) for k, v in times[name].items()}
            lint = (f"{t['lint']:.2f} s | {n / t['lint']:,.0f}" if "lint" in t else "— | —")
            print(f"| {n:,} | {name} | {t['import']:.2f} s | {n / t['import']:,.0f} | {lint} | "
                  f"{t['list']:.2f} s | {t['import MiB']:.0f} / {t['list MiB']:.0f} MiB |")
    tick = learn_tick(5 if args.quick else 20)
    print()
    print(f"a tick that learns a rule, 211 paper rules (median ms of "
          f"{5 if args.quick else 20} misses):")
    for k, v in tick.items():
        print(f"  {k:28} {v:8.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The tables of docs/navigation.md: the navigation mode against the straight line, and its levers.

    python benchmarks/navigation_table.py --matches 1000 --seed 0 [--out out/navigation]

plays, for each line-up of the own match (zones, mixed, press), ``--matches`` seeded
matches of 200 ticks with

- the straight baseline and the knowledge base in the ``navigation`` mode (the final
  table: goals per attack with 95% intervals over the matches, and the ratio);
- the knowledge base in the ``paper`` mode, with each lever alone, and in the
  navigation mode less each of its levers (the ablation table: goal rate per
  line-up, collisions per match, the knowledge base's size at the end, and the
  wall time per tick of the knowledge base's series).

The straight baseline plays the same in every mode (it reads neither the homes nor
the levers), so it is played once per line-up. Writes ``navigation.md`` and
``navigation.json`` into ``--out`` when given; prints the Markdown.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from etkb.files import OutputFolder, atomic_write  # noqa: E402
from etkb.match.compare import Comparison, compare  # noqa: E402
from etkb.match.navigation import LEVERS, MODES, Navigation  # noqa: E402
from etkb.match.play import SCENARIOS  # noqa: E402
from etkb.match.sim import MatchConfig  # noqa: E402

LINE_UPS = ("zones", "mixed", "press")


def _configs(only: list[str] | None = None) -> list[tuple[str, frozenset[str]]]:
    """The rows of the ablation, by name and levers (only those named, when given, and
    the navigation mode's row)."""
    kept = MODES["navigation"]
    out = [("paper (no lever)", frozenset()), ("navigation (all kept)", kept)]
    out += [(f"{lever} alone", frozenset({lever})) for lever in LEVERS]
    out += [(f"navigation less {lever}", kept - {lever}) for lever in sorted(kept)]
    out += [(f"navigation and {lever}", kept | {lever}) for lever in LEVERS
            if lever not in kept]
    if only:
        out = [(name, levers) for name, levers in out if name in only or levers == kept]
    return out


def _play(matches: int, seed: int, line_up: str, levers: frozenset[str], deciders: tuple[str, ...],
          workers: int) -> Comparison:
    config = MatchConfig(ticks=200, rivals=SCENARIOS[line_up], navigation=Navigation(levers))
    return compare(matches, seed=seed, config=config, deciders=deciders, workers=workers,
                   scenario=line_up)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--matches", type=int, default=1000, help="seeded matches per line-up")
    ap.add_argument("--seed", type=int, default=0, help="match k plays seed SEED + k")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="worker processes")
    ap.add_argument("--final-only", action="store_true",
                    help="play the final table only (no ablations)")
    ap.add_argument("--straight-with-levers", action="store_true",
                    help="only play the straight runner carried out with the navigation "
                         "mode's levers (what the knowledge base adds to them)")
    ap.add_argument("--only", action="append", default=None, metavar="CONFIG",
                    help="play only this row of the ablation (repeatable; its name as in "
                         "the table, e.g. 'on-ball alone'); the final table is still played, "
                         "it is the navigation mode's row")
    ap.add_argument("--out", type=Path, default=None, help="write navigation.md/.json here")
    args = ap.parse_args(argv)
    if args.matches < 2:
        ap.error("--matches must be at least 2 (an interval needs two matches)")
    names = [name for name, _ in _configs()]
    for name in args.only or ():
        if name not in names:
            ap.error(f"--only must name a row of the ablation ({'; '.join(names)}), "
                     f"actual value: {name!r}")
    t0 = time.perf_counter()
    if args.straight_with_levers:
        print(_straight_with_levers(args.matches, args.seed))
        return 0
    final: dict[str, Comparison] = {}
    for line_up in LINE_UPS:
        final[line_up] = _play(args.matches, args.seed, line_up, MODES["navigation"],
                               ("kb", "straight"), args.workers)
        print(f"final {line_up}: {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    ablation: list[tuple[str, dict[str, Comparison]]] = []
    if not args.final_only:
        # One knowledge-base series per configuration and line-up, a worker process each.
        tasks = [(name, levers, lu) for name, levers in _configs(args.only)
                 if levers != MODES["navigation"] for lu in LINE_UPS]
        done: dict[tuple[str, str], Comparison] = {}
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            futures = {(name, lu): pool.submit(_play, args.matches, args.seed, lu, levers,
                                               ("kb",), 1) for name, levers, lu in tasks}
            for key, fut in futures.items():
                done[key] = fut.result()
                print(f"{key[0]}, {key[1]}: {time.perf_counter() - t0:.0f} s", file=sys.stderr,
                      flush=True)
        for name, levers in _configs(args.only):
            if levers == MODES["navigation"]:
                ablation.append((name, final))
            else:
                ablation.append((name, {lu: done[(name, lu)] for lu in LINE_UPS}))
    md = _markdown(args, final, ablation, time.perf_counter() - t0)
    print(md)
    if args.out is not None:
        with OutputFolder(args.out):
            atomic_write(args.out / "navigation.md", md + "\n")
            atomic_write(args.out / "navigation.json", json.dumps({
                "matches": args.matches, "seed": args.seed,
                "final": {lu: c.as_dict() for lu, c in final.items()},
                "ablation": [{"config": name,
                              "line_ups": {lu: c.as_dict() for lu, c in row.items()}}
                             for name, row in ablation]}, indent=2) + "\n")
    return 0


def _markdown(args: argparse.Namespace, final: dict[str, Comparison],
              ablation: list[tuple[str, dict[str, Comparison]]], seconds: float) -> str:
    only = "".join(f" --only '{name}'" for name in args.only or ())
    lines = [f"`python benchmarks/navigation_table.py --matches {args.matches} --seed {args.seed}"
             f"{' --final-only' if args.final_only else ''}{only}` ({seconds:.0f} s)", "",
             "| line-up | kb (navigation) goals/attack [95%] | straight goals/attack [95%] "
             "| kb / straight | intervals | kb goals/match | straight goals/match "
             "| kb collisions/match | straight collisions/match |",
             "|" + " --- |" * 9]
    for lu, c in final.items():
        kb, st = c.row("kb"), c.row("straight")
        (al, ah), (bl, bh) = kb.goal_rate_interval, st.goal_rate_interval
        apart = "apart" if al > bh or bl > ah else "overlap"
        lines.append(f"| {lu} | {kb.goal_rate:.3f} [{al:.3f}, {ah:.3f}] | {st.goal_rate:.3f} "
                     f"[{bl:.3f}, {bh:.3f}] | {kb.goal_rate / st.goal_rate:.2f} | {apart} | "
                     f"{kb.goals_per_match:.2f} | {st.goals_per_match:.2f} | "
                     f"{kb.collisions_per_match:.2f} | {st.collisions_per_match:.2f} |")
    if ablation:
        lines += ["", "| configuration (levers) | "
                  + " | ".join(f"{lu} goals/attack" for lu in LINE_UPS)
                  + " | collisions (all line-ups) | KB rules at the end ("
                  + " / ".join(LINE_UPS) + ") | kb µs per tick (" + " / ".join(LINE_UPS)
                  + ") |", "|" + " --- |" * (4 + len(LINE_UPS))]
        for name, row in ablation:
            cells = [f"{row[lu].row('kb').goal_rate:.3f}" for lu in LINE_UPS]
            coll = sum(row[lu].row("kb").collisions for lu in LINE_UPS)
            size = " / ".join(str(row[lu].row("kb").kb_rules_after) for lu in LINE_UPS)
            tick = " / ".join(
                f"{1e6 * row[lu].row('kb').seconds / (row[lu].matches * row[lu].config.ticks):.0f}"
                for lu in LINE_UPS)
            levers = ", ".join(sorted(_levers_of(row))) or "none"
            lines.append(f"| {name} ({levers}) | " + " | ".join(cells)
                         + f" | {coll} | {size} | {tick} |")
    return "\n".join(lines)


def _straight_with_levers(matches: int, seed: int) -> str:
    """The straight runner's choices carried out with the navigation levers, per line-up
    (the ``heuristic`` decider)."""
    from etkb.match import play as P
    from etkb.match.compare import summarise

    lines = [f"`python benchmarks/navigation_table.py --matches {matches} --seed {seed} "
             f"--straight-with-levers`", "",
             "| line-up | straight with the levers, goals/attack [95%] | goals/match "
             "| collisions/match |", "|" + " --- |" * 4]
    for lu in LINE_UPS:
        config = MatchConfig(ticks=200, rivals=SCENARIOS[lu], navigation=Navigation(MODES[
            "navigation"]))
        results = [P.play_match(seed + k, decider="heuristic", config=config,
                                record=False).result for k in range(matches)]
        r = summarise("heuristic", results)
        lo, hi = r.goal_rate_interval
        lines.append(f"| {lu} | {r.goal_rate:.3f} [{lo:.3f}, {hi:.3f}] | "
                     f"{r.goals_per_match:.2f} | {r.collisions_per_match:.2f} |")
    return "\n".join(lines)


def _levers_of(row: dict[str, Comparison]) -> frozenset[str]:
    return next(iter(row.values())).config.navigation.levers


if __name__ == "__main__":
    raise SystemExit(main())

"""``etkb learn optimal --field 4x4 --seeds 3`` as a user runs it, and the MDP's tables.

Run: ``python benchmarks/bench_learn_optimal.py`` (``--baseline REV``, default
``f6f7982``, the tree of etkb 0.2; ``--rounds N``). Two figures, each beside a baseline
timed in the same run:

* **The command**, a fresh process each round, interleaved with ``python -c pass`` and
  with the same command run from the older tree (unpacked from git by the harness); wall
  time (what a user waits) and the child's CPU time (what the load does not inflate).
  Goal: at most 0.5 s wall.
* **The tables** (``Tables.build``): seconds per state-action on 10 x 7 and on 16 x 12,
  against the transition-by-transition reading (``Tables.by_transitions``, what 0.2's
  ``build`` did), interleaved. Goal: at most 2 us per state-action; 16 x 12 under 1 s.
"""

from __future__ import annotations

import argparse
import compileall
import os
import sys
import tempfile
from pathlib import Path

import harness

ARGS = ["learn", "optimal", "--field", "4x4", "--seeds", "3", "--no-progress"]


def process_round(argv: list[str], env: dict[str, str] | None, out: Path) -> harness.Timing:
    """One fresh process: its wall time and its own CPU time (user + system)."""
    return harness.run_process([*argv, "--out", str(out)] if "learn" in argv else argv, env,
                               check=True)


def command(baseline: str | None, rounds: int) -> None:
    today = [sys.executable, "-m", "etkb", *ARGS]
    entries = {"python -c pass": ([sys.executable, "-c", "pass"], None)}
    entries["today: etkb " + " ".join(ARGS)] = (today, {**os.environ,
                                                        "PYTHONPATH": str(harness.ROOT)})
    compileall.compile_dir(str(harness.ROOT / "etkb"), quiet=1)
    tree = harness.older_tree(baseline) if baseline else None
    if tree is not None:
        compileall.compile_dir(str(tree / "etkb"), quiet=1)
        old_args = [a for a in ARGS]  # 0.2 writes optimal.png on every run
        entries[f"{baseline}: etkb learn optimal ..."] = (
            [sys.executable, "-c", "from etkb.cli import main; main()", *old_args],
            {**os.environ, "PYTHONPATH": str(tree)})
    elif baseline:
        print(f"(no tree for {baseline}: the older command is not timed)")
    with tempfile.TemporaryDirectory() as tmp:
        rounds_of = {name: (lambda a=argv, e=env, n=name: process_round(
            a, e, Path(tmp) / str(abs(hash(n))))) for name, (argv, env) in entries.items()}
        for fn in rounds_of.values():  # warm: the file cache, numba's on-disk cache
            fn()
        times = harness.alternate(rounds_of, rounds)
    print(f"whole processes, median of {rounds} interleaved rounds; {harness.machine()}")
    base = times["python -c pass"]
    today_name = next(n for n in times if n.startswith("today"))
    for name, t in times.items():
        wall = sorted(t.wall)[len(t.wall) // 2]
        cpu = sorted(t.cpu)[len(t.cpu) // 2]
        line = f"{name:52} wall {wall:6.3f} s  cpu {cpu:6.3f} s"
        if name != "python -c pass":
            line += f"  ({wall / sorted(base.wall)[len(base.wall) // 2]:5.1f}x python -c pass)"
        if name == today_name:
            line += f"  goal <= 0.5 s wall: {'met' if wall <= 0.5 else 'NOT met'}"
        print(line)
    if len(times) == 3:
        old = [n for n in times if n not in ("python -c pass", today_name)][0]
        mw = sorted(times[old].wall)[rounds // 2] / sorted(times[today_name].wall)[rounds // 2]
        mc = sorted(times[old].cpu)[rounds // 2] / sorted(times[today_name].cpu)[rounds // 2]
        print(f"today against {baseline}: {mw:.2f}x faster wall, {mc:.2f}x faster cpu")


def tables(rounds: int) -> None:
    from etkb.field import Field
    from etkb.learner.algorithm.mdp import HalfFieldMDP, Rewards, Tables

    print(f"\nthe MDP's tables, median of {rounds} interleaved rounds; {harness.machine()}")
    harness.set_clock("cpu")
    for w, h in ((10, 7), (16, 12)):
        field = Field(w, h)
        mdp = HalfFieldMDP(field) if field.size <= 150 else None
        pairs = field.size ** 2 * 8
        fns = {"numpy (today)": lambda f=field: Tables._build(f, frozenset(), Rewards())}
        if mdp is not None:
            fns["by transitions (0.2)"] = lambda m=mdp: Tables.by_transitions(m)
        t = harness.interleaved(fns, rounds=rounds if mdp is not None else rounds * 3,
                                warmup=1)
        note = "" if mdp is not None else " (beyond the learner's 150 homes: built directly)"
        for name, timing in t.items():
            per = timing.median / pairs * 1e6
            line = (f"{w}x{h} {name:22} {timing.median * 1000:8.1f} ms cpu  {per:6.2f} us a "
                    f"state-action")
            if name.startswith("numpy"):
                line += f"  goal <= 2 us: {'met' if per <= 2 else 'NOT met'}{note}"
            print(line)
        if len(t) == 2:
            print(f"{w}x{h} numpy against by transitions: "
                  f"{t['by transitions (0.2)'].median / t['numpy (today)'].median:.0f}x faster")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--baseline", default="f6f7982", help="git ref of the older tree ('' none)")
    p.add_argument("--rounds", type=int, default=7)
    args = p.parse_args()
    command(args.baseline or None, args.rounds)
    tables(args.rounds)


if __name__ == "__main__":
    main()

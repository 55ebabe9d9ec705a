"""``etkb reproduce --seed 0``: this tree against an older commit's, in the same run.

The older tree is taken from git (``git archive REV``, :func:`harness.older_tree`) into a
temporary folder; both run with this interpreter and its packages, each as its own process
(``python -c 'from etkb.cli import main; ...'`` with ``PYTHONPATH`` on the tree), first
once with ``--quick`` (numba's and Lark's caches filled, as after an install), then
``--rounds`` times in turn (older, this, older, this ...). Each run's wall time and
CPU time (user + system, the run's worker processes included) are printed, then
the medians and the ratio older / this of each.

Wall-clock ratios of programs that use both cores hold only on an idle machine;
under load, compare the CPU times (and how many cores each run kept busy:
CPU / wall).

Run ``python benchmarks/bench_reproduce.py`` (``--baseline dcd2cc3``: etkb 0.1 with
the layered package; ``--quick``: the quick pipeline only, seconds).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import harness

ROOT = harness.ROOT

RUN = ("import sys; from etkb.cli import main; sys.argv = ['etkb', 'reproduce', '--seed', '0', "
       "'--no-progress', '--out', sys.argv[1]] + sys.argv[2:]; main()")


def run(tree: Path, quick: bool) -> tuple[float, float]:
    """Wall and CPU seconds of one ``etkb reproduce --seed 0`` of ``tree``."""
    with tempfile.TemporaryDirectory() as out:
        t = harness.run_process([sys.executable, "-c", RUN, str(Path(out) / "out"),
                                 *(["--quick"] if quick else [])],
                                {**os.environ, "PYTHONPATH": str(tree)}, tree, check=True,
                                stderr=None)
    return t.wall[0], t.cpu[0]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="dcd2cc3", help="the older commit")
    parser.add_argument("--rounds", type=int, default=2, help="runs of each tree, in turn")
    parser.add_argument("--quick", action="store_true", help="time the quick pipeline")
    args = parser.parse_args(argv)
    older = harness.older_tree(args.baseline, paths=())
    if older is None:
        parser.error(f"git has no commit {args.baseline!r} here")
    trees = [(args.baseline, older), ("this tree", ROOT)]
    for _, tree in trees:
        run(tree, quick=True)  # caches filled
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the start")
    print("| run | tree | wall | CPU | cores busy |")
    print("| ---: | --- | ---: | ---: | ---: |")
    times: dict[str, list[tuple[float, float]]] = {name: [] for name, _ in trees}
    for i in range(args.rounds):
        for name, tree in trees:
            wall, cpu = run(tree, quick=args.quick)
            times[name].append((wall, cpu))
            print(f"| {i + 1} | {name} | {wall:.1f} s | {cpu:.1f} s | {cpu / wall:.2f} |",
                  flush=True)
    (old, _), (new, _) = trees
    med = {n: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v))
           for n, v in times.items()}
    print(f"\nmedians: {old} {med[old][0]:.1f} s wall, {med[old][1]:.1f} s CPU; this tree "
          f"{med[new][0]:.1f} s wall, {med[new][1]:.1f} s CPU; {old} / this: "
          f"{med[old][0] / med[new][0]:.2f}x wall, {med[old][1] / med[new][1]:.2f}x CPU; "
          f"load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())

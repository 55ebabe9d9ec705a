"""One stage's own work of ``etkb reproduce --seed 0``, this tree against an older commit's.

Each workload runs in one process (no pool: the CPU it takes is the stage's own work, not
the way it is spread over cores), as a fresh ``python -c`` with ``PYTHONPATH`` on a tree,
the trees taking turns round by round (the one that goes first changing each round). It
prints each run's CPU time (user + system, ``getrusage``) and wall time, the medians,
the ratio older / this, and checks that both trees computed the same results (a digest of
every score, or of every comparison row, printed by the run itself):

- ``match``: ``compare_all`` of the default run's three line-ups and four deciders, 200
  ticks, ``--matches`` matches each (the default run plays 300);
- ``mapping``: ``--seeds`` seeds of Figure 6 (1,000 points, every method and query
  budget) and of the camera frame (default one; the default run does five, which
  ``--seeds 5 --rounds 1`` checks);
- ``learn``: the whole learning stage (Figures 3 and 4, the rules, the layouts), after
  one untimed run of each tree (numba's cache of the compiled loop is per tree, as after
  an install).

``--workers 2`` runs the match's and the mapping's pools as ``etkb reproduce`` does on
two cores (their worker processes' CPU counted too): what the pools cost over the work.

Run ``python benchmarks/bench_stage_work.py match --baseline main --rounds 3`` (no stage:
each in turn).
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

_DIGEST = ("import hashlib, json\n"
           "def untimed(v):\n"  # timings are the machine's, not the results
           "    if isinstance(v, dict):\n"
           "        return {k: untimed(x) for k, x in v.items()\n"
           "                if k not in ('seconds', 'timing') and not k.endswith(('_seconds', "
           "'_per_s', '_us'))}\n"
           "    return [untimed(x) for x in v] if isinstance(v, (list, tuple)) else v\n"
           "def digest(value):\n"
           "    text = json.dumps(untimed(json.loads(json.dumps(value, default=repr))), "
           "sort_keys=True)\n"
           "    print('digest', hashlib.sha256(text.encode()).hexdigest()[:16])\n")

WORKLOADS = {
    "match": _DIGEST + (
        "import sys\n"
        "from etkb.match.compare import compare_all\n"
        "from etkb.match.play import SCENARIOS\n"
        "from etkb.match.sim import MatchConfig\n"
        "configs = [(n, MatchConfig(ticks=200, rivals=SCENARIOS[n])) for n in sorted(SCENARIOS)]\n"
        "cs = compare_all(int(sys.argv[1]), configs, seed=0, workers=int(sys.argv[3]))\n"
        "digest([c.as_dict() for c in cs])\n"),
    "mapping": _DIGEST + (
        "import sys\n"
        "from etkb.mapping.figure6 import ari_vs_queries, camera_frame\n"
        "seeds = tuple(range(int(sys.argv[2])))\n"
        "scores = ari_vs_queries(n=1000, seeds=seeds, workers=int(sys.argv[3]))\n"
        "cam = camera_frame(n=1000, seeds=seeds, workers=int(sys.argv[3]))\n"
        "digest([s.__dict__ for s in scores + cam])\n"),
    "learn": _DIGEST + (
        "import sys, tempfile\n"
        "from etkb.stages.learning import reproduce_stage\n"
        "with tempfile.TemporaryDirectory() as out:\n"
        "    r = reproduce_stage(out, seed=0, quick=False)\n"
        "r.pop('seconds', None)\n"
        "digest(r)\n"),
}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("stage", nargs="?", choices=sorted(WORKLOADS),
                        help="one workload (default: each in turn)")
    parser.add_argument("--baseline", default="main", help="the older commit")
    parser.add_argument("--rounds", type=int, default=3, help="runs of each tree, in turn")
    parser.add_argument("--matches", type=int, default=40,
                        help="matches per line-up and decider (match)")
    parser.add_argument("--seeds", type=int, default=1, help="seeds of Figure 6 (mapping)")
    parser.add_argument("--workers", type=int, default=1,
                        help="processes of the match's and the mapping's pools (default 1: "
                             "no pool; 2 on two cores is what etkb reproduce runs)")
    args = parser.parse_args(argv)
    older = harness.older_tree(args.baseline, paths=())
    if older is None:
        parser.error(f"git has no commit {args.baseline!r} here")
    trees = [(args.baseline, older), ("this tree", ROOT)]
    stages = [args.stage] if args.stage else sorted(WORKLOADS)
    return max(compare(stage, trees, args) for stage in stages)


def compare(stage: str, trees: list[tuple[str, Path]], args: argparse.Namespace) -> int:
    """Time ``stage``'s workload on both trees in turn; 1 if their results differ."""
    if stage == "learn":
        for _, tree in trees:  # numba's disk cache is per tree: filled first, untimed
            _timed(tree, stage, args)
    print(f"\n{stage}: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} "
          "at the start")
    print("| round | tree | CPU | wall | digest |")
    print("| ---: | --- | ---: | ---: | --- |")
    times: dict[str, list[float]] = {name: [] for name, _ in trees}
    digests: dict[str, set[str]] = {name: set() for name, _ in trees}
    for i in range(args.rounds):
        for name, tree in (trees if i % 2 == 0 else trees[::-1]):
            wall, cpu, digest = _timed(tree, stage, args)
            times[name].append(cpu)
            digests[name].add(digest)
            print(f"| {i + 1} | {name} | {cpu:.2f} s | {wall:.2f} s | {digest} |", flush=True)
    (old, _), (new, _) = trees
    a, b = statistics.median(times[old]), statistics.median(times[new])
    same = digests[old] == digests[new] and len(digests[new]) == 1
    print(f"\nmedian CPU: {old} {a:.2f} s, this tree {b:.2f} s: {old} / this {a / b:.2f}x; "
          f"results {'the same' if same else 'DIFFERENT'}; load average "
          f"{os.getloadavg()[0]:.1f} at the end", flush=True)
    return 0 if same else 1


def _timed(tree: Path, stage: str, args: argparse.Namespace) -> tuple[float, float, str]:
    """One run (:func:`harness.run_process`): its wall and CPU seconds (its pool's worker
    processes included) and its digest."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1"}
    argv = [sys.executable, "-c", WORKLOADS[stage], str(args.matches), str(args.seeds),
            str(args.workers)]
    with tempfile.TemporaryFile("w+") as out:
        t = harness.run_process(argv, env, tree, check=True, stdout=out.fileno(), stderr=None)
        out.seek(0)
        digest = next((line.split()[1] for line in out if line.startswith("digest ")), "?")
    return t.wall[0], t.cpu[0], digest


if __name__ == "__main__":
    sys.exit(main())

"""How fast ``etkb`` starts, as whole processes, against ``python -c pass``.

Run: ``python benchmarks/bench_startup.py``. Times each command as a fresh process
(the way a user or an editor runs it), interleaved round by round with the baseline
so that a change of load on the machine touches both alike, and prints the medians
and their ratios. Goals: ``etkb --version`` within 1.5x of ``python -c pass`` (it
imports nothing but etkb's version), ``etkb lint rules/paper/tables.etr`` within 3x
(a canonical file is read without Lark, and only the rule-file commands are
imported); ``etkb --help`` within 2x of ``python -c "import click"``, which it needs.

``--before DIR`` also times an older etkb: DIR is a folder holding its ``etkb``
package (and ``learner``, for 0.1), imported ahead of the installed one.
"""

from __future__ import annotations

import argparse
import compileall
import os
import sys
from pathlib import Path

import harness

ROOT = Path(__file__).resolve().parents[1]
ROUNDS = 15

COMMANDS: dict[str, list[str]] = {
    "python -c pass (baseline)": [sys.executable, "-c", "pass"],
    "python -c 'import click'": [sys.executable, "-c", "import click"],
    "etkb --version": [sys.executable, "-m", "etkb", "--version"],
    "etkb --help": [sys.executable, "-m", "etkb", "--help"],
    "etkb lint rules/paper/tables.etr": [sys.executable, "-m", "etkb", "lint",
                                         str(ROOT / "rules" / "paper" / "tables.etr")],
}
GOALS = {"etkb --version": 1.5, "etkb lint rules/paper/tables.etr": 3.0}
"""Each goal's ratio to the baseline, ``python -c pass``."""
CLICK_GOALS = {"etkb --help": 2.0}
"""Each goal's ratio to ``python -c "import click"``."""


Command = tuple[list[str], dict[str, str] | None]


def run_once(argv: list[str], env: dict[str, str] | None) -> harness.Timing:
    """One run of ``argv`` as a fresh process: its wall time and the CPU time it used."""
    return harness.run_process(argv, env)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=Path, help="a folder holding an older etkb to time too")
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                        help="the wall clock a user waits (default), or the CPU time each "
                             "process used (steadier on a loaded machine)")
    args = parser.parse_args()
    harness.set_clock(args.clock)
    commands: dict[str, Command] = {name: (argv, None) for name, argv in COMMANDS.items()}
    if args.before is not None:
        env = {**os.environ, "PYTHONPATH": str(args.before.resolve())}
        old = [sys.executable, "-c", "from etkb.cli import main; main()"]
        commands["before: etkb --help"] = ([*old, "--help"], env)
        commands["before: etkb lint rules/paper/tables.etr"] = (
            [*old, "lint", COMMANDS["etkb lint rules/paper/tables.etr"][-1]], env)
    # An installed wheel has its bytecode compiled at install time; so must the trees here.
    for tree in (ROOT / "etkb", *([args.before] if args.before else [])):
        compileall.compile_dir(str(tree), quiet=1)
    # Warmed once each (the file cache), then in turn; each round is one fresh process.
    for argv, env in commands.values():
        run_once(argv, env)
    times = harness.alternate({name: lambda argv=argv, env=env: run_once(argv, env)
                               for name, (argv, env) in commands.items()}, ROUNDS)
    base_name = next(iter(commands))
    base = times[base_name].median
    click_base = times["python -c 'import click'"].median
    print(f"whole processes, median of {ROUNDS} interleaved rounds, {args.clock} clock; "
          f"{harness.machine()}")
    for name, timing in times.items():
        median = timing.median
        line = f"{name:40} {median * 1000:7.1f} ms  {median / base:5.2f}x baseline"
        for goals, against, what in ((GOALS, base, "python -c pass"),
                                     (CLICK_GOALS, click_base, "import click")):
            if name in goals:
                ratio = median / against
                met = "met" if ratio <= goals[name] else "NOT met"
                line += f"  ({ratio:.2f}x {what}; goal <= {goals[name]:g}x: {met})"
        print(line)


if __name__ == "__main__":
    main()

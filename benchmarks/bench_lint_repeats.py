"""The linter on repeated and clashing rules: does its cost grow linearly with the rules?

For N copies of one rule (W401) and N rules cycling through three traces for one
condition (E402), it times :func:`etkb.lang.lint.lint_rule_file` on the parsed file
(parsing aside: the parser's cost is the same with or without the checks) and prints
each time's ratio to the smallest N measured in this run. Linear checks give ratios
close to the ratio of the sizes; the pairwise checks of etkb 0.1 gave their square.

Run ``python benchmarks/bench_lint_repeats.py`` (``--quick`` for a short run).
"""

from __future__ import annotations

import argparse

import harness

from etkb.lang.lint import lint_rule_file
from etkb.lang.parser import parse_rule_file

RULE = "rule: robot 1 ball 12 -> <u>6-2</u>-5\n"
TRACES = ("6-2-5", "2-6-5", "5-6-2")


def texts(n: int) -> dict[str, str]:
    return {"copies (W401)": RULE * n,
            "clashes (E402)": "".join(f"rule: robot 1 ball 12 -> {TRACES[i % 3]}\n"
                                      for i in range(n))}


def seconds(text: str, repeat: int = 3) -> tuple[float, int]:
    """The best of ``repeat`` lints of ``text`` (parsed once), and what they found."""
    rule_file = parse_rule_file(text)
    found = len(lint_rule_file(rule_file))
    return harness.measure(lambda: lint_rule_file(rule_file), rounds=repeat, warmup=0).best, found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="Sizes up to 4,000 rules only.")
    args = parser.parse_args()
    sizes = (1_000, 4_000) if args.quick else (1_000, 4_000, 16_000)
    print(f"lint on repeated rules ({harness.machine()}; best of 3)")
    print(f"{'kind':16} {'rules':>7} {'findings':>9} {'seconds':>9} {'ratio':>7}")
    for kind in texts(1):
        base = None
        for n in sizes:
            s, found = seconds(texts(n)[kind])
            base = base or s
            print(f"{kind:16} {n:>7,} {found:>9,} {s:>9.4f} {s / base:>7.1f}")


if __name__ == "__main__":
    main()

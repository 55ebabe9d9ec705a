"""Parse and lint the 211 rows of Tables 2-17: LALR (what etkb uses) against Earley.

Run: ``python benchmarks/bench_language.py``. Both parsers read the same grammar
(``grammar/trace.lark``) and build the same tree; only the parsing algorithm
differs. Prints the median of repeated runs and the ratio, measured in this run.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

from lark import Lark

from etkb.lang.lint import lint_text
from etkb.lang.paper import paper_rules_path
from etkb.lang.parser import _Build, _parser, grammar_text, parse_rule_file

REPEATS = 15


def median_seconds(fn: Callable[[], object], repeats: int = REPEATS) -> float:
    fn()  # warm up: grammar compiled, caches filled
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    text = paper_rules_path().read_text(encoding="utf-8").rstrip("\n")
    rows = text.count("\nrow ")
    earley = Lark(grammar_text(), start="start", parser="earley", lexer="dynamic",
                  propagate_positions=True, maybe_placeholders=False)
    lalr = _parser()
    assert _Build().transform(earley.parse(text)) == _Build().transform(lalr.parse(text, "start"))

    build_lalr = time.perf_counter()
    Lark(grammar_text(), start=["start", "trace", "rule"], parser="lalr", lexer="contextual",
         propagate_positions=True, maybe_placeholders=False)
    build_lalr = time.perf_counter() - build_lalr

    results = {
        "parse, LALR (tree only)": median_seconds(lambda: lalr.parse(text, "start")),
        "parse, Earley (tree only)": median_seconds(lambda: earley.parse(text)),
        "parse_rule_file (LALR + AST)": median_seconds(lambda: parse_rule_file(text)),
        "parse + AST, Earley": median_seconds(lambda: _Build().transform(earley.parse(text))),
        "lint (LALR parse + every check)": median_seconds(lambda: lint_text(text)),
    }
    print(f"{rows} rows, median of {REPEATS} runs")
    for name, seconds in results.items():
        print(f"  {name:34s} {seconds * 1000:8.2f} ms")
    ratio = results["parse, Earley (tree only)"] / results["parse, LALR (tree only)"]
    print(f"  Earley / LALR, parsing:            {ratio:8.1f} x")
    ratio_ast = results["parse + AST, Earley"] / results["parse_rule_file (LALR + AST)"]
    print(f"  Earley / LALR, parse + AST:        {ratio_ast:8.1f} x")
    print(f"  building the LALR parser (once):   {build_lalr * 1000:8.2f} ms")


if __name__ == "__main__":
    main()

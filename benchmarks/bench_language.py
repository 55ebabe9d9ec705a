"""Parse and lint the 211 rows of Tables 2-17: LALR (what etkb uses) against Earley.

Run: ``python benchmarks/bench_language.py``. Both parsers read the same grammar
(``grammar/trace.lark``) and build the same tree; only the parsing algorithm
differs. Prints the median of repeated runs and the ratio, measured in this run.
"""

from __future__ import annotations

import harness
from lark import Lark

from etkb.lang.grammar import _Build, _parser, grammar_text
from etkb.lang.lint import lint_text
from etkb.lang.paper import paper_rules_path
from etkb.lang.parser import parse_rule_file

REPEATS = 15


def main() -> None:
    text = paper_rules_path().read_text(encoding="utf-8").rstrip("\n")
    rows = text.count("\nrow ")
    earley = Lark(grammar_text(), start="start", parser="earley", lexer="dynamic",
                  propagate_positions=True, maybe_placeholders=False)
    lalr = _parser()
    assert _Build().transform(earley.parse(text)) == _Build().transform(lalr.parse(text, "start"))

    with harness.stopwatch() as build:
        Lark(grammar_text(), start=["start", "trace", "rule"], parser="lalr", lexer="contextual",
             propagate_positions=True, maybe_placeholders=False)
    build_lalr = build.wall

    # Warmed up once each (grammar compiled, caches filled), then in turn round by round.
    timings = harness.interleaved({
        "parse, LALR (tree only)": lambda: lalr.parse(text, "start"),
        "parse, Earley (tree only)": lambda: earley.parse(text),
        "parse_rule_file (LALR + AST)": lambda: parse_rule_file(text),
        "parse + AST, Earley": lambda: _Build().transform(earley.parse(text)),
        "lint (LALR parse + every check)": lambda: lint_text(text),
    }, rounds=REPEATS)
    results = {name: t.median for name, t in timings.items()}
    print(f"{rows} rows, median of {REPEATS} interleaved rounds; {harness.machine()}")
    for name, seconds in results.items():
        print(f"  {name:34s} {seconds * 1000:8.2f} ms")
    ratio = results["parse, Earley (tree only)"] / results["parse, LALR (tree only)"]
    print(f"  Earley / LALR, parsing:            {ratio:8.1f} x")
    ratio_ast = results["parse + AST, Earley"] / results["parse_rule_file (LALR + AST)"]
    print(f"  Earley / LALR, parse + AST:        {ratio_ast:8.1f} x")
    print(f"  building the LALR parser (once):   {build_lalr * 1000:8.2f} ms")


if __name__ == "__main__":
    main()

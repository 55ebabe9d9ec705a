"""The table of docs/navigation.md, "Passing in the rules": the own match with teammates.

    python benchmarks/passes_table.py --matches 200 --seed 7000 --teammates 1

plays, for each line-up of the own match (zones, mixed, press), ``--matches`` seeded
matches of 200 ticks in the ``navigation`` mode (``--mode``) with ``--teammates``
robots of ours besides the striker, and three deciders on the same matches:

- ``kb``: the knowledge base of the paper's Tables 2-17 (and the mode's situation
  rules), grown in play, as ``etkb match compare`` plays it;
- ``kb + passes``: the same with the rules of ``--pass-rules`` (default
  ``rules/learned/4x4-passes.etr``, written by ``etkb learn passes``) imported after
  the tables;
- ``heuristic``: the straight runner with the mode's levers.

Prints goals per match (mean and 95% normal interval over the matches), goals per
attack, passes kicked per match and collisions per match, as Markdown.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from etkb.decide.learning import LearningDecider  # noqa: E402
from etkb.lang.paper import paper_rules_path  # noqa: E402
from etkb.match.navigation import navigation_mode  # noqa: E402
from etkb.match.play import SCENARIOS, open_match_kb, play_match  # noqa: E402
from etkb.match.sim import MatchConfig, MatchResult  # noqa: E402

LINE_UPS = ("zones", "mixed", "press")
DECIDERS = ("kb", "kb + passes", "heuristic")


def series(name: str, config: MatchConfig, matches: int, seed: int, passes: Path
           ) -> list[MatchResult]:
    """One decider's matches, a knowledge base's grown over them in order."""
    rules = (paper_rules_path(), passes) if name == "kb + passes" else None
    decider = "heuristic" if name == "heuristic" else "kb"
    with tempfile.TemporaryDirectory() as tmp:
        source = kb = None
        if decider == "kb":
            kb = open_match_kb(Path(tmp) / "kb.sqlite", rules, config.pitch.grid,
                               situations=config.situations)
            source = LearningDecider(kb, defer=config.navigation.learn_defer)
        try:
            return [play_match(seed + k, decider=decider, config=config, source=source,
                               record=False).result for k in range(matches)]
        finally:
            if source is not None:
                source.close()
            if kb is not None:
                kb.close()


def cell(results: list[MatchResult]) -> str:
    n = len(results)
    goals = [r.goals for r in results]
    mean = sum(goals) / n
    sd = math.sqrt(sum((g - mean) ** 2 for g in goals) / (n - 1)) if n > 1 else 0.0
    half = 1.96 * sd / math.sqrt(n)
    attacks = sum(r.attacks for r in results)
    return (f"**{mean:.2f}** ({mean - half:.2f}-{mean + half:.2f}); "
            f"{sum(goals) / max(attacks, 1):.3f}; {sum(r.passes for r in results) / n:.2f}; "
            f"{sum(r.collisions for r in results) / n:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--matches", type=int, default=200)
    ap.add_argument("--seed", type=int, default=7000)
    ap.add_argument("--teammates", type=int, default=1)
    ap.add_argument("--mode", default="navigation")
    ap.add_argument("--pass-rules", type=Path, default=Path("rules/learned/4x4-passes.etr"))
    args = ap.parse_args()
    print(f"own match, {args.matches} matches of 200 ticks a cell from seed {args.seed}, "
          f"mode {args.mode}, {args.teammates} teammate(s); each cell: goals per match "
          "(95% interval); goals per attack; passes per match; collisions per match\n")
    print("| line-up | " + " | ".join(DECIDERS) + " |")
    print("| --- |" + " --- |" * len(DECIDERS))
    for line_up in LINE_UPS:
        config = MatchConfig(ticks=200, rivals=SCENARIOS[line_up], teammates=args.teammates,
                             navigation=navigation_mode(args.mode))
        cells = [cell(series(d, config, args.matches, args.seed, args.pass_rules))
                 for d in DECIDERS]
        print(f"| {line_up} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()

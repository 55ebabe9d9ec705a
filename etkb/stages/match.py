"""The fourth stage for the one-command pipeline: a match to watch and the comparison.

:func:`reproduce_stage` plays the seeded demonstration match (``replay.html``,
``match.json``, and one tick of it drawn as ``figure5.png``) and compares the
knowledge base with the baselines against every rival line-up (``comparison.md``
and ``comparison.json``). Every number it returns was measured in that run.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..files import atomic_write, claim, discard, output_folder
from ..mapping.geometry import RCSS, HalfField
from ..match.compare import Comparison, compare_all, comparison_table
from ..match.figure5 import draw_tick, telling_tick
from ..match.play import KINDS, SCENARIOS, RuleSource, play_match, write_match
from ..match.sim import MatchConfig
from ..progress import SILENT, Reporter

__all__ = ["reproduce_stage"]

DEMO_TICKS, DEMO_TEAMMATES, DEMO_SCENARIO = 600, 1, "mixed"
"""The demonstration match: 60 s of play, striker and one teammate against the mixed line-up."""
FULL_MATCHES, FULL_TICKS = 300, 200
"""The comparison of a default run: per line-up, matches of 200 ticks for every decider."""
QUICK_MATCHES, QUICK_TICKS, QUICK_DEMO_TICKS = 12, 100, 150
"""The comparison and the match of a quick run (seconds)."""

PAPER_CLAIM = ("no figures; \"online experience and high decision-making power in the face of "
               "new situations\" (Section 5)")


def versus(kb_rate: float, straight_rate: float, kb_match: float, straight_match: float,
           rivals: tuple[str, ...] = ()) -> str:
    """The word beside the knowledge base's goal rates against the straight line's: who
    scores more per attack and per match, and why the two can disagree."""
    def more(a: float, b: float) -> str:
        if abs(a - b) <= 0.02 * max(a, b, 1e-9):
            return "as much as"
        return "more than" if a > b else "less than"

    per_attack, per_match = more(kb_rate, straight_rate), more(kb_match, straight_match)
    text = f"the knowledge base scores {per_attack} the straight line per attack"
    text += " and per match" if per_match == per_attack else f", {per_match} it per match"
    if per_match != per_attack and kb_rate > 0 and straight_rate > 0:
        # goals a match = goals an attack x attacks a match: the attacks tell the two apart
        kb_attacks, straight_attacks = kb_match / kb_rate, straight_match / straight_rate
        text += (f": it plays {kb_attacks:.1f} attacks a match, the straight line "
                 f"{straight_attacks:.1f}")
        if kb_attacks < straight_attacks:
            text += " (its attacks are longer: routing around rivals through the homes takes time)"
    if "chaser" in rivals and kb_rate < straight_rate:
        text += ("; the chaser stands in the ball's own home, which no trace can avoid, and "
                 "catches the traces' longer, turning paths (docs/match.md)")
    return text


def reproduce_stage(out: Path, *, seed: int, quick: bool, progress: Reporter = SILENT,
                    pitch: HalfField = RCSS, rules: RuleSource | None = None) -> dict[str, Any]:
    """Play the demonstration match and the comparison under ``out``; return what they measured.

    ``pitch`` is the half field with its grid of homes (the simulator's with the
    paper's 4 x 4 by default); ``rules`` the rules the knowledge base starts from
    and the engine decides with (default: :func:`etkb.match.play.rules_for` the grid).
    """
    with output_folder(out):  # etkb's files of an earlier run are replaced, no others
        return _reproduce(Path(out), seed=seed, quick=quick, progress=progress, pitch=pitch,
                          rules=rules)


def _reproduce(out: Path, *, seed: int, quick: bool, progress: Reporter,
               pitch: HalfField = RCSS, rules: RuleSource | None = None) -> dict[str, Any]:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    demo_ticks = QUICK_DEMO_TICKS if quick else DEMO_TICKS
    matches = QUICK_MATCHES if quick else FULL_MATCHES
    ticks = QUICK_TICKS if quick else FULL_TICKS

    config = MatchConfig(ticks=demo_ticks, rivals=SCENARIOS[DEMO_SCENARIO],
                         teammates=DEMO_TEAMMATES, pitch=pitch)
    kb_path = out / "kb.sqlite"
    discard(kb_path)  # a fresh knowledge base (only etkb's own): the same seed, the same match
    claim(kb_path)
    with progress.bar(demo_ticks, "match") as update:
        run = play_match(seed, decider="kb", config=config, kb_path=kb_path, progress=update,
                         rules=rules)
    paths = write_match(out, run, title=f"etkb match ({DEMO_SCENARIO} line-up)")
    assert run.log is not None
    draw_tick(run.log, telling_tick(run.log), out / "figure5.png")

    names = sorted(SCENARIOS)
    with progress.bar(matches * len(KINDS) * len(names), "comparison") as update:
        # Every line-up's matches in one pool: the workers stay busy to the end.
        comparisons: list[Comparison] = compare_all(
            matches, [(name, MatchConfig(ticks=ticks, rivals=SCENARIOS[name], pitch=pitch))
                      for name in names], seed=seed, rules=rules, progress=update)
    command = f"etkb match compare --matches {matches} --seed {seed} --ticks {ticks}"
    if pitch.grid != RCSS.grid:
        command += f" --field {pitch.grid.width}x{pitch.grid.height}"
    md = [f"`{command}`", ""]
    for c in comparisons:
        md += [f"**{c.scenario}** ({', '.join(c.config.rivals)}; {c.matches} matches of "
               f"{c.config.ticks} ticks)", "", comparison_table(c), ""]
    atomic_write(out / "comparison.md", "\n".join(md))
    atomic_write(out / "comparison.json", json.dumps(
        {"command": command, "comparisons": [c.as_dict() for c in comparisons]}, indent=2) + "\n")

    r = run.result
    headline: list[dict[str, Any]] = [
        {"what": f"demo match (seed {seed}, {demo_ticks} ticks, {DEMO_SCENARIO} line-up): "
                 "goals / attacks",
         "ours": f"{r.goals} / {r.attacks}", "paper": "a small match (Figure 5)"},
        {"what": "demo match: decisions the knowledge base answered / missed (loops among "
                 "the misses); its rules at the start and the end (a miss learns a rule "
                 "only when none is stored for the situation)",
         "ours": f"{r.hits} answered / {r.misses} missed ({r.loops} loops); rules "
                 f"{run.kb_rules_before} at the start, {run.kb_rules_after} at the end"
                 + (" (none learned)" if run.kb_rules_after == run.kb_rules_before else ""),
         "paper": "new traces that reach the goal are added (Section 4, third stage)"},
    ]
    rates: dict[str, dict[str, float]] = {}
    for c in comparisons:
        rates[c.scenario] = {row.decider: round(row.goal_rate, 4) for row in c.rows}
        kb, straight, rnd = c.row("kb"), c.row("straight"), c.row("random")
        headline.append({
            "what": f"{c.scenario} ({', '.join(c.config.rivals)}): goals per attack, kb / "
                    f"engine only / straight / random ({c.matches} matches)",
            "ours": " / ".join(f"{c.row(k).goal_rate:.3f}" for k in KINDS),
            "paper": PAPER_CLAIM})
        headline.append({
            "what": f"{c.scenario}: goals per match, kb / straight; what the two rates say",
            "ours": f"{kb.goals_per_match:.2f} / {straight.goals_per_match:.2f}; "
                    + versus(kb.goal_rate, straight.goal_rate, kb.goals_per_match,
                             straight.goals_per_match, tuple(c.config.rivals)),
            "paper": ""})
        headline.append({
            "what": f"{c.scenario}: collisions with occupied homes per match, kb / straight / "
                    "random",
            "ours": f"{kb.collisions_per_match:.2f} / {straight.collisions_per_match:.2f} / "
                    f"{rnd.collisions_per_match:.2f}",
            "paper": "obstacle avoidance (Section 4, second stage)"})
        headline.append({
            "what": f"{c.scenario}: KB hits / misses (of them loops), rules learned (of them on "
                    "a loop); decisions with no legal move without learning",
            "ours": f"{kb.hits} / {kb.misses} ({kb.loops}), {kb.learned} ({kb.loops_learned}); "
                    f"{c.row('engine').holds}",
            "paper": ""})
    return {
        "headline": headline,
        "figures": [{"file": "figure5.png",
                     "caption": f"Figure 5: one tick of the demonstration match (seed {seed}, "
                                f"{DEMO_SCENARIO} line-up): place homes, occupancy and each "
                                "robot's decision"}],
        "artefacts": ["replay.html", "match.json", "comparison.md", "comparison.json", "kb.sqlite"],
        "goal_rates": rates,
        "demo": {"goals": r.goals, "attacks": r.attacks, "hits": r.hits, "misses": r.misses,
                 "loops": r.loops,
                 "kb_rules_before": run.kb_rules_before, "kb_rules_after": run.kb_rules_after,
                 "collisions": r.collisions},
        "comparison_seconds": round(sum(c.seconds for c in comparisons), 2),
        "files": {k: str(p.relative_to(out)) for k, p in paths.items()},
    }

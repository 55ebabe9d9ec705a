"""The pipeline on a field other than the paper's 4 x 4: ``etkb reproduce --field WxH``.

Tables 2-17, Figures 3 and 4 as the paper drew them and Figure 6's synthetic data
belong to the paper's 4 x 4 field, so on another field the pipeline runs what
carries over, each number measured in the run:

``learn``
    the default learner (:data:`etkb.learner.studies.experiments.DEFAULT`) on the field:
    % optimal against episodes over the seeds (a Figure 4 of one curve), how many
    runs become all-optimal and stay; the rules learned exactly for the field
    (``learned_WxH.etr``, linted with coverage); whether a learned table's
    traces equal the exact ones;
``kb``
    a knowledge base for the field filled from those rules but a few rows (as
    Tables 2-17 leave conditions out on 4 x 4): the conditions the engine
    answers, the left-out ones learned on a miss (and whether the learned trace
    is the row's), export and reimport, decision times;
``match``
    the demonstration match and the comparison of :mod:`etkb.stages.match` on
    the field (:func:`etkb.match.play.match_pitch`), deciding with those rules.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..decide.learning import LearningDecider
from ..engine.core import Engine
from ..field import Field
from ..files import atomic_write, claim, discard, output_folder
from ..kb.store import KnowledgeBase
from ..lang.lint import lint_text
from ..lang.parser import load_rule_file
from ..lang.printer import format_rule_file
from ..lang.syntax import RuleFile
from ..progress import SILENT, Reporter
from . import match as match_stage
from .knowledge import _timing

__all__ = ["learn_stage", "kb_stage", "match_stage_on", "rules_name"]


def rules_name(field: Field) -> str:
    """``learned_10x7.etr``: the learn stage's rule file for ``field``."""
    return f"learned_{field.width}x{field.height}.etr"


def _episodes(n_states: int, quick: bool) -> int:
    # The default learner's slowest of 20 runs became all-optimal within about 36 episodes
    # per state on 4x4 to 10x7 (docs/learning.md); the budget leaves room to see it stay.
    return max(2_000, (40 if quick else 80) * n_states)


def learn_stage(out: Path, *, seed: int, quick: bool, progress: Reporter = SILENT,
                field: Field) -> dict[str, Any]:
    """The default learner on ``field`` over the seeds, and the field's exact rules."""
    from ..learner.algorithm.agents import Agent
    from ..learner.algorithm.compress import compress, learned_traces, rule_file, totals
    from ..learner.algorithm.mdp import HalfFieldMDP, check_learnable
    from ..learner.studies.experiments import DEFAULT, figure4
    from ..learner.synthesis.solve import solve

    check_learnable(field)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    mdp = HalfFieldMDP(field)
    n_states = int(mdp.tables.starts.size)
    seeds = tuple(range(seed, seed + (2 if quick else 20)))
    episodes = _episodes(n_states, quick)
    every = max(100, n_states // 10)
    episodes -= episodes % every
    fig = figure4(out, seeds=seeds, episodes=episodes, config=DEFAULT, n_steps=(1,),
                  eval_every=every, mdp=mdp, name="figure4_default", progress=progress)
    one = fig["per_n_steps"]["1"]

    q_star = np.asarray(solve(mdp))
    rows = compress(learned_traces(mdp, q_star))
    t = totals(rows, field)
    size = f"{field.width}x{field.height}"
    text = format_rule_file(rule_file(rows, field, (
        f"Rules learned on the {size} half field: exact values (value iteration, "
        "undiscounted).",)))
    path = out / rules_name(field)
    atomic_write(path, text)
    problems = lint_text(text, str(path), coverage=True)
    progress.say(f"{path.name}: {t['rows']} rows, {t['conditions']} conditions; "
                 f"lint {len(problems)} diagnostics")

    agent = Agent(mdp, DEFAULT, np.random.default_rng(seed), counts=False)
    agent.run(episodes)
    from_table = learned_traces(mdp, agent.q, exact=False)
    exact = learned_traces(mdp, q_star)
    same = sum(from_table[k] == exact[k] for k in exact)
    first = one["median_first_all_optimal"]
    headline = [
        {"what": f"default learner on {size}: runs all-optimal and staying within "
                 f"{episodes:,} episodes",
         "ours": f"{one['stayed_all_optimal']}/{one['runs']}"
                 + (f", median first all-optimal episode {first:,.0f}" if first is not None
                    else f" (final {one['final_percent_min']:.1f} % optimal at least)"),
         "paper": "4x4 only (about 57,800 episodes)"},
        {"what": f"rules learned for {size}: rows / conditions", "ours":
            f"{t['rows']} / {t['conditions']}", "paper": "4x4 only (211 rows)"},
        {"what": "traces by the count rule (paper convention)",
         "ours": f"{t['traces']} ({t['traces_paper_convention']})", "paper": ""},
        {"what": "lint diagnostics of the learned rules (coverage included)",
         "ours": len(problems), "paper": ""},
        {"what": f"learned table's traces equal the exact ones (seed {seed}, "
                 f"{episodes:,} episodes)",
         "ours": f"{same}/{len(exact)}", "paper": ""},
    ]
    return {
        "field": size, "goals": list(field.goals), "states": n_states,
        "headline": headline, "figure4_default": fig["per_n_steps"], "episodes": episodes,
        "rows": t["rows"], "conditions": t["conditions"], "traces": t["traces"],
        "lint": [str(d) for d in problems],
        "learned_table_traces_equal_exact": f"{same}/{len(exact)}",
        "figures": [{"file": "figure4_default.png",
                     "caption": f"The default learner on the {size} field (one-step "
                                "Q-learning, ε(s) = N(s)^-0.5, α = 1): % of states whose "
                                f"greedy action is optimal against episodes; mean of "
                                f"{len(seeds)} seeds, band min-max"}],
        "artefacts": {"figure4_png": "figure4_default.png", "figure4_csv": "figure4_default.csv",
                      "rules": path.name},
    }


def _rules(out: Path, field: Field) -> Any:
    """The learn stage's rule file beside ``out``, else the rules learned for ``field``."""
    from ..match.play import learned_rules

    path = Path(out).parent / "learn" / rules_name(field)
    return path if path.is_file() else learned_rules(field)


def kb_stage(out: Path, *, seed: int, quick: bool, progress: Reporter = SILENT,
             field: Field) -> dict[str, Any]:
    """A knowledge base for ``field`` from its learned rules: coverage, misses, round trip."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with output_folder(out):
        rules = _rules(out, field)
        rf = rules if not isinstance(rules, Path) else load_rule_file(rules)
        for name in ("kb.sqlite", "reimported.sqlite"):
            discard(out / name)
            claim(out / name)
        # Some rows are left out, as Tables 2-17 leave out conditions on 4x4: the
        # knowledge base learns them on a miss (each miss solves the field anew).
        rng = np.random.default_rng(seed)
        rows = [r for r in rf.rules if not r.trace.is_goal]
        left_out = {id(rows[int(i)]) for i in rng.choice(len(rows), size=min(len(rows),
                                                         3 if quick else 10), replace=False)}
        kept = RuleFile(tuple(e for e in rf.entries if id(e) not in left_out), rf.path)
        missing = [(r.condition.robot, b, r.trace) for r in rows if id(r) in left_out
                   for b in r.condition.balls]
        with KnowledgeBase(out / "kb.sqlite", field=field) as kb:
            imported = kb.import_file(kept)
            engine = Engine.from_kb(kb)
            pairs = [(r, b) for r in field.homes for b in field.homes if r != b]

            def answered() -> int:
                e = Engine.from_kb(kb)
                return sum(1 for r, b in pairs if (d := e.decide(r, b)).legal
                           and d.rule is not None)

            before = answered()
            progress.say(f"imported {imported.added} rules, {len(left_out)} rows left out on "
                         f"purpose to learn on a miss; answers {before}/{len(pairs)} conditions")
            decider = LearningDecider(kb)
            same = 0
            for robot, ball, trace in missing:
                d = decider.decide(robot, ball)
                same += bool(d.legal and d.rule is not None and d.rule.trace == trace)
            learned = decider.learned
            after = answered()
            export_path = out / "kb.etr"
            text = kb.export(export_path)
            lint_errors = sum(1 for d in lint_text(text, str(export_path))
                              if d.severity == "error")
            kb_rules = [s.rule for s in kb.rules()]
            final = len(kb)
            events = [e.__dict__ for e in decider.events]
        atomic_write(out / "learning.json", json.dumps(events, indent=2, default=str) + "\n")
        with KnowledgeBase(out / "reimported.sqlite", field=field) as again:
            again.import_file(export_path)
            identical = [s.rule for s in again.rules()] == kb_rules
        discard(out / "reimported.sqlite")
        timing = _timing(engine, 5_000 if quick else 50_000, seed)
    size = f"{field.width}x{field.height}"
    headline = [
        {"what": f"rules imported into the {size} knowledge base from the learned file; rows "
                 "left out on purpose, to be learned on a miss",
         "ours": f"{imported.added} imported; {len(left_out)} left out",
         "paper": "211 rows for 4x4 (10 of its 240 conditions have no row)"},
        {"what": f"conditions of {size} answered before / after learning on a miss",
         "ours": f"{before}/{len(pairs)} / {after}/{len(pairs)}", "paper": ""},
        {"what": "left-out conditions learned on a miss (the learned trace is the row's)",
         "ours": f"{learned}/{len(missing)} ({same})",
         "paper": "new traces are added (Section 4, third stage)"},
        {"what": "export: lint errors; reimport identical", "ours": f"{lint_errors}; {identical}",
         "paper": ""},
        {"what": "decide, median µs", "ours": timing["decide_median_us"], "paper": ""},
        {"what": "batch decisions per second", "ours": timing["batch_decisions_per_s"],
         "paper": ""},
    ]
    return {"headline": headline, "field": size, "rules_imported": imported.added,
            "rows_left_out": len(left_out), "conditions": len(pairs),
            "conditions_answered_before": before, "conditions_answered_after": after,
            "left_out_conditions": len(missing), "learned_on_a_miss": learned,
            "learned_equal_the_row": same, "rules_after_learning": final,
            "export_lint_errors": lint_errors, "export_reimport_identical": identical,
            **timing, "artefacts": ["kb.sqlite", "kb.etr", "learning.json"]}


def match_stage_on(out: Path, *, seed: int, quick: bool, progress: Reporter = SILENT,
                   field: Field) -> dict[str, Any]:
    """:func:`etkb.stages.match.reproduce_stage` on ``field``, with its learned rules."""
    from ..match.play import match_pitch

    return match_stage.reproduce_stage(out, seed=seed, quick=quick, progress=progress,
                                       pitch=match_pitch(field), rules=_rules(out, field))

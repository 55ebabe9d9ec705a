"""Stages 1-2 of the paper for the pipeline: Figures 3 and 4, the learned rules, Tables 2-17.

:func:`reproduce_stage` runs the learning experiments of :mod:`etkb.learner.studies.experiments`,
writes the rules learned on the 4x4 half field, compares them with the paper's
tables and studies obstacle layouts.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..files import atomic_write
from ..lang.printer import format_rule_file
from ..learner.algorithm.agents import Agent
from ..learner.algorithm.compress import compress, learned_traces, rule_file, totals
from ..learner.algorithm.mdp import HalfFieldMDP
from ..learner.studies.experiments import GLIE_Q_LAMBDA, PAPER, figure3, figure4, write_csv
from ..learner.studies.obstacles import compare_layouts, summarise
from ..learner.studies.reproduction import compare, write_report
from ..learner.synthesis.solve import solve
from ..progress import SILENT, Reporter

__all__ = ["reproduce_stage"]


def reproduce_stage(out: Path, *, seed: int, quick: bool, progress: Reporter = SILENT
                    ) -> dict[str, Any]:
    """Stages 1-2 of the paper: Figures 3 and 4, the learned rules, the comparison.

    ``quick`` runs small budgets (seconds); the default runs the paper's 80,000
    episodes for Figure 3 and a 20-seed sweep for Figure 4 (about a minute).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = tuple(range(seed, seed + (2 if quick else 20)))
    episodes = 2_000 if quick else 80_000
    glie_episodes = 8_000 if quick else 10_000
    fig3 = figure3(out, seed=seed, episodes=episodes, progress=progress)
    paper = figure4(out, seeds=seeds, episodes=episodes, config=PAPER, name="figure4_paper",
                    progress=progress)
    glie = figure4(out, seeds=seeds, episodes=glie_episodes, config=GLIE_Q_LAMBDA,
                   eval_every=50, name="figure4_glie-q-lambda", progress=progress)

    mdp = HalfFieldMDP()
    q_star = np.asarray(solve(mdp))
    rules = compress(learned_traces(mdp, q_star))
    atomic_write(out / "learned_4x4.etr", format_rule_file(rule_file(rules, mdp.field, (
        "Rules learned on the 4x4 half field: exact values (value iteration, undiscounted).",))))
    # The traces a learned table gives (greedy-rollout returns) against the exact ones.
    agent = Agent(mdp, GLIE_Q_LAMBDA, np.random.default_rng(seed), counts=False)
    agent.run(glie_episodes)
    from_table = learned_traces(mdp, agent.q, exact=False)
    exact = learned_traces(mdp, q_star)
    same = sum(from_table[k] == exact[k] for k in exact)
    comparison = compare(mdp)
    write_report(comparison, out / "reproduction.md", command="etkb reproduce (stage learn)")
    layouts = summarise(compare_layouts(50 if quick else 500, seed=seed))
    columns = ["layouts", "optimal", "longer", "stuck", "loop", "optimal_share",
               "mean_extra_steps_when_longer"]
    write_csv(out / "obstacles.csv", columns, [[layouts[k] for k in columns]])
    t = totals(rules, mdp.field)
    h = comparison.headline()
    g4 = glie["per_n_steps"]["4"]
    p4 = paper["per_n_steps"]["4"]
    first = g4["median_first_all_optimal"]
    headline = [
        {"what": "episode the greedy policy becomes all-optimal (4 steps)",
         "ours": (f"GLIE Q(λ): median {first:.0f}, {g4['stayed_all_optimal']}/{g4['runs']}"
                  f" runs stay" if first is not None else "GLIE Q(λ): not reached"),
         "paper": "about 57,800 of 80,000"},
        {"what": "paper's set-up (SARSA(λ), ε 0.1): runs all-optimal, 4 steps",
         "ours": f"{p4['stayed_all_optimal']}/{p4['runs']} (final {p4['final_percent_mean']:.1f}"
                 f" % optimal)", "paper": "optimal at about 57,800"},
        {"what": f"rows / the robot-ball conditions they cover (of {t['conditions']})",
         "ours": f"{t['rows']} / {t['conditions']}",
         "paper": f"211 / {t['conditions'] - h['uncovered_conditions']} "
                  f"({h['uncovered_conditions']} of {t['conditions']} have no row)"},
        {"what": "traces by the count rule (paper convention)",
         "ours": f"{t['traces']} ({t['traces_paper_convention']})", "paper": "761"},
        {"what": "apart conditions: top-1 / exact ties / ceiling",
         "ours": f"{h['apart_top1']} / {h['apart_ties_exact']} / {h['apart_ceiling']}",
         "paper": "Tables 2-17"},
        {"what": "dribbling conditions: top-1 / best tier",
         "ours": f"{h['dribble_top1']} / {h['dribble_best_tier_exact']}", "paper": "Tables 2-17"},
        {"what": "learned table's traces equal the exact ones",
         "ours": f"{same}/{len(exact)}", "paper": ""},
        {"what": "obstacle layouts: obstacle-free rules optimal",
         "ours": f"{layouts['optimal']}/{layouts['layouts']} (longer {layouts['longer']}, "
                 f"loop {layouts['loop']}, stuck {layouts['stuck']})",
         "paper": "minimal computational burden"},
    ]
    return {
        "headline": headline,
        "figure3": fig3,
        "figure4_paper": paper["per_n_steps"],
        "figure4_glie_q_lambda": glie["per_n_steps"],
        "paper_optimal_episode": 57_800,
        "glie_median_first_all_optimal_4_steps":
            glie["per_n_steps"]["4"]["median_first_all_optimal"],
        "paper_constant_eps_all_optimal_runs_4_steps":
            paper["per_n_steps"]["4"]["stayed_all_optimal"],
        "rows": t["rows"], "paper_rows": 211, "traces": t["traces"], "paper_traces": 761,
        "traces_paper_convention": t["traces_paper_convention"],
        "conditions": t["conditions"],
        "learned_table_traces_equal_exact": f"{same}/{len(exact)}",
        "agreement": comparison.headline(),
        "obstacles": layouts,
        "figures": [
            {"file": "figure3.png",
             "caption": f"Figure 3: cumulative episodes against cumulative steps, the paper's "
                        f"set-up (SARSA(λ), ε = α = 0.1, 4 steps), {episodes:,} episodes, "
                        f"seed {seed}"},
            {"file": "figure4_paper.png",
             "caption": f"Figure 4, the paper's set-up: % of states whose greedy action is "
                        f"optimal against episodes, for 1-5 steps; mean of {len(seeds)} seeds, "
                        "band min-max"},
            {"file": "figure4_glie-q-lambda.png",
             "caption": f"Figure 4 with GLIE Watkins Q(λ) (ε = 1/(1 + episode/1000), α = 1): "
                        f"% optimal against episodes, for 1-5 steps; mean of {len(seeds)} "
                        "seeds, band min-max"},
        ],
        "artefacts": {"figure3_png": "figure3.png", "figure3_csv": "figure3.csv",
                      "figure4_paper_png": "figure4_paper.png",
                      "figure4_glie_png": "figure4_glie-q-lambda.png",
                      "rules": "learned_4x4.etr", "reproduction": "reproduction.md",
                      "obstacles_csv": "obstacles.csv"},
    }

"""The algorithm: the half-field MDP, exact values, the learning loop, its agents, traces.

:mod:`~etkb.learner.algorithm.mdp` (the model, any field and obstacle set),
:mod:`~etkb.learner.algorithm.env` and :mod:`~etkb.learner.algorithm.gym_env`
(Gymnasium-style and real Gymnasium environments), :mod:`~etkb.learner.algorithm.values`
(exact Q* by value iteration), :mod:`~etkb.learner.algorithm.core` and
:mod:`~etkb.learner.algorithm.agents` (the learning loop, compiled by numba or plain
Python, and the agents that run it), :mod:`~etkb.learner.algorithm.extract` and
:mod:`~etkb.learner.algorithm.compress` (values to ranked traces, traces to rows of a
rule file). Nothing here imports the studies or the rule synthesis above it.

The names below load on first use (the agents pull in numba only when touched);
:mod:`~etkb.learner.algorithm.gym_env` needs ``etkb[gym]`` and is imported by name only.
"""

from __future__ import annotations

from ...exports import lazy_exports

__all__, __getattr__ = lazy_exports(__name__, {
    "mdp": ("DIRECTIONS", "Rewards", "HalfFieldMDP", "Tables", "Transition", "DribbleAway",
            "Metric", "MAX_HOMES", "check_learnable", "free_tables"),
    "env": ("HalfFieldEnv", "EpisodeOverError"),
    "values": ("DEFAULT_GAMMA", "value_iteration", "greedy_values", "optimal_actions",
               "percent_optimal", "reachable", "Scorer"),
    "core": ("SARSA_LAMBDA", "NSTEP_SARSA", "Q_LAMBDA", "ACCUMULATING", "REPLACING",
             "LoopTables", "LoopParams", "LoopState", "run_block", "run_block_jit", "next_u01",
             "score_greedy", "score_greedy_jit"),
    "agents": ("AgentConfig", "Agent", "RunStats", "CheckpointError", "ALGORITHMS", "TRACES",
               "SCHEDULES", "MAX_EPISODES", "MAX_STEPS"),
    "extract": ("Tier", "candidate_values", "rollout_values", "rank", "trace_from_tiers",
                "extract_trace", "greedy_rollout", "paper_notation", "EXACT_TOL"),
    "compress": ("learned_traces", "compress", "expand", "rule_file", "totals"),
})

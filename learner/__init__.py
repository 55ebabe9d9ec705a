"""Stage 1 and 2 of the paper: the half-field MDP, eligibility-trace agents, and traces.

``learner`` builds on :mod:`etkb` (the field graph and the trace AST); nothing
in :mod:`etkb` imports it except at the few places that need learning.

Modules, one job each: :mod:`~learner.mdp` (the model), :mod:`~learner.env`
(Gymnasium-style API), :mod:`~learner.values` (exact Q*), :mod:`~learner.core` and
:mod:`~learner.agents` (the learning loop and its agents), :mod:`~learner.extract`
and :mod:`~learner.compress` (traces and rule files), :mod:`~learner.solve` (one
rule on demand), :mod:`~learner.experiments` (Figures 3 and 4),
:mod:`~learner.obstacles` and :mod:`~learner.reproduction` (the studies).

The public names below load on first use, so ``import learner`` stays cheap (the
agents pull in numba only when touched).
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "HalfFieldMDP", "Rewards", "Tables", "HalfFieldEnv", "value_iteration", "percent_optimal",
    "Agent", "AgentConfig", "extract_trace", "learned_traces", "compress", "expand",
    "learn_rule", "LearnedRule",
]

_WHERE = {
    "HalfFieldMDP": "mdp", "Rewards": "mdp", "Tables": "mdp", "HalfFieldEnv": "env",
    "value_iteration": "values", "percent_optimal": "values", "Agent": "agents",
    "AgentConfig": "agents", "extract_trace": "extract", "learned_traces": "compress",
    "compress": "compress", "expand": "compress", "learn_rule": "solve", "LearnedRule": "solve",
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    raise AttributeError(f"module 'learner' has no attribute {name!r}")

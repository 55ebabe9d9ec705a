"""Stage 1 and 2 of the paper: the half-field MDP, eligibility-trace agents, and traces.

The folder ``learner/`` at the top of the repository is this package,
:mod:`etkb.learner`. It builds on the field graph, the trace language and the
engine; the deciders above it use it to learn a rule on a miss.

Modules, one job each: :mod:`~etkb.learner.mdp` (the model), :mod:`~etkb.learner.env`
(Gymnasium-style API), :mod:`~etkb.learner.values` (exact Q*), :mod:`~etkb.learner.core` and
:mod:`~etkb.learner.agents` (the learning loop and its agents), :mod:`~etkb.learner.extract`
and :mod:`~etkb.learner.compress` (traces and rule files), :mod:`~etkb.learner.solve` (one
rule on demand), :mod:`~etkb.learner.experiments` (Figures 3 and 4),
:mod:`~etkb.learner.obstacles` and :mod:`~etkb.learner.reproduction` (the studies),
:mod:`~etkb.learner.exact` (exact obstacle-aware rules for every layout of up to k rivals),
:mod:`~etkb.learner.diagnose` (exact epsilon-greedy values, a run's wrong states),
:mod:`~etkb.learner.sweep` and :mod:`~etkb.learner.backend` (grids of seeded runs,
serially or on Dask's distributed scheduler).

The public names below load on first use, so ``import etkb.learner`` stays cheap (the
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
    raise AttributeError(f"module 'etkb.learner' has no attribute {name!r}")

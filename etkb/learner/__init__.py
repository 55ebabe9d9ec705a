"""Stage 1 and 2 of the paper: the half-field MDP, eligibility-trace agents, and traces.

The folder ``learner/`` at the top of the repository is this package,
:mod:`etkb.learner`. It builds on the field graph, the trace language and the
engine; the deciders above it use it to learn a rule on a miss.

Three sub-packages, one job each, each building only on the ones before it:

* :mod:`etkb.learner.algorithm` — the algorithm: the model (``mdp``), the Gymnasium-style
  environments (``env``, ``gym_env``), exact Q* (``values``), the learning loop and its
  agents (``core``, ``agents``), traces and rule files (``extract``, ``compress``).
* :mod:`etkb.learner.studies` — studies and sweeps: Figures 3 and 4 (``experiments``),
  obstacles (``obstacles``), the paper's tables (``reproduction``), exact epsilon-greedy
  values and a run's wrong states (``diagnose``), grids of seeded runs serially or on Dask's
  distributed scheduler (``sweep``, ``backend``).
* :mod:`etkb.learner.synthesis` — rule synthesis: one rule on demand (``solve``), exact
  obstacle-aware rules for every layout of up to k rivals (``exact``), the contested ball
  and the robot on it (``situations``).

Each sub-package re-exports its public names; the most used are re-exported here too. All
load on first use, so ``import etkb.learner`` stays cheap (the agents pull in numba only
when touched).
"""

from __future__ import annotations

from ..exports import lazy_exports

__all__, __getattr__ = lazy_exports(__name__, {
    "algorithm.mdp": ("HalfFieldMDP", "Rewards", "Tables"),
    "algorithm.env": ("HalfFieldEnv",),
    "algorithm.values": ("value_iteration", "percent_optimal"),
    "algorithm.agents": ("Agent", "AgentConfig"),
    "algorithm.extract": ("extract_trace",),
    "algorithm.compress": ("learned_traces", "compress", "expand"),
    "synthesis.solve": ("learn_rule", "LearnedRule"),
})

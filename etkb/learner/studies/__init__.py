"""Studies and sweeps: the paper's experiments, obstacles, the reproduction, diagnoses, grids.

:mod:`~etkb.learner.studies.experiments` (Figures 3 and 4, the all-optimal study),
:mod:`~etkb.learner.studies.obstacles` (learned traces read with obstacles against the
optimum), :mod:`~etkb.learner.studies.reproduction` (our traces against the paper's
Tables 2-17), :mod:`~etkb.learner.studies.diagnose` (exact epsilon-greedy values, a run's
wrong states), :mod:`~etkb.learner.studies.sweep` and
:mod:`~etkb.learner.studies.backend` (grids of seeded runs, serially or on Dask's
distributed scheduler). They build on :mod:`etkb.learner.algorithm` only.

Both :mod:`~etkb.learner.studies.obstacles` and :mod:`~etkb.learner.studies.sweep` have a
``summarise``; it is not re-exported here, so import it from its module.
"""

from __future__ import annotations

from ...exports import lazy_exports

__all__, __getattr__ = lazy_exports(__name__, {
    "experiments": ("PAPER", "GLIE_Q_LAMBDA", "GLIE_SARSA", "DEFAULT", "GLIE_SARSA_VISITS",
                    "CONFIGS", "figure3", "figure4", "optimal_study", "first_all_optimal",
                    "write_csv", "run_to_optimal", "OptimalRun", "MAX_SEEDS"),
    "obstacles": ("LayoutResult", "follow_rules", "compare_layouts", "MAX_LAYOUTS"),
    "reproduction": ("ConditionResult", "Comparison", "compare", "write_report", "model_scan",
                     "CLASSES"),
    "diagnose": ("below_q_star", "policy_value", "soft_policy_values", "greedy_margin",
                 "Margin", "wrong_states", "WrongState", "ActionReport"),
    "sweep": ("SweepTask", "grid", "run_task", "run_sweep", "write_sweep", "same_numbers",
              "MAX_RUNS"),
    "backend": ("map_tasks", "session", "BackendError", "default_workers", "batch_sizes",
                "MAX_WORKERS"),
})

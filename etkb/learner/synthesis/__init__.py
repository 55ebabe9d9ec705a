"""Rule synthesis: rules made on demand or in bulk from the MDP's exact values.

:mod:`~etkb.learner.synthesis.solve` (one rule for a situation the knowledge base lacks),
:mod:`~etkb.learner.synthesis.exact` (exact obstacle-aware rules for every layout of up to
k rivals, serially or on Dask), :mod:`~etkb.learner.synthesis.situations` (the contested
ball and the robot on it). They build on :mod:`etkb.learner.algorithm` and the task
backend of :mod:`etkb.learner.studies`.
"""

from __future__ import annotations

from ...exports import lazy_exports

__all__, __getattr__ = lazy_exports(__name__, {
    "solve": ("LearnedRule", "learn_rule", "solve"),
    "exact": ("ExactResult", "build_exact", "layouts", "count_layouts", "obstacle_free_rules",
              "exact_engine", "ANY", "DEFAULT_CHUNK", "MAX_ENTRIES"),
    "situations": ("plain_values", "race_values", "contested_traces", "contested_dribbles",
                   "rival_reach", "on_ball_traces", "situation_rules", "SITUATIONS_MARK"),
})

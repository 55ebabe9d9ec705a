"""Stage 1 and 2 of the paper: the half-field MDP, eligibility-trace agents, and traces.

``learner`` builds on :mod:`etkb` (the field graph and the trace AST); nothing
in :mod:`etkb` imports it except at the few places that need learning.
"""

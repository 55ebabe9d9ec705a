"""The match on the half field (Figure 5): physics, rivals, deciders, play, comparisons, replay."""

from __future__ import annotations

from ..exports import lazy_exports

__all__, __getattr__ = lazy_exports(__name__, {
    "sim": ("MatchConfig", "MatchResult"),
    "play": ("MatchRun", "play_match", "write_match", "make_mapper"),
    "compare": ("Comparison", "compare_all"),
})

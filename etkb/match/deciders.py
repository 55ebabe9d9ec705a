"""The own match's deciders: those of :mod:`etkb.policy`, which every world shares.

Kept so that ``etkb.match.deciders`` reads as before; the records live in
:mod:`etkb.policy.choice`, the deciders in :mod:`etkb.policy.deciders`.
"""

from __future__ import annotations

from ..policy import (
    Choice,
    Decider,
    DeciderBase,
    EngineDecider,
    Kind,
    RandomDecider,
    StraightDecider,
    View,
)

__all__ = ["View", "Choice", "Decider", "DeciderBase", "EngineDecider", "StraightDecider",
           "RandomDecider", "Kind"]

"""The inference engine: match a condition, resolve ties right to left by occupancy, explain."""

from __future__ import annotations

from ..exports import lazy_exports

__all__, __getattr__ = lazy_exports(__name__, {
    "core": ("Engine", "BatchDecisions"),
    "decision": ("Decision", "EngineRule", "Move"),
})

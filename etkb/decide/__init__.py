"""Deciding with a knowledge base: learn on a miss, notice loops within an attack, say why."""

from __future__ import annotations

from ..exports import lazy_exports

__all__, __getattr__ = lazy_exports(__name__, {
    "learning": ("LearningDecider", "LearnEvent", "AttackHistory"),
    "why": ("Why", "explain"),
})

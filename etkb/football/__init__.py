"""Google Research Football as a world: its observations read into homes, decisions carried out
with its actions (docs/football.md)."""

from __future__ import annotations

from ..exports import lazy_exports

__all__, __getattr__ = lazy_exports(__name__, {
    "play": ("Run", "EpisodeResult", "RunResult"),
})

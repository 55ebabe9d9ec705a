"""The RoboCup Soccer Simulator 2D: its protocol, clients, scenarios, and the KB player."""

from __future__ import annotations

from ..exports import lazy_exports

__all__, __getattr__ = lazy_exports(__name__, {
    "runner": ("Scenario", "EpisodeResult", "RunResult", "play_episodes"),
    "session": ("PlayRequest", "PlayOutcome", "play_run"),
})

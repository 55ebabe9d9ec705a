"""The knowledge base: rules in SQLite with where each came from; never imports the engine."""

from __future__ import annotations

from ..exports import lazy_exports

__all__, __getattr__ = lazy_exports(__name__, {
    "store": ("KnowledgeBase", "open_kb", "DEFAULT_KB", "SCHEMA_VERSION"),
    "records": ("Source", "StoredRule", "ImportReport", "KBDiff"),
})

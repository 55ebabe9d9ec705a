"""The paper's stages as reproducible runs, the pipeline that chains them, and its report."""

from __future__ import annotations

from ..exports import lazy_exports

__all__, __getattr__ = lazy_exports(__name__, {
    "pipeline": ("Stage", "STAGES", "field_stages", "run_pipeline"),
})

"""The trace-language stage for the pipeline: what the linter finds in Tables 2-17."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..files import atomic_write
from ..lang.findings import findings, findings_markdown, paper_lint
from ..progress import SILENT, Reporter

__all__ = ["reproduce_stage"]


def reproduce_stage(out: Path, *, seed: int, quick: bool, progress: Reporter = SILENT
                    ) -> dict[str, Any]:
    """Lint the paper's tables into ``out``; ``seed`` and ``quick`` change nothing here."""
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "paper-findings.md", findings_markdown())
    atomic_write(out / "paper-lint.json",
        json.dumps([d.as_dict() for d in paper_lint()], ensure_ascii=False, indent=2) + "\n",
        encoding="utf-8")
    result = findings()
    uncovered = result["conditions_without_rule"]
    result["headline"] = [
        {"what": "rows transcribed from Tables 2-17", "ours": result["rows"], "paper": 211},
        {"what": "traces in the count column", "ours": result["count_column_total"],
         "paper": 761},
        {"what": "lint errors / warnings on the tables as printed",
         "ours": f"{result['errors']} / {result['warnings']}", "paper": ""},
        {"what": "traces by the paper's own count rule: as printed / errata applied",
         "ours": f"{result['count_rule_total_printed']} / {result['count_rule_total_corrected']}",
         "paper": 761},
        {"what": "PDF glitches in the errata", "ours": result["errata"], "paper": ""},
        {"what": "conditions with no row", "ours": f"{len(uncovered)} of {result['conditions']}",
         "paper": ""},
    ]
    result["artefacts"] = ["paper-findings.md", "paper-lint.json"]
    return result

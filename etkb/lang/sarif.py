"""Findings as SARIF 2.1.0, the format code-scanning tools read (``etkb lint --format sarif``).

One run of the tool ``etkb``: every code of :data:`etkb.lang.lint.CODES` as a rule
(its summary and severity), every finding as a result with its region (1-based,
end column exclusive, as SARIF counts) and, when the linter has one, its fix as
text. Artifact URIs are the paths as given, relative ones kept relative.

>>> from etkb.lang.lint import lint_text
>>> log = sarif_log(lint_text("row 1: robot 1 ball 5 -> 2-6-1<>5 count 1\\n", "a.etr"))
>>> log["version"], log["runs"][0]["results"][0]["ruleId"]
('2.1.0', 'W202')
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import PurePath
from urllib.parse import quote

from .lint import CODES, Diagnostic

__all__ = ["sarif_log", "SARIF_SCHEMA"]

SARIF_SCHEMA = "https://json.schemastore.org/sarif-2.1.0.json"

_LEVEL = {"error": "error", "warning": "warning"}


def _uri(path: str) -> str:
    return quote(PurePath(path).as_posix(), safe="/:")


def _region(d: Diagnostic) -> dict[str, int]:
    region = {"startLine": d.line, "startColumn": d.column}
    if d.end_line is not None and d.end_column is not None:
        region.update(endLine=d.end_line, endColumn=d.end_column)
    return region


def sarif_log(diagnostics: Iterable[Diagnostic], version: str | None = None
              ) -> dict[str, object]:
    """A SARIF 2.1.0 log of ``diagnostics`` (JSON-ready); ``version`` is etkb's."""
    index = {code: i for i, code in enumerate(CODES)}
    rules = [{"id": c.code, "name": c.code, "shortDescription": {"text": c.summary},
              "defaultConfiguration": {"level": _LEVEL[c.severity]}} for c in CODES.values()]
    results = []
    for d in diagnostics:
        message = d.message + (f" (fix: {d.fix})" if d.fix else "")
        result: dict[str, object] = {
            "ruleId": d.code, "ruleIndex": index[d.code], "level": _LEVEL[d.severity],
            "message": {"text": message},
            "locations": [{"physicalLocation": {
                "artifactLocation": {"uri": _uri(d.path)}, "region": _region(d)}}],
        }
        results.append(result)
    return {
        "$schema": SARIF_SCHEMA, "version": "2.1.0",
        "runs": [{"tool": {"driver": {"name": "etkb", **({"version": version} if version else {}),
                                      "rules": rules}},
                  "columnKind": "unicodeCodePoints", "results": results}],
    }

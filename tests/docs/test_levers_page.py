"""docs/levers.md is the lever registry's own page: generated, and checked here."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from etkb.policy.levers import LEVERS, MODES

ROOT = Path(__file__).resolve().parents[2]


def _tool():
    spec = importlib.util.spec_from_file_location("levers_page",
                                                  ROOT / "docs" / "tools" / "levers_page.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_levers_page_is_the_registrys():
    text = (ROOT / "docs" / "levers.md").read_text(encoding="utf-8")
    assert text == _tool().page(), "run: python docs/tools/levers_page.py docs/levers.md"
    for name in (*LEVERS, *MODES):
        assert f"| `{name}` |" in text

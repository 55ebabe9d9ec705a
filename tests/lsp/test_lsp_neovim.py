"""A real editor against `etkb lsp`: Neovim's built-in LSP client, headless.

CI installs Debian's neovim (.ci/run); where there is none the test is skipped.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support import DATA

pytest.importorskip("pygls")

NVIM = shutil.which("nvim")
SCRIPT = DATA / "nvim_lsp.lua"


@pytest.mark.skipif(NVIM is None, reason="neovim is not installed")
def test_neovim_shows_the_diagnostic_and_formats(tmp_path: Path) -> None:
    rules = tmp_path / "bad.etr"
    # Home 7 is not a neighbour of home 1 (E201, an error); the spacing is not canonical.
    rules.write_text("row 1:  robot 1 ball 12 ->  6-2-7   count 1\n", encoding="utf-8")
    out = tmp_path / "out.json"
    env = {**os.environ, "ETKB_FILE": str(rules), "ETKB_OUT": str(out),
           "ETKB_PYTHON": sys.executable, "XDG_STATE_HOME": str(tmp_path / "state"),
           "XDG_DATA_HOME": str(tmp_path / "data")}
    assert NVIM is not None
    subprocess.run([NVIM, "--headless", "--clean", "-n", "-c", f"luafile {SCRIPT}"],
                   env=env, cwd=tmp_path, timeout=120, check=True,
                   stdin=subprocess.DEVNULL, capture_output=True)
    result = json.loads(out.read_text(encoding="utf-8"))
    assert result["waited"] is True
    by_code = {d["code"]: d for d in result["diagnostics"]}
    assert set(by_code) == {"E201", "W202"}
    e201 = by_code["E201"]
    assert e201["severity"] == 1  # vim.diagnostic.severity.ERROR
    # The 7 of the trace: line 0, columns 32 to 33 (0-based, end exclusive).
    assert (e201["lnum"], e201["col"], e201["end_lnum"], e201["end_col"]) == (0, 32, 0, 33)
    assert "home 7 is not a neighbour" in e201["message"]
    assert result["formatted"] == "row 1: robot 1 ball 12 -> 6-2-7 count 1"
    assert rules.read_text(encoding="utf-8").startswith("row 1:  robot")  # nothing saved

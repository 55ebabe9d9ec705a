"""What the benchmarks share: an older module loaded from git beside today's, peak memory.

The benchmarks run as scripts (``python benchmarks/bench_kb.py``), so this folder is
on ``sys.path`` and they import it as ``baseline``.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parent.parent


def module_from_git(rev: str, path: str, name: str) -> ModuleType | None:
    """The file ``path`` of commit ``rev``, imported as module ``name`` (None: no git)."""
    try:
        text = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{path}"],
                              check=True, capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    copy = Path(tempfile.mkdtemp(prefix="etkb-baseline-")) / Path(path).name
    copy.write_text(text, encoding="utf-8")
    spec = importlib.util.spec_from_file_location(name, copy)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def peak_rss_kib() -> int:
    """This process's peak resident memory so far (Linux; 0 elsewhere)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0

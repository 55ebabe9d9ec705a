"""Run ``etkb`` as a hostile user would, capped, and say what class the run ended in.

Every case of tests/hostile runs the real command line in a child process whose
address space (``RLIMIT_AS``) and CPU time are capped and which is killed after a
wall-clock limit, so that a hang or a memory blow-up is a class, not a stuck test.
The classes, as the corpus counts them:

* ``traceback``: a Python traceback, or etkb's "failed unexpectedly";
* ``hang``: still running at the wall-clock limit;
* ``memory``: ran out of its address space (a ``MemoryError``, or killed by it);
* ``leak``: printed a secret the case planted;
* ``clear``: a non-zero exit and one line on standard error, matching the case (a
  usage error's usage and hint before it aside);
* ``accepted``: exit 0 and what the case checks holds;
* ``wrong``: anything else (a wrong exit, an unclear message, a wrong result).
"""

from __future__ import annotations

import os
import re
import resource
import signal
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import IO

MEMORY_BYTES = 2 * 1024 ** 3
"""Address-space cap of a child (numpy and numba reserve much virtual memory)."""
CPU_SECONDS = 120
SECONDS = 90
"""Wall-clock cap of one run: a hang, not a slow case."""
SECRET = "etkb-hostile-secret-5e1d"


@dataclass
class Run:
    status: int | None
    """exit status; None: killed at the wall-clock limit"""
    stdout: str
    stderr: str


def _limits(file_bytes: int | None = None) -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))
    resource.setrlimit(resource.RLIMIT_CPU, (CPU_SECONDS, CPU_SECONDS))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    if file_bytes is not None:
        # A full disk, as far as this process can tell: a write past file_bytes in any
        # file fails with EFBIG (Python ignores SIGXFSZ; SQLite says "disk I/O error").
        resource.setrlimit(resource.RLIMIT_FSIZE, (file_bytes, file_bytes))


def etkb(*argv: str, cwd: Path, stdin: bytes | IO[bytes] | None = None,
         stdout: IO[bytes] | None = None, seconds: float = SECONDS,
         file_bytes: int | None = None) -> Run:
    """``etkb ARGV`` in ``cwd``, capped; ``stdin`` bytes to feed or a file to read;
    ``file_bytes``: no file may grow past it (a full disk)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path), "COLUMNS": "200",
           "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    if file_bytes is not None:
        env["PYTHONDONTWRITEBYTECODE"] = "1"  # no cache written where the case writes
    env.pop("ETKB_TRACEBACK", None)
    feed = stdin if isinstance(stdin, bytes) else None
    proc = subprocess.Popen([sys.executable, "-m", "etkb", *argv], cwd=cwd, env=env,
                            stdin=subprocess.PIPE if feed is not None else
                            (stdin or subprocess.DEVNULL),
                            stdout=stdout or subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=lambda: _limits(file_bytes), start_new_session=True)
    try:
        out, err = proc.communicate(feed, timeout=seconds)
        status: int | None = proc.returncode
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        status = None
    return Run(status, (out or b"").decode("utf-8", "replace"),
               err.decode("utf-8", "replace"))


def classify(run: Run, says: str = "", check: Callable[[Run], bool] | None = None) -> str:
    """The class of ``run`` (see the module): ``says`` is what a clear refusal's line
    must match, ``check`` what an accepted run must satisfy."""
    text = run.stdout + run.stderr
    if run.status is None:
        return "hang"
    if "MemoryError" in text or "out of memory" in text or run.status == -signal.SIGKILL:
        return "memory"
    if "Traceback" in text or "failed unexpectedly" in text or "Fatal Python" in text:
        return "traceback"
    if SECRET in text:
        return "leak"
    if run.status != 0:
        lines = [line for line in run.stderr.splitlines() if line.strip()]
        if run.status == 2 and lines[:1] and lines[0].startswith("Usage: "):
            lines = lines[2:]  # click's usage error: its usage and hint, then the one line
        return "clear" if len(lines) == 1 and re.search(says, lines[0]) else "wrong"
    return "accepted" if check is None or check(run) else "wrong"

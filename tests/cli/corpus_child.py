"""Runs hostile-corpus cases through ``etkb.cli.main`` in one child process.

Started by tests/test_hostile_corpus.py with its memory capped (``RLIMIT_AS``) and
its CPU time capped (``RLIMIT_CPU``); each case also gets a wall-clock alarm, so
a case that hangs is reported as a hang and the next one runs. Reads the cases
as JSON on standard input; writes one JSON result per case on standard output.
"""

import contextlib
import hashlib
import io
import json
import os
import signal
import sys
from pathlib import Path


class Hang(BaseException):
    """The alarm of a case that ran too long (not an Exception: etkb must not catch it)."""


def _alarm(signum, frame):
    raise Hang()


def snapshot(paths):
    """sha256 of every file under ``paths`` (files, or folders walked), by path."""
    found = {}
    for p in map(Path, paths):
        files = [p] if not p.is_dir() else sorted(q for q in p.rglob("*"))
        for f in files:
            if f.is_file() and not f.is_symlink():
                found[str(f)] = hashlib.sha256(f.read_bytes()).hexdigest()
    return found


def run_case(case, seconds):
    before = snapshot(case["protect"])
    out, err = io.StringIO(), io.StringIO()
    status, hung = None, False
    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(seconds)
    sys.argv = ["etkb", *case["argv"]]
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            from etkb.cli import main

            main()
        status = 0
    except SystemExit as exit_:
        code = exit_.code
        status = code if isinstance(code, int) else (0 if code is None else 1)
    except Hang:
        hung = True
    except BaseException as exc:  # noqa: BLE001 - the corpus counts what escaped
        err.write(f"Traceback (most recent call last):\n  escaped: {type(exc).__name__}: {exc}\n")
        status = -1
    finally:
        signal.alarm(0)
    after = snapshot(case["protect"])
    # Files that were there before and are changed or gone; new files beside them are
    # allowed (etkb writes beside files it did not create).
    changed = sorted(k for k in before if before[k] != after.get(k))
    return {"id": case["id"], "status": status, "hung": hung, "changed": changed,
            "stdout": out.getvalue()[-4000:], "stderr": err.getvalue()[-4000:]}


def main():
    request = json.load(sys.stdin)
    os.chdir(request["cwd"])
    for case in request["cases"]:
        result = run_case(case, request["seconds"])
        sys.__stdout__.write(json.dumps(result) + "\n")
        sys.__stdout__.flush()


if __name__ == "__main__":
    main()

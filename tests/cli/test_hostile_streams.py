"""The streams: standard input closed, standard output full or closed, for every command
that reads or writes them. Each case runs `etkb` as a real process (the shell's `<&-`
and `> /dev/full` cannot be had in-process) and must end in one line on standard
error, or nothing, and the exit status it says; never a traceback or a hang.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from etkb.lang.paper import paper_rules_path

RULES = str(paper_rules_path())
RULE = b"row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2\xc3\x972=2\n"

# name -> (arguments, stdin: "closed" | bytes | None, stdout: "full" | "closed" | None,
#          the exit status, the one line of standard error, "" for none)
CASES = {
    "lint-stdin-closed": (["lint", "-"], "closed", None, 1, "standard input is closed"),
    "fmt-stdin-closed": (["fmt", "-"], "closed", None, 1, "standard input is closed"),
    "lint-stdin-closed-json": (["lint", "--format", "json", "-"], "closed", None, 1,
                               "standard input is closed"),
    "lint-fix-stdin-closed": (["lint", "--fix", "-"], "closed", None, 1,
                              "standard input is closed"),
    "lint-file-stdin-closed": (["lint", RULES], "closed", None, 0, "1 file: 0 errors"),
    "lint-full": (["lint", RULES], None, "full", 1, "cannot write to standard output"),
    "lint-json-full": (["lint", "--format", "json", RULES], None, "full", 1,
                       "cannot write to standard output"),
    "lint-sarif-full": (["lint", "--format", "sarif", RULES], None, "full", 1,
                        "cannot write to standard output"),
    "lint-stdin-full": (["lint", "-"], RULE, "full", 1, "cannot write to standard output"),
    "lint-fix-stdin-full": (["lint", "--fix", "-"], RULE, "full", 1,
                            "cannot write to standard output"),
    "fmt-stdin-full": (["fmt", "-"], RULE, "full", 1, "cannot write to standard output"),
    "fmt-diff-full": (["fmt", "--diff", "-"], b"row 3:  robot 1 ball 12 -> 6-2-5\n", "full", 1,
                      "cannot write to standard output"),
    "show-full": (["show", RULES], None, "full", 1, "cannot write to standard output"),
    "show-json-full": (["show", "--json", RULES], None, "full", 1,
                       "cannot write to standard output"),
    "mirror-full": (["mirror", RULES], None, "full", 1, "cannot write to standard output"),
    "symmetry-full": (["symmetry", RULES], None, "full", 1, "cannot write to standard output"),
    "version-full": (["--version"], None, "full", 1, "cannot write to standard output"),
    "help-full": (["--help"], None, "full", 1, "cannot write to standard output"),
    "lint-help-full": (["lint", "--help"], None, "full", 1, "cannot write to standard output"),
    "lint-stdout-closed": (["lint", RULES], None, "closed", 0, "1 file: 0 errors"),
    "show-stdout-closed": (["show", RULES], None, "closed", 0, ""),
    "version-stdout-closed": (["--version"], None, "closed", 0, ""),
    "fmt-stdin-closed-stdout-full": (["fmt", "-"], "closed", "full", 1,
                                     "standard input is closed"),
}


def _run(args, stdin, stdout):
    """Run etkb with its streams as the case says (closed: the descriptor not open)."""
    close = []
    if stdin == "closed":
        close.append(0)
    if stdout == "closed":
        close.append(1)
    out = open(os.devnull if stdout != "full" else "/dev/full", "wb")  # noqa: SIM115

    def shut():
        for fd in close:
            os.close(fd)
    try:
        return subprocess.run([sys.executable, "-m", "etkb", *args],
                              input=stdin if isinstance(stdin, bytes) else None,
                              stdin=None if isinstance(stdin, bytes) else subprocess.DEVNULL,
                              stdout=out, stderr=subprocess.PIPE, preexec_fn=shut,
                              timeout=120)
    finally:
        out.close()


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize("name", CASES)
def test_a_closed_or_full_stream_ends_in_one_line_and_the_right_status(name):
    args, stdin, stdout, status, line = CASES[name]
    run = _run(args, stdin, stdout)
    err = run.stderr.decode("utf-8", "replace")
    assert run.returncode == status, err
    assert "Traceback" not in err and "unexpectedly" not in err and "Exception" not in err
    assert err.count("\n") == (1 if line else 0), err
    assert line in err

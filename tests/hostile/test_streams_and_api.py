"""The streams and the Python API, round 3.

Streams: every command that prints, with its standard output full (``/dev/full``), its
standard error full, or its standard input not text, ends with one line (or, with no
room for it, silently) and a non-zero exit, as tests/cli/test_hostile_streams.py asks of
lint and fmt. API: the parsers and the linter take a ``str`` and say so, naming the
argument, for anything else (a ``TypeError``, never an ``AttributeError`` from inside).
"""

from __future__ import annotations

from pathlib import Path

import pytest

import etkb
from tests.hostile.runner import Run, classify
from tests.hostile.runner import etkb as run_etkb

FULL = r"^Error: cannot write to standard output: No space left on device$"
PRINTING = {
    "decide": ["decide", "--robot", "1", "--ball", "12", "--occupied", "2"],
    "decide-json": ["decide", "--robot", "1", "--ball", "12", "--json"],
    "explain": ["explain", "--robot", "1", "--ball", "12"],
    "learn-solve": ["learn", "solve", "--robot", "1", "--ball", "12"],
    "learn-solve-json": ["learn", "solve", "--robot", "1", "--ball", "12", "--json"],
    "learn-policy-value": ["learn", "policy-value", "--field", "3x3"],
    "rcss-doctor": ["rcss", "doctor"],
    "kb-help": ["kb", "--help"],
}


@pytest.mark.parametrize("name", sorted(PRINTING))
def test_a_full_standard_output_is_said_in_one_line(tmp_path, name):
    with open("/dev/full", "wb") as full:
        run = run_etkb(*PRINTING[name], cwd=tmp_path, stdout=full)
    # Where no etkb.sqlite is, decide says first that the paper's tables answer.
    told = "\n".join(line for line in run.stderr.splitlines() if not line.startswith("note: "))
    assert classify(Run(run.status, run.stdout, told), FULL) == "clear", run


def test_a_full_standard_error_still_exits_non_zero(tmp_path):
    with open("/dev/full", "wb") as full:
        import subprocess
        import sys

        proc = subprocess.run([sys.executable, "-m", "etkb", "lint", "missing.etr"],
                              cwd=tmp_path, stderr=full, capture_output=False,
                              stdout=subprocess.PIPE, timeout=60)
    assert proc.returncode == 1
    assert b"missing.etr:1:1: E002" in proc.stdout


@pytest.mark.parametrize("data, says", [
    (b"\xff\xfe row 1", r"^Error: -: not UTF-8 text \(invalid start byte at byte 0\)$"),
    (b"\x00" * 100, r"^Error: -:1:1: E001 unexpected text; expected 'field', 'row', 'rule'"),
], ids=["not-utf8", "nul-bytes"])
def test_standard_input_that_is_not_text_is_said(tmp_path, data, says):
    run = run_etkb("fmt", "-", cwd=tmp_path, stdin=data)
    first = run.stderr.splitlines()[:1]  # then, for a syntax error, the hint to lint it
    assert classify(Run(run.status, run.stdout, "\n".join(first)), says) == "clear", run
    assert "\x00" not in run.stderr


def test_standard_input_without_end_is_read_only_to_the_cap(tmp_path):
    with open("/dev/zero", "rb") as zero:
        run = run_etkb("lint", "-", cwd=tmp_path, stdin=zero)
    assert classify(run, r"standard input: larger than 8 MB") == "clear", run


API = ["lint_text", "parse_rule_file", "parse_rule", "parse_trace"]
NOT_TEXT = [None, 3, ["row 1: robot 1 ball 2 -> Goal"], b"row 1: robot 1 ball 2 -> Goal\n",
            Path("rules.etr")]


@pytest.mark.parametrize("value", NOT_TEXT, ids=lambda v: type(v).__name__)
@pytest.mark.parametrize("name", API)
def test_the_parsers_and_the_linter_take_a_str_and_say_so(name, value):
    with pytest.raises(TypeError, match=r"^text must be a str, actual value: "):
        getattr(etkb, name)(value)


@pytest.mark.parametrize("name, text", [("lint_text", "row 3: robot 1 ball 12 -> 6\n"),
                                        ("parse_rule_file", "row 3: robot 1 ball 12 -> 6\n"),
                                        ("parse_rule", "rule: robot 1 ball 12 -> 6"),
                                        ("parse_trace", "<u>6-2</u>-5")])
def test_a_str_is_read_as_before(name, text):
    assert getattr(etkb, name)(text) is not None

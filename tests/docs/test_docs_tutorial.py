"""The tutorial, run as written: its shell steps, then its Python block, in one folder."""

from __future__ import annotations

import doctest
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support import ROOT

TUTORIAL = ROOT / "docs" / "tutorial.md"


def console_steps(text: str) -> list[tuple[str, str]]:
    """``(command, expected output)`` for every ``$`` line of every ``console`` block."""
    steps: list[tuple[str, str]] = []
    for block in re.findall(r"```console\n(.*?)```", text, flags=re.S):
        command: list[str] = []
        for line in block.splitlines():
            if line.startswith("$ "):
                command = [line[2:]]
                steps.append(("", ""))
            elif line.startswith("> ") or line == ">":
                command.append(line[2:])
            else:
                steps[-1] = (steps[-1][0], steps[-1][1] + line + "\n")
                continue
            steps[-1] = ("\n".join(command), steps[-1][1])
    return steps


def matches(expected: str, actual: str) -> bool:
    """Line by line, ``...`` standing for any text."""
    exp, act = expected.rstrip("\n").splitlines(), actual.rstrip("\n").splitlines()
    if len(exp) != len(act):
        return False
    return all(re.fullmatch(".*?".join(map(re.escape, e.split("..."))), a.rstrip())
               for e, a in zip(exp, act, strict=True))


def test_tutorial_runs_as_written(tmp_path):
    text = TUTORIAL.read_text(encoding="utf-8")
    steps = console_steps(text)
    assert len(steps) >= 8
    env = dict(os.environ, PYTHONUNBUFFERED="1",
               PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    for command, expected in steps:
        run = subprocess.run(["bash", "-c", "exec 2>&1\n" + command], cwd=tmp_path, env=env,
                             capture_output=True, text=True, timeout=120)
        assert matches(expected, run.stdout), (
            f"$ {command}\n--- expected ---\n{expected}--- got ---\n{run.stdout}")

    # the Python block, in the same folder
    parser = doctest.DocTestParser()
    test = parser.get_doctest(text, {}, "tutorial", str(TUTORIAL), 0)
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
        runner.run(test)
    finally:
        os.chdir(cwd)
    assert test.examples and runner.failures == 0


@pytest.mark.parametrize("expected,actual,ok", [
    ("a ... b", "a xyz b", True), ("a", "b", False), ("x\n", "x\ny\n", False)])
def test_output_matching_treats_dots_as_any_text(expected, actual, ok):
    assert matches(expected, actual) is ok

"""The hooks of .pre-commit-hooks.yaml, run by the pre-commit package on a temporary repository.

Offline: the hooks are run as `repo: local` with `language: system` and the etkb
of this environment, the way docs/editors.md describes for machines without
network access. Their ids, entries and file patterns are the ones the hooks file
publishes.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support import ROOT

yaml = pytest.importorskip("yaml")
pytest.importorskip("pre_commit")

HOOKS = ROOT / ".pre-commit-hooks.yaml"
CANONICAL = "row 1: robot 1 ball 2 -> Goal\n"


def git(repo: Path, *args: str) -> None:
    subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True, timeout=60)


@pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")
def test_pre_commit_runs_the_lint_and_fmt_hooks(tmp_path: Path) -> None:
    hooks = yaml.safe_load(HOOKS.read_text(encoding="utf-8"))
    assert [h["id"] for h in hooks] == ["etkb-lint", "etkb-fmt"]
    local = []
    for hook in hooks:
        assert hook["entry"].startswith("etkb ")
        local.append({**hook, "language": "system",
                      "entry": f"{sys.executable} -m etkb {hook['entry'][len('etkb '):]}"})
    repo = tmp_path / "repo"
    repo.mkdir()
    git(repo, "init", "-q")
    git(repo, "config", "user.email", "t@example.org")
    git(repo, "config", "user.name", "t")
    (repo / ".pre-commit-config.yaml").write_text(
        yaml.safe_dump({"repos": [{"repo": "local", "hooks": local}]}), encoding="utf-8")
    (repo / "good.etr").write_text(CANONICAL, encoding="utf-8")
    (repo / "bad.etr").write_text("row 1: robot 6 ball 6-7 -> 2\n", encoding="utf-8")
    (repo / "ugly.etr").write_text("row 1:  robot 1 ball 2 ->   Goal\n", encoding="utf-8")
    (repo / "notes.txt").write_text("row 1: robot 6 ball 6-7 -> 2\n", encoding="utf-8")
    git(repo, "add", ".")
    env = {**os.environ, "PRE_COMMIT_HOME": str(tmp_path / "cache"), "NO_COLOR": "1"}

    def run() -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "pre_commit", "run", "--all-files",
                               "--color", "never"], cwd=repo, env=env, capture_output=True,
                              text=True, timeout=300)

    first = run()
    assert first.returncode == 1, first.stdout + first.stderr
    assert "bad.etr:1:8: E102 the robot's home 6 is among the ball homes 6-7" in first.stdout
    assert "notes.txt" not in first.stdout  # only *.etr files are passed to the hooks
    assert "reformatted ugly.etr" in first.stdout
    assert (repo / "ugly.etr").read_text(encoding="utf-8") == CANONICAL
    (repo / "bad.etr").write_text(CANONICAL, encoding="utf-8")
    git(repo, "add", ".")
    second = run()
    assert second.returncode == 0, second.stdout + second.stderr
    assert second.stdout.count("Passed") == 2

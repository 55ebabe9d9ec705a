"""Files that are not ours: links out of a folder, secrets behind them, files with other
names (hard links), owners and modes that formatting must keep.

Each case runs `etkb` as the user would (in-process, through ``etkb.cli.main``) and
asserts the exact outcome: what is linted or skipped, that no byte of a secret is
printed (text, JSON, SARIF), and that a file keeps its inode, links, owner, group and
mode, or is refused with a message saying why and left as it was.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

SECRET = "hunter2-etkb-not-for-your-eyes"
RULE = "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n"
UGLY = "row 3:  robot 1 ball 12 -> <u>6-2</u>-5   count 2×1=2\n"


def etkb(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "etkb", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=120)


@pytest.fixture
def tree(tmp_path):
    """A folder of rule files beside a secret, with every kind of link into and out of it."""
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "secret.txt").write_text(f"password = {SECRET}\nkey: {SECRET}\n")
    (outside / "rules.etr").write_text(RULE)
    rules = tmp_path / "rules"
    (rules / "sub").mkdir(parents=True)
    (rules / "a.etr").write_text(RULE)
    (rules / "sub" / "b.etr").write_text(RULE)
    (rules / "secret.etr").symlink_to(outside / "secret.txt")
    (rules / "out.etr").symlink_to(outside / "rules.etr")
    (rules / "in.etr").symlink_to(rules / "a.etr")
    (rules / "outdir").symlink_to(outside)
    (rules / "loop").symlink_to(rules)
    (rules / "dangling.etr").symlink_to(tmp_path / "nowhere.etr")
    (rules / "dev.etr").symlink_to("/dev/zero")
    (rules / ".hidden").mkdir()
    (rules / ".hidden" / "h.etr").write_text("junk\n")
    return tmp_path


@pytest.mark.parametrize("output", ["text", "json", "sarif"])
def test_walking_a_folder_follows_no_link_and_says_which_it_skipped(tree, output):
    run = etkb("lint", "--format", output, "rules", cwd=tree)
    assert run.returncode == 0, run.stderr
    assert SECRET not in run.stdout + run.stderr
    skipped = sorted(line.split()[1].rstrip(":") for line in run.stderr.splitlines()
                     if line.startswith("skipped "))
    assert skipped == sorted(f"rules/{n}" for n in ("dangling.etr", "dev.etr", "in.etr",
                                                    "loop", "out.etr", "outdir",
                                                    "secret.etr"))
    if output == "text":
        assert "2 files: 0 errors, 0 warnings" in run.stderr


@pytest.mark.parametrize("output", ["text", "json", "sarif"])
def test_a_file_that_is_no_rule_file_is_reported_without_quoting_it(tree, output):
    run = etkb("lint", "--format", output, "rules/secret.etr", cwd=tree)  # named: read
    assert run.returncode == 1
    assert SECRET not in run.stdout + run.stderr and "password" not in run.stdout
    assert "E001" in run.stdout + run.stderr


def test_a_rule_file_with_a_bad_line_still_shows_the_line(tmp_path):
    (tmp_path / "r.etr").write_text(RULE + "row 4: robot 1 ball -> 2\n")
    run = etkb("lint", "r.etr", cwd=tmp_path)
    assert "row 4: robot 1 ball -> 2" in run.stdout


def test_fmt_through_folders_skips_links_and_changes_nothing_outside(tree):
    for name in ("rules/a.etr", "outside/rules.etr"):
        (tree / name).write_text(UGLY)
    run = etkb("fmt", "rules", cwd=tree)
    assert run.returncode == 0, run.stderr
    assert (tree / "rules/a.etr").read_text() == RULE
    assert (tree / "outside/rules.etr").read_text() == UGLY
    assert (tree / "rules/in.etr").is_symlink() and (tree / "rules/out.etr").is_symlink()


def test_fmt_refuses_a_hard_linked_file_and_keeps_both_names(tmp_path):
    (tmp_path / "a.etr").write_text(UGLY)
    os.link(tmp_path / "a.etr", tmp_path / "b.etr")
    run = etkb("fmt", "a.etr", cwd=tmp_path)
    assert run.returncode == 1
    assert "hard links" in run.stderr and run.stderr.count("\n") == 1
    assert (tmp_path / "a.etr").read_text() == (tmp_path / "b.etr").read_text() == UGLY
    assert os.stat(tmp_path / "a.etr").st_ino == os.stat(tmp_path / "b.etr").st_ino
    fixable = "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=3\n"  # E301, fixable
    (tmp_path / "c.etr").write_text(fixable)
    os.link(tmp_path / "c.etr", tmp_path / "d.etr")
    fix = etkb("lint", "--fix", "c.etr", cwd=tmp_path)
    assert fix.returncode == 1 and "hard links" in fix.stderr
    assert (tmp_path / "d.etr").read_text() == fixable


def test_fmt_of_a_named_link_formats_its_target_and_keeps_the_link(tmp_path):
    (tmp_path / "target.etr").write_text(UGLY)
    (tmp_path / "link.etr").symlink_to(tmp_path / "target.etr")
    run = etkb("fmt", "link.etr", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "link.etr").is_symlink()
    assert (tmp_path / "target.etr").read_text() == RULE


@pytest.mark.parametrize("mode", [0o600, 0o640, 0o664, 0o2755])
def test_fmt_keeps_the_files_mode(tmp_path, mode):
    path = tmp_path / "a.etr"
    path.write_text(UGLY)
    path.chmod(mode)
    assert etkb("fmt", "a.etr", cwd=tmp_path).returncode == 0
    assert path.read_text() == RULE and (path.stat().st_mode & 0o7777) == mode


@pytest.mark.skipif(os.geteuid() != 0, reason="giving a file to another user needs root")
def test_fmt_run_as_root_keeps_another_users_file_theirs(tmp_path):
    path = tmp_path / "a.etr"
    path.write_text(UGLY)
    os.chown(path, 65534, 65534)
    assert etkb("fmt", "a.etr", cwd=tmp_path).returncode == 0
    info = path.stat()
    assert path.read_text() == RULE and (info.st_uid, info.st_gid) == (65534, 65534)


@pytest.mark.skipif(os.geteuid() != 0 or not Path("/usr/bin/setpriv").exists(),
                    reason="needs root to make the file another user's, and setpriv")
def test_fmt_refuses_a_file_it_could_only_replace_by_one_of_its_own():
    # The file is root's but writable by everyone: a new file would be the unprivileged
    # user's, so formatting refuses and leaves it as it was. (pytest's own temporary
    # folders are private to root; the user needs to reach this one.)
    tmp_path = Path(tempfile.mkdtemp(prefix="etkb-owner-"))
    tmp_path.chmod(0o777)
    path = tmp_path / "a.etr"
    path.write_text(UGLY)
    path.chmod(0o666)
    run = subprocess.run(["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups",
                          sys.executable, "-m", "etkb", "fmt", "a.etr"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120,
                         env={**os.environ, "HOME": str(tmp_path)})
    assert run.returncode == 1, run.stderr
    assert "belongs to user 0" in run.stderr and path.read_text() == UGLY
    assert path.stat().st_uid == 0
    shutil.rmtree(tmp_path)

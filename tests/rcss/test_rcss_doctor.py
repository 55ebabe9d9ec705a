"""Finding an installed rcssserver and ``etkb rcss doctor``, with stand-in binaries.

The stand-ins are shell scripts that print what the real server prints first (its
banner, ``rcssserver-19.0.0``, from upstream's ``main.cpp``) and exit; no server runs.
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from etkb.cli import cli
from etkb.rcss.server import ServerNotFound, banner_version, check_server, find_server


def _script(path, text: str):
    path.write_text("#!/bin/sh\n" + text)
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return path


@pytest.fixture
def no_server(monkeypatch, tmp_path):
    monkeypatch.delenv("ETKB_RCSSSERVER", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    return tmp_path


def test_find_server_looks_at_the_variable_then_path(no_server, monkeypatch):
    with pytest.raises(ServerNotFound, match="none is on PATH"):
        find_server()
    bindir = no_server / "bin"
    bindir.mkdir()
    on_path = _script(bindir / "rcssserver", "echo rcssserver-19.0.0\n")
    monkeypatch.setenv("PATH", str(bindir))
    assert find_server() == on_path
    other = _script(no_server / "mine", "echo rcssserver-19.0.0\n")
    monkeypatch.setenv("ETKB_RCSSSERVER", str(other))
    assert find_server() == other


def test_a_named_server_that_is_missing_is_an_error_not_a_fall_through(no_server, monkeypatch):
    bindir = no_server / "bin"
    bindir.mkdir()
    _script(bindir / "rcssserver", "echo rcssserver-19.0.0\n")
    monkeypatch.setenv("PATH", str(bindir))
    monkeypatch.setenv("ETKB_RCSSSERVER", str(no_server / "nothing"))
    with pytest.raises(ServerNotFound, match="from ETKB_RCSSSERVER"):
        find_server()
    with pytest.raises(ServerNotFound, match="from --server"):
        find_server(no_server / "nothing")


def test_no_build_cache_is_looked_at(no_server, monkeypatch):
    # binaries where the old build recipe put them (a checkout's .cache/rcssserver/build,
    # the user's cache, etkb/rcssserver-19.0.0/build) are not found: only the variable
    # and PATH
    for base in (no_server / ".cache" / "rcssserver",
                 no_server / "xdg" / "etkb" / "rcssserver-19.0.0",
                 no_server / "home" / ".cache" / "etkb" / "rcssserver-19.0.0"):
        (base / "build").mkdir(parents=True)
        _script(base / "build" / "rcssserver", "echo rcssserver-19.0.0\n")
    monkeypatch.setenv("XDG_CACHE_HOME", str(no_server / "xdg"))
    monkeypatch.setenv("HOME", str(no_server / "home"))
    monkeypatch.chdir(no_server)
    with pytest.raises(ServerNotFound, match="none is on PATH"):
        find_server()
    monkeypatch.delenv("XDG_CACHE_HOME")
    with pytest.raises(ServerNotFound, match="none is on PATH"):
        find_server()


@pytest.mark.parametrize(("console", "version"), [
    ("rcssserver-19.0.0\n\nCopyright (C) 1995, 1996, 1997, 1998, 1999 ...\n", "19.0.0"),
    ("rcssserver-18.1.3\n", "18.1.3"),
    ("usage: something else\n", None),
    ("", None),
])
def test_banner_version(console, version):
    assert banner_version(console) == version


def test_doctor_reports_the_server_and_its_version(no_server):
    binary = _script(no_server / "rcssserver",
                     "echo rcssserver-19.0.0; echo; echo Copyright; exit 1\n")
    report = check_server(binary)
    assert report["ok"] and report["server"] == str(binary) and report["version"] == "19.0.0"
    result = CliRunner().invoke(cli, ["rcss", "doctor", "--server", str(binary), "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.output)["version"] == "19.0.0"


def test_doctor_without_a_server_says_what_to_do_and_fails(no_server):
    result = CliRunner().invoke(cli, ["rcss", "doctor"])
    assert result.exit_code == 1
    assert "server:  not found" in result.output
    assert "https://github.com/rcsoccersim/rcssserver" in result.output
    assert "Traceback" not in result.output


def test_doctor_refuses_a_binary_that_is_not_rcssserver(no_server):
    binary = _script(no_server / "fake", "echo hello\n")
    result = CliRunner().invoke(cli, ["rcss", "doctor", "--server", str(binary)])
    assert result.exit_code == 1 and "no rcssserver banner" in result.output


@pytest.mark.parametrize("argv", [
    ["rcss", "server", "--seconds", "0.1"],
    ["rcss", "play", "--start-server", "--episodes", "1", "--no-replay"],
])
def test_commands_that_need_a_server_say_so_in_one_line(no_server, argv):
    result = CliRunner().invoke(cli, [*argv] + (["--out", str(no_server / "out")]
                                                if "play" in argv else []))
    assert result.exit_code != 0
    lines = [ln for ln in result.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "no rcssserver found" in lines[0], result.output
    assert isinstance(result.exception, SystemExit)  # refused, not crashed
    assert not os.path.exists(no_server / "out")  # nothing made before the server is found


MISSING = {"empty PATH": {"PATH": "/nonexistent"},
           "bogus ETKB_RCSSSERVER": {"PATH": "/usr/bin:/bin",
                                     "ETKB_RCSSSERVER": "/nowhere/rcssserver"}}


@pytest.mark.parametrize("missing", list(MISSING))
@pytest.mark.parametrize("argv", [
    ["rcss", "server", "--seconds", "0.1"],
    ["rcss", "play", "--start-server", "--episodes", "1", "--decider", "straight"],
])
def test_a_real_process_without_a_server_says_so_in_one_line_and_fails(tmp_path, missing, argv):
    env = {k: v for k, v in os.environ.items() if k != "ETKB_RCSSSERVER"}
    env.update(MISSING[missing], PYTHONPATH=os.pathsep.join(sys.path))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "etkb", *argv, *(
        ["--out", str(out)] if "play" in argv else [])], env=env, cwd=tmp_path,
        capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and proc.stdout == "", (proc.stdout, proc.stderr)
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: no "), proc.stderr
    assert "rcssserver" in lines[0] and "docs/rcss.md" in lines[0]
    assert "Traceback" not in proc.stderr and not out.exists()


@pytest.mark.parametrize(("missing", "advice"), [
    ("empty PATH", "install one from https://github.com/rcsoccersim/rcssserver"),
    ("bogus ETKB_RCSSSERVER", "point it at an installed rcssserver, or unset it"),
])
def test_doctor_in_a_real_process_says_what_to_do(tmp_path, missing, advice):
    env = {k: v for k, v in os.environ.items() if k != "ETKB_RCSSSERVER"}
    env.update(MISSING[missing], PYTHONPATH=os.pathsep.join(sys.path))
    proc = subprocess.run([sys.executable, "-m", "etkb", "rcss", "doctor"], env=env,
                          cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    said = dict(line.split(":", 1) for line in proc.stdout.splitlines()[:3])
    assert said["server"].strip() == "not found" and said["unshare"].strip()
    assert any(advice in line for line in proc.stdout.splitlines()
               if line.startswith("to do:")), proc.stdout


def test_live_tests_fail_instead_of_skipping_where_they_are_required(tmp_path):
    # No server (an empty PATH, no ETKB_RCSSSERVER): each live test says why, and fails.
    env = {k: v for k, v in os.environ.items() if k != "ETKB_RCSSSERVER"}
    env.update(PATH="/nonexistent", ETKB_LIVE_REQUIRED="1",
               PYTHONPATH=os.pathsep.join(sys.path))
    live = Path(__file__).with_name("test_rcss_live.py")
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "-o", "addopts=", str(live)], env=env, cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stdout[-2000:]
    assert "the live tests must run here (ETKB_LIVE_REQUIRED=1), but no rcssserver found" \
        in proc.stdout
    assert " passed" not in proc.stdout and " skipped" not in proc.stdout

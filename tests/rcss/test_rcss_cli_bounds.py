"""``etkb rcss play``'s options that need no server: bounds, server parameters, places,
and a failed run's exit."""

from __future__ import annotations

import json
import stat

import pytest
from click.testing import CliRunner

from etkb.cli import cli
from etkb.rcss import runner as R
from etkb.rcss import session
from etkb.rcss.formation import read_places
from etkb.rcss.server import LocalServer, user_options


@pytest.mark.parametrize(("args", "says"), [
    (["--episodes", "10001"], "--episodes"), (["--episodes", "99999999999999999999"],
                                               "--episodes"),
    (["--cycles", "6001"], "--cycles"), (["--episode-seconds", "1e9"], "--episode-seconds"),
])
def test_counts_without_end_are_refused_at_once(tmp_path, args, says):
    out = CliRunner().invoke(cli, ["rcss", "play", "--out", str(tmp_path / "o"), *args])
    assert out.exit_code == 2 and says in out.output and "Traceback" not in out.output
    assert not (tmp_path / "o").exists()


def test_the_scenario_bounds_are_value_errors_naming_the_argument():
    with pytest.raises(ValueError, match="episodes"):
        R.Scenario(episodes=R.MAX_EPISODES + 1)
    with pytest.raises(ValueError, match="cycles"):
        R.Scenario(cycles=R.MAX_CYCLES + 1)
    with pytest.raises(ValueError, match="episode_seconds"):
        R.Scenario(episode_seconds=float("inf"))
    assert R.Scenario(episodes=R.MAX_EPISODES).episodes == R.MAX_EPISODES


def test_server_parameters_of_the_user_reach_the_servers_command_line(tmp_path):
    binary = tmp_path / "rcssserver"
    binary.write_text("#!/bin/sh\n")
    binary.chmod(binary.stat().st_mode | stat.S_IXUSR)
    extra = user_options(["use_offside=true", "half_time=300", "server::player_rand=0.05"])
    server = LocalServer(binary, extra=extra)
    assert {"server::use_offside=true", "server::half_time=300",
            "server::player_rand=0.05"} <= set(server.options)
    assert "server::use_offside=false" not in server.options  # the user's wins


@pytest.mark.parametrize("bad", ["synch_mode=false", "port=7000", "coach=false",
                                 "use offside=true", "x=(a)", "=1", "half_time"])
def test_server_parameters_etkb_needs_or_that_are_not_pairs_are_refused(tmp_path, bad):
    with pytest.raises(ValueError, match="server parameter"):
        user_options([bad])
    out = CliRunner().invoke(cli, ["rcss", "play", "--start-server", "--server-param", bad,
                                   "--out", str(tmp_path / "o")])
    assert out.exit_code == 1 and "server parameter" in out.output
    assert "Traceback" not in out.output and not (tmp_path / "o").exists()


def test_rival_places_files_are_read_in_the_teams_own_frame_and_checked(tmp_path):
    f = tmp_path / "places.txt"
    f.write_text("# HELIOS-like back line\n1 -51 0\n2 -42 -14  # left back\n")
    assert read_places(f) == ((1, 51.0, 0.0), (2, 42.0, 14.0))
    for text, where in (("1 -51\n", ":1:1:"), ("1 -51 0\n1 -40 0\n", ":2:1:"),
                        ("12 0 0\n", ":1:1:"), ("  3 60 0\n", ":1:3:"), ("1 a b\n", ":1:1:")):
        f.write_text(text)
        with pytest.raises(ValueError, match=where):
            read_places(f)
    out = CliRunner().invoke(cli, ["rcss", "play", "--rivals", "external", "--rival-places",
                                   str(f), "--out", str(tmp_path / "o")])
    assert out.exit_code == 1 and ":1:1:" in out.output and "Traceback" not in out.output
    out = CliRunner().invoke(cli, ["rcss", "play", "--rival-places", "leave",
                                   "--out", str(tmp_path / "o")])
    assert out.exit_code == 1 and "--rivals external" in out.output


def test_a_run_that_failed_exits_non_zero_with_its_reason(tmp_path, monkeypatch):
    def failed(scenario, **kw):
        run = R.RunResult(scenario)
        run.failure = "episode 1 stalled: no new world for 20 steps (9 of the trainer's " \
                      "datagrams dropped)"
        return run

    monkeypatch.setattr(session, "play_episodes", failed)
    out = CliRunner().invoke(cli, ["rcss", "play", "--episodes", "3", "--decider", "straight",
                                   "--json", "--out", str(tmp_path / "o")])
    assert out.exit_code == 1
    assert "the run failed after 0 of 3 episode(s): episode 1 stalled" in out.output
    summary = json.loads((tmp_path / "o" / "results.json").read_text())
    assert summary["failure"].startswith("episode 1 stalled")  # the results are kept


def test_the_users_server_parameters_reach_the_server_etkb_starts(tmp_path):
    # A stand-in that writes down its command line and exits, as a server refusing
    # an option would: the command says so in one line, and the options were passed.
    args = tmp_path / "args"
    binary = tmp_path / "rcssserver"
    binary.write_text(f'#!/bin/sh\nfor a in "$@"; do echo "$a"; done > {args}\n'
                      'echo rcssserver-19.0.0; echo; echo "Unknown option: x"; exit 3\n')
    binary.chmod(binary.stat().st_mode | stat.S_IXUSR)
    out = CliRunner().invoke(cli, ["rcss", "server", "--server", str(binary), "--seconds",
                                   "1", "--server-param", "half_time=-1", "--server-param",
                                   "use_offside=true", "--server-param",
                                   "server::player_rand=0.05"])
    assert out.exit_code == 1 and isinstance(out.exception, SystemExit), out.output
    assert out.output.strip().splitlines() == [
        "Error: rcssserver exited with status 3 at start; its last words: Unknown option: x"]
    passed = args.read_text().split()
    assert {"server::half_time=-1", "server::use_offside=true",
            "server::player_rand=0.05", "server::synch_mode=true"} <= set(passed)
    assert "server::use_offside=false" not in passed and "server::half_time=300" not in passed

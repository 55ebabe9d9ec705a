"""Live tests: the kb player against an installed rcssserver, in a private network.

Each test runs ``etkb rcss play --start-server`` inside ``unshare -n`` (loopback
only, brought up first): the server, the trainer, the player and the rival
processes all talk over that namespace's loopback, noise off, synch mode, every
episode bounded by cycles and by a wall-clock limit, the whole run by a timeout.

The server is the user's to install (``ETKB_RCSSSERVER`` or ``PATH``, docs/rcss.md);
the project builds none. The tests skip with a one-line reason where no server or no
``unshare`` is there, and fail instead where ``ETKB_LIVE_REQUIRED=1`` says they must run.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest
from transcripts import ROOT

from etkb.rcss.server import ServerNotFound, find_server, private_network

REQUIRED = os.environ.get("ETKB_LIVE_REQUIRED") == "1"


def _server_or_reason() -> tuple[object, str | None]:
    try:
        binary = find_server()
    except ServerNotFound as e:
        return None, str(e).split(";")[0]
    for tool in ("unshare", "ip"):
        if shutil.which(tool) is None:
            return None, f"{tool} is not installed"
    return binary, None


@pytest.fixture(scope="module")
def server_binary():
    binary, why = _server_or_reason()
    if why is not None:
        if REQUIRED:
            pytest.fail(f"the live tests must run here (ETKB_LIVE_REQUIRED=1), but {why}")
        pytest.skip(why)
    return binary


def _play(tmp_path, binary, *args: str, timeout: float = 600) -> dict:
    tmp_path.mkdir(parents=True, exist_ok=True)
    out = tmp_path / "out"
    argv = [sys.executable, "-m", "etkb", "rcss", "play", "--start-server", "--server",
            str(binary), "--json", "--quiet", "--out", str(out), "--no-replay",
            "--episode-seconds", "30", *args]
    proc = subprocess.run(private_network(argv), capture_output=True, text=True,
                          stdin=subprocess.DEVNULL, timeout=timeout, cwd=tmp_path, env=_env())
    assert proc.returncode == 0, proc.stderr[-2000:] + proc.stdout[-2000:]
    summary = json.loads(proc.stdout)
    assert json.loads((out / "results.json").read_text()) == summary
    return summary


def _env() -> dict[str, str]:
    # The checkout under test, not whichever etkb the interpreter would find from the
    # temporary folder (the player and the rival processes inherit it).
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    return env


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def _all_ended(summary: dict) -> None:
    procs = summary["processes"]
    assert procs["server"]["ended"] and procs["server"]["exit"] is not None
    assert procs["rivals_ended"]
    for pid in [procs["server"]["pid"], *(r["pid"] for r in procs["rivals"])]:
        assert _gone(pid), f"process {pid} is still running"


def test_the_kb_player_scores_in_at_least_28_of_30_episodes(tmp_path, server_binary):
    s = _play(tmp_path, server_binary, "--episodes", "30", "--rivals", "none",
              "--decider", "kb", "--seed", "0")
    assert s["episodes"] == 30
    assert s["goals"] >= 28, s["endings"]
    assert s["server_errors"] == 0 and s["errors"] == []
    assert s["malformed_datagrams"] == 0
    assert s["endings"]["stalled"] == 0
    assert s["learned_before_kickoff"] == 10  # the ten conditions the tables lack
    # how fast is bench_rcss.py's to say; a live test on a shared machine only sees that
    # the first decision was timed, since the knowledge base is warm before kick-off
    assert s["first_decision_ms"] >= 0
    _all_ended(s)


def test_rival_processes_play_and_end(tmp_path, server_binary):
    static = _play(tmp_path / "static", server_binary, "--episodes", "4", "--rivals",
                   "static", "--decider", "engine", "--seed", "1")
    assert len(static["processes"]["rivals"]) == 3
    assert static["server_errors"] == 0
    _all_ended(static)
    chasers = _play(tmp_path / "chasers", server_binary, "--episodes", "4", "--rivals",
                    "chasers", "--decider", "straight", "--seed", "1")
    assert len(chasers["processes"]["rivals"]) == 2
    assert chasers["server_errors"] == 0
    assert chasers["episodes"] == 4 and chasers["endings"]["stalled"] == 0
    _all_ended(chasers)


def test_the_wall_stands_in_the_straight_lines_way_and_the_kb_goes_round_it(tmp_path,
                                                                            server_binary):
    kw = ("--episodes", "10", "--rivals", "wall", "--seed", "0")
    straight = _play(tmp_path / "straight", server_binary, *kw, "--decider", "straight")
    kb = _play(tmp_path / "kb", server_binary, *kw, "--decider", "kb", "--mode", "navigation")
    for s in (straight, kb):
        assert len(s["processes"]["rivals"]) == 3 and s["server_errors"] == 0
        assert s["episodes"] == 10 and s["endings"]["stalled"] == 0
        _all_ended(s)
    starts = [e["start"] for e in straight["episodes_detail"]]
    assert starts == [e["start"] for e in kb["episodes_detail"]]  # the same seeded walls
    assert all(len(st["rivals"]) == 3 for st in starts)
    # the straight line dribbles into the wall; the knowledge base goes round it
    assert straight["endings"]["tackle"] >= 5, straight["endings"]
    assert kb["goals"] >= straight["goals"] + 3, (kb["endings"], straight["endings"])
    # ... and, with the guard on its commands, enters no home a standing rival holds
    assert kb["collisions"] == 0, [e["collisions"] for e in kb["episodes_detail"]]
    assert straight["collisions"] > 0


def test_the_kb_player_plays_on_the_8x6_homes_of_its_rules(tmp_path, server_binary):
    rules = ROOT / "rules" / "learned" / "8x6.etr"
    s = _play(tmp_path, server_binary, "--episodes", "5", "--rivals", "wall", "--decider", "kb",
              "--mode", "navigation", "--seed", "0", "--rules", str(rules))
    assert (s["field"], s["goal_homes"], s["rules"]) == ("8x6", [4, 5], [str(rules)])
    assert s["learned_before_kickoff"] == 0  # the learned rules cover every condition
    assert s["server_errors"] == 0 and s["endings"]["stalled"] == 0
    assert s["goals"] >= 3 and s["collisions"] <= 2, (s["endings"], s["collisions"])
    _all_ended(s)
    homes = set()
    for line in (tmp_path / "out" / "episodes" / "episode-0001.jsonl").read_text().splitlines():
        rec = json.loads(line)
        homes |= {rec["homes"]["robot"], rec["homes"]["ball"], *rec["homes"]["rivals"]}
        assert rec["choice"]["rule"] is None or not rec["choice"]["kb"] == "hit" \
            or rec["choice"]["rule"].startswith("8x6.etr:")
    assert max(homes) > 16 and homes <= set(range(1, 49))  # 8 x 6 homes, not 4 x 4


def test_no_server_is_a_clear_error_not_a_traceback(tmp_path, server_binary):
    argv = [sys.executable, "-m", "etkb", "rcss", "play", "--episodes", "1", "--decider",
            "straight", "--out", str(tmp_path / "out")]
    proc = subprocess.run(private_network(argv), capture_output=True, text=True,
                          stdin=subprocess.DEVNULL, timeout=120, cwd=tmp_path)
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr
    assert "Error:" in proc.stderr and "rcss server" in proc.stderr


def test_protocol_19_and_a_clustering_mapper_play_too(tmp_path, server_binary):
    s = _play(tmp_path, server_binary, "--episodes", "3", "--protocol", "19", "--mapper",
              "kmeans", "--decider", "kb", "--seed", "2")
    assert (s["protocol"], s["mapper"], s["episodes"]) == (19, "kmeans", 3)
    assert s["server_errors"] == 0 and s["endings"]["stalled"] == 0
    _all_ended(s)


def test_the_server_command_starts_and_stops_a_server(tmp_path, server_binary):
    argv = [sys.executable, "-m", "etkb", "rcss", "server", "--server", str(server_binary),
            "--seconds", "1", "--json"]
    proc = subprocess.run(private_network(argv), capture_output=True, text=True,
                          stdin=subprocess.DEVNULL, timeout=60, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    info = json.loads(proc.stdout)
    assert info["trainer_port"] == 6001 and "server::synch_mode=true" in info["options"]
    assert _gone(info["pid"])
    assert not (tmp_path / "~").exists()  # its configuration went to a temporary folder

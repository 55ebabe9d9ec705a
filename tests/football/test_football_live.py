"""Live tests: the real game (Google Research Football), seeded episodes of two academy
scenarios.

They skip only where the football extra is not installed, and fail instead where CI
says they must run (``ETKB_FOOTBALL_REQUIRED=1``, set by ``.ci/run``, which installs
it). The game steps about 300 times a second here, so the whole module plays a few
thousand steps: well under a minute on two cores.
"""

from __future__ import annotations

import os
import tempfile

import pytest

from etkb.football.game import FootballMissing, load

REQUIRED = os.environ.get("ETKB_FOOTBALL_REQUIRED") == "1"

try:
    load()
except FootballMissing as missing:
    if REQUIRED:
        raise RuntimeError(f"the football live tests must run here "
                           f"(ETKB_FOOTBALL_REQUIRED=1), but {missing}") from None
    pytest.skip(str(missing), allow_module_level=True)

from etkb.football.endings import ENDINGS  # noqa: E402
from etkb.football.game import Game, episode_seed  # noqa: E402
from etkb.football.observation import read_frame  # noqa: E402
from etkb.football.play import MAX_STEPS, Run, play  # noqa: E402

EMPTY = "academy_empty_goal_close"
KEEPER = "academy_run_to_score_with_keeper"


def _children() -> set[int]:
    import psutil

    return {p.pid for p in psutil.Process().children(recursive=True)}




def test_the_adapter_reads_every_observation_of_two_scenarios():
    from etkb.football.adapter import Adapter

    for scenario in (EMPTY, KEEPER):
        adapter = Adapter()
        with Game(scenario) as game:
            obs = game.reset(episode_seed(3, 0))
            done = False
            n = 0
            while not done:
                frame = read_frame(obs)
                s = adapter.read(frame, game.steps)
                assert 1 <= s.view.robot <= 16 and 1 <= s.view.ball <= 16
                assert s.view.robot != s.view.ball
                assert s.view.robot not in s.view.occupied
                n += 1
                obs, _, done = game.step(19)  # the game's own AI plays
            read_frame(obs)  # the last one too
            assert n == game.steps and n > 5


def test_builtin_and_kb_score_on_the_empty_goal(tmp_path, monkeypatch):
    # A temporary folder of this test's own: whatever the game or etkb leave in it stays.
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    before = _children()
    results = {}
    for decider in ("builtin", "kb"):
        run = Run(scenario=EMPTY, episodes=3, decider=decider, seed=11)
        results[decider] = play(run, kb_path=tmp_path / "kb.sqlite")
    for decider, r in results.items():
        s = r.summary()
        assert s["episodes"] == 3
        assert s["goals"] >= 2, (decider, s)
        for e in r.episodes:
            assert e.ending in ENDINGS and e.steps < MAX_STEPS  # each ended by itself
    kb = results["kb"].summary()
    assert kb["decisions"] > 0 and kb["hits"] + kb["misses"] > 0
    assert _children() <= before  # no process left behind
    assert list(tmp.iterdir()) == []  # the game's temporary folders are gone


def test_the_kb_plays_whole_seeded_episodes_with_a_keeper(tmp_path):
    run = Run(scenario=KEEPER, episodes=3, decider="kb", seed=5, mode="navigation")
    records: list[list[dict]] = []
    r = play(run, kb_path=tmp_path / "kb.sqlite", record=lambda i: True,
             on_episode=lambda ep, rec: records.append(rec or []))
    assert len(r.episodes) == 3
    for e, rec in zip(r.episodes, records, strict=True):
        assert e.ending in ENDINGS and 0 < e.steps < MAX_STEPS
        assert len(rec) == e.steps  # one record, one decision or kept plan, per step
        assert all("choice" in step for step in rec)
    s = r.summary()
    assert s["decisions"] >= 3 and s["etkb_us_per_step"] is not None
    again = play(run, kb_path=tmp_path / "kb2.sqlite")
    # the same seeds, the same episodes
    assert [e.seed for e in again.episodes] == [e.seed for e in r.episodes]


def test_the_gymnasium_environment_passes_check_env():
    from gymnasium.utils.env_checker import check_env

    from etkb.football.gym_env import FootballGym

    env = FootballGym(EMPTY)
    try:
        check_env(env, skip_render_check=True)
        obs, _ = env.reset(seed=4)
        total, done, n = 0.0, False, 0
        while not done and n < 500:
            obs, reward, terminated, truncated, info = env.step(12 if n % 2 else 5)
            total += reward
            done = terminated or truncated
            n += 1
        assert done and info["ending"] in ENDINGS
    finally:
        env.close()


def test_the_cli_plays_and_writes_a_replay(tmp_path):
    import json

    from click.testing import CliRunner

    from etkb.cli import cli

    out = tmp_path / "out"
    result = CliRunner().invoke(cli, ["football", "compare", "--scenario", EMPTY, "--episodes",
                                      "2", "--decider", "scripted", "--decider", "random",
                                      "--replays", "1", "--dump", "1", "--out", str(out),
                                      "--json", "-q"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.output)
    assert [r["decider"] for r in doc["runs"]] == ["scripted", "random"]
    assert (out / "replays" / "scripted-0001.html").read_text().count("match-log") >= 1
    assert json.loads((out / "results.json").read_text())["runs"][0]["episodes"] == 2
    # the game's own dump, only of the episodes asked for
    import pickle

    dumps = sorted(p.name for p in (out / "dumps").iterdir())
    assert dumps == ["random-0001.dump", "scripted-0001.dump"]
    with open(out / "dumps" / "scripted-0001.dump", "rb") as f:
        first = pickle.load(f)  # the game's trace: one pickled step after another
    assert "observation" in first and "debug" in first

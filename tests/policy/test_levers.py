"""A lever of one's own, added in one module: every world plays it, every CLI offers it."""

from __future__ import annotations

from dataclasses import replace

import pytest
from click.testing import CliRunner

from etkb.cli import cli
from etkb.mapping.geometry import RCSS
from etkb.match.navigation import navigation_mode
from etkb.match.play import SCENARIOS, play_match
from etkb.match.sim import MatchConfig
from etkb.policy import Choice, View
from etkb.policy.levers import LEVERS, MODES, Lever, levers_for, register, unregister
from etkb.rcss import protocol as P
from etkb.rcss.adapter import Adapter
from etkb.rcss.navigation import navigate, read
from etkb.rcss.runner import Scenario


@pytest.fixture
def slow_carry():
    """The dummy lever: every dribble is carried at the goal centre, and each call counted."""
    calls: list[str] = []

    def carry(view: View, choice: Choice) -> Choice:
        calls.append(choice.kind)
        if choice.kind != "dribble":
            return choice
        return replace(choice, point=(RCSS.length, 0.0), note="the dummy lever's carry")

    register(Lever("dummy", "carry", "carries every dribble at the goal centre", carry=carry))
    yield calls
    unregister("dummy")
    assert "dummy" not in LEVERS


@pytest.fixture
def wary_read():
    """A dummy read lever: every view is read as contested, and each call counted."""
    calls: list[int] = []

    def wary(view: View) -> View:
        calls.append(view.robot)
        return replace(view, contested=True)

    register(Lever("dummy-read", "read", "reads every view as contested", read=wary))
    yield calls
    unregister("dummy-read")


def test_a_read_lever_of_ones_own_changes_the_view_in_both_worlds(wary_read):
    run = play_match(3, decider="kb", config=MatchConfig(
        ticks=60, rivals=SCENARIOS["zones"], navigation=navigation_mode("paper",
                                                                        ["dummy-read"])))
    assert run.log["ticks"] and len(wary_read) > 0
    wary_read.clear()
    text = '(see_global 7 ((b) 30.5 0 0 0) ((p "A" 1) 30 0 0 0 0 0))'
    s = Adapter("A", 1).read(P.parse(text.encode() + b"\0"))  # type: ignore[arg-type]
    assert not s.view.contested
    assert read(s, levers_for("rcss")) is s
    got = read(s, levers_for("rcss", levers=["dummy-read"]))
    assert got.view.contested and wary_read == [s.view.robot]


def test_the_own_match_plays_a_lever_of_ones_own(slow_carry):
    config = MatchConfig(ticks=120, rivals=SCENARIOS["zones"],
                         navigation=navigation_mode("paper", ["dummy"]))
    run = play_match(3, decider="kb", config=config)
    assert slow_carry and "dribble" in slow_carry
    # the match carries a dribble with a point of its own around the home's centre
    actions = [d["action"] for t in run.log["ticks"] for d in t["decisions"]]
    assert any(a.endswith(", around a rival") for a in actions)
    plain = play_match(3, decider="kb", config=replace(config, navigation=navigation_mode(
        "paper")))
    assert not any(d["action"].endswith(", around a rival")
                   for t in plain.log["ticks"] for d in t["decisions"])


def test_the_simulator_client_plays_the_same_lever(slow_carry):
    assert Scenario(levers=("dummy",), decider="engine").levers == ("dummy",)
    text = '(see_global 7 ((b) 30.5 0 0 0) ((p "A" 1) 30 0 0 0 0 0))'
    seen = P.parse(text.encode() + b"\0")
    s = Adapter("A", 1).read(seen)  # type: ignore[arg-type]
    assert s.view.has_ball
    out = navigate(Choice("dribble", robot_to=s.view.ball, ball_to=2), s, RCSS,
                   levers_for("rcss", levers=["dummy"]))
    assert out.point == (RCSS.length, 0.0) and slow_carry == ["dribble"]


@pytest.fixture
def stand_on_ball():
    """A dummy decide lever: a carrier stands (the rules decide off the ball), each call
    counted."""
    calls: list[bool] = []

    def stand(view: View) -> Choice | None:
        calls.append(view.has_ball)
        return Choice("hold", note="the dummy lever stands") if view.has_ball else None

    register(Lever("dummy-stand", "decide", "a carrier stands", decide=stand))
    yield calls
    unregister("dummy-stand")


def _football_player(levers: tuple[str, ...]):
    """The heuristic's player of the football world with exactly ``levers`` (no game
    needed), and the recorded observations of an episode with the ball carried."""
    import gzip
    import json

    from etkb.football.deciders import build_player
    from etkb.football.play import Run
    from tests.support import DATA

    with gzip.open(DATA / "football_episodes.json.gz") as f:
        episodes = json.load(f)["episodes"]
    ep = next(e for e in episodes if e["scenario"] == "academy_run_to_score_with_keeper")
    run = Run(scenario=ep["scenario"], decider="heuristic", levers=levers)
    return build_player(run), [s["obs"] for s in ep["steps"]]


def _played(player, observations):
    """Every step's (situation, choice carried out, action) of ``observations``."""
    from etkb.football.observation import read_frame

    player.reset()
    out = []
    for k, obs in enumerate(observations):
        act = player.act(read_frame(obs), k)
        s, choice, _ = player._last
        out.append((s, choice, act))
    return out


def test_the_football_world_plays_levers_of_ones_own(slow_carry, wary_read, stand_on_ball):
    from etkb.football.actions import ACTIONS

    player, observations = _football_player(("race", "dummy"))
    steps = _played(player, observations)
    carried = [c for _, c, _ in steps if c.note == "the dummy lever's carry"]
    assert carried and all(c.point == (RCSS.length, 0.0) for c in carried)
    assert len(slow_carry) == len(steps) and "dribble" in slow_carry
    plain, _ = _football_player(("race",))
    assert not any(c.note == "the dummy lever's carry" for _, c, _ in _played(plain, observations))
    # a read lever changes the view every step, before the decider reads it
    player, _ = _football_player(("dummy-read",))
    steps = _played(player, observations)
    assert len(wary_read) == len(steps) and all(s.view.contested for s, _, _ in steps)
    # a decide lever decides instead of the world's levers: the carrier stands
    player, _ = _football_player(("shoot", "dummy-stand"))
    steps = _played(player, observations)
    on_ball = [(c, a) for s, c, a in steps if s.view.has_ball]
    assert on_ball and len(stand_on_ball) == len(steps)
    assert all(c.kind == "hold" and ACTIONS[a] in ("idle", "release_direction")
               for c, a in on_ball)


def test_every_command_offers_the_lever_and_refuses_an_unknown_one(slow_carry, tmp_path):
    runner = CliRunner()
    for command in (["match"], ["rcss", "play"], ["football", "play"]):
        assert "dummy" in runner.invoke(cli, [*command, "--help"]).output
        bad = runner.invoke(cli, [*command, "--lever", "no-such-lever"])
        assert bad.exit_code == 2 and "no-such-lever" in bad.output
    got = runner.invoke(cli, ["match", "--lever", "dummy", "--decider", "kb", "--ticks",
                              "60", "--out", str(tmp_path / "m"), "--json"])
    assert got.exit_code == 0, got.output
    assert slow_carry


def test_modes_are_defined_once_and_each_world_plays_the_levers_it_has():
    assert levers_for("match", "navigation") == {"reading", "commit", "shoot", "evade",
                                                 "offball", "background", "smooth",
                                                 "unstick", "passed", "metric-rules", "ahead"}
    assert levers_for("rcss", "navigation") == {"reading", "shoot", "evade", "race",
                                                "blocked-shot", "guard"}
    assert levers_for("match", "paper") == levers_for("rcss", "paper") == frozenset()
    assert set(MODES["navigation"]) <= set(LEVERS)
    with pytest.raises(ValueError, match="race"):
        levers_for("match", levers=["race"])
    with pytest.raises(ValueError, match="taken"):
        register(Lever("commit", "decide", "again"))
    with pytest.raises(ValueError, match="carry function only"):
        Lever("x", "carry", "wrong hook", read=lambda v: v)

"""The simulator client on the knowledge base's field: 8 x 6 homes, and fields never mixed."""

from __future__ import annotations

import json

import pytest

from etkb.cli import cli
from etkb.errors import KnowledgeBaseError
from etkb.field import DEFAULT_FIELD, Field
from etkb.kb.store import KnowledgeBase
from etkb.lang.paper import paper_rules_path
from etkb.mapping.geometry import RCSS
from etkb.match.play import match_pitch
from etkb.rcss import protocol as P
from etkb.rcss.adapter import Adapter
from etkb.rcss.deciders import build_decider, play_field
from etkb.rcss.results import episode_replay_log
from etkb.rcss.runner import PLACES, EpisodeResult
from etkb.rules import RULES_DIR

R8x6 = RULES_DIR / "learned" / "8x6.etr"
R4x4 = RULES_DIR / "learned" / "4x4.etr"
F8x6 = Field(8, 6)


def _world(me, ball, rivals=()):
    text = (f'(see_global 7 ((b) {ball[0]} {ball[1]} 0 0) ((p "A" 1) {me[0]} {me[1]} 0 0 0 0)'
            + "".join(f' ((p "R" {i + 1}) {x} {y} 0 0 0 0)' for i, (x, y) in enumerate(rivals))
            + ")")
    m = P.parse(text.encode() + b"\0")
    assert isinstance(m, P.SeeGlobal)
    return m


def test_the_field_is_the_rules_then_the_knowledge_bases_then_the_papers(tmp_path):
    assert play_field() == DEFAULT_FIELD
    assert play_field([paper_rules_path()]) == DEFAULT_FIELD
    assert play_field([R8x6]) == F8x6
    kb = KnowledgeBase(tmp_path / "kb.sqlite", field=F8x6)
    kb.close()
    assert play_field((), tmp_path / "kb.sqlite") == F8x6  # an existing kb records its field
    assert play_field([R8x6], tmp_path / "kb.sqlite") == F8x6
    assert play_field((), tmp_path / "new.sqlite") == DEFAULT_FIELD  # a new one: the default


def test_rules_of_different_fields_never_mix(tmp_path):
    with pytest.raises(ValueError, match="never mix") as err:
        play_field([R4x4, R8x6])
    assert "8x6 goal 4 5" in str(err.value) and "4x4 goal 2 3" in str(err.value)
    KnowledgeBase(tmp_path / "kb.sqlite", field=F8x6).close()
    with pytest.raises(ValueError, match="never mix") as err:
        play_field([paper_rules_path()], tmp_path / "kb.sqlite")
    assert "kb.sqlite is written for the field 8x6 goal 4 5" in str(err.value)
    # The deciders refuse them too, when called without play_field.
    with pytest.raises(ValueError, match="8x6 goal 4 5"):
        build_decider("engine", RCSS, rules=[R8x6])
    with pytest.raises(ValueError, match="8x6 goal 4 5"):
        build_decider("kb", RCSS, kb_path=tmp_path / "other.sqlite", rules=[R8x6])
    assert not (tmp_path / "other.sqlite").exists()
    with pytest.raises(KnowledgeBaseError, match="written for the field 8x6"):
        build_decider("kb", RCSS, kb_path=tmp_path / "kb.sqlite")
    with pytest.raises(ValueError, match="rules must be a sequence"):
        build_decider("engine", RCSS, rules=R8x6)  # type: ignore[arg-type]


def test_the_adapter_reads_the_pitch_as_8x6_homes():
    pitch = match_pitch(F8x6)
    a = Adapter("A", 1, pitch=pitch)
    s = a.read(_world((20.0, 5.0), (30.0, 0.0), [(40.0, 3.0), (5.0, -30.0)]))
    assert s.robot_home == pitch.home_of(20.0, 5.0) == 29
    assert s.view.ball == pitch.home_of(30.0, 0.0) == 21 and s.view.ball > 16
    assert s.rival_homes == (13, 41) and s.view.occupied == (13, 41)
    # the same world on the paper's 4 x 4 homes
    s4 = Adapter("A", 1).read(_world((20.0, 5.0), (30.0, 0.0), [(40.0, 3.0), (5.0, -30.0)]))
    assert (s4.robot_home, s4.view.ball, s4.rival_homes) == (11, 7, (3, 13))


def test_the_kb_decider_plays_the_8x6_rules_and_learns_on_that_field(tmp_path):
    pitch = match_pitch(F8x6)
    decider, warm = build_decider("kb", pitch, kb_path=tmp_path / "kb.sqlite", rules=[R8x6])
    try:
        assert warm.learned == 0 and warm.kb_rules == 918  # the learned rules cover all
        assert decider.kb.field == F8x6
        s = Adapter("A", 1, pitch=pitch).read(_world((20.0, 5.0), (30.0, 0.0)))
        c = decider.choose(s.view)
        assert c.kb == "hit" and c.rule is not None and c.rule.startswith("8x6.etr:")
        assert c.kind == "dribble" and c.ball_to in F8x6.neighbours(21)
    finally:
        decider.close()
        decider.kb.close()
    # Played again, the knowledge base keeps its field; no rules are needed.
    again, warm = build_decider("kb", pitch, kb_path=tmp_path / "kb.sqlite")
    try:
        assert warm.kb_rules == 918 and again.kb.field == F8x6
    finally:
        again.close()
        again.kb.close()


def test_a_new_kb_on_a_finer_field_without_rules_gets_the_rules_learned_for_it(tmp_path):
    decider, warm = build_decider("kb", match_pitch(F8x6), kb_path=tmp_path / "kb.sqlite")
    try:
        assert warm.kb_rules == 918 and warm.learned == 0
    finally:
        decider.close()
        decider.kb.close()


def test_the_engine_decider_plays_the_8x6_rules():
    pitch = match_pitch(F8x6)
    decider, warm = build_decider("engine", pitch, rules=[R8x6])
    assert warm.kb_rules == 918
    s = Adapter("A", 1, pitch=pitch).read(_world((45.0, -30.0), (5.0, 30.0)))
    c = decider.choose(s.view)
    assert c.kind == "move" and c.robot_to in F8x6.neighbours(s.view.robot)


def test_static_rivals_are_placed_on_the_papers_homes_on_every_field():
    assert PLACES.grid == DEFAULT_FIELD


def test_an_episode_on_8x6_opens_in_the_replay_page_with_its_homes():
    pitch = match_pitch(F8x6)
    s = Adapter("A", 1, pitch=pitch).read(_world((20.0, 5.0), (30.0, 0.0)))
    rec = {"t": 7, "me": [20.0, 5.0, 0.0], "ball": [30.0, 0.0, 0.0, 0.0], "rivals": [],
           "homes": {"robot": s.robot_home, "read": s.view.robot, "ball": s.view.ball,
                     "rivals": [], "occupied": []},
           "has_ball": False,
           "choice": {"kind": "dribble", "robot_to": 21, "ball_to": 14, "rule": "8x6.etr:632",
                      "kb": "hit", "explanation": "why"},
           "decided": True, "why": "start", "command": "(dash 100)", "action": "dribbles"}
    result = EpisodeResult(
        episode=0, ending="goal", cycles=1, start={"ball": [30, 0], "player": [20, 5]},
        decisions=1, hits=1, misses=0, fallbacks=0, tackles=0, wall_seconds=0.1)
    log = episode_replay_log(result, [rec], pitch=pitch,
                             scenario={"seed": 0, "decider": "kb", "rivals": "none"})
    assert log["header"]["config"]["pitch"]["grid"] == [8, 6]
    assert len(log["header"]["centres"]) == 48


def test_the_cli_refuses_rules_of_two_fields_before_writing_anything(runner, tmp_path):
    out = tmp_path / "out"
    got = runner.invoke(cli, ["rcss", "play", "--episodes", "1", "--out", str(out),
                              "--rules", str(R4x4), "--rules", str(R8x6), "--port", "6100"])
    assert got.exit_code == 1 and "never mix" in got.output, got.output
    assert "Traceback" not in got.output and not out.exists()
    KnowledgeBase(tmp_path / "kb.sqlite", field=F8x6).close()
    got = runner.invoke(cli, ["rcss", "play", "--episodes", "1", "--out", str(out),
                              "--kb", str(tmp_path / "kb.sqlite"), "--rules", str(R4x4),
                              "--port", "6100"])
    assert got.exit_code == 1 and "written for the field 8x6 goal 4 5" in got.output
    assert "Traceback" not in got.output and not out.exists()
    help_text = runner.invoke(cli, ["rcss", "play", "--help"]).output
    assert "--rules" in help_text and "8x6" in help_text


def test_the_results_say_the_field():
    from etkb.rcss.results import results_markdown
    from etkb.rcss.runner import RunResult, Scenario

    run = RunResult(Scenario(episodes=1), grid="8x6")
    assert run.summary()["field"] == "8x6"
    assert "field 8x6" in results_markdown(run).splitlines()[0]
    assert json.dumps(run.summary())


def test_a_ball_in_the_servers_goal_is_a_goal_where_the_pitchs_mouth_is_narrowed():
    from types import SimpleNamespace

    from etkb.rcss.runner import Scenario, _Game

    pitch = match_pitch(Field(10, 7))
    assert pitch.goal_width == pytest.approx(13.6)
    game = object.__new__(_Game)
    game.s = Scenario()
    game.pitch = pitch
    game.side = "l"
    game.kickable = 1.085
    game.trainer = SimpleNamespace(hears=[])
    game.player = SimpleNamespace(state=SimpleNamespace(server_param={"goal_width": 14.02}))
    world = P.parse(b'(see_global 9 ((b) 52.7 6.9 0 0) ((p "A" 1) 40 0 0 0 0 0))\0')
    assert game._ending(world, 5) == "goal"  # inside the server's posts (+-7.01 m)
    game.player.state.server_param = {}  # no parameters heard: the pitch's mouth
    assert game._ending(world, 5) == "out"
    wide = P.parse(b'(see_global 9 ((b) 52.7 7.2 0 0) ((p "A" 1) 40 0 0 0 0 0))\0')
    game.player.state.server_param = {"goal_width": 14.02}
    assert game._ending(wide, 5) == "out"

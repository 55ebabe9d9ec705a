"""The adapter, the plans, the commands and the output folder, without a server."""

from __future__ import annotations

import json
import time

import pytest
from transcripts import datagram, records

from etkb.cli import cli
from etkb.errors import OutputConflictError
from etkb.files import MANIFEST, OutputFolder
from etkb.kb.store import KnowledgeBase
from etkb.lang.paper import paper_rules_path
from etkb.mapping.geometry import RCSS
from etkb.match.deciders import Choice
from etkb.match.replay import replay_html
from etkb.rcss import protocol as P
from etkb.rcss.act import Act, go_to, kick_to
from etkb.rcss.adapter import Adapter, Plan
from etkb.rcss.deciders import BackgroundLearner, build_decider
from etkb.rcss.results import episode_replay_log, planned_names, write_episode
from etkb.rcss.runner import EpisodeResult, Scenario, wilson


def world(text: str) -> P.SeeGlobal:
    m = P.parse(text.encode() + b"\0")
    assert isinstance(m, P.SeeGlobal)
    return m


def test_the_recorded_kick_cycle_reads_as_the_robot_beside_the_ball_with_it():
    recs = records("episode_v15_nonoise.trainer.jsonl")
    kick = next(r for r in recs if r.get("msg", "").startswith("(see_global 55 "))
    a = Adapter("PyKB", 1)
    s = a.read(world(kick["msg"]))
    assert s.view.ball == RCSS.home_of(30.0054, 12.059)
    assert s.view.has_ball and s.ball_dist <= 1.085
    # On the ball's home, the robot is read in a neighbour of it, never the ball's home.
    assert s.robot_home == s.view.ball and s.view.robot in RCSS.grid.neighbours(s.view.ball)
    assert s.view.occupied == (RCSS.home_of(40, 25),)  # the passive teammate counts too


def test_positions_off_the_half_field_map_onto_its_border():
    a = Adapter("A", 1)
    s = a.read(world('(see_global 3 ((b) -20 40 0 0) ((p "A" 1) 60 -50 0 0 0 0))'))
    assert s.view.ball == 16 and s.robot_home == 1


def test_a_missing_player_is_a_value_error():
    with pytest.raises(ValueError, match="world must show player A 1"):
        Adapter("A", 1).read(world("(see_global 3 ((b) 1 2 0 0))"))


def _situation(me=(20.0, 0.0, 0.0), ball=(30.0, 0.0), rivals=(), *, me_v=(0.0, 0.0),
               ball_v=(0.0, 0.0)):
    me = (*me, 0.0)[:3]
    text = (f'(see_global 7 ((b) {ball[0]} {ball[1]} {ball_v[0]} {ball_v[1]}) ((p "A" 1) '
            f'{me[0]} {me[1]} {me_v[0]} {me_v[1]} {me[2]} 0)'
            + "".join(f' ((p "R" {i + 1}) {x} {y} 0 0 0 0)' for i, (x, y) in enumerate(rivals))
            + ")")
    return Adapter("A", 1).read(world(text))


def test_a_walk_is_kept_until_it_reaches_its_home_or_stops_being_valid():
    s = _situation(me=(5.0, -30.0), ball=(30.0, 0.0))  # robot in 13, ball in 7
    assert (s.view.robot, s.view.ball) == (13, 7)
    plan = Plan(Choice("move", robot_to=10), s.time, 13, 7, ())
    assert plan.finished(s, 60) is None  # still on its way: keep it
    clipped = _situation(me=(12.0, -14.0), ball=(30.0, 0.0))  # through home 14
    assert clipped.view.robot == 14 and plan.finished(clipped, 60) is None
    assert plan.finished(_situation(me=(20.0, -10.0), ball=(30.0, 0.0)), 60) == "reached"
    assert plan.finished(_situation(me=(5.0, -30.0), ball=(30.0, 20.0)), 60) == \
        "the ball moved"
    assert plan.finished(_situation(me=(5.0, -30.0), rivals=[(20.0, -10.0)]), 60) == \
        "target taken"
    old = Plan(Choice("move", robot_to=10), s.time - 60, 13, 7, ())
    assert old.finished(s, 60) == "too old"


def test_a_dribble_ends_when_the_ball_reaches_its_home_or_is_lost():
    plan = Plan(Choice("dribble", robot_to=7, ball_to=3), 7, 11, 7, ())
    assert plan.finished(_situation(me=(29.0, 0.5), ball=(30.0, 0.5)), 60) is None
    assert plan.finished(_situation(me=(40.0, 1.0), ball=(42.0, 1.0)), 60) == "reached"
    assert plan.finished(_situation(me=(20.0, 1.0), ball=(30.0, 1.0)), 60) == "lost the ball"


def test_commands_turn_then_dash_and_kick_toward_the_target():
    s = _situation(me=(20.0, 0.0, 90.0))
    assert go_to(s, 30.0, 0.0) == "(turn -90.0)"
    s = _situation(me=(20.0, 0.0, 0.0))
    assert go_to(s, 30.0, 0.0) == "(dash 100)"
    near = _situation(me=(29.5, 0.0, 0.0), ball=(30.0, 0.0))
    kick = kick_to(near, 52.5, 0.0, 2.7)
    power, direction = (float(v) for v in kick[len("(kick "):-1].split())
    assert 0 < power <= 100 and abs(direction) < 1e-6
    side = kick_to(near, 30.0, 20.0, 0.75)
    assert float(side[len("(kick "):-1].split()[1]) == pytest.approx(90.0)


def test_a_walk_steps_around_an_occupied_home():
    act = Act(RCSS, [RCSS.centre(h) for h in RCSS.grid.homes])
    # Robot in 14 heading for 6 straight through 10, which a rival holds.
    s = _situation(me=(12.8, -8.5, 0.0), ball=(40.0, 20.0), rivals=[(20.0, -8.0)])
    assert s.robot_home == 14 and 10 in s.rival_homes
    cmd, _ = act.command(Choice("move", robot_to=6), s)
    straight = Act(RCSS, act.centres, avoids_occupied=False).command(Choice("move", robot_to=6),
                                                                       s)[0]
    assert straight == "(dash 100)" and cmd.startswith("(turn ")  # turns aside first


def test_a_miss_falls_back_at_once_and_follows_the_rule_learned_in_the_background(tmp_path):
    kb = KnowledgeBase(tmp_path / "kb.sqlite")
    kb.import_file(paper_rules_path())
    learner = BackgroundLearner(kb, RCSS)
    try:
        # Robot 1, ball 16 has no rule in the paper's tables (one of the ten).
        s = _situation(me=(47.0, -26.0), ball=(5.0, 26.0))
        assert (s.view.robot, s.view.ball) == (1, 16)
        first = learner.choose(s.view)  # answers at once, while the worker learns
        assert first.kb == "miss" and first.rule == "fallback: straight"
        assert learner._job is not None and learner._job[0] == (1, 16, frozenset())
        deadline = time.monotonic() + 60
        while learner._job is not None and time.monotonic() < deadline:
            time.sleep(0.01)
            learner._collect()
        later = learner.choose(s.view)
        assert later.kb == "miss" and later.note.startswith("learned in the background")
        assert learner.learned == 1 and learner.choose(s.view).kb == "hit"
    finally:
        learner.close()
        kb.close()


def test_the_kb_decider_is_warm_before_kick_off(tmp_path):
    decider, warm = build_decider("kb", RCSS, kb_path=tmp_path / "kb.sqlite")
    try:
        assert warm.learned == 10
        s = _situation(me=(47.0, -26.0), ball=(5.0, 26.0))
        assert decider.choose(s.view).kb == "hit"  # learned before kick-off
    finally:
        decider.close()
    with pytest.raises(ValueError, match="decider must be one of"):
        build_decider("random", RCSS)


def test_an_episode_is_written_into_the_out_folders_episodes_and_never_over_a_foreign_file(
        tmp_path):
    # The folder's own rules are tested with OutputFolder; here, what a run writes.
    assert planned_names(2) == ["results.json", "results.md",
                                "episodes/episode-0001.jsonl", "episodes/episode-0001.html",
                                "episodes/episode-0002.jsonl", "episodes/episode-0002.html"]
    rec = _record()
    result = EpisodeResult(
        episode=0, ending="goal", cycles=1, start={"ball": [30, 0], "player": [20, 0]},
        decisions=1, hits=1, misses=0, fallbacks=0, tackles=0, wall_seconds=0.1)
    scenario = {"seed": 0, "decider": "kb", "rivals": "static", "cycles": 300}
    with OutputFolder(tmp_path) as out:
        paths = write_episode(out, result, [rec], scenario=scenario)
        assert paths == [tmp_path / "episodes" / "episode-0001.jsonl",
                         tmp_path / "episodes" / "episode-0001.html"]
        assert json.loads(paths[0].read_text()) == rec
        assert "<html" in paths[1].read_text().lower()
        # A second run replaces its own episode; without a replay page, only the log.
        assert write_episode(out, result, [rec], scenario=scenario, replay=False) == paths[:1]
    assert json.loads((tmp_path / MANIFEST).read_text())["files"] == [
        "episodes/episode-0001.html", "episodes/episode-0001.jsonl"]
    foreign = tmp_path / "episodes" / "episode-0002.jsonl"
    foreign.write_text("mine")
    with OutputFolder(tmp_path) as out, pytest.raises(OutputConflictError,
                                                      match="episode-0002.jsonl: exists"):
        write_episode(out, EpisodeResult(
            episode=1, ending="out", cycles=1, start=result.start,
            decisions=1, hits=1, misses=0, fallbacks=0, tackles=0, wall_seconds=0.1),
            [rec], scenario=scenario)
    assert foreign.read_text() == "mine"
    assert not (tmp_path / "episodes" / "episode-0002.html").exists()


def _record() -> dict:
    s = _situation(me=(20.0, 0.0), ball=(30.0, 0.0), rivals=[(40.0, 5.0)])
    return {"t": 7, "me": [20.0, 0.0, 0.0], "ball": [30.0, 0.0, 0.0, 0.0],
            "rivals": [[40.0, 5.0]],
            "homes": {"robot": s.robot_home, "read": s.view.robot, "ball": s.view.ball,
                      "rivals": list(s.rival_homes), "occupied": list(s.view.occupied)},
            "has_ball": False,
            "choice": {"kind": "move", "robot_to": 7, "ball_to": None, "rule": "row 1",
                       "kb": "hit", "explanation": "why"},
            "decided": True, "why": "none", "command": "(dash 100)",
            "action": "walks toward the centre of home 7"}


def test_an_episode_log_opens_in_the_replay_page():
    rec = _record()
    result = EpisodeResult(
        episode=0, ending="goal", cycles=1, start={"ball": [30, 0], "player": [20, 0]},
        decisions=1, hits=1, misses=0, fallbacks=0, tackles=0, wall_seconds=0.1)
    log = episode_replay_log(result, [rec], scenario={"seed": 0, "decider": "kb",
                                                      "rivals": "static", "cycles": 300})
    assert len(log["header"]["roster"]) == 2 and len(log["ticks"][0]["positions"]) == 3
    assert log["ticks"][0]["decisions"][0]["action"].startswith("runs toward")
    page = replay_html(log, title="episode 1")
    assert "<canvas" in page and '"source":"rcssserver"' in page


def test_scenario_bad_values_name_the_argument():
    for kw, name in (({"episodes": 0}, "episodes"), ({"rivals": "many"}, "rivals"),
                     ({"decider": "random"}, "decider"), ({"episode_seconds": 0}, "episode")):
        with pytest.raises(ValueError, match=name):
            Scenario(**kw)


def test_wilson_interval():
    assert wilson(0, 0) == (0.0, 1.0)
    lo, hi = wilson(30, 30)
    assert hi == 1.0 and 0.88 < lo < 0.89


def test_cli_errors_are_messages_not_tracebacks(runner, tmp_path):
    # A file of the user's that the run would write: refused before the server is
    # asked (none runs on this port), and nothing in the folder changes.
    for name in ("results.json", "episodes/episode-0002.html"):
        folder = tmp_path / name.replace("/", "-")
        (folder / name).parent.mkdir(parents=True)
        (folder / name).write_text("not etkb's")
        out = runner.invoke(cli, ["rcss", "play", "--episodes", "2", "--out", str(folder),
                                  "--port", "6100"])
        assert out.exit_code == 1 and "Traceback" not in out.output
        assert f"{name.split('/')[-1]}: exists and was not written by etkb" in out.output
        assert "choose another --out" in out.output and "rcssserver" not in out.output
        assert (folder / name).read_text() == "not etkb's"
        assert sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*")
                      if p.is_file()) == [name]
    (tmp_path / "a-file").write_text("mine")
    out = runner.invoke(cli, ["rcss", "play", "--out", str(tmp_path / "a-file")])
    assert out.exit_code == 2 and "is a file" in out.output and "Traceback" not in out.output
    out = runner.invoke(cli, ["rcss", "play", "--episodes", "0"])
    assert out.exit_code == 2 and "Traceback" not in out.output
    out = runner.invoke(cli, ["rcss", "server", "--server", str(tmp_path / "none")])
    assert out.exit_code == 1 and "no executable rcssserver" in out.output
    assert "etkb rcss play" in runner.invoke(cli, ["rcss", "--help"]).output


def test_a_transcript_datagram_with_a_bad_player_count_is_a_protocol_error():
    text = next(r["msg"] for r in records("episode_v15_nonoise.trainer.jsonl")
                if r.get("msg", "").startswith("(see_global 10 "))
    assert isinstance(P.parse(datagram({"msg": text})), P.SeeGlobal)
    with pytest.raises(P.ProtocolError):
        P.parse(text.replace("((b)", "((b) 1", 1).encode())


def test_a_loop_of_the_tables_traces_is_broken_with_the_straight_line(tmp_path):
    kb = KnowledgeBase(tmp_path / "kb.sqlite")
    kb.import_file(paper_rules_path())
    learner = BackgroundLearner(kb, RCSS)
    try:
        at5 = _situation(me=(39.0, -17.5), ball=(19.0, 16.0))
        at2 = _situation(me=(40.0, -16.0), ball=(19.0, 16.0))
        assert (at5.view.robot, at2.view.robot, at5.view.ball) == (5, 2, 11)
        assert learner.choose(at5.view).robot_to == 2  # row 72
        assert learner.choose(at2.view).robot_to == 5  # row 27
        broken = learner.choose(at5.view)
        assert broken.kb == "loop" and broken.kind == "chase" and learner.loops == 1
        assert learner.choose(at2.view).kb == "hit"  # only the situation that closed it
        assert learner.choose(at5.view).kb == "loop"
        learner.reset()
        assert learner.choose(at5.view).kb == "hit"
    finally:
        learner.close()
        kb.close()


def test_the_navigation_mode_shoots_on_a_clear_line_within_range_and_evades_a_rival():
    from etkb.rcss.navigation import SHOT_RANGE, navigate

    dribble = Choice("dribble", robot_to=6, ball_to=2, rule="r")
    s = _situation(me=(39.5, 5.0), ball=(40.0, 5.0))
    assert s.view.has_ball and navigate(dribble, s, RCSS).kind == "shoot"
    # a rival on the line to the goal centre: the shot goes at the open part of the mouth
    centre = _situation(me=(39.5, 5.0), ball=(40.0, 5.0), rivals=[(46.0, 2.6)])
    shot = navigate(dribble, centre, RCSS)
    assert shot.kind == "shoot" and shot.point is not None and shot.point[1] > 2.0
    assert Act(RCSS, [RCSS.centre(h) for h in RCSS.grid.homes]).command(shot, centre)[1] \
        == "shoots at the goal"
    # a rival just ahead of the ball blocks every line: no shot
    blocked = _situation(me=(39.5, 5.0), ball=(40.0, 5.0), rivals=[(42.0, 5.0)])
    assert navigate(dribble, blocked, RCSS).kind == "dribble"
    # nor the rules' own shot: it becomes a carry at the goal, round the rival
    own = navigate(Choice("shoot", rule="tables.etr:94"), blocked, RCSS)
    assert own.kind == "dribble" and own.rule == "tables.etr:94" and own.point is not None
    far = _situation(me=(52.5 - SHOT_RANGE - 3.5, 0.0), ball=(52.5 - SHOT_RANGE - 3.0, 0.0))
    assert navigate(dribble, far, RCSS) is dribble
    # a rival ahead of the ball: the dribble keeps its home and turns around it
    ahead = _situation(me=(20.0, -8.5), ball=(20.5, -8.5), rivals=[(24.0, -8.5)])
    c = navigate(Choice("dribble", robot_to=10, ball_to=6, rule="r"), ahead, RCSS)
    assert c.kind == "dribble" and c.ball_to == 6 and c.point is not None
    off = _situation(me=(20.0, 0.0), ball=(40.0, 5.0))
    assert navigate(dribble, off, RCSS) is dribble  # off the ball: as decided


def test_the_navigation_modes_sticky_reading_in_the_adapter():
    a = Adapter("A", 1, sticky=True)
    first = a.read(world('(see_global 7 ((b) 19.7 -5.2 0 0) ((p "A" 1) 19.0 -5.2 0 0 0 0))'))
    then = a.read(world('(see_global 8 ((b) 20.2 -4.8 0 0) ((p "A" 1) 19.5 -4.8 0 0 0 0))'))
    assert first.view.ball == then.view.ball == 10
    assert first.view.robot == then.view.robot == 14
    fresh = Adapter("A", 1).read(
        world('(see_global 8 ((b) 20.2 -4.8 0 0) ((p "A" 1) 19.5 -4.8 0 0 0 0))'))
    assert fresh.view.robot == 11
    with pytest.raises(ValueError, match="mode must be one of"):
        Scenario(mode="fast")


def test_the_navigation_mode_races_for_a_contested_ball_instead_of_walking_home_by_home():
    from etkb.rcss.navigation import CONTEST_MARGIN, CONTEST_RADIUS, navigate

    walk = Choice("move", robot_to=11, rule="r")
    race = _situation(me=(10.0, 0.0), ball=(30.0, 5.0), rivals=[(30.0 + CONTEST_RADIUS - 1, 5.0)])
    c = navigate(walk, race, RCSS)
    assert c.kind == "chase" and c.rule == "navigation: contested ball"
    # a rival as far from the ball as the robot is, plus the margin, races it too
    near = _situation(me=(10.0, 0.0), ball=(30.0, 5.0), rivals=[(30.0 + CONTEST_RADIUS + 5, 5.0)])
    assert navigate(walk, near, RCSS).kind == "chase"
    calm = _situation(me=(27.0, 5.0), ball=(30.0, 5.0),
                      rivals=[(30.0 + 3.0 + CONTEST_MARGIN + 1.0, 5.0)])
    assert navigate(walk, calm, RCSS) is walk


def test_the_chaser_turns_on_a_fresh_sight_only():
    from etkb.rcss.rivals import chaser_command

    off = P.parse(b"(see 3 ((b) 13.5 56))")
    assert chaser_command(off) == "(turn 56)"
    # the same sight a cycle later (the server sends one every second cycle): turning
    # by 56 again would face the chaser 56 degrees off the other way; it runs instead
    assert chaser_command(off, fresh=False, last="(turn 56)") == "(dash 100)"
    assert chaser_command(off, fresh=False, last="(dash 100)") == "(dash 100)"
    assert chaser_command(P.parse(b"(see 3)"), fresh=False, last="(turn 60)") == "(turn 60)"
    assert chaser_command(off, fresh=True, last="(turn 56)") == "(turn 56)"


def test_the_navigation_race_meets_a_rolling_ball_and_enters_the_balls_home():
    from etkb.rcss.act import intercept_point

    centres = [RCSS.centre(h) for h in RCSS.grid.homes]
    # Robot in 10 at the border of 6, which holds the ball and a rival.
    s = _situation(me=(25.8, -8.5, 0.0), ball=(30.0, -8.5), rivals=[(31.0, -10.0)])
    assert s.robot_home == 10 and s.view.ball == 6 and 6 in s.rival_homes
    chase = Choice("chase", point=(30.0, -8.5), rule="r")
    paper, _ = Act(RCSS, centres).command(chase, s)
    race, what = Act(RCSS, centres, race=True).command(chase, s)
    assert paper.startswith("(turn ") and race == "(dash 100)" and what == "runs to meet the ball"
    # a rolling ball is met ahead of where it is, no farther than where it stops
    rolling = _situation(me=(20.0, 5.0), ball=(30.0, 0.0), ball_v=(1.0, 0.0))
    x, y = intercept_point(rolling)
    assert 31.0 < x < 30.0 + 1.0 / (1 - 0.94) and y == pytest.approx(0.0)


def test_the_navigation_walk_looks_as_far_ahead_as_the_robot_coasts():
    centres = [RCSS.centre(h) for h in RCSS.grid.homes]
    # Robot in 10 running at 1 m/cycle toward 6, which a rival holds: a metre ahead is
    # still 10, but the robot's own way carries it over the border while it turns.
    s = _situation(me=(24.5, -8.5, 0.0), ball=(45.0, 20.0), rivals=[(33.0, -8.5)],
                   me_v=(1.0, 0.0))
    assert s.robot_home == 10 and 6 in s.rival_homes
    walk = Choice("move", robot_to=2)
    assert Act(RCSS, centres).command(walk, s)[0] == "(dash 100)"
    assert Act(RCSS, centres, race=True).command(walk, s)[0].startswith("(turn ")
    # the corner of an occupied home on the way counts, not only the point at the end
    corner = _situation(me=(25.3, -0.6, 49.0), ball=(41.3, 18.0), rivals=[(19.7, 8.5)],
                        me_v=(0.5, 0.55))
    assert 11 in corner.rival_homes
    cmd, _ = Act(RCSS, centres, race=True).command(Choice("chase", point=(41.3, 18.0)), corner)
    assert cmd.startswith("(turn ")


def test_the_wall_line_up_stands_in_the_straight_lines_way():
    import numpy as np

    from etkb.control import point_segment_distance
    from etkb.rcss.runner import WALL_GAP, WALL_SIDE, wall_places

    for seed in range(50):
        rng = np.random.default_rng([seed, 1])
        ball = (float(rng.uniform(10, 45)), float(rng.uniform(-25, 25)))
        places = wall_places(rng, ball, RCSS)
        assert len(places) == 3
        for p in places:
            assert point_segment_distance(p, ball, RCSS.goal_centre) <= WALL_SIDE + 1e-9
            assert ((p[0] - ball[0]) ** 2 + (p[1] - ball[1]) ** 2) ** 0.5 >= WALL_GAP - 1.0
            assert 0.0 < p[0] < RCSS.length
    with pytest.raises(ValueError, match="n must be"):
        wall_places(np.random.default_rng(0), (20.0, 0.0), RCSS, 4)
    assert Scenario(rivals="wall").rivals == "wall"

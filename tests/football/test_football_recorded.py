"""The game's world read from recorded observations (no game needed): the frame, the homes,
the actions, the endings.

``tests/data/football_episodes.json.gz`` holds five seeded episodes of three academy
scenarios, recorded from gfootball 2.10.2 by ``tests/football/record.py``.
"""

from __future__ import annotations

import gzip
import json
import math
from dataclasses import replace
from functools import cache

import pytest
from hypothesis import given
from hypothesis import strategies as st

from etkb.football.actions import ACTIONS, DIRECTIONS, STICKY, Command, action, direction_of
from etkb.football.adapter import Adapter
from etkb.football.endings import ENDINGS, ending
from etkb.football.observation import FOOTBALL, X_METRES, Y_METRES, metres, read_frame
from etkb.policy import Choice, DeciderBase
from tests.support import DATA


@cache
def episodes() -> list[dict]:
    with gzip.open(DATA / "football_episodes.json.gz") as f:
        doc = json.load(f)
    assert doc["format"] == "etkb-football-episodes"
    return doc["episodes"]


def frames(ep):
    return [read_frame(s["obs"]) for s in ep["steps"]]


def test_every_recorded_observation_reads_into_a_frame_on_the_pitch():
    n = 0
    for ep in episodes():
        for f in frames(ep):
            n += 1
            assert abs(f.ball[0]) <= 1.1 * X_METRES and abs(f.ball[1]) <= 0.5 * Y_METRES
            assert 0 <= f.active < len(f.ours) and len(f.sticky) == len(STICKY)
            assert f.mode in ("normal", "kickoff", "goal_kick", "free_kick", "corner",
                              "throw_in", "penalty")
    assert n > 100


def test_the_recorded_endings_are_read_again_from_the_last_two_frames():
    seen = set()
    for ep in episodes():
        fs = frames(ep)
        assert ending(fs[-2], fs[-1], done=True) == ep["ending"]
        assert ep["ending"] in ENDINGS
        # no step before the last ends the episode
        assert not any(s.get("done") for s in ep["steps"][:-1])
        assert all(ending(a, b, done=False) is None for a, b in zip(fs, fs[1:], strict=False))
        seen.add(ep["ending"])
    assert "goal" in seen  # the empty goal is scored
    # a goal is the score going up, and its reward is +1
    for ep in episodes():
        if ep["ending"] == "goal":
            assert ep["steps"][-1]["reward"] == 1.0


def test_the_homes_of_every_recorded_frame_follow_the_grid():
    for ep in episodes():
        adapter = Adapter()
        for k, f in enumerate(frames(ep)):
            s = adapter.read(f, k)
            v = s.view
            bx, by = f.ball_xy
            assert v.ball == FOOTBALL.home_of(min(max(bx, 0.0), X_METRES), by, outside="clip")
            assert s.robot_home == FOOTBALL.home_of(max(f.me[0], 0.0), f.me[1], outside="clip")
            assert v.robot != v.ball and v.robot in FOOTBALL.grid.homes
            if s.robot_home != v.ball:
                assert v.robot == s.robot_home
            else:  # read beside the ball, as every world reads it
                assert FOOTBALL.grid.adjacent(v.robot, v.ball)
            assert v.robot not in v.occupied and v.ball not in v.occupied
            # the players of our own half occupy nothing
            on_half = [p for p in f.theirs if p[0] >= 0.0]
            assert len(s.rival_homes) == len(on_half)
            assert v.has_ball == (f.owner_team == 0 and f.owner_player == f.active)


def test_the_empty_goal_scenario_starts_where_its_script_says():
    ep = next(e for e in episodes() if e["scenario"] == "academy_empty_goal_close")
    f = frames(ep)[0]
    # builder.SetBallPosition(0.77, 0.0), our player at 0.75: the goal row, beside the goal
    assert f.ball_xy == pytest.approx(metres(0.77, 0.0), abs=0.5)
    assert f.ours[1] == pytest.approx(metres(0.75, 0.0), abs=0.5)
    assert f.active == 0  # the game hands our striker over from the first step on
    assert frames(ep)[1].active == 1
    assert f.keeper is not None and f.keeper[0] < 0  # their keeper is far away: empty goal
    assert Adapter().read(f).view.occupied == ()


def test_the_recorded_actions_follow_the_sticky_state():
    """The scripted episodes: each step's action is the one :func:`action` picks from the
    sticky state the observation reported, and the game then holds what was asked."""
    for ep in episodes():
        if ep["decider"] != "scripted":
            continue
        steps = ep["steps"]
        for before, after in zip(steps, steps[1:], strict=False):
            name = ACTIONS[before["action"]]
            sticky = dict(zip(STICKY, after["obs"]["sticky_actions"], strict=True))
            if name in DIRECTIONS:
                assert sticky[name] == 1
            elif name == "sprint":
                assert sticky["sprint"] == 1
            elif name == "release_sprint":
                assert sticky["sprint"] == 0


@given(st.floats(-1, 1), st.floats(-1, 1))
def test_a_direction_is_the_nearest_of_eight(dx, dy):
    if math.hypot(dx, dy) < 1e-6:
        return
    d = direction_of(dx, dy)
    k = DIRECTIONS.index(d)
    off = (math.atan2(dy, dx) - k * math.pi / 4 + math.pi) % (2 * math.pi) - math.pi
    assert abs(off) <= math.pi / 8 + 1e-9


def test_a_command_is_reached_one_action_a_step():
    sticky = [0] * 13
    want = Command("top_right", sprint=True, dribble=True)
    taken = []
    for _ in range(5):
        a = ACTIONS[action(want, tuple(sticky))]
        taken.append(a)
        if a in DIRECTIONS:
            sticky[:8] = [int(STICKY[i] == a) for i in range(8)]
        elif a in ("sprint", "dribble"):
            sticky[STICKY.index(a)] = 1
    assert taken == ["top_right", "sprint", "dribble", "top_right", "top_right"]
    assert ACTIONS[action(Command(None), tuple(sticky))] == "release_direction"
    assert ACTIONS[action(Command(builtin=True), tuple(sticky))] == "builtin_ai"
    with pytest.raises(ValueError, match="direction must be one of"):
        Command("up")
    with pytest.raises(ValueError, match="sticky must hold 13 flags"):
        action(want, (0,))


def test_a_choice_becomes_the_command_of_the_world():
    from etkb.football.act import command_for

    ep = next(e for e in episodes() if e["scenario"] == "academy_run_to_score_with_keeper")
    f = frames(ep)[0]
    adapter = Adapter()
    s = adapter.read(f)
    centres = adapter.centres
    # off the ball a dribble or a shot first runs at the ball
    off = replace(s, view=replace(s.view, has_ball=False))
    assert command_for(Choice("shoot"), off, FOOTBALL, centres)[1] == "runs at the ball"
    on = replace(s, view=replace(s.view, has_ball=True))
    cmd, doing = command_for(Choice("shoot"), on, FOOTBALL, centres)
    assert cmd.kick == "shot" and doing == "shoots"
    cmd, _ = command_for(Choice("move", robot_to=2), s, FOOTBALL, centres)
    assert cmd.direction is not None and cmd.sprint
    assert command_for(Choice("hold"), s, FOOTBALL, centres)[0] == Command(None)


def test_bad_observations_are_refused_naming_the_key():
    obs = dict(episodes()[0]["steps"][0]["obs"])
    with pytest.raises(ValueError, match="'ball'"):
        read_frame({k: v for k, v in obs.items() if k != "ball"})
    with pytest.raises(ValueError, match=r"observation\['active'\]"):
        read_frame({**obs, "active": 99})
    with pytest.raises(ValueError, match=r"observation\['left_team'\]"):
        read_frame({**obs, "left_team": [[float("nan"), 0.0]]})
    with pytest.raises(ValueError, match="must be a mapping"):
        read_frame([1, 2])  # type: ignore[arg-type]


def test_the_smooth_lever_carries_the_ball_at_the_farthest_home_of_the_rules_way():
    from etkb import Engine, paper_rules_path
    from etkb.football.navigation import MODES, Levers, ball_way, navigate
    from etkb.policy import EngineDecider

    engine = Engine.from_rule_file(paper_rules_path())
    ep = next(e for e in episodes() if e["scenario"] == "academy_run_to_score_with_keeper"
              and e["decider"] == "scripted")
    adapter = Adapter()
    s = next(s for k, f in enumerate(frames(ep)) if (s := adapter.read(f, k)).view.has_ball)
    choice = EngineDecider(engine).choose(s.view)
    assert choice.kind == "dribble" and choice.ball_to is not None
    way = ball_way(engine, s.view.ball, choice.ball_to, s.view.occupied)
    assert way and way[-1] is None  # the rules' way ends in a goal
    smooth = navigate(choice, s, FOOTBALL, Levers(frozenset({"smooth"})), engine)
    # nobody stands ahead but the keeper: straight at the shot's aim, past every home
    assert smooth.point is not None and smooth.point[0] == pytest.approx(FOOTBALL.length)
    assert "carried straight at the goal" in smooth.note
    # without the lever, or for a decider without rules, the choice stays the home's
    assert navigate(choice, s, FOOTBALL, MODES["paper"], engine) is choice
    assert navigate(choice, s, FOOTBALL, Levers(frozenset({"smooth"}))) == choice


def test_the_command_line_offers_the_levers_the_football_world_plays():
    from click.testing import CliRunner

    from etkb.cli import cli
    from etkb.policy.levers import lever_names

    shown = CliRunner().invoke(cli, ["football", "play", "--help"], terminal_width=400).output
    offered = shown.split("--lever [", 1)[1].split("]", 1)[0].split("|")
    assert tuple(offered) == lever_names("football")


def _carrier_with(f, ball, keeper, rivals=None):
    """Frame ``f`` of the recorded game with our player on the ball at ``ball``, their
    keeper at ``keeper`` and (when given) their field players at ``rivals``."""
    ours = list(f.ours)
    ours[f.active] = ball
    roles = list(f.their_roles)
    theirs = list(f.theirs)
    k = roles.index(0)
    theirs[k] = keeper
    if rivals is not None:
        theirs = [keeper, *rivals]
        roles = [0] + [1] * len(rivals)
    return replace(f, ours=tuple(ours), theirs=tuple(theirs), their_roles=tuple(roles),
                   ball=(ball[0], ball[1], 0.1), owner_team=0, owner_player=f.active)


def test_the_keeper_shot_shoots_only_past_the_keeper_and_aims_away_from_it():
    from etkb.football.navigation import Levers, navigate

    ep = next(e for e in episodes() if e["scenario"] == "academy_run_to_score_with_keeper")
    f = frames(ep)[0]
    dribble = Choice("dribble", ball_to=2)
    shoot = Levers(frozenset({"shoot"}))
    both = Levers(frozenset({"shoot", "keeper-shot"}))
    # 16 m out with the keeper 5 m ahead, on the line: the plain lever shoots, and the
    # keeper model says the keeper reaches the ball
    s = Adapter().read(_carrier_with(f, (38.0, 0.0), (43.0, 0.0)))
    assert s.view.has_ball
    assert navigate(dribble, s, FOOTBALL, shoot).kind == "shoot"
    assert navigate(dribble, s, FOOTBALL, both) == dribble
    # 10 m out on the left with the keeper at the left post: a shot at the far side
    s = Adapter().read(_carrier_with(f, (45.0, -4.0), (54.0, -3.6)))
    c = navigate(dribble, s, FOOTBALL, both)
    assert c.kind == "shoot" and c.point is not None and c.point[1] > 2.0
    # the rules' own shot is aimed away from the keeper too, and left alone without it
    own = Choice("shoot", point=(54.4, -3.0))
    assert navigate(own, s, FOOTBALL, both).point == c.point
    assert navigate(own, s, FOOTBALL, shoot) is own


def test_a_blocked_carrier_passes_to_the_free_teammate():
    from etkb.football.act import command_for
    from etkb.football.navigation import Levers, navigate, pass_target

    ep = next(e for e in episodes() if e["scenario"] == "academy_3_vs_1_with_keeper")
    f = frames(ep)[4]  # three of ours on the edge of the box, their defender before the goal
    adapter = Adapter()
    s = adapter.read(f, 4)
    assert s.view.has_ball and len(s.view.rivals) == 1
    dribble = Choice("dribble", ball_to=2)
    lever = Levers(frozenset({"pass"}))
    c = navigate(dribble, s, FOOTBALL, lever)
    mate = pass_target(s, FOOTBALL, lever)
    assert c.kind == "pass" and c.point == mate and mate in f.teammates
    assert abs(mate[1]) > 8.0  # a wing player, away from the defender
    assert navigate(dribble, s, FOOTBALL, MODES_PAPER()) is dribble
    cmd, doing = command_for(c, s, FOOTBALL, adapter.centres)
    assert cmd.kick == "short_pass" and doing == "passes"
    assert cmd.direction == direction_of(mate[0] - f.me[0], mate[1] - f.me[1])
    # with the defender out of the way there is nothing to pass around
    away = Adapter().read(_carrier_with(f, f.me, f.keeper, rivals=[(20.0, 30.0)]))
    assert pass_target(away, FOOTBALL, lever) is None
    assert navigate(dribble, away, FOOTBALL, lever) is dribble


def MODES_PAPER():  # noqa: N802
    from etkb.football.navigation import MODES

    return MODES["paper"]


def test_a_kick_is_pressed_once_and_not_held():
    # The game kicks a few steps after the press, and a kick pressed again meanwhile is
    # held (which delays it): a player asked to shoot every step presses it once.
    from etkb.football.actions import index
    from etkb.football.deciders import KICK_WAIT, DeciderPlayer
    from etkb.football.navigation import MODES
    from etkb.policy import DeciderBase

    class Shooter(DeciderBase):
        name = "shooter"
        avoids_occupied = False

        def choose(self, view):
            return Choice("shoot", point=(54.4, 0.0))

    ep = next(e for e in episodes() if e["scenario"] == "academy_run_to_score_with_keeper")
    f = _carrier_with(frames(ep)[0], (40.0, 0.0), (54.0, 0.0))
    player = DeciderPlayer(Shooter(), FOOTBALL, levers=MODES["paper"], commit=False)
    facing = list(STICKY).index("right")
    f = replace(f, sticky=tuple(int(i == facing) for i in range(len(STICKY))))
    acts = [ACTIONS[player.act(f, step)] for step in range(2 * KICK_WAIT + 1)]
    assert acts[0] == "shot" and acts[KICK_WAIT] == "shot" and acts[2 * KICK_WAIT] == "shot"
    assert acts.count("shot") == 3
    assert index("shot") == ACTIONS.index("shot")


def test_a_rules_pass_step_is_carried_out_with_the_games_pass_to_that_teammate():
    from etkb.control import cell_of, onto
    from etkb.engine.core import Engine
    from etkb.football.act import command_for
    from etkb.lang.parser import parse_rule_file
    from etkb.policy.deciders import EngineDecider

    ep = next(e for e in episodes() if e["scenario"] == "academy_3_vs_1_with_keeper")
    f = frames(ep)[4]  # three of ours on the edge of the box, in the carrier's two homes
    assert not Adapter().read(f, 4).view.teammates  # on 4 x 4 no teammate has a home apart
    # One wing player runs on toward the goal line, into a home of its own.
    ours = list(f.ours)
    wing = next(i for i, p in enumerate(ours) if i != f.active and p[1] > 8.0)
    ours[wing] = (47.0, ours[wing][1])
    f = replace(f, ours=tuple(ours))
    adapter = Adapter()
    s = adapter.read(f, 4)
    v = s.view
    assert v.has_ball and v.teammates  # the teammates' homes, read for the rules
    mate_home = v.teammates[0]
    rule = (f"rule: robot {v.robot} ball {v.ball} teammates {mate_home} -> "
            f"{v.ball}>{mate_home}\n")
    choice = EngineDecider(Engine.from_rule_file(parse_rule_file(rule))).choose(v)
    assert (choice.kind, choice.ball_to) == ("pass", mate_home)
    cmd, doing = command_for(choice, s, FOOTBALL, adapter.centres)
    on_home = [p for p in f.teammates
               if p[0] >= 0.0 and cell_of(FOOTBALL, *onto(FOOTBALL, *p)) == mate_home]
    assert on_home and cmd.kick in ("short_pass", "long_pass") and doing == "passes"
    assert any(cmd.direction == direction_of(p[0] - f.me[0], p[1] - f.me[1]) for p in on_home)


def test_a_loose_ball_is_run_at_where_the_player_meets_it():
    # The scripted runner's touch ahead in the recorded episode: the ball rolls alone
    # (steps 44-57) and the runner takes it again at step 58.
    from etkb.football.act import LEAD, command_for
    from etkb.football.navigation import Levers, meeting_point, navigate

    ep = next(e for e in episodes() if e["scenario"] == "academy_run_to_score_with_keeper"
              and e["decider"] == "scripted")
    f = frames(ep)
    k = 46
    assert f[k].owner_team == -1 and f[k + 12].owner_team == 0
    lever = Levers(frozenset({"intercept"}))
    s = Adapter().read(f[k], k)
    mx, my = meeting_point(s, lever)
    # the point is where the ball will be when the player can reach it: the recorded ball
    # is there within 0.3 m t steps on, and t is the first step the player's sprint
    # (plus its reach) covers the way to the ball then
    me = f[k].me
    t = next(t for t in range(1, 30)
             if math.hypot(f[k + t].ball[0] - me[0], f[k + t].ball[1] - me[1])
             <= lever.meet_reach + lever.run_speed * t)
    assert math.hypot(f[k + t].ball[0] - mx, f[k + t].ball[1] - my) < 0.3
    assert math.hypot(mx - me[0], my - me[1]) <= lever.meet_reach + lever.run_speed * t
    # a fixed lead of three steps of the ball's motion stops well short of it
    lead = (f[k].ball[0] + LEAD * f[k].ball_direction[0],
            f[k].ball[1] + LEAD * f[k].ball_direction[1])
    assert mx - lead[0] > 1.5
    # carried out: the kb's dribble off the ball (and a chase) runs at the meeting point
    c = navigate(Choice("dribble", robot_to=s.view.ball, ball_to=2), s, FOOTBALL, lever)
    assert c.kind == "chase" and c.point == (mx, my)
    cmd, doing = command_for(c, s, FOOTBALL, Adapter().centres)
    assert cmd.direction == direction_of(mx - me[0], my - me[1]) and cmd.sprint
    assert navigate(Choice("chase"), s, FOOTBALL, MODES_PAPER()).point is None
    # a ball a player of theirs carries goes on at its speed: no roll's slowing
    carried = Adapter().read(replace(f[k], owner_team=1, owner_player=1), k)
    cx, _ = meeting_point(carried, lever)
    assert cx > mx


def test_our_throw_in_is_taken_at_once_with_a_pass_to_a_free_teammate():
    # The game waits for the taker of a set piece (and kicks a short pass for it after 20
    # steps): with the lever our player, holding the ball for a throw-in, passes at once,
    # to the teammate with a clear lane nearest the way the rules' dribble takes the ball.
    from etkb.football.deciders import DeciderPlayer
    from etkb.football.navigation import Levers, navigate, set_piece_pass, taking

    ep = next(e for e in episodes() if e["scenario"] == "academy_3_vs_1_with_keeper")
    f0 = frames(ep)[4]
    me, wing, back = (30.0, 35.0), (38.7, 16.6), (20.0, 25.0)  # on the touchline

    def throw_in(rival, mode=5):
        ours = [f0.ours[0], me, wing, back]
        f = replace(f0, ours=tuple(ours), active=1)
        return replace(_carrier_with(f, me, f0.keeper, rivals=[rival]), game_mode=mode)

    lever = Levers(frozenset({"set-piece"}))
    f = throw_in((25.0, 31.0))
    s = Adapter().read(f, 4)
    assert taking(s) and not taking(Adapter().read(replace(f, game_mode=0), 4))
    dribble = Choice("dribble", ball_to=2)  # toward the goal: the wing's way
    c = navigate(dribble, s, FOOTBALL, lever)
    assert (c.kind, c.point) == ("pass", wing)
    assert set_piece_pass(s, FOOTBALL, lever, FOOTBALL.centre(2)) == wing
    assert navigate(dribble, s, FOOTBALL, MODES_PAPER()) is dribble
    # a rival in the wing's lane: the other teammate
    blocked = Adapter().read(throw_in((34.4, 25.8)), 4)
    assert navigate(dribble, blocked, FOOTBALL, lever).point == back
    # a throw-in is never shot; a free kick the rules shoot is
    shoot = Choice("shoot")
    assert navigate(shoot, s, FOOTBALL, lever).kind == "pass"
    assert navigate(shoot, Adapter().read(throw_in((25.0, 31.0), 3), 4), FOOTBALL,
                    lever) is shoot

    class Dribbler(DeciderBase):
        name = "dribbler"

        def choose(self, view):
            return dribble

    facing = list(STICKY).index(direction_of(wing[0] - me[0], wing[1] - me[1]))
    f = replace(f, sticky=tuple(int(i == facing) for i in range(len(STICKY))))
    player = DeciderPlayer(Dribbler(), FOOTBALL, levers=lever, commit=False)
    assert ACTIONS[player.act(f, 0)] == "short_pass"
    # without the lever the player presses no kick: the game waits, then kicks for it
    plain = DeciderPlayer(Dribbler(), FOOTBALL, levers=MODES_PAPER(), commit=False)
    assert not any(ACTIONS[plain.act(f, k)] in ("short_pass", "long_pass") for k in range(20))


def test_a_walk_goes_straight_unless_its_next_step_enters_an_occupied_home():
    # A carrier 23 m out (where the receiver of academy_pass_and_shoot_with_keeper takes
    # the ball): the rules' dribble to home 3 (the keeper stands in it) heads straight at
    # its centre; the steering turns it only where the straight step would enter a home
    # another player stands in.
    from etkb.football.act import command_for

    ep = next(e for e in episodes() if e["scenario"] == "academy_run_to_score_with_keeper")
    adapter = Adapter()
    me = (32.3, -9.0)
    f = _carrier_with(frames(ep)[0], me, (53.0, 0.0), rivals=[(20.0, 30.0)])
    s = adapter.read(f, 0)
    tx, ty = FOOTBALL.centre(3)
    cmd, _ = command_for(Choice("dribble", ball_to=3), s, FOOTBALL, adapter.centres)
    assert cmd.direction == direction_of(tx - me[0], ty - me[1]) == "bottom_right"
    # a rival on the home the straight step enters: the walk turns aside
    f = _carrier_with(frames(ep)[0], (40.5, -9.0), (53.0, 0.0), rivals=[(45.0, -9.0)])
    s = adapter.read(f, 0)
    assert 2 in s.taken and s.robot_home == 6
    cmd, _ = command_for(Choice("dribble", ball_to=2), s, FOOTBALL, adapter.centres)
    assert direction_of(*(a - b for a, b in zip(FOOTBALL.centre(2), (40.5, -9.0),
                                                strict=True))) == "right"
    assert cmd.direction == "bottom"

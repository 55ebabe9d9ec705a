"""The client against a real opponent, from the protocol: the side, the other team, the
referee's calls, booked players, an outside team's places, the server's parameters.

Each test plays one episode of the runner against a scripted server
(:mod:`scripted`): the messages are those upstream's coach serializer and referee send.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scripted import attack, game, referee, see_global

from etkb.rcss.runner import FAIR_PLACES, KICK_OFF_GAP, MAX_DROPPED, STALE_STEPS

# -- 1. the side -----------------------------------------------------------------------


def test_a_player_on_the_right_counts_only_its_own_goals():
    # HELIOS connected first: our player is on the right, and goal_l is the other side's
    right = {"ball": (-30.0, 0.0), "me": (-20.0, -5.0, 180.0)}  # the server's frame
    g, trainer, _ = game(attack([], ["goal_l_1"], **right), side="r")
    assert g.episode(0)[0].ending == "conceded"
    g, _, _ = game(attack([], ["goal_r_1"], **right), side="r")
    assert g.episode(0)[0].ending == "goal"
    g, _, _ = game(attack([], ["goal_l_1"]), side="l")
    assert g.episode(0)[0].ending == "goal"


def test_a_player_on_the_right_plays_mirrored():
    # the right team attacks x = -52.5: the trainer places in the server's frame, turned
    g, trainer, _ = game(attack([], [], [], ball=(-30.0, 0.0), me=(-29.5, 0.0, 180.0)),
                         side="r", cycles=3)
    result, _ = g.episode(0)
    bx, by = result.start["ball"]
    px, py = result.start["player"]
    assert 10 <= bx <= 45 and 5 <= px <= 45  # the start is drawn in our frame ...
    ball_move = next(c for c in trainer.conn.sent if c.startswith("(move (ball)"))
    me_move = next(c for c in trainer.conn.sent if c.startswith("(move (player ETKB 1)"))
    assert [float(v) for v in ball_move.split()[2:4]] == pytest.approx([-bx, -by], abs=1e-3)
    mx, my, mbody = (float(v) for v in me_move.rstrip(")").split()[4:7])
    assert (mx, my) == pytest.approx((-px, -py), abs=1e-3)  # ... and moved, turned
    assert math.cos(math.radians(mbody - result.start["body"])) == pytest.approx(-1, abs=1e-3)
    # on the ball at (-30, 0) facing the left goal, the straight line kicks it ahead (0 deg)
    kicks = [c for c in g.player.conn.sent if c.startswith("(kick")]
    assert kicks and abs(float(kicks[0].rstrip(")").split()[2])) < 1.0, g.player.conn.sent


# -- 2. the other team, whatever its name; the goalie's catch ---------------------------


def test_every_player_of_the_other_team_is_a_rival():
    opp = '((p "HELIOS_base" 2) 30.5 0.3 0 0 180 0)'  # at the ball
    g, _, _ = game(attack([], others=(opp,)), cycles=50)
    assert g.episode(0)[0].ending == "tackle"


def test_a_goalies_catch_ends_the_attack_as_caught():
    keeper = '((p "HELIOS_base" 1 goalie) 31.5 0 0 0 180 0)'
    g, _, _ = game(attack([], ["goalie_catch_ball_r"], ["free_kick_r"], others=(keeper,)),
                   cycles=50)
    assert g.episode(0)[0].ending == "caught"
    # ... and the free kick it gives is the catch, not a free kick, in the same step
    g, _, _ = game(attack([], ["goalie_catch_ball_r", "free_kick_r"], others=(keeper,)),
                   cycles=50)
    assert g.episode(0)[0].ending == "caught"


# -- 3. a booked player ---------------------------------------------------------------


@pytest.mark.parametrize("flags", ["y", "r", "f", "k y", "t r", "f y"])
def test_a_booked_rival_does_not_blind_the_client(flags):
    booked = f'((p "HELIOS_base" 4) 10 -30 0 0 180 0 {flags})'
    g, trainer, _ = game(attack([], [], ["goal_l_1"], others=(booked,)), cycles=50)
    result, _ = g.episode(0)
    assert result.ending == "goal" and trainer.conn.malformed == 0
    assert g.failure(result) is None


def test_a_world_that_stalls_fails_the_run_with_its_reason():
    bad = "(see_global 2 ((b) 1 2 0 0) ((p \"A\" 1) 1 2 0 0 0 0 q))"
    steps = attack([])
    steps += [[bad] for _ in range(STALE_STEPS + 2)]
    g, _, _ = game(steps, cycles=200)
    result, _ = g.episode(0)
    assert result.ending == "stalled"
    reason = g.failure(result)
    assert reason is not None and "datagrams were dropped" in reason and "malformed" in reason


def test_a_stall_without_dropped_datagrams_names_the_stall():
    steps = attack([])
    steps += [[] for _ in range(STALE_STEPS + 2)]  # the server steps, the world never comes
    g, trainer, _ = game(steps, cycles=200)
    result, _ = g.episode(0)
    assert result.ending == "stalled" and trainer.conn.malformed == 0
    assert "no new world for 20 steps" in g.failure(result)


def test_more_than_a_handful_of_dropped_datagrams_stop_the_run():
    bad = "(see_global 2 ((b) 1 2 0 0) ((p \"A\" 1) 1 2 0 0 0 0 q))"
    steps = attack([], [bad] * (MAX_DROPPED + 1), [], ["goal_l_1"])
    g, _, _ = game(steps, cycles=50)
    result, _ = g.episode(0)
    assert result.ending == "goal"
    assert f"{MAX_DROPPED + 1} malformed datagrams" in g.failure(result)


# -- 4. the referee's calls end an attack, each with its own ending ----------------------


@pytest.mark.parametrize(("call", "ending"), [
    ("kick_in_r", "kick_in"), ("kick_in_l", "kick_in"), ("goal_kick_r", "goal_kick"),
    ("corner_kick_l", "corner_kick"), ("foul_charge_r", "foul"), ("foul_push_l", "foul"),
    ("free_kick_l", "free_kick"), ("indirect_free_kick_r", "free_kick"),
    ("offside_l", "offside"), ("back_pass_r", "back_pass"), ("drop_ball", "drop_ball"),
    ("free_kick_fault_l", "fault"), ("catch_fault_r", "fault"), ("time_over", "time_up"),
])
def test_each_referees_call_ends_the_attack_with_its_own_ending(call, ending):
    g, _, _ = game(attack([], [call]), cycles=50)
    assert g.episode(0)[0].ending == ending


def test_calls_that_stop_nothing_let_the_attack_go_on():
    g, _, _ = game(attack([], ["yellow_card_r_4"], ["play_on"], [], ["goal_l_1"]), cycles=50)
    result, _ = g.episode(0)
    assert (result.ending, result.cycles) == ("goal", 5)


def test_a_ball_the_referee_puts_back_on_the_line_ends_as_its_call():
    # the referee's kick-in leaves the ball on the touchline (y = 34), not over it
    steps = attack([])
    steps.append([referee(3, "kick_in_r"), see_global(3, (30.0, 34.0), (20.0, 5.0, 0.0))])
    g, _, _ = game(steps, cycles=50)
    assert g.episode(0)[0].ending == "kick_in"


# -- 5. an outside team ------------------------------------------------------------------


def _ball_draw(seed: int, episode: int) -> tuple[float, float]:
    rng = np.random.default_rng([seed, episode])
    return float(rng.uniform(10, 45)), float(rng.uniform(-25, 25))


def test_an_outside_team_is_placed_at_fair_places_and_says_so():
    keeper = '((p "HELIOS_base" 1 goalie) 40 20 0 0 0 0)'  # where the last episode left it
    back = '((p "HELIOS_base" 2) 10 0 0 0 0 0)'
    g, trainer, _ = game(attack([], ["goal_l_1"], others=(keeper, back)), rivals="external",
                         rival_places=FAIR_PLACES, cycles=50)
    result, _ = g.episode(0)
    moves = [c for c in trainer.conn.sent if c.startswith("(move (player HELIOS_base")]
    assert moves == ["(move (player HELIOS_base 1) 51 0 180 0 0)",
                     "(move (player HELIOS_base 2) 42 -14 180 0 0)"]
    assert [r["placed"] for r in result.start["rivals"]] == [True, True]


def test_an_outside_team_can_be_left_where_it_stands_but_never_on_the_ball():
    bx, by = _ball_draw(0, 0)
    on_ball = f'((p "HELIOS_base" 3) {bx} {by} 0 0 0 0)'
    g, trainer, _ = game(attack([], ["goal_l_1"], others=(on_ball,)), rivals="external",
                         rival_places=None, cycles=50)
    result, _ = g.episode(0)
    assert not [c for c in trainer.conn.sent if c.startswith("(move (player HELIOS")]
    assert result.start["rivals"] == [{"team": "HELIOS_base", "unum": 3, "x": round(bx, 3),
                                       "y": round(by, 3), "placed": False}]
    nx, ny = result.start["ball"]
    assert math.hypot(nx - bx, ny - by) >= KICK_OFF_GAP  # the ball was drawn again


def test_an_outside_goalie_without_a_place_of_its_own_goes_to_its_goal():
    keeper = '((p "Opp" 7 goalie) 0 0 0 0 0 0)'
    g, trainer, _ = game(attack([], ["goal_l_1"], others=(keeper,)), rivals="external",
                         rival_places=((2, 40.0, 0.0),), cycles=50)
    g.episode(0)
    assert "(move (player Opp 7) 51 0 180 0 0)" in trainer.conn.sent


def test_an_outside_team_on_the_left_is_placed_in_the_servers_frame():
    # our player on the right: the outside team defends x = -52.5 in the server's frame
    keeper = '((p "Opp" 1 goalie) -40 0 0 0 0 0)'
    g, trainer, _ = game(attack([], ["goal_r_1"], others=(keeper,), ball=(-30.0, 0.0),
                                me=(-20.0, 0.0, 180.0)), side="r",
                         rivals="external", rival_places=FAIR_PLACES, cycles=50)
    assert g.episode(0)[0].ending == "goal"
    assert "(move (player Opp 1) -51 0 0 0 0)" in trainer.conn.sent


# -- 7. the server's parameters, as the server reports them --------------------------------


def test_the_kickable_distance_is_the_servers_not_a_constant():
    params = "(server_param (ball_size 0.2) (kickable_margin 1.5) (use_offside 1) (half_time 300))"
    ptype = "(player_type (id 0) (player_size 0.3) (kickable_margin 1.5))"
    near = '((p "Opp" 2) 31.8 0 0 0 180 0)'  # 1.8 m from the ball: in reach of 2.0 m
    steps = attack([], [], others=(near,))
    g, _, _ = game(steps, player_steps=[[params, ptype]] + [[] for _ in steps[1:]], cycles=50)
    result, _ = g.episode(0)
    assert result.ending == "tackle"
    assert g.kickable == pytest.approx(2.0)
    assert g.run.server["use_offside"] == 1 and g.run.server["half_time"] == 300
    # ... and so are the ball's roll and the keeper's reach a shot is judged by
    physics = ("(server_param (ball_decay 0.9) (ball_speed_max 2.5) (catchable_area_l 1.5)"
               " (catchable_area_w 1.2))")
    g, _, _ = game(steps, player_steps=[[physics]] + [[] for _ in steps[1:]], cycles=1)
    assert g.episode(0)[0].ending == "timeout"
    assert (g.shot.ball_decay, g.shot.ball_speed) == (0.9, 2.5)
    assert g.shot.catch_reach == pytest.approx(math.hypot(1.5, 1.2 / 2))
    # with the server's default type, 1.8 m is out of reach
    g, _, _ = game(attack([], [], [], others=(near,)), cycles=3)
    assert g.episode(0)[0].ending == "timeout"

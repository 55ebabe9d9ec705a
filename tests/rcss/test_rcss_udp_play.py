"""``etkb rcss play`` end to end against a scripted server over UDP, as a user runs it.

Two stubs (:func:`stub.server`) stand for rcssserver's player port and, one above
it, its trainer port; each sends its script and waits for the client's ``(done)``
after every ``(think)``. The messages are written from the protocol: ``init`` as
the server answers a player (``(init r 1 before_kick_off)`` when the other team
connected first), ``see_global`` as upstream's coach serializer writes it (a
player's flags ``t``/``k``/``f``, then a card ``y``/``r``), the referee's play modes
as the trainer hears them (``(hear referee T kick_in_r)``). What the command wrote
(``results.json``) and what it said are checked, not the runner's insides.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from scripted import see_global
from stub import server

from etkb.cli import cli

TRAINER_INIT = [b"(init ok)\0", b"(ok eye on)\0", b"(ok ear on)\0"]
THINK = b"(think)\0"


def _steps(*events: list[str], others: tuple[str, ...] = (),
           ball: tuple[float, float] = (30.0, 0.0),
           me: tuple[float, float, float] = (20.0, 5.0, 0.0),
           world: str | None = None) -> list[list[str]]:
    """The trainer's datagrams of each step: the world before the placement, ``play_on``,
    then one step per entry of ``events`` (that step's calls). ``world`` replaces the
    see_global of the steps after the placement."""
    def seen(t: int) -> str:
        return world.replace("{t}", str(t)) if world else see_global(t, ball, me, *others)

    steps = [[see_global(0, ball, me, *others)],
             ["(hear referee 1 play_on)", seen(1)]]
    for t, calls in enumerate(events, start=2):
        steps.append([*(f"(hear referee {t} {c})" for c in calls), seen(t)])
    return steps


def play(tmp_path: Path, steps: list[list[str]], *args: str, side: str = "l",
         player_first: tuple[bytes, ...] = ()) -> tuple[object, dict | None, list[str]]:
    """Run ``etkb rcss play`` against the stubs; the CLI's result, its results.json
    (None if it wrote none) and what the trainer sent."""
    player_script = [f"(init {side} 1 before_kick_off)\0".encode(), *player_first]
    player_script += [THINK] * len(steps)
    trainer_script = list(TRAINER_INIT)
    for step in steps:
        trainer_script += [d.encode() + b"\0" for d in step] + [THINK]
    player, trainer = server(player_script, trainer_script, timeout=3.0)
    out = tmp_path / "out"
    try:
        result = CliRunner().invoke(cli, [
            "rcss", "play", "--port", str(player.port), "--episodes", "1",
            "--decider", "straight", "--no-replay", "--episode-seconds", "2",
            "--out", str(out), *args])
    finally:
        player.close()
        trainer.close()
    summary = json.loads((out / "results.json").read_text()) \
        if (out / "results.json").is_file() else None
    sent = [d.decode().rstrip("\0") for kind, d in trainer.received if kind == "dedicated"]
    return result, summary, sent


def _ending(summary: dict | None) -> str | None:
    assert summary is not None, "no results.json written"
    return summary["episodes_detail"][0]["ending"]


# -- 1. the side comes from init --------------------------------------------------------


def test_on_the_right_the_left_teams_goal_is_conceded_and_the_ball_placed_mirrored(tmp_path):
    # The other team connected first: the server puts us on the right. goal_l_1 is theirs.
    steps = _steps([], ["goal_l_1"], ball=(-30.0, 0.0), me=(-20.0, -5.0, 180.0))
    result, summary, sent = play(tmp_path, steps, side="r")
    assert result.exit_code == 0, result.output
    assert _ending(summary) == "conceded" and summary["goals"] == 0
    # The right team attacks x = -52.5: its ball goes on the left half of the server's frame.
    ball = next(c for c in sent if c.startswith("(move (ball)"))
    assert float(ball.split()[2]) < -5.0, ball


def test_on_the_left_the_left_teams_goal_is_ours(tmp_path):
    result, summary, _ = play(tmp_path, _steps([], ["goal_l_1"]))
    assert result.exit_code == 0, result.output
    assert _ending(summary) == "goal" and summary["goals"] == 1


# -- 2. every player of the other team is a rival; the keeper's catch ----------------------


def test_a_player_of_a_team_of_any_name_at_the_ball_wins_it(tmp_path):
    opponent = '((p "HELIOS_base" 2) 30.4 0.2 0 0 180 0)'  # 0.45 m from the ball
    result, summary, _ = play(tmp_path, _steps([], [], [], others=(opponent,)),
                              "--cycles", "3")
    assert _ending(summary) == "tackle", result.output


def test_the_keepers_catch_ends_the_episode_as_caught(tmp_path):
    keeper = '((p "HELIOS_base" 1 goalie) 50 0 0 0 180 0)'
    steps = _steps([], ["goalie_catch_ball_r", "free_kick_r"], [], others=(keeper,))
    result, summary, _ = play(tmp_path, steps, "--cycles", "10")
    assert _ending(summary) == "caught", result.output


# -- 3. a card does not blind the client; a stalled world fails the run ---------------------


def test_a_player_booked_during_the_episode_does_not_blind_the_client(tmp_path):
    # Charged with a foul and shown a yellow card after kick-off: from then on every
    # see_global carries "f y" after that player's numbers. The attack goes on, and
    # ends when its cycles are up, which only a client that reads those worlds knows.
    player = '((p "HELIOS_base" 4) 10 -30 0 0 180 0{})'
    clean = _steps([], others=(player.format(""),))
    booked = _steps([], [], [], [], others=(player.format(" f y"),))
    steps = clean[:3] + [["(hear referee 3 yellow_card_r_4)", *booked[3]]] + booked[4:]
    result, summary, _ = play(tmp_path, steps, "--cycles", "4")
    assert _ending(summary) == "timeout", result.output
    assert summary["episodes_detail"][0]["cycles"] == 4
    assert result.exit_code == 0 and summary["malformed_datagrams"] == 0


def test_a_world_that_stops_coming_fails_the_run_in_one_line(tmp_path):
    bad = '(see_global {t} ((b) 30 0 0 0) ((p "ETKB" 1) 20 5 0 0 0 0 q))'  # q: no flag
    steps = _steps(*([[]] * 40), world=bad)
    result, summary, _ = play(tmp_path, steps, "--cycles", "300")
    assert result.exit_code == 1, result.output
    assert _ending(summary) == "stalled"
    said = [ln for ln in result.output.splitlines() if ln.startswith("Error:")]
    assert len(said) == 1 and "malformed datagrams were dropped" in said[0], result.output
    assert "Traceback" not in result.output
    assert summary["failure"] == said[0].split(": ", 1)[1].split(": ", 1)[1]


def test_a_world_that_stops_changing_fails_the_run_with_the_stall(tmp_path):
    # after kick-off the server steps on, and sends the trainer no see_global any more
    steps = _steps()
    steps += [[] for _ in range(30)]
    result, summary, _ = play(tmp_path, steps, "--cycles", "300")
    assert result.exit_code == 1, result.output
    said = [ln for ln in result.output.splitlines() if ln.startswith("Error:")]
    assert said == ["Error: the run failed after 1 of 1 episode(s): episode 1 stalled: no new "
                    "world for 20 steps (0 of the trainer's datagrams dropped)"], result.output
    assert _ending(summary) == "stalled" and summary["malformed_datagrams"] == 0


# -- 4. the referee's calls end the episode with their own ending ----------------------------


@pytest.mark.parametrize(("call", "ending"), [
    ("kick_in_r", "kick_in"), ("corner_kick_l", "corner_kick"), ("goal_kick_r", "goal_kick"),
    ("offside_l", "offside"), ("foul_charge_r", "foul"), ("back_pass_l", "back_pass"),
    ("drop_ball", "drop_ball"),
])
def test_a_referees_call_ends_the_episode_with_its_ending(tmp_path, call, ending):
    # the referee has put the ball back on the touchline (y = 34): in, not out
    result, summary, _ = play(tmp_path, _steps([], [call], [], ball=(30.0, 34.0)),
                              "--cycles", "10")
    assert _ending(summary) == ending, result.output


# -- 5. an outside team -------------------------------------------------------------------


def test_an_outside_team_is_placed_fairly_or_left_and_the_command_says_which(tmp_path):
    keeper = '((p "HELIOS_base" 1 goalie) 40 20 0 0 0 0)'  # where the last episode left it
    steps = _steps([], ["goal_l_1"], others=(keeper,))
    result, summary, sent = play(tmp_path, steps, "--rivals", "external")
    assert result.exit_code == 0, result.output
    assert "(move (player HELIOS_base 1) 51 0 180 0 0)" in sent
    assert "placed at each kick-off (fair places)" in result.output
    result, summary, sent = play(tmp_path / "2", steps, "--rivals", "external",
                                 "--rival-places", "leave")
    assert not [c for c in sent if c.startswith("(move (player HELIOS")]
    assert "left where they stand" in result.output
    assert summary["episodes_detail"][0]["start"]["rivals"][0]["placed"] is False


# -- 7. what the server reports is read, not assumed -------------------------------------------


def test_the_kickable_distance_is_the_one_the_server_reports(tmp_path):
    params = (b"(server_param (ball_size 0.2) (kickable_margin 1.5) (use_offside 1))\0",
              b"(player_type (id 0) (player_size 0.3) (kickable_margin 1.5))\0")
    near = '((p "Rivals" 2) 31.8 0 0 0 180 0)'  # 1.8 m from the ball: within 2.0 m, not 1.085
    steps = _steps([], [], [], others=(near,))
    result, summary, _ = play(tmp_path, steps, "--cycles", "3", player_first=params)
    assert _ending(summary) == "tackle", result.output
    assert summary["server"]["use_offside"] == 1  # reported as the server gave it
    result, summary, _ = play(tmp_path / "2", steps, "--cycles", "3")
    assert _ending(summary) == "timeout", result.output


def test_with_no_server_at_the_port_the_command_says_what_to_check_in_one_line(tmp_path):
    # Ports bound but silent, as when nothing of rcssserver's listens there.
    player, trainer = server([], [], timeout=0.5)
    try:
        result = CliRunner().invoke(cli, [
            "rcss", "play", "--port", str(player.port), "--episodes", "1", "--decider",
            "straight", "--out", str(tmp_path / "out")])
    finally:
        player.close()
        trainer.close()
    assert result.exit_code == 1 and isinstance(result.exception, SystemExit), result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "no answer from the server" in lines[0], result.output
    assert "is an rcssserver running in synch mode with server::coach=true" in lines[0]
    assert not (tmp_path / "out" / "results.json").exists()

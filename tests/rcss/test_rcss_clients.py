"""The player and trainer clients against a UDP stub replaying the recorded sessions."""

from __future__ import annotations

import pytest
from stub import Stub
from transcripts import datagram, records

from etkb.rcss import protocol as P
from etkb.rcss.player import Player, check_team, check_version
from etkb.rcss.trainer import Trainer
from etkb.rcss.transport import Connection, ServerGone


def _script(name: str, conn: str) -> tuple[list[bytes], list[list[str]]]:
    """The server's datagrams to ``conn`` and, per ``think``, the commands the client sent."""
    recs = [r for r in records(name) if r["conn"] == conn and "msg" in r]
    script = [datagram(r) for r in recs if r["dir"] == "recv"]
    per_think: list[list[str]] = []
    current: list[str] = []
    seen_init = False
    for r in recs:
        if r["dir"] == "send":
            if not seen_init:
                seen_init = True  # the init itself
            elif r["msg"] == "(done)":
                per_think.append(current)
                current = []
            elif r["msg"] not in ("(bye)", "(synch_see)"):
                current.append(r["msg"])
    # End the script at the last think the recorded client answered (a trainer's
    # recording goes on past its bye).
    thinks = [i for i, d in enumerate(script) if d == b"(think)\0"]
    if len(thinks) > len(per_think):
        script = script[:thinks[len(per_think) - 1] + 1]
    return script, per_think


def test_the_player_plays_a_whole_recorded_episode_through_the_udp_stub():
    script, commands = _script("episode_v15_nonoise.player.jsonl", "player")
    stub = Stub(script).start()
    player = Player("PyKB", port=stub.port)
    try:
        init = player.connect(timeout=5)
        assert init == P.Init("l", 1, "before_kick_off")
        goals = []
        for step in commands:
            assert player.pump(5), "the stub stopped before the recorded episode's end"
            goals += [(h.time, h.mode) for h in player.state.hears if h.mode == "goal_l_1"]
            for c in step:
                player.command(c)
            player.done()
        player.bye()
    finally:
        stub.close()
    assert stub.finished, stub.error
    assert goals and goals[0] == (70, "goal_l_1")
    assert player.state.thinks == len(commands) == 128
    assert len(player.state.player_types) == 18
    assert player.state.server_param["synch_mode"] == 1
    # Everything after init went to the reply's new port, none to the well-known one.
    kinds = [k for k, _ in stub.received]
    assert kinds[0] == "init" and "init" not in kinds[1:]
    sent = [d for _, d in stub.received[1:]]
    assert sent.count(b"(done)\0") == 128
    assert sent[0] == b"(synch_see)\0"
    assert b"(kick 100 -71.1)\0" in sent
    assert sent[-1] == b"(bye)\0"
    assert player.conn.errors == [] and player.conn.malformed == 0


def test_the_trainer_connects_and_sees_the_goal_through_the_udp_stub():
    script, commands = _script("episode_v15_nonoise.trainer.jsonl", "trainer")
    stub = Stub(script).start()
    trainer = Trainer(port=stub.port)
    try:
        trainer.connect(timeout=5)
        balls = []
        modes = []
        for step in commands:
            assert trainer.pump(5)
            modes += [h.mode for h in trainer.hears if h.mode]
            if trainer.world is not None and trainer.world.ball is not None:
                balls.append((trainer.world.time, trainer.world.ball.x))
            for c in step:
                trainer.conn.send(c)
            trainer.done()
    finally:
        trainer.bye()
        stub.close()
    assert stub.finished, stub.error
    assert "goal_l_1" in modes and "kick_off_r" in modes
    assert max(x for _, x in balls) > 52.5
    assert trainer.play_mode == "kick_off_r"


def test_error_replies_are_counted_with_the_commands_that_caused_them():
    recs = [r for r in records("errors_v15.jsonl") if r["conn"] == "trainer" and "msg" in r]
    script = [datagram(r) for r in recs if r["dir"] == "recv"]
    stub = Stub(script[:3] + [b"(error illegal_mode)\0", b"(think)\0"]).start()
    trainer = Trainer(port=stub.port)
    try:
        trainer.connect(timeout=5)
        trainer.conn.send("(change_mode nonsense)")
        assert trainer.pump(5)
        trainer.done()
    finally:
        trainer.bye()
        stub.close()
    assert trainer.conn.errors == [("(change_mode nonsense)", "illegal_mode")]


def test_a_refused_init_is_a_connection_error():
    stub = Stub([b"(error no_more_player_or_goalie_or_illegal_client_version)\0"]).start()
    player = Player("PyKB", port=stub.port)
    try:
        with pytest.raises(ConnectionError, match="no_more_player"):
            player.connect(timeout=5)
    finally:
        player.bye()
        stub.close()


def test_a_malformed_datagram_is_counted_and_skipped():
    stub = Stub([b"(init l 1 before_kick_off)\0", b"(see 3 ((f c) 1\0", b"\xff\0",
                 b"(think)\0"]).start()
    player = Player("PyKB", port=stub.port)
    try:
        player.connect(timeout=5)
        assert player.pump(5)
        player.done()
    finally:
        player.bye()
        stub.close()
    assert player.conn.malformed == 2


def test_silence_is_server_gone():
    conn = Connection("127.0.0.1", 9)  # discard: nothing answers
    try:
        conn.send("(init PyKB (version 15))")
        with pytest.raises((ServerGone, ConnectionError)):
            conn.wait_for(lambda m: True, 0.2)
    finally:
        conn.close()


@pytest.mark.parametrize("bad", [("version", 14), ("version", "15"), ("team", ""),
                                 ("team", "a b"), ("team", "x" * 16)])
def test_bad_arguments_are_value_errors_naming_them(bad):
    name, value = bad
    with pytest.raises(ValueError, match=name):
        check_version(value) if name == "version" else check_team(value)


def test_bad_host_and_port_are_value_errors():
    with pytest.raises(ValueError, match="port"):
        Connection("127.0.0.1", 0)
    with pytest.raises(ValueError, match="host"):
        Connection("", 6000)
    with pytest.raises(ValueError, match="mode"):
        Trainer().change_mode("nonsense")

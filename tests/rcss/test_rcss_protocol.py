"""The protocol parser on every datagram the real server sent, and on malformed ones."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from transcripts import FILES, TRANSCRIPTS, datagram, records

from etkb.rcss import protocol as P


@pytest.mark.parametrize("name", FILES)
def test_every_server_datagram_parses_to_a_known_message(name):
    received = [r for r in records(name) if r["dir"] == "recv" and "msg" in r]
    assert received
    for r in received:
        m = P.parse(datagram(r))
        assert not isinstance(m, P.Unknown), r["msg"][:80]
        if r["msg"].startswith(("(see ", "(sense_body ", "(see_global ")):
            assert m.time == r["cycle"]


def test_the_handshake_and_its_parameters():
    recs = records("episode_v15_nonoise.player.jsonl")
    msgs = [P.parse(datagram(r)) for r in recs if r["dir"] == "recv" and "msg" in r]
    init = msgs[0]
    assert init == P.Init("l", 1, "before_kick_off")
    sp = next(m for m in msgs if isinstance(m, P.ServerParam))
    assert sp.params["goal_width"] == 14.02
    assert sp.params["synch_mode"] == 1
    assert sp.params["game_log_dir"] == "./"
    assert len(sp.params) == 188
    types = [m for m in msgs if isinstance(m, P.PlayerType)]
    assert [t.id for t in types] == list(range(18))
    assert types[0].params["kickable_margin"] == 0.7


def test_v19_has_more_parameters_and_sense_body_fields():
    msgs = [P.parse(datagram(r)) for r in records("session_v19.player.jsonl")
            if r["dir"] == "recv" and "msg" in r]
    sp = next(m for m in msgs if isinstance(m, P.ServerParam))
    assert len(sp.params) == 200
    assert "max_catch_angle" in sp.params
    pt = next(m for m in msgs if isinstance(m, P.PlayerType))
    assert len(pt.params) == 29  # 30 fields, id apart
    body = next(m for m in msgs if isinstance(m, P.SenseBody))
    assert body.fields["focus_point"] == (0, 0)
    assert body.count("change_focus") == 0
    assert body.fields["tackle"] == {"expires": (0,), "count": (0,)}
    assert body.stamina == 8000
    sees = [m for m in msgs if isinstance(m, P.See)]
    centre = [o for s in sees for o in s.objects if o.kind == "flag" and o.name == ("c",)]
    assert any(o.dist is not None and not o.dist.is_integer() and o.dist != round(o.dist, 1)
               for o in centre)  # gaussian_see: unquantised distances


def test_see_shapes():
    m = P.parse(b'(see 5 ((f c) 10 0 0 0) ((p "PyKB" 2) 31.5 -20 0 0 -90 0) '
                b'((p "PyKB") 44.7 3) ((p) 60 -4) ((B) 0.4 41) ((l r) 62.4 -89) ((b) 9 1 -0 0))\0')
    assert isinstance(m, P.See)
    kinds = [(o.kind, o.name, o.dist, o.direction) for o in m.objects]
    assert kinds[:4] == [("flag", ("c",), 10.0, 0.0), ("player", ('"PyKB"', "2"), 31.5, -20.0),
                         ("player", ('"PyKB"',), 44.7, 3.0), ("player", (), 60.0, -4.0)]
    p2 = m.objects[1]
    assert (p2.team, p2.unum, p2.body, p2.head) == ("PyKB", 2, -90.0, 0.0)
    assert m.objects[4].behind and m.objects[4].kind == "ball"
    assert m.objects[5].kind == "line"
    assert m.ball is m.objects[4]


def test_see_global_with_exponent_floats():
    recs = records("episode_v15_nonoise.trainer.jsonl")
    seen = [r for r in recs if "e-" in r.get("msg", "") and r["msg"].startswith("(see_global")]
    assert seen
    for r in seen:
        m = P.parse(datagram(r))
        assert isinstance(m, P.SeeGlobal)
        assert m.ball is not None and m.player("PyKB", 1) is not None
    goal = next(P.parse(datagram(r)) for r in recs
                if r.get("msg", "").startswith("(see_global 70 "))
    assert goal.ball.x > 52.5 + 0.085
    assert goal.goals["r"] == P.GlobalObject(52.5, 0.0)


def test_trainer_replies_ending_in_newline():
    texts = {r["msg"] for r in records("errors_v15.jsonl") if r["dir"] == "recv"
             and r.get("msg", "").endswith("\n")}
    assert texts == {"(ok team_names (team l PyKB))\n", "(ok recover)\n"}
    assert P.parse(b"(ok recover)\n\0") == P.Ok("recover", ())
    ok = P.parse(b"(ok team_names (team l PyKB))\n\0")
    assert ok == P.Ok("team_names", (["team", "l", "PyKB"],))


def test_hear_in_the_player_and_the_trainer_orders():
    assert P.parse(b"(hear 70 referee goal_l_1)\0").mode == "goal_l_1"
    t = P.parse(b"(hear referee 70 goal_l_1)\0")
    assert (t.time, t.sender, t.mode) == (70, "referee", "goal_l_1")
    mate = P.parse(b'(hear 31 -5 our 2 "hello")\0')
    assert (mate.sender, mate.unum, mate.direction, mate.message) == ("our", 2, -5.0, "hello")
    me = P.parse(b'(hear 34 self "go")\0')
    assert (me.sender, me.message) == ("self", "go")
    coach = P.parse(b'(hear 0 coach "hello")\0')
    assert (coach.sender, coach.mode) == ("coach", None)
    seen_by_trainer = P.parse(b'(hear 30 (p "PyKB" 2) "hello")\0')
    assert (seen_by_trainer.sender, seen_by_trainer.team, seen_by_trainer.unum) == \
        ("player", "PyKB", 2)
    own = P.parse(b'(hear 13 referee "hi")\0')
    assert (own.sender, own.message) == ("referee", "hi")


def test_ok_look_is_the_ground_truth_and_other_oks_keep_their_arguments():
    m = P.parse(b'(ok look 3 ((g r) 52.5 0) ((g l) -52.5 0) ((b) 2.8236 0 0.830584 0) '
                b'((p "PyKB" 1) -10 0 0 0 90 90))\0')
    assert isinstance(m, P.SeeGlobal) and m.time == 3 and m.ball.vx == 0.830584
    assert P.parse(b"(ok check_ball 0 in_field)\0") == P.Ok("check_ball", ("0", "in_field"))


def test_old_protocol_sense_body_and_other_messages():
    body = P.parse(b"(sense_body 0 (view_mode high normal) (stamina 8000 1) (speed 0) "
                   b"(head_angle 0) (kick 0))\0")
    assert body.speed == (0.0, 0.0) and body.count("kick") == 0
    assert P.parse(b"(change_player_type 1 3)\0") == P.ChangePlayerType(1, 3)
    assert P.parse(b"(score 0 0 0)\0") == P.Score(0, 0, 0)
    assert P.parse(b"(reconnect l before_kick_off)\0") == P.Reconnect("l", "before_kick_off")
    assert P.parse(b"(think)\0") == P.Think()
    assert P.parse(b"(init ok)\0") == P.Init(None, None, None)
    assert P.parse(b"(fullstate 3 (pmode play_on))\0") == \
        P.Unknown("fullstate", ("3", ["pmode", "play_on"]))


def test_every_error_reply_of_the_error_session_is_recognised():
    path = TRANSCRIPTS / "errors_v15.summary.jsonl"
    if not path.is_file():
        pytest.skip("errors_v15.summary.jsonl not found beside the repository")
    replies = [json.loads(line) for line in path.open(encoding="utf-8")]
    errors = {}
    for entry in replies:
        for reply in entry.get("replies", []):
            if reply.startswith("<"):
                continue  # the summary's marker for an init burst, not a datagram
            m = P.parse(reply.encode() + b"\0")
            if reply.startswith("(error"):
                assert isinstance(m, P.ErrorReply)
                errors[m.text] = errors.get(m.text, 0) + 1
            elif reply.startswith("(warning"):
                assert isinstance(m, P.WarningReply)
    assert set(errors) >= {
        "illegal_command_form", "unknown_command", "illegal_teamname",
        "no_more_player_or_goalie_or_illegal_client_version", "already_have_offline_coach",
        "illegal_object_form", "illegal_mode", "out_of_range_player_type",
    }


BAD = [
    b"", b"\0", b"(dash 100", b"dash 100\0", b"()", b"(see 5 ((f c) 10 0 0 0)", b"(see x)\0",
    b"(see 5 ((f c) ten 0))\0", b"(see 5 ((z q) 1 2))\0", b"(see 5 (f c) 1)\0",
    b"(see_global 1 ((b) 1 2))\0", b"(sense_body)\0", b"(hear 1 2)\0",
    b'(hear 1 -5 their 2 "x")\0', b"(init l one play_on)\0", b"(init x 1 play_on)\0",
    b"(error)\0", b"(think now)\0", b"(ok)\0", b"(think)(think)\0", b"(think))\0",
    b'(hear 1 self "open)\0', b"\xff\xfe(think)\0", b"(th\0ink)\0", b"((think))\0",
    b"(score 1 2)\0", b"(player_type (speed 1))\0", b"(server_param (a 1 2))\0",
    b"(see 5 ((f c) 1 2 3))\0", b"(see_global 1 ((p \"A\" 1) 1 2 3))\0",
]


@pytest.mark.parametrize("raw", BAD)
def test_malformed_datagrams_give_a_protocol_error(raw):
    with pytest.raises(P.ProtocolError, match="malformed") as info:
        P.parse(raw)
    assert isinstance(info.value, ValueError)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=200) | st.text(alphabet='()" -.0123456789abeps\n', max_size=80))
def test_arbitrary_datagrams_parse_or_raise_a_protocol_error(raw):
    try:
        P.parse(raw)
    except P.ProtocolError:
        pass


def test_skipped_kinds_are_checked_for_their_shape_only():
    skip = frozenset({"see", "sense_body"})
    m = P.parse(b"(see 3 ((b) 1 2) ((f c) 3 4))\0", skip)
    assert m == P.Skipped("see", "(see 3 ((b) 1 2) ((f c) 3 4))")
    assert isinstance(P.parse(b"(see_global 3 ((b) 1 2 0 0))\0", skip), P.SeeGlobal)
    assert isinstance(P.parse(b"(sense_body 3 (stamina 1 2))\0", skip), P.Skipped)
    with pytest.raises(P.ProtocolError, match="unbalanced"):
        P.parse(b"(see 3 ((b) 1 2)\0", skip)
    for r in records("episode_v15_nonoise.player.jsonl"):
        if r["dir"] == "recv" and "msg" in r and r["msg"].startswith(("(see ", "(sense_body ")):
            assert isinstance(P.parse(datagram(r), skip), P.Skipped)


# -- what upstream's coach serializer sends (serializercoachstdv14.cpp) ----------------

def test_every_flag_of_a_booked_player_is_read():
    # serializeVisualPlayer: the numbers, then t | k | f, then r | y
    m = P.parse(b'(see_global 90 ((b) 10 2 0 0) ((p "ETKB" 1) 9 2 0 0 45 0 y)'
                b' ((p "Opp" 1 goalie) 50 0 0 0 180 0 k r) ((p "Opp" 2) 30 1 0 0 0 0 f y)'
                b' ((p "Opp" 3) 31 1 0 0 0 0 12 t r) ((p "Opp" 4) 32 1 0 0 0 0 f))\0')
    assert isinstance(m, P.SeeGlobal) and len(m.players) == 5
    assert [(p.action, p.card) for p in m.players] == [
        (None, "y"), ("k", "r"), ("f", "y"), ("t", "r"), ("f", None)]
    assert m.players[3].point == 12
    # ... and in a player's own see
    see = P.parse(b'(see 5 ((p "Opp" 2) 10 20 0 0 90 0 t y) ((b) 3 4))\0')
    assert (see.objects[0].action, see.objects[0].card, see.objects[0].head) == ("t", "y", 0)


@pytest.mark.parametrize("raw", [
    b'(see_global 1 ((p "A" 1) 1 2 0 0 0 0 y k))\0',   # the card comes after the action
    b'(see_global 1 ((p "A" 1) 1 2 0 0 0 0 y y))\0',
    b'(see_global 1 ((p "A" 1) 1 2 0 0 0 0 q))\0',
])
def test_flags_out_of_order_or_unknown_are_protocol_errors(raw):
    with pytest.raises(P.ProtocolError):
        P.parse(raw)


@pytest.mark.parametrize("depth", [P.MAX_DEPTH + 1, 5000, 100_000])
def test_deep_nesting_is_a_protocol_error_not_a_recursion_error(depth):
    for head in (b"sense_body 1 ", b"see 1 ", b"ok look 1 ", b"hear 1 self "):
        raw = b"(" + head + b"(x " * depth + b")" * depth + b")\0"
        with pytest.raises(P.ProtocolError, match="nested"):
            P.parse(raw)
        # a kind the caller skips is checked for its shape only, never built into a tree
        skipped = head.split()[0] in (b"see", b"sense_body")
        if skipped:
            assert isinstance(P.parse(raw, frozenset({"see", "sense_body"})), P.Skipped)
        else:
            with pytest.raises(P.ProtocolError, match="nested"):
                P.parse(raw, frozenset({"see", "sense_body"}))


@settings(max_examples=200, deadline=None)
@given(st.recursive(st.sampled_from(["1", "-0.5", "x", '"t"', "k", "y", "goalie"]),
                    lambda kids: st.lists(kids, max_size=4), max_leaves=60),
       st.sampled_from(["see", "see_global", "sense_body", "hear", "ok", "init", "score",
                        "server_param", "player_type", "change_player_type", "think"]))
def test_any_nesting_of_any_kind_parses_or_raises_a_protocol_error(body, head):
    def show(x):
        return x if isinstance(x, str) else "(" + " ".join(show(c) for c in x) + ")"
    raw = f"({head} {show(body)})"
    try:
        P.parse(raw)
        P.parse(raw, frozenset({"see", "sense_body"}))
    except P.ProtocolError:
        pass

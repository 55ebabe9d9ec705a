"""The protocol parser against numbers no server sends: player 0, 12 or 99, a negative
cycle. Each case is a message recorded from rcssserver (tests/rcss/transcripts.py) with
one number changed, or, for the shapes no transcript holds, written as the server
would; each must be a :class:`~etkb.rcss.protocol.ProtocolError` saying which number
and why, and the same message with a number in range must parse.
"""

from __future__ import annotations

import re

import pytest

from etkb.rcss import protocol as P
from tests.rcss.transcripts import FILES, TRANSCRIPTS, records

# (kind, where the number stands in a recorded message, the word the error uses)
FIELDS = [
    ("init", r"^\(init [lr] (\d+)", "init reply", "unum"),
    ("see", r"^\(see (\d+)", "see", "time"),
    ("see", r'\(p "[^"]+" (\d+)', "see", "unum"),
    ("see_global", r"^\(see_global (\d+)", "see_global", "time"),
    ("see_global", r'\(p "[^"]+" (\d+)', "see_global", "unum"),
    ("ok look", r"^\(ok look (\d+)", "ok look", "time"),
    ("ok look", r'\(p "[^"]+" (\d+)', "ok look", "unum"),
    ("sense_body", r"^\(sense_body (\d+)", "sense_body", "time"),
    ("hear", r"^\(hear (\d+)", "hear", "time"),
    ("hear", r"^\(hear \d+ -?[\d.]+ our (\d+)", "hear", "unum"),
    ("score", r"^\(score (\d+)", "score", "time"),
    ("change_player_type", r"^\(change_player_type (\d+)", "change_player_type", "unum"),
]
BAD = {"unum": ["0", "99", "12", "-1", "100000"], "time": ["-1", "-100", "-1.0"]}
GOOD = {"unum": ["1", "11"], "time": ["0", "6000"]}
WRITTEN = [  # shapes of the trainer and the referee, as the server prints them
    ('(hear 5 (p "PyKB" {}) "hi")', "hear", "unum"),
    ("(hear referee {} play_on)", "hear", "time"),
    ('(see_global {} ((b) 0 0 0 0))', "see_global", "time"),
    ("(change_player_type {} 3)", "change_player_type", "unum"),
    ("(init r {} before_kick_off)", "init reply", "unum"),
]


def _recorded() -> dict[tuple[str, str], str]:
    """For each field, the first message a server sent that holds it (none without the
    recorded transcripts: this runs at collection, where ``records`` cannot skip)."""
    found: dict[tuple[str, str], str] = {}
    for name in FILES:
        if not (TRANSCRIPTS / name).is_file():
            continue
        for record in records(name):
            msg = record.get("msg")
            if record.get("dir") != "recv" or not isinstance(msg, str):
                continue
            for kind, pattern, _, _ in FIELDS:
                head = "(" + kind + " "
                if (kind, pattern) not in found and msg.startswith(head) \
                        and re.search(pattern, msg):
                    found[kind, pattern] = msg
    return found


def _cases(values: dict[str, list[str]]) -> list[tuple[str, str, str, str, str]]:
    """(id, message, the error's kind word, the field, the value) for every value."""
    recorded = _recorded()
    out = []
    for kind, pattern, says, field in FIELDS:
        msg = recorded.get((kind, pattern))
        if msg is None:
            continue
        match = re.search(pattern, msg)
        assert match is not None
        for value in values[field]:
            changed = msg[:match.start(1)] + value + msg[match.end(1):]
            out.append((f"{kind}-{field}-{value}", changed, says, field, value))
    for shape, says, field in WRITTEN:
        for value in values[field]:
            out.append((f"written-{shape.split()[0][1:]}-{field}-{value}", shape.format(value),
                        says, field, value))
    return out


def _refusal(says: str, field: str, value: str) -> str:
    number = str(int(float(value)))
    if field == "time":
        return (rf"^malformed {says}: time {re.escape(number)} is negative \(the server's "
                rf"cycles count from 0\)$")
    return rf"^malformed {says}: player number {re.escape(number)} is not one of 1 to 11$"


def test_the_recorded_transcripts_hold_every_field_the_corpus_changes():
    recorded = _recorded()
    if not recorded:
        pytest.skip("no recorded transcripts")
    assert {k for k, _ in recorded} == {kind for kind, *_ in FIELDS}, sorted(recorded)


@pytest.mark.parametrize(("message", "says", "field", "value"),
                         [c[1:] for c in _cases(BAD)], ids=[c[0] for c in _cases(BAD)])
def test_a_player_number_out_of_1_to_11_or_a_negative_time_is_a_protocol_error(
        message, says, field, value):
    with pytest.raises(P.ProtocolError) as raised:
        P.parse(message.encode() + b"\0")
    assert re.search(_refusal(says, field, value), str(raised.value)), str(raised.value)


@pytest.mark.parametrize(("message", "says", "field", "value"),
                         [c[1:] for c in _cases(GOOD)], ids=[c[0] for c in _cases(GOOD)])
def test_the_same_messages_with_numbers_in_range_parse(message, says, field, value):
    assert not isinstance(P.parse(message.encode() + b"\0"), P.Unknown)

"""A rule's pass in the own match: the striker kicks the ball to the teammate it names."""

from __future__ import annotations

from etkb.engine.core import Engine
from etkb.field import DEFAULT_FIELD
from etkb.lang.parser import parse_rule_file
from etkb.match.play import match_pitch
from etkb.match.sim import Match, MatchConfig
from etkb.policy.deciders import EngineDecider

BALL, MATE = 14, 6
RULES = "".join(f"rule: robot {r} ball {BALL} teammates {MATE} -> {BALL}>{MATE}\n"
                for r in (BALL, *sorted(DEFAULT_FIELD.neighbours(BALL))))


def _match() -> Match:
    engine = Engine.from_rule_file(parse_rule_file(RULES))
    config = MatchConfig(ticks=200, rivals=(), teammates=1)
    m = Match([EngineDecider(engine), EngineDecider(engine)], seed=7000, config=config)
    m.step()  # the kick-off; then the situation of the test
    pitch = match_pitch(DEFAULT_FIELD)
    striker, mate = m.ours
    striker.x, striker.y = pitch.centre(BALL)
    mate.x, mate.y = pitch.centre(MATE)
    m.ball.x, m.ball.y = striker.x + 0.5, striker.y
    m.ball.vx = m.ball.vy = 0.0
    m.ball.owner = 0
    return m


def test_a_pass_step_kicks_the_ball_to_the_teammate_who_takes_it():
    m = _match()
    first = m.step()
    assert first is not None
    d = first["decisions"][0]
    assert d["kind"] == "pass" and d["ball_to"] == MATE
    assert "pass to mate 1" in first["events"]
    assert d["action"] == f"passes to mate 1 on home {MATE}"
    for _ in range(60):
        record = m.step()
        assert record is not None
        if m.ball.owner == 1:
            break
    assert m.ball.owner == 1, "the teammate never took the pass"
    assert "mate 1 has the ball" in record["events"]


def test_without_the_teammate_on_its_home_the_rule_does_not_hold():
    m = _match()
    m.ours[1].x, m.ours[1].y = match_pitch(DEFAULT_FIELD).centre(16)
    record = m.step()
    assert record is not None
    assert record["decisions"][0]["kind"] == "hold"  # no rule without a teammate on 6

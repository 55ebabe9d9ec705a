"""A 10 x 7 field (70 homes, past a 64-bit mask) end to end: learn, rules, KB, engine, match."""

from __future__ import annotations

import pytest

from etkb.decide.learning import LearningDecider
from etkb.engine.core import Engine
from etkb.field import Field
from etkb.kb.store import KnowledgeBase
from etkb.lang.syntax import Rule, RuleFile
from etkb.learner.algorithm.compress import compress, learned_traces, rule_file
from etkb.learner.algorithm.mdp import HalfFieldMDP
from etkb.learner.synthesis.solve import solve
from etkb.mapping.geometry import HalfField
from etkb.match.play import play_match
from etkb.match.sim import MatchConfig

FIELD = Field(10, 7)


@pytest.fixture(scope="module")
def kb(tmp_path_factory):
    mdp = HalfFieldMDP(FIELD)
    rf = rule_file(compress(learned_traces(mdp, solve(mdp))), FIELD, ("10 x 7, learned",))
    # Leave out the rows for robot 70 and ball 58: the match's learner fills them in.
    kept = tuple(e for e in rf.entries if not (isinstance(e, Rule) and e.condition.robot == 70
                                               and 58 in e.condition.balls))
    with KnowledgeBase(tmp_path_factory.mktemp("kb") / "kb.sqlite", field=FIELD) as kb:
        report = kb.import_file(RuleFile(kept))  # linted: learned rules are clean on any field
        assert report.added == len(rf.rules) - 1 > 1000
        yield kb


def test_the_engine_decides_every_condition_of_a_10x7_field(kb):
    engine = Engine.from_kb(kb)
    assert engine.field.size == 70
    pairs = [(r, b) for r in FIELD.homes for b in FIELD.homes if r != b]
    missing = {(r, b) for r, b in pairs if not engine.decide(r, b).legal}
    assert (70, 58) in missing and all(r == 70 for r, _ in missing)
    # Homes past the 64th take part in occupancy like any other.
    free = engine.decide(67, 45)
    blocked = engine.decide(67, 45, [free.robot_to])
    assert blocked.robot_to != free.robot_to and free.robot_to in FIELD.neighbours(67)


def test_a_match_on_a_10x7_field_plays_and_learns_on_a_miss(kb):
    config = MatchConfig(pitch=HalfField(grid=FIELD, goal_width=12.0), ticks=600)
    decider = LearningDecider(kb)
    run = play_match(0, decider="kb", config=config, source=decider, record=False)
    assert run.result.decisions == 600 and run.result.attacks > 0 and run.result.goals > 0
    # Robot 70 (past the 64th home) with ball 58 has no rule: a miss, learned and kept.
    robot, ball, occupied = 70, 58, [69]
    before = len(kb)
    d = decider.decide(robot, ball, occupied)
    assert d.legal and d.robot_to in FIELD.neighbours(robot) - {69} and len(kb) == before + 1
    assert decider.events[-1].reason == "no rule" and d.ref == decider.events[-1].rule_id
    assert d.rule == kb.get(d.ref).rule
    # The engine kept up to date rule by rule decides as one built afresh from the KB.
    fresh = Engine(Engine.from_kb(kb).rules, FIELD)
    assert fresh.decide(robot, ball, occupied).rule == d.rule


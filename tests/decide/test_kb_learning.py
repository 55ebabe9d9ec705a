"""Learning on a miss: hits answered from the KB, misses learned, checked, stored, reused."""

import pytest

from etkb.decide.learning import LearningDecider, learning_condition
from etkb.kb.store import KnowledgeBase
from etkb.lang.lint import lint_text
from etkb.lang.paper import paper_rules_path
from etkb.lang.parser import parse_rule_file


@pytest.fixture
def kb(tmp_path):
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        kb.import_file(paper_rules_path())
        yield kb


def test_a_hit_is_answered_from_the_kb_without_learning(kb):
    calls = []
    decider = LearningDecider(kb, learn=lambda *a, **k: calls.append(a))
    d = decider.decide(1, 12, occupied=[2])
    assert d.robot_to == 6 and d.rule_id == 3 and calls == []
    assert decider.counters() == {"hits": 1, "misses": 0, "learned": 0, "unlearnable": 0}


def test_a_condition_the_tables_lack_is_learned_stored_and_then_a_hit(kb):
    decider = LearningDecider(kb)
    d = decider.decide(1, 16)
    assert d.legal and d.rule is not None and d.rule.condition.occupied == ()
    assert len(kb) == 212 and decider.counters()["learned"] == 1
    again = decider.decide(1, 16)
    assert again.rule == d.rule and decider.hits == 1 and len(kb) == 212
    stored = kb.get(d.ref)
    assert stored.source.kind == "learned" and stored.source.algorithm == "value-iteration"
    assert stored.q_values is not None and len(stored.q_values) == len(d.rule.trace.ranked())


def test_a_rule_learned_under_obstacles_is_conditioned_on_the_occupied_candidates(kb):
    decider = LearningDecider(kb)
    d = decider.decide(1, 16, occupied=[6, 11])  # 6 is a neighbour of 1, 11 is not
    assert d.rule.condition.occupied == (6,)
    assert d.robot_to != 6
    # Without 6 occupied the learned rule does not apply: a second rule is learned.
    general = decider.decide(1, 16)
    assert general.rule.condition.occupied == () and len(kb) == 213


def test_learning_condition_uses_the_balls_neighbours_when_dribbling(kb):
    c = learning_condition(kb.field, 10, 14, occupied=[13, 1, 9])
    assert c.occupied == (9, 13) and c.balls == (14,)


def test_a_layout_that_boxes_the_robot_in_is_a_miss_nothing_can_learn(kb):
    decider = LearningDecider(kb)
    d = decider.decide(1, 12, occupied=[2, 5, 6])  # every listed home of row 3
    assert not d.legal and len(kb) == 211
    assert decider.events[-1].reason == "blocked" and decider.events[-1].outcome == "unlearnable"


def test_a_blocked_rule_is_relearned_with_the_layout_as_its_condition(tmp_path):
    # An expert rule that lists only part of the robot's moves.
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        kb.import_file(parse_rule_file("rule: robot 6 ball 16 -> [10-11]\n"), lint=False)
        decider = LearningDecider(kb)
        d = decider.decide(6, 16, occupied=[10, 11, 1])
        assert d.legal and d.robot_to in (2, 3, 5, 7, 9)
        assert d.rule.condition.occupied == (1, 10, 11)
        assert decider.events[-1].reason == "blocked" and len(kb) == 2


def test_learned_rules_lint_clean_and_export_and_reimport_identically(kb, tmp_path):
    decider = LearningDecider(kb)
    assert decider.decide(1, 16, occupied=[6]).rule.condition.occupied == (6,)
    uncovered = [(1, 15), (1, 16), (4, 9), (4, 13), (10, 14), (13, 4), (13, 11), (16, 1),
                 (16, 2), (16, 3)]
    for robot, ball in uncovered:
        assert decider.decide(robot, ball).legal
    assert decider.learned == 11 and kb.stats()["covered"] == 240
    text = kb.export(tmp_path / "all.etr")
    learned = [line for line in text.splitlines() if line.startswith("rule:")]
    assert len(learned) == 11
    errors = [d for d in lint_text(text) if d.severity == "error"]
    assert errors == []
    with KnowledgeBase(tmp_path / "again.sqlite") as again:
        again.import_file(tmp_path / "all.etr")
        assert [s.rule for s in again.rules()] == [s.rule for s in kb.rules()]


def test_a_rule_another_writer_stored_first_is_followed(kb, tmp_path):
    other = KnowledgeBase(kb.path)
    decider = LearningDecider(kb)
    decider.decide(1, 12)  # builds the engine before the other writer adds its rule
    other.import_file(parse_rule_file("rule: robot 1 ball 16 -> 2-6-5\n"), lint=False)
    other.close()
    # The decider's engine is stale; before learning it rereads the KB and finds the rule.
    d = decider.decide(1, 16)
    assert d.legal and d.robot_to == 2 and len(kb) == 212
    assert decider.counters() == {"hits": 2, "misses": 0, "learned": 0, "unlearnable": 0}


def test_the_robot_on_the_balls_home_is_no_miss_and_learns_nothing(kb):
    calls = []
    decider = LearningDecider(kb, learn=lambda *a, **k: calls.append(a))
    d = decider.decide(6, 6, [6, 7])
    assert d.on_ball and not d.legal
    assert (decider.hits, decider.misses, calls) == (0, 0, [])
    assert decider.decide(1, 12, [1, 12]).legal and calls == []


@pytest.mark.parametrize("durable,during", [(False, 1), (True, 2)])
def test_a_learned_rule_is_committed_without_waiting_for_the_disk_unless_durable(
        kb, monkeypatch, durable, during):
    seen = []
    add_rule = kb.add_rule

    def spy(*args, **kwargs):
        seen.append(kb.db.execute("PRAGMA synchronous").fetchone()[0])
        return add_rule(*args, **kwargs)

    monkeypatch.setattr(kb, "add_rule", spy)
    before = kb.db.execute("PRAGMA synchronous").fetchone()[0]
    d = LearningDecider(kb, durable=durable).decide(1, 16)
    assert d.legal and len(kb) == 212 and seen == [during]
    assert before == 2 and kb.db.execute("PRAGMA synchronous").fetchone()[0] == 2
    with KnowledgeBase(kb.path) as again:  # committed: another connection reads it
        assert len(again) == 212

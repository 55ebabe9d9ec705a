"""Learning on a loop: a trace that brings the robot back to where it has been is a miss."""

import pytest

from etkb.decide.learning import AttackHistory, LearningDecider
from etkb.engine.core import Engine
from etkb.kb.store import KnowledgeBase
from etkb.lang.lint import lint_text
from etkb.lang.paper import paper_rules_path

# Rows 7 and 58 of Tables 2-17 with homes 2 and 6 occupied: robot 1 ball 5 swaps to
# robot 5 ball 1 (`2-6-1<>5`), which swaps back (`2-6-5<>1`).
SWAP = ((1, 5), (5, 1))
OCC = (2, 6)


@pytest.fixture
def kb(tmp_path):
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        kb.import_file(paper_rules_path())
        yield kb


def _next(d):
    return (d.robot_to, d.ball if d.ball_to is None else d.ball_to)


def _walk(decider, start, occupied, *, history=None, steps=20):
    """Follow the decisions in the discrete model; the situations and decisions met."""
    here, seen, decisions = start, [], []
    for _ in range(steps):
        kwargs = {} if history is None else {"history": history}
        d = decider.decide(*here, occupied, **kwargs)
        seen.append(here)
        decisions.append((here, d.robot_to, d.ball_to, d.goal, d.ref))
        if not d.legal or d.scores:
            break
        here = _next(d)
    return seen, decisions


def test_the_paper_rules_swap_robot_and_ball_back_and_forth_under_this_occupancy(kb):
    seen, _ = _walk(LearningDecider(kb), SWAP[0], OCC, steps=6)
    assert seen == [SWAP[0], SWAP[1]] * 3


def test_a_two_state_swap_loop_is_a_miss_and_the_learned_rule_is_stored_and_breaks_it(kb):
    decider, history = LearningDecider(kb), AttackHistory()
    first = decider.decide(*SWAP[0], OCC, history=history)
    assert first.rule_id == 7 and _next(first) == SWAP[1]
    assert decider.decide(*SWAP[1], OCC, history=history).rule_id == 58
    assert decider.loop_misses == 0 and decider.hits == 2
    # Back at robot 1 ball 5: the loop is a miss, a rule is learned under 2 and 6.
    d = decider.decide(*SWAP[0], OCC, history=history)
    event = decider.events[-1]
    assert (decider.misses, decider.loop_misses, decider.learned, decider.loops_learned) == \
           (1, 1, 1, 1)
    assert event.reason == "loop" and event.outcome == "learned"
    assert event.loop == (SWAP[0], SWAP[1], SWAP[0])
    assert d.ref == event.rule_id and d.rule.condition.occupied == OCC
    assert _next(d) != SWAP[1]
    stored = kb.get(event.rule_id)
    assert stored.source.kind == "learned"
    assert stored.source.params["miss"] == "loop"
    assert stored.source.params["loop"] == [[1, 5], [5, 1], [1, 5]]
    # The engine picks the new, more specific rule under that occupancy, the paper's
    # row 7 without it.
    engine = Engine.from_kb(kb)
    assert engine.decide(*SWAP[0], OCC).ref == event.rule_id
    assert engine.decide(*SWAP[0], (2,)).rule_id == 7
    errors = [x for x in lint_text(kb.export()) if x.severity == "error"]
    assert errors == []
    # From there the traces reach the goal without coming back.
    seen, _ = _walk(decider, SWAP[0], OCC, history=AttackHistory())
    assert len(seen) == len(set(seen)) and Engine.from_kb(kb).decide(*seen[-1], OCC).scores


def test_a_loop_whose_learned_trace_cannot_reach_the_goal_stores_nothing_and_is_followed(kb):
    # Rows 71 and 59 with 2, 3 and 7 occupied: both goal homes are blocked.
    decider, history = LearningDecider(kb), AttackHistory()
    for here in ((6, 5), (5, 6)):
        decider.decide(*here, (2, 3, 7), history=history)
    d = decider.decide(6, 5, (2, 3, 7), history=history)
    assert d.rule_id == 71 and len(kb) == 211
    assert (decider.loop_misses, decider.loops_learned, decider.unlearnable) == (1, 0, 1)
    assert decider.events[-1].outcome == "unlearnable"


def _loops_on_a_free_field():
    """The situations whose decisions, followed on a free field, come back (the rules alone)."""
    decider = Engine.from_rule_file(paper_rules_path())
    found = set()
    for robot in range(1, 17):
        for ball in range(1, 17):
            if robot != ball:
                seen, _ = _walk(decider, (robot, ball), ())
                if len(seen) != len(set(seen)):
                    found.add((robot, ball))
    return found


def test_where_the_traces_do_not_loop_a_history_changes_no_decision_and_no_counter(tmp_path):
    # Every situation on a free field whose decisions, followed, reach the goal.
    with KnowledgeBase(tmp_path / "a.sqlite") as a, KnowledgeBase(tmp_path / "b.sqlite") as b:
        a.import_file(paper_rules_path())
        b.import_file(paper_rules_path())
        looping = _loops_on_a_free_field()
        plain, remembering = LearningDecider(a), LearningDecider(b)
        walked = 0
        for robot in range(1, 17):
            for ball in range(1, 17):
                if robot == ball or (robot, ball) in looping:
                    continue
                _, without = _walk(plain, (robot, ball), ())
                _, with_history = _walk(remembering, (robot, ball), (), history=AttackHistory())
                assert with_history == without
                walked += 1
        assert walked == 240 - len(looping) > 200
        assert remembering.counters() == plain.counters()
        assert remembering.loop_misses == remembering.loops_learned == 0
        assert [s.rule for s in a.rules()] == [s.rule for s in b.rules()]


def test_a_loop_on_a_free_field_is_a_miss_no_rule_can_condition_on(kb):
    # Rows 11 and 50 tie four homes each; scanned right to left, robot 2 walks to 5 and
    # robot 5 back to 2 (ball 11). With nothing occupied a learned rule would have the
    # paper's rule's own condition: nothing is stored and the paper's rule is followed.
    decider = LearningDecider(kb)
    assert (2, 11) in _loops_on_a_free_field()
    seen, _ = _walk(decider, (2, 11), (), history=AttackHistory(), steps=3)
    assert seen == [(2, 11), (5, 11), (2, 11)]
    assert decider.loop_misses == 1 and decider.loops_learned == 0 and len(kb) == 211
    assert decider.events[-1].detail.endswith("a rule with this exact condition exists and is "
                                              "blocked")


def test_staying_in_a_situation_is_not_a_loop():
    history = AttackHistory()
    assert history.observe(1, 5, OCC) is None
    history.follow(None, None, 5)  # no legal move: it stays
    assert history.observe(1, 5, OCC) is None and history.chain == ((1, 5),)


def test_a_return_the_decisions_did_not_lead_to_is_not_a_loop():
    history = AttackHistory()
    history.observe(1, 5, OCC)
    history.follow(5, 1, 5)
    history.observe(5, 1, OCC)
    history.follow(9, None, 1)  # it meant to go to 9 ...
    assert history.observe(1, 5, OCC) is None  # ... and the world put it back: a new chain
    assert history.chain == ((1, 5),)


def test_a_change_of_occupancy_starts_a_new_chain():
    history = AttackHistory()
    history.observe(1, 5, OCC)
    history.follow(5, 1, 5)
    history.observe(5, 1, (2,))
    history.follow(1, 5, 1)
    assert history.observe(1, 5, (2,)) is None


def test_a_loop_counts_once_per_situation_and_attack_and_clear_forgets_it():
    history = AttackHistory()

    def go_round():
        found = []
        for here, there in ((SWAP[0], SWAP[1]), (SWAP[1], SWAP[0])) * 2:
            found.append(history.observe(*here, OCC))
            history.follow(there[0], there[1], here[1])
        return found

    assert go_round() == [None, None, (SWAP[0], SWAP[1], SWAP[0]),
                          (SWAP[1], SWAP[0], SWAP[1])]
    assert go_round() == [None] * 4
    history.clear()
    assert history.chain == () and go_round()[2] is not None


def test_a_history_that_is_not_an_attack_history_is_refused(kb):
    with pytest.raises(ValueError) as err:
        LearningDecider(kb).decide(1, 5, OCC, history=[(1, 5)])
    assert str(err.value) == "history must be an AttackHistory, actual value: [(1, 5)]"


def test_an_interrupted_chain_sees_no_return_across_the_interruption():
    history = AttackHistory()
    history.observe(*SWAP[0], OCC)
    history.follow(SWAP[1][0], SWAP[1][1], SWAP[0][1])
    history.observe(*SWAP[1], OCC)
    history.follow(SWAP[0][0], SWAP[0][1], SWAP[1][1])
    history.interrupt()  # a teammate took the ball; it gave it back where it was
    assert history.chain == ()
    assert history.observe(*SWAP[0], OCC) is None and history.chain == (SWAP[0],)


def test_an_interruption_keeps_the_loops_already_counted_in_the_attack():
    history = AttackHistory()
    for here, there in ((SWAP[0], SWAP[1]), (SWAP[1], SWAP[0])):
        history.observe(*here, OCC)
        history.follow(there[0], there[1], here[1])
    assert history.observe(*SWAP[0], OCC) is not None
    history.interrupt()
    for here, there in ((SWAP[0], SWAP[1]), (SWAP[1], SWAP[0])):
        history.observe(*here, OCC)
        history.follow(there[0], there[1], here[1])
    assert history.observe(*SWAP[0], OCC) is None  # counted once in this attack already

"""An unlearnable situation remembered, and learning off the tick (``defer``), reproducibly."""

import tempfile
import threading
import time
from pathlib import Path

import pytest

from etkb.decide.learning import LearningDecider
from etkb.kb.store import KnowledgeBase
from etkb.lang.paper import paper_rules_path
from etkb.learner.synthesis.solve import learn_rule
from etkb.match.navigation import navigation_mode
from etkb.match.play import SCENARIOS, open_match_kb, play_match
from etkb.match.sim import MatchConfig


@pytest.fixture
def kb(tmp_path):
    with KnowledgeBase(tmp_path / "kb.sqlite") as kb:
        kb.import_file(paper_rules_path())
        yield kb


class Counting:
    """The exact learner, counting its calls (and, with ``delay``, slow)."""

    def __init__(self, delay: float = 0.0) -> None:
        self.calls: list[tuple[int, int, frozenset[int]]] = []
        self.delay = delay
        self.lock = threading.Lock()

    def __call__(self, field, robot, ball, occupied, *, rewards=None):
        with self.lock:
            self.calls.append((robot, ball, occupied))
        if self.delay:
            time.sleep(self.delay)
        return learn_rule(field, robot, ball, occupied, rewards=rewards)


# -- the memory of unlearnable situations --------------------------------------------


def test_a_situation_found_unlearnable_is_remembered_not_learned_again(kb):
    learner = Counting()
    decider = LearningDecider(kb, learn=learner)
    for _ in range(5):  # a robot boxed in: every listed home of row 3 occupied, tick on tick
        d = decider.decide(1, 12, occupied=[2, 5, 6])
        assert not d.legal
    assert learner.calls == [(1, 12, frozenset({2, 5, 6}))]
    assert (decider.misses, decider.unlearnable, decider.remembered) == (5, 5, 4)
    # Each miss is still reported as before, with the same reason and detail.
    assert len({(e.reason, e.outcome, e.detail) for e in decider.events}) == 1
    assert decider.events[-1].outcome == "unlearnable" and len(kb) == 211
    # Another occupancy is another situation, learned on its own.
    decider.decide(1, 12, occupied=[2, 5, 6, 7])
    assert len(learner.calls) == 2 and decider.remembered == 4


def test_a_loop_that_cannot_be_stored_is_remembered_too(kb):
    from etkb.decide.learning import AttackHistory

    learner = Counting()
    decider = LearningDecider(kb, learn=learner)
    # Robot 2 walks to 5 and back (ball 11) on a free field: the learned rule would have
    # the paper's rule's condition, so nothing is stored; met again, it is not relearned.
    for _ in range(2):
        history = AttackHistory()
        for robot in (2, 5, 2):
            decider.decide(robot, 11, (), history=history)
    assert decider.loop_misses == 2 and decider.remembered == 1 and len(learner.calls) == 1


# -- learning off the tick -----------------------------------------------------------


def test_defer_must_be_a_whole_number_of_ticks(kb):
    for bad in (-1, 1.5, True, "2"):
        with pytest.raises(ValueError, match="defer"):
            LearningDecider(kb, defer=bad)


def test_off_the_tick_the_robot_plays_the_safe_move_and_the_rule_arrives_at_its_tick(kb):
    gate = threading.Event()

    def slow(*args, **kwargs):
        gate.wait(5)
        return learn_rule(*args, **kwargs)

    decider = LearningDecider(kb, learn=slow, defer=2)
    # Robot 1 ball 16: no row of Tables 2-17. The safe move: no legal move, it holds.
    first = decider.decide(1, 16)
    assert not first.legal and decider.misses == 1 and decider.pending == 1 and len(kb) == 211
    decider.advance()  # tick 1: not due
    assert not decider.decide(1, 16).legal and decider.deferred == 1 and decider.pending == 1
    gate.set()
    for job in list(decider._pending.values()):
        job.future.result(timeout=30)  # ready before its tick, however loaded the machine
    decider.advance()  # tick 2: due, and ready
    assert decider.pending == 0 and decider.learned == 1 and len(kb) == 212
    assert decider.waits == 0
    d = decider.decide(1, 16)
    assert d.legal and d.ref == decider.events[-1].rule_id and decider.hits == 1
    decider.close()


def test_a_result_not_ready_at_its_tick_is_waited_for_and_counted(kb):
    gate = threading.Event()

    def held(*args, **kwargs):
        gate.wait(30)
        return learn_rule(*args, **kwargs)

    decider = LearningDecider(kb, learn=held, defer=1)
    decider.decide(1, 16)
    threading.Timer(1.0, gate.set).start()  # let go only once the tick is waiting
    decider.advance()  # due now, the learner still held: the tick waits for it
    assert decider.waits == 1 and decider.learned == 1 and decider.decide(1, 16).legal
    decider.close()


def test_an_unlearnable_result_off_the_tick_is_remembered(kb):
    learner = Counting()
    decider = LearningDecider(kb, learn=learner, defer=1)
    decider.decide(1, 12, occupied=[2, 5, 6])
    decider.settle()
    assert decider.unlearnable == 1 and decider.pending == 0
    decider.decide(1, 12, occupied=[2, 5, 6])
    assert decider.pending == 0 and decider.remembered == 1 and len(learner.calls) == 1
    decider.close()


def _series(config, learn, matches=12):
    with tempfile.TemporaryDirectory() as tmp:
        kb = open_match_kb(Path(tmp) / "kb.sqlite")
        source = LearningDecider(kb, learn=learn, defer=config.navigation.learn_defer)
        results = [play_match(seed, decider="kb", config=config, source=source,
                              record=False).result for seed in range(matches)]
        rules = [(s.rule, s.id) for s in kb.rules()]
        source.close()
        kb.close()
    return results, rules, source


BACKGROUND = MatchConfig(ticks=200, rivals=SCENARIOS["zones"],
                         navigation=navigation_mode("navigation", ("reading", "commit", "shoot",
                                                                   "evade", "background")))


def test_a_seeded_series_learning_off_the_tick_is_the_same_however_fast_the_learner():
    fast, fast_rules, fast_src = _series(BACKGROUND, Counting())
    slow, slow_rules, slow_src = _series(BACKGROUND, Counting(delay=0.02))
    assert fast == slow and fast_rules == slow_rules
    assert fast_src.learned == slow_src.learned > 0
    assert slow_src.waits > 0  # each slow result came late and was waited for, counted
    assert slow_src.events == fast_src.events


def test_the_background_lever_plays_the_kb_off_the_tick_and_the_comparison_counts_waits():
    from etkb.match.compare import compare

    assert BACKGROUND.navigation.learn_defer == 2
    assert navigation_mode("paper").learn_defer == 0
    cmp = compare(12, seed=0, config=BACKGROUND, deciders=("kb",), workers=1)
    row = cmp.row("kb")
    assert row.learned > 0 and row.learn_waits >= 0
    again = compare(12, seed=0, config=BACKGROUND, deciders=("kb",), workers=1).row("kb")
    assert (again.goals, again.attacks, again.misses, again.kb_rules_after) == \
           (row.goals, row.attacks, row.misses, row.kb_rules_after)

"""The engine at scale: 20,000 occupancy-conditioned rules, incremental updates, any field size."""

from __future__ import annotations

import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from etkb.engine import compile as compile_module
from etkb.engine.compile import TABLE_SMALL_HOMES
from etkb.engine.core import (
    TABLE_MIN_RULES,
    Engine,
    EngineRule,
    destination_tiers,
    occupancy_words,
    occupied_mask,
)
from etkb.engine.synthetic import occupancy_rules
from etkb.field import Field
from etkb.lang.parser import parse_rule
from etkb.lang.syntax import Rule

FIELD = Field()


@pytest.fixture(scope="module")
def rules_20k() -> list[Rule]:
    return occupancy_rules(FIELD, 20_000, seed=1)


@pytest.fixture(scope="module")
def engine_20k(rules_20k) -> Engine:
    return Engine([EngineRule(r) for r in rules_20k], FIELD)


def reference(field: Field, rules: list[Rule], robot: int, ball: int, occupied: set[int]
              ) -> tuple[int | None, int | None, int | None, bool]:
    """Brute force: every rule's condition checked, the most specific (first) one scanned."""
    holding = [(i, r) for i, r in enumerate(rules)
               if r.condition.robot == robot and ball in r.condition.balls
               and set(r.condition.occupied) <= occupied and not set(r.condition.free) & occupied]
    if not holding:
        return None, None, None, False
    index, rule = min(holding, key=lambda e: (-e[1].condition.specificity, e[0]))
    for tier in destination_tiers(field, rule, robot, ball):
        for target in reversed(tier):
            if target.must_be_free is None or target.must_be_free not in occupied:
                return index, target.robot_to, target.ball_to, True
    return index, None, None, False


def situations(field: Field) -> st.SearchStrategy[tuple[int, int, frozenset[int]]]:
    def layout(pair: tuple[int, int]) -> st.SearchStrategy[tuple[int, int, frozenset[int]]]:
        robot, ball = pair
        others = [h for h in field.homes if h not in pair]
        return st.frozensets(st.sampled_from(others), max_size=len(others)).map(
            lambda occ: (robot, ball, occ))
    pairs = [(r, b) for r in field.homes for b in field.homes if r != b]
    return st.sampled_from(pairs).flatmap(layout)


def test_the_generated_rules_have_many_per_condition_and_get_tables(engine_20k):
    pairs = [p for p in engine_20k._pairs if p is not None]
    assert len(pairs) == 240
    assert min(len(p.rules) for p in pairs) >= 80 > TABLE_MIN_RULES
    assert all(p.table is not None for p in pairs)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(situations(FIELD))
def test_decisions_at_20k_rules_equal_a_brute_force_reference(engine_20k, rules_20k, situation):
    robot, ball, occupied = situation
    d = engine_20k.decide(robot, ball, sorted(occupied))
    index, robot_to, ball_to, legal = reference(FIELD, rules_20k, robot, ball, set(occupied))
    assert d.rule is (None if index is None else rules_20k[index])
    assert (d.robot_to, d.ball_to, d.legal) == (robot_to, ball_to, legal)
    batch = engine_20k.decide_batch(np.array([robot]), np.array([ball]),
                                    np.array([occupied_mask(occupied)], dtype=np.uint64))
    assert engine_20k.outcome(int(batch.outcome[0]), robot, ball) is d


def queries(field: Field, n: int, seed: int) -> list[tuple[int, int, tuple[int, ...]]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        robot, ball = (int(h) for h in rng.choice(field.size, 2, replace=False) + 1)
        others = [h for h in field.homes if h not in (robot, ball)]
        k = int(rng.integers(0, min(12, len(others))))
        out.append((robot, ball, tuple(int(h) for h in rng.choice(others, k, replace=False))))
    return out


def same(a, b) -> bool:
    keys = ("robot", "ball", "legal", "robot_to", "ball_to", "goal", "scores", "move", "rule",
            "tier", "skipped", "ref")
    return all(getattr(a, k) == getattr(b, k) for k in keys)


def crowded(field: Field, n: int, seed: int) -> list[Rule]:
    """A rule for every (robot, ball), and ``n`` more over a few of them (tables, on any field)."""
    some = [(r, b) for r in (1, 2, field.size) for b in (3, field.size - 1)]
    return (occupancy_rules(field, field.size * (field.size - 1), seed=seed)
            + occupancy_rules(field, n, seed=seed + 1, pairs=some))


@pytest.mark.parametrize("field,n", [(FIELD, 5000), (Field(10, 7), 3000)])
def test_incremental_updates_equal_a_full_rebuild(field, n):
    rules = [EngineRule(r, ref=i) for i, r in enumerate(crowded(field, n, seed=2))]
    n = len(rules)
    rng = np.random.default_rng(3)
    order = [rules[i] for i in rng.permutation(len(rules))]  # new rules land anywhere
    full = Engine(order, field)
    step = Engine(order[:n // 2], field)
    for start in range(n // 2, n, n // 8):
        step = step.extended(order[start:start + n // 8])
    one_by_one = Engine(order[:n - 20], field)
    for er in order[n - 20:]:
        one_by_one = one_by_one.extended([er])
    qs = queries(field, 3000, 4)
    for robot, ball, occ in qs:
        want = full.decide(robot, ball, occ)
        assert same(step.decide(robot, ball, occ), want), (robot, ball, occ)
        assert same(one_by_one.decide(robot, ball, occ), want), (robot, ball, occ)
    robots = np.array([q[0] for q in qs])
    balls = np.array([q[1] for q in qs])
    masks = occupancy_words([q[2] for q in qs], field.size)
    a, b = full.decide_batch(robots, balls, masks), step.decide_batch(robots, balls, masks)
    for name in ("legal", "robot_to", "ball_to", "goal", "rule", "tier"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_extending_leaves_the_original_engine_as_it_was():
    rules = [EngineRule(r) for r in occupancy_rules(FIELD, 500, seed=5)]
    base = Engine(rules[:300])
    before = [base.decide(r, b, o) for r, b, o in queries(FIELD, 500, 6)]
    base.extended(rules[300:])
    assert all(d is base.decide(r, b, o) for d, (r, b, o) in zip(before, queries(FIELD, 500, 6),
                                                                  strict=True))
    with pytest.raises(TypeError, match="rules must be EngineRule"):
        base.extended([rules[0].rule])  # type: ignore[list-item]


@pytest.mark.parametrize("small", [0, TABLE_SMALL_HOMES])
@pytest.mark.parametrize("width,height", [(10, 7), (12, 8)])
def test_fields_past_64_homes_decide_with_scalar_and_batch_queries(width, height, small,
                                                                   monkeypatch):
    # With no small tables, the conditions of few rules are scanned: both paths are met.
    monkeypatch.setattr(compile_module, "TABLE_SMALL_HOMES", small)
    field = Field(width, height)
    rules = crowded(field, 3000, seed=7)
    engine = Engine([EngineRule(r) for r in rules], field)
    tables = sum(p is not None and p.table is not None for p in engine._pairs)
    scans = sum(p is not None and p.table is None for p in engine._pairs)
    assert tables == 6 and scans if small == 0 else tables > 6
    qs = queries(field, 400, 8)
    qs += [(r, b, o) for r in (1, 2) for b in (3,) for _, _, o in queries(field, 100, 9)
           if r not in o and b not in o]
    masks = occupancy_words([q[2] for q in qs], field.size)
    assert masks.shape == (len(qs), 2)
    batch = engine.decide_batch(np.array([q[0] for q in qs]), np.array([q[1] for q in qs]), masks)
    for i, (robot, ball, occ) in enumerate(qs):
        d = engine.decide(robot, ball, occ)
        index, robot_to, ball_to, legal = reference(field, rules, robot, ball, set(occ))
        assert d.rule is (None if index is None else rules[index])
        assert (d.robot_to, d.ball_to, d.legal) == (robot_to, ball_to, legal)
        assert engine.outcome(int(batch.outcome[i]), robot, ball) is d
    top = field.size  # home 70 (or 96) is bit 5 (or 31) of the second word
    with pytest.raises(ValueError, match=f"occupied_mask must set only bits 0..{top - 1}"):
        engine.decide_batch(np.array([1]), np.array([2]), occupancy_words([1 << top], 128))
    with pytest.raises(ValueError, match="occupied_mask must have the shape"):
        engine.decide_batch(np.array([1]), np.array([2]), np.zeros((1, 3), dtype=np.uint64))


def test_obstacles_on_the_robots_or_the_balls_home_are_left_out_by_the_tables(engine_20k):
    qs = queries(FIELD, 300, 10)
    for robot, ball, occ in qs:
        assert engine_20k.decide(robot, ball, (*occ, robot, ball)) is \
            engine_20k.decide(robot, ball, occ)
    robots, balls = np.array([q[0] for q in qs]), np.array([q[1] for q in qs])
    plain = engine_20k.decide_batch(robots, balls, occupancy_words([q[2] for q in qs], 16))
    marked = engine_20k.decide_batch(robots, balls, occupancy_words(
        [(*o, r, b) for r, b, o in qs], 16))
    assert np.array_equal(plain.outcome, marked.outcome)
    on_ball = engine_20k.decide(5, 5, [6])
    assert on_ball.on_ball and not on_ball.legal and on_ball.rule is None


def test_outcomes_are_made_on_first_use_and_kept(engine_20k):
    outcomes = engine_20k.outcomes
    n = len(outcomes)
    assert n > 5 * 20_000 // 2  # every rule numbers its steps and its "blocked" outcome
    for i in (0, 1, n // 3, n - 1):
        d = outcomes[i]
        assert d.index == i and outcomes[i] is d
    assert outcomes[-1] is outcomes[n - 1]
    assert [d.index for d in outcomes[5:8]] == [5, 6, 7]
    with pytest.raises(IndexError):
        outcomes[n]


def test_rules_sharing_a_trace_keep_their_own_rule_and_ref():
    general = parse_rule("rule: robot 6 ball 16 -> [5-7-9]-10")
    crowded_ = parse_rule("rule: robot 6 ball 16 occupied 11 -> [5-7-9]-10")
    engine = Engine([EngineRule(general, ref=1), EngineRule(crowded_, ref=2)])
    a, b = engine.decide(6, 16), engine.decide(6, 16, [11])
    assert (a.robot_to, a.ref, a.rule) == (b.robot_to, 1, general)
    assert (b.ref, b.rule) == (2, crowded_) and a is not b


def test_threads_deciding_at_once_get_one_decision_per_outcome(rules_20k):
    # The first 6,000 rules cover a third of the conditions: tables and "no rule" alike.
    engine = Engine([EngineRule(r) for r in rules_20k[:6000]], FIELD)
    qs = queries(FIELD, 2000, 11)
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # threads take turns as often as they can
    try:
        with ThreadPoolExecutor(4) as pool:
            runs = list(pool.map(lambda _: [engine.decide(r, b, o) for r, b, o in qs],
                                 range(4)))
    finally:
        sys.setswitchinterval(interval)
    for decisions in runs[1:]:
        assert all(a is b for a, b in zip(runs[0], decisions, strict=True))
    assert all(d is engine.outcomes[d.index] for d in runs[0] if d.rule is not None)

"""Exact obstacle-aware rules: the engine with them decides optimally on every layout."""

from __future__ import annotations

import functools
import json
import random
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from etkb.cli import cli
from etkb.engine.core import Engine
from etkb.field import DEFAULT_FIELD, Field
from etkb.kb.store import KnowledgeBase
from etkb.lang.lint import lint_text
from etkb.lang.parser import load_rule_file, parse_rule_file
from etkb.learner.algorithm.mdp import HalfFieldMDP, Tables
from etkb.learner.algorithm.values import value_iteration
from etkb.learner.studies.obstacles import compare_layouts, summarise
from etkb.learner.synthesis.exact import (
    build_exact,
    count_layouts,
    exact_engine,
    layouts,
    obstacle_free_rules,
)

ROOT = Path(__file__).resolve().parents[2]
BASE = ROOT / "rules" / "learned" / "4x4.etr"
SHIPPED = ROOT / "rules" / "learned" / "4x4-exact-k3.etr"
PAPER = ROOT / "rules" / "paper" / "tables.etr"


def not_optimal(engine: Engine, f: Field, occupied: tuple[int, ...]) -> list[tuple[int, int]]:
    """The states (robot, ball) where the engine's move is not optimal with ``occupied``.

    Independent of the precompute: the model is built with the obstacles and solved
    here, and every decision goes through :meth:`Engine.decide`.
    """
    mdp, q = _solved(f, tuple(sorted(occupied)))
    wrong = []
    for robot, ball in mdp.states():
        if mdp.terminal(robot, ball):
            continue
        s = mdp.index(robot, ball)
        best = max((q[s, t.action] for t in mdp.transitions(robot, ball)), default=-np.inf)
        if not np.isfinite(best):
            continue  # no goal in reach: no move is better than another
        d = engine.decide(robot, ball, occupied)
        if not d.legal or d.robot_to is None:
            wrong.append((robot, ball))
            continue
        mover, target = (ball, d.ball_to) if d.ball_to is not None else (robot, d.robot_to)
        if q[s, mdp.action_to(mover, target)] != best:
            wrong.append((robot, ball))
    return wrong


@functools.lru_cache(maxsize=1024)
def _solved(f: Field, occupied: tuple[int, ...]) -> tuple[HalfFieldMDP, np.ndarray]:
    mdp = HalfFieldMDP(f, frozenset(occupied))
    return mdp, value_iteration(mdp)


@pytest.fixture(scope="module")
def k2() -> object:
    return build_exact(DEFAULT_FIELD, 2, load_rule_file(BASE), base_name="rules/learned/4x4.etr")


def test_blocked_tables_equal_the_model_built_with_the_obstacles():
    rnd = random.Random(0)
    for f in (DEFAULT_FIELD, Field(3, 3), Field(6, 5)):
        free = HalfFieldMDP(f).tables
        for _ in range(15):
            occ = tuple(rnd.sample(list(f.homes), rnd.randint(0, 4)))
            want = Tables.build(HalfFieldMDP(f, frozenset(occ)))
            got = free.blocked(occ)
            assert np.array_equal(HalfFieldMDP(f, frozenset(occ)).tables.mask, want.mask)
            for name in ("next_state", "reward", "mask", "terminal", "valid", "starts"):
                assert np.array_equal(getattr(want, name), getattr(got, name)), (f, occ, name)


def test_layouts_are_every_set_of_up_to_k_homes():
    assert count_layouts(16, 3) == 697 == len(layouts(DEFAULT_FIELD, 3))
    assert layouts(Field(3, 3), 1)[:3] == [(), (1,), (2,)]


def test_the_base_and_exact_rules_decide_optimally_on_every_layout_of_up_to_two(k2):
    engine = exact_engine(load_rule_file(BASE), k2.rules, DEFAULT_FIELD)
    reading = Engine.from_rule_file(BASE)
    missed = 0
    for occ in layouts(DEFAULT_FIELD, 2):
        assert not_optimal(engine, DEFAULT_FIELD, occ) == [], occ
        missed += len(not_optimal(reading, DEFAULT_FIELD, occ))
    # The reading alone is not optimal everywhere: the rules have work to do.
    assert missed == sum(s["decisions"] - s["reading_optimal"] for s in k2.stats) > 0
    assert all(s["exact_optimal"] == s["decisions"] for s in k2.stats)


def test_every_exact_rule_names_occupancy_and_no_two_can_clash(k2):
    assert all(r.condition.specificity >= 1 for r in k2.rules)
    assert all(not {r.condition.robot, *r.condition.balls} & {*r.condition.occupied,
                                                              *r.condition.free}
               for r in k2.rules)
    assert lint_text(k2.text, "exact.etr") == []


def test_the_paper_tables_as_base_are_made_exact_too():
    base = load_rule_file(PAPER)
    result = build_exact(DEFAULT_FIELD, 1, base)
    # The paper's tables are not optimal on the empty field (errata): the exact rules
    # cover those too, with a test so that they beat the general row.
    assert result.stats[0]["reading_optimal"] < result.stats[0]["decisions"]
    engine = exact_engine(base, result.rules, DEFAULT_FIELD)
    for occ in layouts(DEFAULT_FIELD, 1):
        assert not_optimal(engine, DEFAULT_FIELD, occ) == [], occ
    assert lint_text(result.text, "paper-exact.etr") == []


def test_a_rule_of_the_precompute_beats_the_reading_on_robot_1_ball_12_rival_on_7():
    # Obstacle-free, robot 1 ball 12 reads <u>6-2</u>-5: 6 and 2 tie (-3), and right
    # to left the robot goes to 2. With a rival on 7, 2 costs -4 and 6 still -3.
    mdp = HalfFieldMDP(DEFAULT_FIELD, frozenset({7}))
    q = value_iteration(mdp)
    s = mdp.index(1, 12)
    value = {t.target: q[s, t.action] for t in mdp.transitions(1, 12)}
    assert value == {2: -4.0, 6: -3.0, 5: -4.0}
    reading = Engine.from_rule_file(BASE).decide(1, 12, [7])
    assert (reading.robot_to, reading.rule.condition.specificity) == (2, 0)
    exact = exact_engine(load_rule_file(BASE), load_rule_file(SHIPPED), DEFAULT_FIELD)
    d = exact.decide(1, 12, [7])
    assert d.robot_to == 6 and d.rule.condition.specificity >= 1
    assert d.rule.comment and "exact" in d.rule.comment
    assert value[d.robot_to] == max(value.values()) > value[reading.robot_to]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sets(st.integers(1, 16), min_size=3, max_size=3))
def test_the_shipped_rules_are_optimal_on_random_layouts_of_three_rivals(occupied):
    engine = _shipped_engine()
    assert not_optimal(engine, DEFAULT_FIELD, tuple(sorted(occupied))) == []


_ENGINE: list[Engine] = []


def _shipped_engine() -> Engine:
    if not _ENGINE:
        _ENGINE.append(exact_engine(load_rule_file(BASE), load_rule_file(SHIPPED),
                                    DEFAULT_FIELD))
    return _ENGINE[0]


def test_the_shipped_file_lints_clean_and_regenerates_identically():
    text = SHIPPED.read_text(encoding="utf-8")
    assert lint_text(text, str(SHIPPED)) == []
    again = build_exact(DEFAULT_FIELD, 3, load_rule_file(BASE), base_name="rules/learned/4x4.etr")
    assert again.text == text
    assert again.check["optimal"] == again.check["decisions"]


def test_a_two_process_cluster_gives_the_serial_rules():
    pytest.importorskip("distributed")
    f = Field(4, 4)
    serial = build_exact(f, 1, chunk=3)
    cluster = build_exact(f, 1, chunk=3, workers=2)
    assert cluster.text == serial.text and cluster.stats == serial.stats


def test_the_8x6_solve_on_a_real_two_worker_cluster_equals_serial_on_a_subset():
    """`etkb learn exact --field 8x6 --max-rivals 3` is a cluster's job (18,473 layouts):
    its solve tasks, on a local cluster of 2 worker processes, give the serial arrays
    bit for bit on layouts of every rival count."""
    pytest.importorskip("distributed")
    from etkb.lang.printer import format_rule_file
    from etkb.learner.algorithm.mdp import Rewards
    from etkb.learner.studies.backend import map_tasks
    from etkb.learner.synthesis.exact import _solve_chunk, _SolveTask

    f = Field(8, 6)
    text = format_rule_file(obstacle_free_rules(f), "plain")
    every = layouts(f, 3)
    rng = random.Random(0)
    subset = [every[0]] + [lay for k in (1, 2, 3)
                           for lay in rng.sample([x for x in every if len(x) == k], 5)]
    tasks = [_SolveTask(f, Rewards(), text, tuple(subset[i:i + 4]))
             for i in range(0, len(subset), 4)]
    serial = map_tasks(_solve_chunk, tasks)
    cluster = map_tasks(_solve_chunk, tasks, workers=2)
    assert len(cluster) == len(serial) == 4
    for ours, theirs in zip(serial, cluster, strict=True):
        for a, b in zip(ours, theirs, strict=True):
            assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    assert serial[0][0].shape == (4, 48 * 48)


def test_the_rules_import_into_a_knowledge_base_with_their_reasons(tmp_path, k2):
    path = tmp_path / "exact.etr"
    path.write_text(k2.text, encoding="utf-8")
    with KnowledgeBase(tmp_path / "kb.sqlite", field=DEFAULT_FIELD) as kb:
        kb.import_file(BASE)
        report = kb.import_file(path)
        assert report.added == len(k2.rules)
        stored = [s for s in kb.rules() if s.rule.condition.specificity]
        assert len(stored) == len(k2.rules)
        assert all(s.rule.comment and s.rule.comment.startswith(" exact:") for s in stored)
        assert all(s.source.file and s.source.file.endswith("exact.etr") for s in stored)
        engine = Engine.from_kb(kb)
        for occ in [(7,), (6, 10), (3, 7)]:
            assert not_optimal(engine, DEFAULT_FIELD, occ) == []


def test_compare_layouts_follows_the_engine_it_is_given(k2):
    engine = exact_engine(load_rule_file(BASE), k2.rules, DEFAULT_FIELD)
    plain = summarise(compare_layouts(120, obstacles=(1, 2), seed=3))
    exact = summarise(compare_layouts(120, obstacles=(1, 2), seed=3, engine=engine))
    assert exact["optimal"] == 120 > plain["optimal"]
    with pytest.raises(ValueError, match="engine must be an Engine for the field 3x3"):
        compare_layouts(5, field=Field(3, 3), engine=engine)


def test_bad_arguments_are_refused_by_name():
    with pytest.raises(ValueError, match="max_rivals must be a whole number 1..14"):
        build_exact(DEFAULT_FIELD, 0)
    with pytest.raises(ValueError, match="max_rivals must be smaller on a 10x7 field"):
        build_exact(Field(10, 7), 3)
    with pytest.raises(ValueError, match="chunk must be a whole number"):
        build_exact(DEFAULT_FIELD, 1, chunk=0)
    specific = parse_rule_file("rule: robot 1 ball 12 occupied 6 -> 2-5\n")
    with pytest.raises(ValueError, match="base must hold general rules only"):
        build_exact(DEFAULT_FIELD, 1, specific)
    with pytest.raises(ValueError, match="base must be written for the field 3x3"):
        build_exact(Field(3, 3), 1, obstacle_free_rules(DEFAULT_FIELD))


def test_cli_writes_a_clean_file_and_never_replaces_a_foreign_one(tmp_path):
    out = tmp_path / "exact.etr"
    args = ["learn", "exact", "--field", "3x3", "--max-rivals", "2", "-o", str(out), "--json"]
    r = CliRunner().invoke(cli, args)
    assert r.exit_code == 0, r.output
    s = json.loads(r.output)
    assert s["field"] == "3x3" and s["lint"] == [] and s["rules"] > 0
    assert s["check"]["optimal"] == s["check"]["decisions"]
    assert s["bytes"] == len(out.read_bytes())
    assert CliRunner().invoke(cli, args).exit_code == 0  # its own file is replaced
    mine = tmp_path / "mine.etr"
    mine.write_text("# my notes\n", encoding="utf-8")
    r = CliRunner().invoke(cli, ["learn", "exact", "--field", "3x3", "--max-rivals", "1",
                                 "-o", str(mine)])
    assert r.exit_code != 0 and "was not written by `etkb learn exact`" in r.output
    assert mine.read_text(encoding="utf-8") == "# my notes\n"
    r = CliRunner().invoke(cli, ["learn", "exact", "--field", "3x3", "--max-rivals", "8",
                                 "-o", str(out)])
    assert r.exit_code != 0 and "at most 7" in r.output and "Traceback" not in r.output
    r = CliRunner().invoke(cli, ["learn", "exact", "--field", "3x3", "--base", str(BASE),
                                 "-o", str(out)])
    assert r.exit_code != 0 and "written for the field 4x4" in r.output


def test_cli_obstacles_follows_the_base_and_the_exact_rules(tmp_path, k2):
    path = tmp_path / "exact.etr"
    path.write_text(k2.text, encoding="utf-8")
    r = CliRunner().invoke(cli, ["learn", "obstacles", "--layouts", "200", "--min-obstacles",
                                 "2", "--max-obstacles", "2", "--base", str(BASE), "--rules",
                                 str(path), "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["optimal"] == 200

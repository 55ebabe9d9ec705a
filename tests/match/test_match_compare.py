"""The baseline comparison on a few matches."""

import pytest

from etkb.match.compare import compare, comparison_table, summarise
from etkb.match.play import KINDS, SCENARIOS, play_match
from etkb.match.sim import MatchConfig

CONFIG = MatchConfig(ticks=150, rivals=SCENARIOS["zones"])


@pytest.fixture(scope="module")
def small():
    return compare(6, seed=0, config=CONFIG, workers=1, scenario="zones")


def test_every_decider_gets_a_row_over_the_same_matches(small):
    assert [r.decider for r in small.rows] == list(KINDS)
    assert all(r.matches == 6 for r in small.rows)
    assert all(r.decisions == 6 * 150 for r in small.rows)


def test_only_the_knowledge_base_counts_hits_and_misses(small):
    kb = small.row("kb")
    assert kb.hits + kb.misses == kb.decisions
    assert kb.kb_rules_after == kb.kb_rules_before + kb.learned
    assert len(small.learned_rules) == kb.learned
    for name in ("engine", "straight", "random"):
        row = small.row(name)
        assert row.hits == row.misses == 0 and row.kb_rules_before is None


def test_learning_on_a_miss_leaves_no_robot_without_a_move_where_the_rules_alone_do(small):
    # The paper's tables lack 10 conditions; the rules alone hold there, the KB learns.
    assert small.row("engine").holds > 0
    assert small.row("kb").holds <= small.row("engine").holds


def test_the_straight_baseline_is_the_one_that_enters_occupied_homes(small):
    assert small.row("straight").collisions >= small.row("kb").collisions


def test_the_comparison_is_reproducible_and_the_same_in_worker_processes(small):
    again = compare(6, seed=0, config=CONFIG, workers=2, scenario="zones",
                    deciders=("kb", "straight"))
    for name in ("kb", "straight"):
        a, b = small.row(name), again.row(name)
        assert (a.goals, a.attacks, a.collisions, a.hits, a.misses, a.endings) == \
               (b.goals, b.attacks, b.collisions, b.hits, b.misses, b.endings)


def test_match_k_of_a_comparison_is_the_match_of_seed_plus_k():
    cmp = compare(3, seed=10, config=CONFIG, deciders=("straight",), workers=1)
    alone = [play_match(10 + k, decider="straight", config=CONFIG, record=False).result
             for k in range(3)]
    assert cmp.row("straight") == summarise("straight", alone, seconds=cmp.row("straight").seconds)


def test_progress_hears_of_every_match():
    told = []
    compare(2, config=MatchConfig(ticks=30), deciders=("straight", "random"), workers=1,
            progress=told.append)
    assert sum(told) == 4


def test_the_table_has_a_row_per_decider(small):
    table = comparison_table(small).splitlines()
    assert len(table) == 2 + len(KINDS)
    assert table[2].startswith("| kb |")


@pytest.mark.parametrize("kwargs, message", [
    ({"matches": 0}, "matches must be a whole number 1..100000, actual value: 0"),
    ({"seed": -2}, "seed must be a whole number >= 0, actual value: -2"),
    ({"deciders": ("kb", "magic")}, "deciders must be among kb, engine, straight, random, "
                                    "heuristic, actual value: 'magic'"),
])
def test_bad_comparison_input_is_refused(kwargs, message):
    args = {"matches": 1, **kwargs}
    with pytest.raises(ValueError) as err:
        compare(**args)
    assert str(err.value) == message


def test_a_comparison_makes_the_engine_deciders_engine_once(monkeypatch):
    # Once for every line-up and chunk of matches (made before the pool forks), and
    # not kept after the comparison: a rule file changed between two is read again.
    from dataclasses import replace

    from etkb.match import compare as compare_module
    from etkb.match import play
    from etkb.match.compare import compare_all
    from etkb.match.play import SCENARIOS
    from etkb.match.sim import MatchConfig

    made = []
    real = play.match_engine
    monkeypatch.setattr(play, "match_engine", lambda *a, **k: made.append(a) or real(*a, **k))
    configs = [(n, MatchConfig(ticks=120, rivals=SCENARIOS[n])) for n in sorted(SCENARIOS)]
    first = compare_all(2, configs, deciders=("engine",), workers=1)
    assert len(made) == 1 and not compare_module._ENGINES
    compare_all(2, configs, deciders=("engine",), workers=1)
    assert len(made) == 2
    monkeypatch.setattr(play, "match_engine", real)
    again = compare_all(2, configs, deciders=("engine",), workers=1)

    def played(cs):  # the rows but their wall time
        return [replace(r, seconds=0.0) for c in cs for r in c.rows]
    assert played(again) == played(first) and sum(r.attacks for r in played(first)) > 0

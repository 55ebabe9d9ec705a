"""Work split across processes gives exactly the serial results for the same seed."""

from __future__ import annotations

from dataclasses import replace

from etkb.mapping.figure6 import ari_vs_queries, camera_frame
from etkb.match.compare import compare
from etkb.match.sim import MatchConfig


def test_figure6_in_two_processes_equals_one():
    kw = dict(n=150, seeds=(0, 1), queries=(0, 40), methods=("grid", "kmeans", "mpck_ec"))
    assert ari_vs_queries(workers=2, **kw) == ari_vs_queries(workers=1, **kw)


def test_the_camera_frame_in_two_processes_equals_one():
    kw = dict(n=150, seeds=(0, 1), methods=("kmeans",))
    assert camera_frame(workers=2, **kw) == camera_frame(workers=1, **kw)


def test_match_compare_in_chunks_equals_a_serial_run():
    config = MatchConfig(ticks=120)
    serial = compare(6, seed=3, config=config, workers=1)
    split = compare(6, seed=3, config=config, workers=2)
    assert [replace(r, seconds=0.0) for r in split.rows] == \
        [replace(r, seconds=0.0) for r in serial.rows]
    assert split.learned_rules == serial.learned_rules


def test_comparisons_sharing_one_pool_equal_each_played_alone():
    from etkb.match.compare import compare_all
    from etkb.match.play import SCENARIOS

    configs = [(name, MatchConfig(ticks=100, rivals=SCENARIOS[name]))
               for name in ("press", "zones")]
    together = compare_all(5, configs, seed=2, workers=2)
    for (name, config), shared in zip(configs, together, strict=True):
        alone = compare(5, seed=2, config=config, workers=1, scenario=name)
        assert shared.scenario == name and shared.config == config
        assert [replace(r, seconds=0.0) for r in shared.rows] == \
            [replace(r, seconds=0.0) for r in alone.rows]
        assert shared.learned_rules == alone.learned_rules

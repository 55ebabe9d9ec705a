"""Counts without end: every count of the learner and of `etkb match compare` has an upper
bound, and a count over it is refused at once, before any work or allocation."""

from __future__ import annotations

import time

import numpy as np
import pytest
from click.testing import CliRunner

from etkb.cli import cli
from etkb.learner.algorithm.agents import MAX_EPISODES, MAX_STEPS, Agent, AgentConfig
from etkb.learner.algorithm.mdp import HalfFieldMDP
from etkb.learner.studies.backend import MAX_WORKERS, map_tasks
from etkb.learner.studies.experiments import MAX_SEEDS, figure4, run_to_optimal
from etkb.learner.studies.obstacles import MAX_LAYOUTS, compare_layouts
from etkb.learner.studies.sweep import MAX_RUNS, grid
from etkb.match.compare import MAX_MATCHES, compare_all
from etkb.match.sim import MatchConfig

HUGE = 1_000_000_000

CLI_CASES = [
    ["match", "compare", "--matches", str(HUGE)],
    ["learn", "figure3", "--episodes", str(HUGE)],
    ["learn", "figure3", "--n-steps", str(HUGE)],
    ["learn", "figure4", "--episodes", str(HUGE)],
    ["learn", "figure4", "--seeds", str(HUGE)],
    ["learn", "optimal", "--seeds", str(HUGE)],
    ["learn", "optimal", "--workers", str(HUGE)],
    ["learn", "sweep", "--seeds", str(HUGE)],
    ["learn", "sweep", "--n-steps", str(HUGE)],
    ["learn", "diagnose", "--episodes", str(HUGE)],
    ["learn", "obstacles", "--layouts", str(HUGE)],
    ["learn", "exact", "--workers", str(HUGE)],
]


@pytest.mark.parametrize("argv", CLI_CASES, ids=[" ".join(a[:3]) for a in CLI_CASES])
def test_a_count_over_its_bound_is_refused_at_once_by_the_cli(argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where the commands' default output folders would go
    start = time.monotonic()
    r = CliRunner().invoke(cli, argv)
    assert r.exit_code == 2 and "is not in the range" in r.output, r.output
    assert "Traceback" not in r.output and time.monotonic() - start < 10
    assert not any(tmp_path.iterdir())  # nothing written


def test_the_grid_is_counted_before_it_is_built():
    start = time.monotonic()
    with pytest.raises(ValueError, match=f"runs of the grid must be a whole number <= {MAX_RUNS}"):
        grid(fields=[(4, 4)], configs=("default",), seeds=range(HUGE))
    # 100,000 runs fit: 50,000 seeds x 2 configurations
    assert len(grid(fields=[(4, 4)], configs=("default", "paper"), seeds=range(50_000))) == MAX_RUNS
    assert time.monotonic() - start < 30


@pytest.mark.parametrize("call, name", [
    (lambda: Agent(HalfFieldMDP(), AgentConfig(), np.random.default_rng(0)).run(MAX_EPISODES + 1),
     "episodes"),
    (lambda: AgentConfig(n_steps=MAX_STEPS + 1), "n_steps"),
    (lambda: AgentConfig(max_steps=HUGE), "max_steps"),
    (lambda: run_to_optimal(HalfFieldMDP(), AgentConfig(), 0, eval_every=HUGE), "eval_every"),
    (lambda: figure4(None, seeds=range(MAX_SEEDS + 1)), "number of seeds"),  # type: ignore[arg-type]
    (lambda: compare_layouts(MAX_LAYOUTS + 1), "n_layouts"),
    (lambda: map_tasks(abs, [1], workers=MAX_WORKERS + 1), "workers"),
    (lambda: compare_all(MAX_MATCHES + 1, [("mixed", MatchConfig(ticks=10))]), "matches"),
])
def test_a_count_over_its_bound_is_a_value_error_naming_it(call, name):
    start = time.monotonic()
    with pytest.raises(ValueError, match=name):
        call()
    assert time.monotonic() - start < 10

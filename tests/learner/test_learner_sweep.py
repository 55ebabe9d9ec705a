"""Sweeps: the grid, the serial run, and a 2-process Dask cluster giving the same numbers."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from click.testing import CliRunner

from etkb.cli import cli
from etkb.learner.studies.backend import map_tasks
from etkb.learner.studies.sweep import grid, run_sweep, same_numbers, summarise, write_sweep

SMALL = dict(fields=[(4, 4), (5, 4)], configs=["default", "glie-q-lambda"], seeds=[0, 1],
             max_episodes=30_000)


def test_the_grid_is_every_combination_in_order():
    tasks = grid(**SMALL)
    assert len(tasks) == 8
    assert [t.seed for t in tasks[:2]] == [0, 1] and tasks[0].field == "4x4"
    assert {t.n_steps for t in tasks if t.config == "glie-q-lambda"} == {4}


@pytest.mark.parametrize("kwargs, message", [
    ({"configs": ["nope"]}, "configs must be among"),
    ({"schedules": ["weekly"]}, "schedules must be among"),
    ({"seeds": []}, "seeds must name at least one value"),
    ({"fields": [(13, 12)]}, "at most 150 homes"),
    ({"seeds": [-1]}, "seeds must be whole numbers"),
])
def test_bad_grids_are_refused_before_anything_runs(kwargs, message):
    with pytest.raises(ValueError, match=message):
        grid(**{**SMALL, **kwargs})


def test_a_two_process_cluster_gives_the_serial_numbers(tmp_path):
    pytest.importorskip("distributed")
    tasks = grid(**SMALL)
    serial = run_sweep(tasks)
    cluster = run_sweep(tasks, workers=2)
    assert same_numbers(serial, cluster)
    assert all(r["episode"] is not None for r in serial)
    s = write_sweep(tmp_path, cluster)
    assert (tmp_path / "sweep.png").is_file() and len(s["cells"]) == 4
    assert (tmp_path / "sweep.csv").read_text().count("\n") == 9


def _results_held(_: int) -> int:
    """How many results the worker running this task holds, after a pause that lets the
    client read the ones before."""
    import time

    from distributed import get_worker

    time.sleep(0.3)
    return len(get_worker().data)


def test_a_worker_frees_each_result_once_it_is_read():
    # A worker that kept every result until the whole map ended ran its later tasks up
    # to three times slower (etkb learn exact on 1 worker: 0.30 s a task, then 0.99 s).
    pytest.importorskip("distributed")
    from etkb.learner.studies.backend import session

    with session(workers=1) as client:
        held = map_tasks(_results_held, list(range(8)), client=client)
    assert max(held) <= 2, held


def test_summary_counts_runs_that_stay():
    rows = [{"field": "4x4", "goals": "2,3", "config": "c", "schedule": "own", "n_steps": 1,
             "seed": s, "max_episodes": 10, "eval_every": 0, "episode": e, "seconds": 0.1,
             "episodes_played": 10, "steps": 5, "final_percent": p, "stays": st}
            for s, (e, p, st) in enumerate([(4, 100.0, True), (None, 90.0, False),
                                            (6, 100.0, True)])]
    (cell,) = summarise(rows)
    assert (cell["runs"], cell["all_optimal"], cell["median_episodes"]) == (3, 2, 5.0)
    assert cell["final_percent_min"] == 90.0


def test_map_tasks_refuses_bad_arguments():
    with pytest.raises(ValueError, match="workers must be a whole number"):
        map_tasks(abs, [1], workers=-1)
    with pytest.raises(ValueError, match="scheduler must be an address"):
        map_tasks(abs, [1], scheduler="localhost")
    assert map_tasks(abs, [-1, 2]) == [1, 2]


def test_cli_sweep_serially_and_optimal_on_another_field(tmp_path):
    r = CliRunner().invoke(cli, ["learn", "sweep", "--workers", "0", "--field", "4x4",
                                 "--field", "5x4", "--seeds", "2", "--no-progress", "--json",
                                 "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert [c["all_optimal"] for c in json.loads(r.output)["cells"]] == [2, 2]
    r = CliRunner().invoke(cli, ["learn", "optimal", "--field", "6x5", "--seeds", "1",
                                 "--no-progress", "--out", str(tmp_path)])
    assert r.exit_code == 0 and "6x5" in r.output and "1/1" in r.output, r.output
    assert not (tmp_path / "optimal.png").exists()  # figures drawn only when asked for
    r = CliRunner().invoke(cli, ["learn", "sweep", "--field", "9", "--out", str(tmp_path)])
    assert r.exit_code == 2 and "is not a field WxH" in r.output


def test_learn_optimal_draws_its_figure_only_with_png_and_imports_matplotlib_only_then(
        tmp_path):
    code = ("import sys; from etkb.cli import cli; "
            "cli(sys.argv[1:], standalone_mode=False); "
            "print('matplotlib' in sys.modules)")
    for flag, drawn in (("--no-png", False), ("--png", True)):
        out = tmp_path / flag
        r = subprocess.run([sys.executable, "-c", code, "learn", "optimal", "--seeds", "1",
                            "--no-progress", flag, "--out", str(out)],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip().endswith(str(drawn)), r.stdout
        assert (out / "optimal.png").exists() is drawn and (out / "optimal.json").exists()


def test_the_cli_names_the_sweep_schedules():
    from etkb.cli import learn
    from etkb.learner.studies.sweep import SCHEDULES

    assert set(learn._SCHEDULES) == set(SCHEDULES)


def test_a_6x5_field_end_to_end_rules_kb_decide(tmp_path, monkeypatch):
    """--field reaches the knowledge base: learn the 6x5 rules, init a 6x5 KB, decide."""
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    assert runner.invoke(cli, ["learn", "rules", "--field", "6x5", "--out", "r.etr"]
                         ).exit_code == 0
    r = runner.invoke(cli, ["kb", "init", "--field", "6x5", "--goals", "3,4"])
    assert r.exit_code == 0, r.output
    assert "492 rules added" in runner.invoke(cli, ["kb", "import", "r.etr"]).output
    r = runner.invoke(cli, ["decide", "--robot", "1", "--ball", "20", "--occupied", "8"])
    assert r.exit_code == 0 and r.output.startswith("walk: the robot to 7"), r.output
    r = runner.invoke(cli, ["kb", "init", "--kb", "x.sqlite", "--field", "6x5", "--goals", "9"])
    assert r.exit_code == 2 and "goal row 1..6" in r.output


@pytest.mark.parametrize("n, threads", [(0, 1), (1, 4), (40, 2), (200, 2), (1000, 16), (7, 1)])
def test_guided_batches_cover_every_item_and_shrink_to_single_items(n, threads):
    from etkb.learner.studies.backend import batch_sizes

    sizes = batch_sizes(n, threads)
    assert sum(sizes) == n and all(k >= 1 for k in sizes)
    assert sizes == sorted(sizes, reverse=True)
    assert not sizes or sizes[-1] == 1
    assert len(sizes) < max(2, n) or n <= 2 * threads


def test_batches_are_checked():
    from etkb.learner.studies.backend import batch_sizes

    with pytest.raises(ValueError, match="batch must be a whole number"):
        map_tasks(abs, [1], batch=-1)
    with pytest.raises(ValueError, match="threads must be a whole number"):
        batch_sizes(3, 0)

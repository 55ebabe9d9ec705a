"""The benchmark harness: turns taken in rotating order, both clocks, the older tree."""

import subprocess
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import harness  # noqa: E402


def test_alternate_rotates_who_goes_first():
    order: list[str] = []

    def round_of(name):
        def one():
            order.append(name)
            return harness.Timing([1.0], [0.5])
        return one

    out = harness.alternate({"a": round_of("a"), "b": round_of("b"), "c": round_of("c")}, 3)
    assert order == ["a", "b", "c", "b", "c", "a", "c", "a", "b"]
    assert out["a"].wall == [1.0] * 3 and out["a"].cpu == [0.5] * 3


def test_interleaved_times_every_candidate_on_both_clocks():
    calls = {"x": 0, "y": 0}

    def bump(k):
        calls[k] += 1

    t = harness.interleaved({"x": lambda: bump("x"), "y": lambda: bump("y")},
                            rounds=4, number=3, warmup=1)
    assert calls == {"x": 13, "y": 13}
    assert len(t["x"].wall) == len(t["x"].cpu) == 4
    assert all(v >= 0 for v in t["y"].wall + t["y"].cpu)


def test_chunked_gives_one_sample_per_item_chunk():
    seen: list[int] = []
    one = harness.chunked(seen.append, [(i,) for i in range(5)], chunk=2)
    for _ in range(4):
        assert len(one().wall) == 1
    assert seen == [0, 1, 2, 3, 4, 0, 1]


def test_in_child_reports_the_value_and_the_childs_memory():
    child = harness.in_child(sum, [1, 2, 3])
    assert child.value == 6 and child.wall >= 0


def test_machine_names_the_cores_and_the_load():
    assert "cores, load " in harness.machine()


def _has_git() -> bool:
    try:
        subprocess.run(["git", "-C", str(harness.ROOT), "rev-parse", "HEAD"], check=True,
                       capture_output=True)
    except (OSError, subprocess.CalledProcessError):
        return False
    return True


@pytest.mark.skipif(not _has_git(), reason="needs the repository's git history")
def test_a_worker_on_an_older_tree_imports_etkb_from_that_tree():
    tree = harness.older_tree("HEAD")
    assert tree is not None and (tree / "etkb" / "__init__.py").is_file()
    with harness.TreeWorker(tree) as older, harness.TreeWorker() as today:
        assert older.call("harness:origin", "etkb").startswith(str(tree))
        assert today.call("harness:origin", "etkb").startswith(str(harness.ROOT))
        with pytest.raises(RuntimeError, match="ModuleNotFoundError"):
            older.call("no_such_module:f")
        assert older.call("harness:machine").startswith(f"{harness.os.cpu_count()} cores")


def test_an_unknown_ref_has_no_tree():
    assert harness.older_tree("no-such-ref-anywhere") is None
    assert harness.older_tree("no-such-ref-anywhere", paths=()) is None


def test_quantile_is_a_sample_at_its_rank_and_refuses_nonsense():
    values = [float(v) for v in range(100, 0, -1)]
    assert harness.quantile(values, 0.5) == 51.0
    assert harness.quantile(values, 0.99) == 100.0 and harness.quantile(values, 1.0) == 100.0
    assert harness.quantile(values, 0.0) == 1.0
    with pytest.raises(ValueError, match="quantile"):
        harness.quantile([], 0.5)
    with pytest.raises(ValueError, match="quantile"):
        harness.quantile(values, 1.5)


def test_latency_keeps_one_sample_a_call_on_both_clocks():
    lat = harness.Latency()
    for n in (1, 200_000, 1):
        with lat:
            sum(range(n))
    assert len(lat.wall) == len(lat.cpu) == 3
    # The busy call is the slowest on the thread's clock (the wall clock may catch a
    # preemption of another call on a loaded machine): the samples are the calls', in order.
    assert lat.cpu.index(max(lat.cpu)) == 1
    assert lat.quantile(1.0, "cpu") == max(lat.cpu)
    assert lat.quantile(0.0, "wall") == min(lat.wall)
    lat.clear()
    assert lat.wall == [] and lat.cpu == []


def test_the_thread_clock_of_a_latency_leaves_out_a_sleep():
    lat = harness.Latency()
    with lat:
        time.sleep(0.05)
    assert lat.wall[0] >= 0.05 and lat.cpu[0] < 0.04


def test_stopwatch_times_the_block_on_three_clocks():
    with harness.stopwatch() as sw:
        time.sleep(0.05)
        sum(range(300_000))
    assert sw.wall >= 0.05
    assert 0 < sw.thread <= sw.cpu + 1e-3 and sw.cpu < sw.wall


def test_run_process_counts_the_childs_cpu_not_this_process():
    busy = harness.run_process([sys.executable, "-c", "sum(range(3_000_000))"], check=True)
    idle = harness.run_process([sys.executable, "-c", "import time; time.sleep(0.3)"])
    assert busy.cpu[0] > 0.02 and busy.wall[0] > 0
    assert idle.wall[0] >= 0.3 and idle.cpu[0] < idle.wall[0] - 0.1
    with pytest.raises(subprocess.CalledProcessError):
        harness.run_process([sys.executable, "-c", "raise SystemExit(3)"], check=True)


def test_cpu_seconds_reads_this_process():
    pytest.importorskip("psutil")
    pid = harness.os.getpid()
    before = harness.cpu_seconds([pid])[pid]
    sum(range(2_000_000))
    assert harness.cpu_seconds([pid])[pid] > before


@pytest.mark.skipif(not _has_git(), reason="needs the repository's git history")
def test_an_older_whole_tree_holds_more_than_the_package():
    tree = harness.older_tree("HEAD", paths=())
    assert tree is not None and (tree / "pyproject.toml").is_file()
    assert harness.older_tree("HEAD", paths=()) == tree
    assert harness.older_tree("HEAD") != tree

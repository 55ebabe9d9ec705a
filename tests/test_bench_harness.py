"""The benchmark harness: turns taken in rotating order, both clocks, the older tree."""

import subprocess
import sys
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

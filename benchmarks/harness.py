"""What every benchmark times with: clocks, interleaved rounds, peak memory, a forked child,
and an older tree of etkb from git as the baseline, run beside today's in the same run.

The benchmarks run as scripts (``python benchmarks/bench_engine.py``), so this folder is
on ``sys.path`` and they ``import harness``. The rules it keeps for them:

* **Interleave.** A candidate and its baseline take turns, round by round, the one that
  goes first changing each round (:func:`interleaved`, :func:`alternate`), so a shared
  machine's load falls on both alike and the ratio between them holds when the absolute
  figures move.
* **Say which clock.** Wall time (``perf_counter``) is what a user waits; this process's
  CPU time (``process_time``) leaves out the time other processes held the core. Each
  :class:`Timing` keeps both; :func:`set_clock` picks the one a script reports.
* **Say the machine.** :func:`machine` is the line every report starts with: the cores and
  the load average while it ran.
* **Time a stretch, a call, a process.** :func:`stopwatch` times a block on the wall clock,
  this process's CPU and the calling thread's CPU; a :class:`Latency` collects one sample a
  call of a hot path (a tick, a cycle) and gives its percentiles on both clocks;
  :func:`run_process` times a whole child process with the CPU time it used.
* **The older tree is a whole tree.** :func:`older_tree` unpacks a git ref with
  ``git archive`` into a temporary folder; a :class:`TreeWorker` runs a benchmark's own
  function in a child process that imports etkb from that tree (and a second one from
  today's), so both sides pay the same start-up and nothing of one leaks into the other.
"""

from __future__ import annotations

import atexit
import contextlib
import gc
import importlib
import importlib.util
import io
import itertools
import json
import multiprocessing as mp
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
"""The tree these benchmarks belong to (today's etkb)."""
HERE = Path(__file__).resolve().parent

__all__ = ["ROOT", "Latency", "Stopwatch", "Timing", "TreeWorker", "alternate", "chunked",
           "clock", "cpu_seconds", "in_child", "interleaved", "machine", "measure",
           "module_from_git", "older_tree", "peak_rss_kib", "quantile", "run_process",
           "set_clock", "stopwatch", "workers"]


clock: Callable[[], float] = time.perf_counter
"""The clock a script reports in: wall time unless :func:`set_clock` chose CPU time."""


def set_clock(name: str) -> Callable[[], float]:
    """Report in ``"wall"`` (``perf_counter``) or ``"cpu"`` (this process's ``process_time``)."""
    global clock
    clock = {"wall": time.perf_counter, "cpu": time.process_time}[name]
    return clock


def machine() -> str:
    """``N cores, load a b c``: what every figure is measured on (the load while it ran)."""
    try:
        load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:  # pragma: no cover - not on Linux or macOS
        load = "unknown"
    return f"{os.cpu_count()} cores, load {load}"


@dataclass
class Timing:
    """Seconds per call, one sample per round, on both clocks."""

    wall: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)

    def add(self, wall: float, cpu: float) -> None:
        self.wall.append(wall)
        self.cpu.append(cpu)

    def samples(self) -> list[float]:
        """The samples on the clock the script reports in."""
        return self.cpu if clock is time.process_time else self.wall

    @property
    def median(self) -> float:
        return statistics.median(self.samples())

    @property
    def best(self) -> float:
        return min(self.samples())

    def quantile(self, q: float, on: str | None = None) -> float:
        """The ``q`` quantile (0.99: the 99th percentile) on clock ``on`` (``"wall"`` or
        ``"cpu"``; None: the one the script reports in)."""
        values = self.samples() if on is None else {"wall": self.wall, "cpu": self.cpu}[on]
        return quantile(values, q)

    def as_dict(self) -> dict[str, list[float]]:
        return {"wall": self.wall, "cpu": self.cpu}

    @classmethod
    def from_dict(cls, d: Mapping[str, list[float]]) -> Timing:
        return cls(list(d["wall"]), list(d["cpu"]))


def quantile(values: Sequence[float], q: float) -> float:
    """The ``q`` quantile of ``values`` as one of them, the sample at rank ``q * n`` (no
    interpolation: a 99th percentile is a tick that happened)."""
    if not values or not 0.0 <= q <= 1.0:
        raise ValueError(f"quantile needs samples and 0 <= q <= 1, got {len(values)} and {q}")
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


class Latency(Timing):
    """One sample a call of a hot path (a tick, a cycle), on the wall clock and the CPU time
    of the thread that made the call (``thread_time``: the other threads and processes
    holding a core meanwhile do not count in it). Time a call with ``with latency: ...``:
    the two clocks are read at each end and nothing else, so the sample is the call's
    (the calls may nest: one Latency for a cycle, another for the decision inside it)."""

    def __init__(self) -> None:
        super().__init__()
        self._start = (0.0, 0.0)

    def __enter__(self) -> Latency:
        # The thread clock is a system call; read outside the wall clock's span, it does
        # not count in the wall sample.
        cpu = time.thread_time()
        self._start = (time.perf_counter(), cpu)
        return self

    def __exit__(self, *exc: object) -> None:
        wall = time.perf_counter()
        cpu = time.thread_time()
        self.wall.append(wall - self._start[0])
        self.cpu.append(cpu - self._start[1])

    def clear(self) -> None:
        """Forget the samples so far (a warm-up's)."""
        self.wall.clear()
        self.cpu.clear()


@dataclass
class Stopwatch:
    """What :func:`stopwatch` measured: seconds of wall time, of this process's CPU and of
    the calling thread's CPU (filled in when the block ends)."""

    wall: float = 0.0
    cpu: float = 0.0
    thread: float = 0.0


@contextlib.contextmanager
def stopwatch() -> Iterator[Stopwatch]:
    """``with stopwatch() as sw: ...``: the block timed on all three clocks (``sw.wall``,
    ``sw.cpu``, ``sw.thread``), for a stretch whose set-up is not timed (a loop's tables
    built before it) or one timed once (a warm-up, a whole run)."""
    sw = Stopwatch()
    w, c, t = time.perf_counter(), time.process_time(), time.thread_time()
    try:
        yield sw
    finally:
        sw.wall = time.perf_counter() - w
        sw.cpu = time.process_time() - c
        sw.thread = time.thread_time() - t


def run_process(argv: Sequence[str], env: Mapping[str, str] | None = None,
                cwd: Path | str | None = None, *, check: bool = False,
                stdout: int | None = subprocess.DEVNULL,
                stderr: int | None = subprocess.DEVNULL) -> Timing:
    """One run of ``argv`` as a fresh process: its wall time and the CPU time (user and
    system) it and the processes it waited for used, from ``resource.getrusage``.

    ``cwd`` None runs it from a neutral folder: ``python -c`` puts the working folder first
    on ``sys.path``. ``check`` raises on a non-zero exit (a benchmark of a failing run is
    no benchmark); by default the run's output is dropped."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = time.perf_counter()
    subprocess.run(list(argv), stdout=stdout, stderr=stderr, check=check,
                   env=None if env is None else dict(env),
                   cwd=tempfile.gettempdir() if cwd is None else cwd)
    wall = time.perf_counter() - wall
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return Timing([wall], [cpu])


def cpu_seconds(pids: Sequence[int]) -> dict[int, float]:
    """The CPU seconds (user and system) each of the running processes ``pids`` has used so
    far (needs psutil): read before and after a stretch, for where a pool's CPU went."""
    import psutil

    out = {}
    for pid in pids:
        t = psutil.Process(pid).cpu_times()
        out[pid] = t.user + t.system
    return out


def _once(fn: Callable[[], object], number: int) -> tuple[float, float]:
    gc.collect()
    w, c = time.perf_counter(), time.process_time()
    for _ in range(number):
        fn()
    return (time.perf_counter() - w) / number, (time.process_time() - c) / number


def measure(fn: Callable[[], object], *, rounds: int = 5, number: int = 1,
            warmup: int = 1) -> Timing:
    """``fn`` timed ``rounds`` times, ``number`` calls a round, after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    t = Timing()
    for _ in range(rounds):
        t.add(*_once(fn, number))
    return t


def alternate(rounds: Mapping[str, Callable[[], Timing]], count: int) -> dict[str, Timing]:
    """``count`` rounds of each entry, taking turns (the first to go shifts each round).

    Each entry times itself and returns its :class:`Timing` (a :class:`TreeWorker` call
    does, so the pipe to the child is not timed); the samples of its rounds are joined."""
    names = list(rounds)
    out = {name: Timing() for name in names}
    for i in range(count):
        shift = i % len(names)
        for name in names[shift:] + names[:shift]:
            t = rounds[name]()
            out[name].wall.extend(t.wall)
            out[name].cpu.extend(t.cpu)
    return out


def interleaved(fns: Mapping[str, Callable[[], object]], *, rounds: int = 7, number: int = 1,
                warmup: int = 1) -> dict[str, Timing]:
    """Each of ``fns`` timed in turn, ``rounds`` times ``number`` calls (see :func:`alternate`)."""
    for fn in fns.values():
        for _ in range(warmup):
            fn()

    def round_of(fn: Callable[[], object]) -> Callable[[], Timing]:
        return lambda: Timing(*map(lambda v: [v], _once(fn, number)))

    return alternate({name: round_of(fn) for name, fn in fns.items()}, rounds)


def chunked(fn: Callable[..., object], items: Sequence[tuple[Any, ...]],
            chunk: int = 1000) -> Callable[[], Timing]:
    """A round for :func:`alternate`: ``fn(*item)`` over the next ``chunk`` items (cycling
    through them), one sample of seconds per item. Deciders given the same items see the
    same chunk in the same round."""
    parts = itertools.cycle([items[i:i + chunk] for i in range(0, len(items), chunk)])

    def one() -> Timing:
        part = next(parts)
        w, c = time.perf_counter(), time.process_time()
        for item in part:
            fn(*item)
        n = len(part)
        return Timing([(time.perf_counter() - w) / n], [(time.process_time() - c) / n])

    return one


def peak_rss_kib() -> int:
    """This process's peak resident memory so far, in KiB (Linux; 0 elsewhere)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


@dataclass(frozen=True)
class Child:
    """What :func:`in_child` measured: seconds on both clocks, the MiB the call added to the
    child's peak memory (None where it cannot be read), and what the call returned."""

    wall: float
    cpu: float
    peak_mib: float | None
    value: Any


def _child(fn: Callable[..., object], args: tuple[object, ...], conn: Any) -> None:
    before = peak_rss_kib()
    w, c = time.perf_counter(), time.process_time()
    value = fn(*args)
    wall, cpu = time.perf_counter() - w, time.process_time() - c
    peak = (peak_rss_kib() - before) / 1024 if before else None
    conn.send(Child(wall, cpu, peak, value))


def in_child(fn: Callable[..., object], *args: object) -> Child:
    """``fn(*args)`` in a forked child, so its peak memory is its own (in this process where
    the platform cannot fork; then the memory is not measured)."""
    if "fork" not in mp.get_all_start_methods():
        w, c = time.perf_counter(), time.process_time()
        value = fn(*args)
        return Child(time.perf_counter() - w, time.process_time() - c, None, value)
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe()
    p = ctx.Process(target=_child, args=(fn, args, child))
    p.start()
    try:
        return parent.recv()  # type: ignore[no-any-return]
    finally:
        p.join()


_TREES: dict[tuple[str, tuple[str, ...]], Path] = {}


@atexit.register
def _remove_trees() -> None:
    for into in _TREES.values():
        shutil.rmtree(into, ignore_errors=True)


def older_tree(ref: str, paths: Sequence[str] = ("etkb",)) -> Path | None:
    """The ``paths`` of git ``ref`` (``()``: its whole tree) unpacked into a temporary
    folder, kept for this process and removed when it ends; None when there is no git or
    no such ref: the benchmark then says so and goes on."""
    key = (ref, tuple(paths))
    if key in _TREES:
        return _TREES[key]
    try:
        data = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", ref,
                               *paths], check=True, capture_output=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    into = Path(tempfile.mkdtemp(prefix=f"etkb-{ref.replace('/', '-')[:20]}-"))
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(into, filter="data")
    _TREES[key] = into
    return into


def module_from_git(rev: str, path: str, name: str) -> ModuleType | None:
    """The one file ``path`` of commit ``rev``, imported here as module ``name`` (None: no
    git). Lighter than :class:`TreeWorker`, but its relative imports reach today's
    modules: use it only for a module whose neighbours kept their interfaces."""
    try:
        text = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{path}"],
                              check=True, capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    copy = Path(tempfile.mkdtemp(prefix="etkb-baseline-")) / Path(path).name
    copy.write_text(text, encoding="utf-8")
    spec = importlib.util.spec_from_file_location(name, copy)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


class TreeWorker:
    """A child Python that imports etkb from ``tree`` (None: today's) and runs a
    benchmark's functions on request: ``call("bench_engine:batch_round", 200_000)``.

    Arguments and results travel as JSON over the child's stdin and stdout, one line each;
    the child keeps its module state between calls (an engine built once, timed many
    times). Use it as a context manager, or :meth:`close` it."""

    def __init__(self, tree: Path | None = None) -> None:
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(
            [str(tree or ROOT), str(HERE), *filter(None, [env.get("PYTHONPATH")])])
        self.tree = tree
        self._proc = subprocess.Popen(
            # From a neutral folder: ``python -c`` puts the working folder first on sys.path.
            [sys.executable, "-c", "import harness; harness._serve()"], env=env,
            cwd=tempfile.gettempdir(), stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            text=True, bufsize=1)

    def call(self, target: str, *args: object) -> Any:
        """``module:function(*args)`` in the child, its JSON-ready result here."""
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._proc.stdin.write(json.dumps([target, list(args)]) + "\n")
        line = self._proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the benchmark worker on {self.tree or ROOT} died "
                               f"running {target}")
        answer = json.loads(line)
        if "error" in answer:
            raise RuntimeError(f"{target} in {self.tree or ROOT}: {answer['error']}")
        return answer["value"]

    def timing(self, target: str, *args: object) -> Callable[[], Timing]:
        """A round for :func:`alternate`: the child's call, which returns a Timing's dict."""
        return lambda: Timing.from_dict(self.call(target, *args))

    def close(self) -> None:
        if self._proc.poll() is None:
            assert self._proc.stdin is not None
            self._proc.stdin.close()
            try:
                self._proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()

    def __enter__(self) -> TreeWorker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def origin(module: str) -> str:
    """Where ``module`` is imported from (in a worker: which tree it runs)."""
    return str(importlib.import_module(module).__file__)


def _serve() -> None:
    """The child of a :class:`TreeWorker`: one JSON request a line, one answer a line."""
    out = sys.stdout
    sys.stdout = sys.stderr  # what a benchmark function prints must not break the pipe
    for line in sys.stdin:
        target, args = json.loads(line)
        module, _, name = target.partition(":")
        try:
            value = getattr(importlib.import_module(module), name)(*args)
            text = json.dumps({"value": value})
        except Exception as e:  # noqa: BLE001 - reported to the parent, which raises
            text = json.dumps({"error": f"{type(e).__name__}: {e}"})
        out.write(text + "\n")
        out.flush()
    # Leave without tearing the heap down: freeing an engine of 200,000 rules object by
    # object takes longer than the benchmark's own rounds.
    sys.stderr.flush()
    os._exit(0)


@contextlib.contextmanager
def workers(baseline: str | None) -> Iterator[tuple[TreeWorker, TreeWorker | None]]:
    """Today's worker and, when ``baseline`` names a ref git has, the older tree's."""
    tree = older_tree(baseline) if baseline else None
    with TreeWorker() as today:
        if tree is None:
            yield today, None
            return
        with TreeWorker(tree) as older:
            yield today, older

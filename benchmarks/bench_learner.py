"""Steps per second of the learning loop: compiled vs a minimal loop, pure Python, MushroomRL;
and the throughput of a sweep on 2 Dask workers against 1.

Run: ``.venv/bin/python benchmarks/bench_learner.py [--episodes N] [--sweep-tasks N]``

Every contender plays SARSA(lambda) with replacing traces truncated to the last 4
pairs, epsilon 0.1 and alpha 0.1 constant, on the same half-field MDP (the 4 x 4
field, the paper's rewards), and the ratios are against the measurements of this
same run:

* ``compiled``      etkb.learner.algorithm.core.run_block_jit (numba; compile time excluded,
                    measured apart)
* ``minimal``       the least numba code that plays the same algorithm (below): no
                    options, no visit counters; it draws the same random numbers and
                    must end with the same table bit for bit, which the benchmark checks
* ``plain``         the same source run as plain Python (the agreement test's path)
* ``careful-py``    a pure-Python loop written for speed: lists, random.Random, a
                    4-entry trace window
* ``textbook-py``   the textbook loop: a full numpy eligibility table decayed and
                    applied every step
* ``mushroom``      MushroomRL 1.10.2 ``SARSALambda`` (if importable): the same
                    dynamics as a MushroomRL ``Environment``; MushroomRL has no action
                    masks, so a disallowed action leaves the state unchanged with the
                    step reward

MushroomRL is not in the ``bench`` extra: version 1.10.2 pins numpy 1.24.4 and
torch 2.5.1, which would downgrade the project's numpy. To include it, install it
without its pins: ``.venv/bin/pip install --no-deps mushroom-rl==1.10.2
opencv-python-headless pygame torch`` (it imports cv2 and pygame at import time).
The comparison is skipped, with a message, when it cannot be imported.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import random
from collections.abc import Callable, Iterator
from typing import Any

import harness
import numpy as np
from numba import njit

from etkb.learner.algorithm import core
from etkb.learner.algorithm.agents import Agent, AgentConfig
from etkb.learner.algorithm.mdp import HalfFieldMDP

N_STEPS, LAM, GAMMA, EPS, ALPHA = 4, 0.9, 1.0, 0.1, 0.1
core.run_block_jit  # noqa: B018 - makes the compiled loop, registering next_u01 with numba


def bench_compiled(mdp: HalfFieldMDP, episodes: int, compiled: bool = True) -> tuple[int, float]:
    agent = Agent(mdp, AgentConfig(n_steps=N_STEPS), np.random.default_rng(0), compiled=compiled)
    with harness.stopwatch() as sw:
        agent.run(episodes)
    return agent.steps_done, sw.wall


@njit(cache=True)
def _minimal_choose(q, mask, s, eps, rs):  # type: ignore[no-untyped-def]
    if core.next_u01(rs) < eps:
        k = 0
        for a in range(8):
            k += mask[s, a]
        j = int(core.next_u01(rs) * k)
        for a in range(8):
            if mask[s, a]:
                if j == 0:
                    return a
                j -= 1
    best = -np.inf
    nb = 0
    first = -1
    for a in range(8):
        if mask[s, a]:
            if q[s, a] > best:
                best, nb, first = q[s, a], 1, a
            elif q[s, a] == best:
                nb += 1
    if nb == 1:
        return first
    j = int(core.next_u01(rs) * nb)
    for a in range(8):
        if mask[s, a] and q[s, a] == best:
            if j == 0:
                return a
            j -= 1
    return first


@njit(cache=True)
def _minimal_sarsa(q, nxt, rew, mask, term, starts, episodes, rs):  # type: ignore[no-untyped-def]
    """SARSA(lambda), replacing traces over the last 4 pairs, constant eps and alpha."""
    ws = np.zeros(N_STEPS, np.int64)
    wa = np.zeros(N_STEPS, np.int64)
    decay = GAMMA * LAM
    steps = 0
    for _ in range(episodes):
        s = starts[int(core.next_u01(rs) * starts.shape[0])]
        a = _minimal_choose(q, mask, s, EPS, rs)
        head = 0
        length = 0
        t = 0
        while True:
            s2 = nxt[s, a]
            t += 1
            ws[head] = s
            wa[head] = a
            head = head + 1 if head + 1 < N_STEPS else 0
            length = min(length + 1, N_STEPS)
            done = term[s2]
            if done:
                delta = rew[s, a] - q[s, a]
            else:
                a2 = _minimal_choose(q, mask, s2, EPS, rs)
                delta = rew[s, a] + GAMMA * q[s2, a2] - q[s, a]
            w = 1.0
            i = head
            for k in range(length):
                i = i - 1 if i > 0 else N_STEPS - 1
                dup = False
                j = head
                for _ in range(k):
                    j = j - 1 if j > 0 else N_STEPS - 1
                    if ws[j] == ws[i] and wa[j] == wa[i]:
                        dup = True
                        break
                if not dup:
                    q[ws[i], wa[i]] += ALPHA * delta * w
                w *= decay
            if done or t >= 1000:
                break
            s, a = s2, a2
        steps += t
    return steps


@njit(cache=True)
def _minimal_choose_p(q, mask, s, eps, rs):  # type: ignore[no-untyped-def]
    if core.next_u01(rs) < eps:
        k = 0
        for a in range(q.shape[1]):
            k += mask[s, a]
        j = int(core.next_u01(rs) * k)
        for a in range(q.shape[1]):
            if mask[s, a]:
                if j == 0:
                    return a
                j -= 1
    best = -np.inf
    nb = 0
    first = -1
    for a in range(q.shape[1]):
        if mask[s, a]:
            if q[s, a] > best:
                best, nb, first = q[s, a], 1, a
            elif q[s, a] == best:
                nb += 1
    if nb == 1:
        return first
    j = int(core.next_u01(rs) * nb)
    for a in range(q.shape[1]):
        if mask[s, a] and q[s, a] == best:
            if j == 0:
                return a
            j -= 1
    return first


@njit(cache=True)
def _minimal_sarsa_p(q, nxt, rew, mask, term, starts, episodes, rs, n_steps, eps, alpha, lam,  # type: ignore[no-untyped-def]
                     gamma):
    """The same, with the parameters and the number of actions known only at run time."""
    ws = np.zeros(n_steps, np.int64)
    wa = np.zeros(n_steps, np.int64)
    decay = gamma * lam
    steps = 0
    for _ in range(episodes):
        s = starts[int(core.next_u01(rs) * starts.shape[0])]
        a = _minimal_choose_p(q, mask, s, eps, rs)
        head = 0
        length = 0
        t = 0
        while True:
            s2 = nxt[s, a]
            t += 1
            ws[head] = s
            wa[head] = a
            head = head + 1 if head + 1 < n_steps else 0
            length = min(length + 1, n_steps)
            done = term[s2]
            if done:
                delta = rew[s, a] - q[s, a]
            else:
                a2 = _minimal_choose_p(q, mask, s2, eps, rs)
                delta = rew[s, a] + gamma * q[s2, a2] - q[s, a]
            w = 1.0
            i = head
            for k in range(length):
                i = i - 1 if i > 0 else n_steps - 1
                dup = False
                j = head
                for _ in range(k):
                    j = j - 1 if j > 0 else n_steps - 1
                    if ws[j] == ws[i] and wa[j] == wa[i]:
                        dup = True
                        break
                if not dup:
                    q[ws[i], wa[i]] += alpha * delta * w
                w *= decay
            if done or t >= 1000:
                break
            s, a = s2, a2
        steps += t
    return steps


def bench_minimal(mdp: HalfFieldMDP, episodes: int, seed_from: Agent, runtime: bool = False,
                  rs: np.ndarray | None = None) -> tuple[int, float, np.ndarray]:
    t = mdp.tables
    q = np.zeros((t.n_states, t.n_actions))
    rs = seed_from._rs.copy() if rs is None else rs
    args = (q, t.next_state, t.reward, t.mask, t.terminal, t.starts, episodes, rs)
    with np.errstate(over="ignore"), harness.stopwatch() as sw:
        if runtime:
            steps = _minimal_sarsa_p(*args, N_STEPS, EPS, ALPHA, LAM, GAMMA)
        else:
            steps = _minimal_sarsa(*args)
    return int(steps), sw.cpu, q


def bench_careful(mdp: HalfFieldMDP, episodes: int) -> tuple[int, float]:
    t = mdp.tables
    allowed = [[int(a) for a in np.flatnonzero(t.mask[s])] for s in range(t.n_states)]
    nxt = t.next_state.tolist()
    rew = t.reward.tolist()
    term = t.terminal.tolist()
    starts = t.starts.tolist()
    q = [[0.0] * t.n_actions for _ in range(t.n_states)]
    rng = random.Random(0)
    rnd, choice = rng.random, rng.choice
    decay = GAMMA * LAM

    def choose(s: int) -> int:
        acts = allowed[s]
        if rnd() < EPS:
            return choice(acts)
        row = q[s]
        best = max(row[a] for a in acts)
        return choice([a for a in acts if row[a] == best])

    steps = 0
    with harness.stopwatch() as sw:
        for _ in range(episodes):
            s = choice(starts)
            a = choose(s)
            window: list[tuple[int, int]] = []
            while True:
                s2 = nxt[s][a]
                r = rew[s][a]
                steps += 1
                if (s, a) in window:
                    window.remove((s, a))  # replacing: the latest visit only
                window.append((s, a))
                if len(window) > N_STEPS:
                    window.pop(0)
                if term[s2]:
                    delta = r - q[s][a]
                else:
                    a2 = choose(s2)
                    delta = r + GAMMA * q[s2][a2] - q[s][a]
                w = ALPHA * delta
                for ps, pa in reversed(window):
                    q[ps][pa] += w
                    w *= decay
                if term[s2]:
                    break
                s, a = s2, a2
    return steps, sw.wall


def bench_textbook(mdp: HalfFieldMDP, episodes: int) -> tuple[int, float]:
    t = mdp.tables
    q = np.zeros((t.n_states, t.n_actions))
    rng = np.random.default_rng(0)

    def choose(s: int) -> int:
        acts = np.flatnonzero(t.mask[s])
        if rng.random() < EPS:
            return int(rng.choice(acts))
        vals = q[s, acts]
        return int(rng.choice(acts[vals == vals.max()]))

    steps = 0
    with harness.stopwatch() as sw:
        for _ in range(episodes):
            e = np.zeros_like(q)
            s = int(rng.choice(t.starts))
            a = choose(s)
            while True:
                s2, r = int(t.next_state[s, a]), float(t.reward[s, a])
                steps += 1
                e[s, a] = 1.0
                if t.terminal[s2]:
                    q += ALPHA * (r - q[s, a]) * e
                    break
                a2 = choose(s2)
                q += ALPHA * (r + GAMMA * q[s2, a2] - q[s, a]) * e
                e *= GAMMA * LAM
                s, a = s2, a2
    return steps, sw.wall


def bench_mushroom(mdp: HalfFieldMDP, episodes: int) -> tuple[int, float] | str:
    try:
        from mushroom_rl.algorithms.value import SARSALambda
        from mushroom_rl.core import Core, Environment, MDPInfo
        from mushroom_rl.policy import EpsGreedy
        from mushroom_rl.utils.parameters import Parameter
        from mushroom_rl.utils.spaces import Discrete
    except Exception as err:  # not installed, or its torch does not load
        return f"not available ({type(err).__name__}: {err})"
    t = mdp.tables
    counter = {"steps": 0}

    class HalfField(Environment):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__(MDPInfo(Discrete(t.n_states), Discrete(t.n_actions), GAMMA, 1000))
            self._rng = np.random.default_rng(0)
            self._s = 0

        def reset(self, state: object = None) -> np.ndarray:
            self._s = int(t.starts[self._rng.integers(t.starts.size)])
            return np.array([self._s])

        def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, dict]:
            a = int(action[0])
            counter["steps"] += 1
            if not t.mask[self._s, a]:
                return np.array([self._s]), -1.0, False, {}
            r = float(t.reward[self._s, a])
            self._s = int(t.next_state[self._s, a])
            return np.array([self._s]), r, bool(t.terminal[self._s]), {}

    env = HalfField()
    agent = SARSALambda(env.info, EpsGreedy(epsilon=Parameter(EPS)), Parameter(ALPHA),
                        lambda_coeff=LAM, trace="replacing")
    with harness.stopwatch() as sw:
        Core(agent, env).learn(n_episodes=episodes, n_steps_per_fit=1, quiet=True)
    return counter["steps"], sw.wall


def compiled_vs_minimal(mdp: HalfFieldMDP, episodes: int, repeats: int) -> None:
    """The real loop against the minimal ones: same table checked, best of ``repeats`` each.

    Two minimal loops: one with every parameter a compile-time constant (4 steps,
    8 actions, eps, alpha, lambda, gamma), one taking them at run time as the real
    loop does. The real loop (:func:`etkb.learner.algorithm.core.run_block_jit`, called as
    ``Agent`` calls it, one block of all the episodes into preallocated per-episode
    outputs) twice: without the visit counters (``Agent(..., counts=False)``, as
    the experiments and sweeps run it) and with them (the default, which ``etkb
    learn diagnose`` reads); and ``Agent.run`` itself, which also allocates and
    returns the per-episode statistics (10,000 episodes a block). Times are the
    process's CPU time (``time.process_time``, read by :func:`harness.stopwatch`): on a
    shared machine a loop's wall time also counts the moments another process held its
    core, which moved this ratio by a factor of two between runs.
    """
    probe = Agent(mdp, AgentConfig(), np.random.default_rng(0))
    bench_minimal(mdp, 10, probe)  # compile both
    bench_minimal(mdp, 10, probe, runtime=True)
    Agent(mdp, AgentConfig(), np.random.default_rng(0), counts=False).run(10)
    names = ("compiled", "compiled+counts", "Agent.run", "minimal", "minimal-runtime")
    rates: dict[str, list[float]] = {k: [] for k in names}
    out_steps = np.zeros(episodes, dtype=np.int64)
    out_returns = np.zeros(episodes, dtype=np.float64)
    for r in range(repeats):  # interleaved, so all see the same load on a shared machine
        agents = []
        for name, counts in (("compiled", False), ("compiled+counts", True), ("Agent.run", False)):
            agent = Agent(mdp, AgentConfig(n_steps=N_STEPS), np.random.default_rng(r),
                          counts=counts)
            rs = agent._rs.copy()
            with harness.stopwatch() as sw:
                if name == "Agent.run":
                    agent.run(episodes)
                else:
                    agent._block(episodes, out_steps, out_returns)
            rates[name].append(agent.steps_done / sw.cpu)
            agents.append(agent)
        for name, runtime in (("minimal", False), ("minimal-runtime", True)):
            steps, secs, q = bench_minimal(mdp, episodes, agent, runtime, rs=rs.copy())
            rates[name].append(steps / secs)
            if not all(np.array_equal(a.q, q) and a.steps_done == steps for a in agents):
                raise SystemExit("the minimal loop is not the same algorithm: tables differ")
    best = {k: max(v) for k, v in rates.items()}
    print(f"compiled vs minimal loops, {episodes:,} episodes, best of {repeats}, CPU time "
          "(tables equal bit for bit): "
          + ", ".join(f"{k} {v:,.0f} steps/s" for k, v in best.items()))
    for loop in ("compiled", "compiled+counts", "Agent.run"):
        for name in ("minimal", "minimal-runtime"):
            print(f"{loop:15s} / {name:15s} time per step = {best[name] / best[loop]:.2f}x  "
                  "(target <= 1.2x)")
    print()


def _warm_worker() -> None:
    """Import the learner and load its compiled loop, as every worker's first task does."""
    from etkb.learner.studies.experiments import _warm_jit

    _warm_jit()


def _timed_task(task: object) -> tuple[dict[str, object], float, float]:
    """:func:`etkb.learner.studies.sweep.run_task`, the CPU seconds its process spent on it and
    those of the thread that ran it (the rest: the worker's own threads meanwhile)."""
    from etkb.learner.studies.sweep import run_task

    with harness.stopwatch() as sw:
        row = run_task(task)  # type: ignore[arg-type]
    return row, sw.cpu, sw.thread


def sweep_throughput(n_tasks: int, rounds: int = 1) -> None:
    """Runs per second of a real sweep with 1 and with 2 Dask workers, and where the CPU went.

    A third set-up, one worker process with 2 threads, is the alternative the
    sweep does not take (the loop releases the GIL, the Python between its blocks
    does not): its ratio to 1 worker is printed beside.

    With ``rounds`` > 1 the set-ups take turns that many times and each keeps its
    best runs/s, as the loop's comparison does: on the project's virtual machine
    the same runs took from 1.9 to 3.6 s of CPU in consecutive measurements with
    nothing else running in it, so one round's ratio can be off by half.

    The tasks are those of ``etkb learn sweep --field 8x6 --config default`` (one
    seeded run each, to all-optimal and as long again), on the sweep's own local
    cluster (:func:`etkb.learner.studies.backend.session`) and sent as the sweep sends
    them (:func:`etkb.learner.studies.backend.map_tasks`, guided batches). Each worker
    builds the field's model once, on the clock. Excluded: the cluster's start
    and each worker's import of the learner and load of its compiled loop
    (``client.run`` on every worker first), which a sweep pays once per worker.

    The CPU accounting separates our overhead from the machine's: per run, the
    CPU of the thread that ran it, the rest of its worker process meanwhile, and
    this process (the scheduler, the nannies and the client live here); and the
    cores all of them kept busy. On a machine shared with other work two workers
    may get much less than two cores, and the ratio then measures the sharing;
    if the runs' own CPU grows from 1 to 2 workers, the two cores slow each other.
    """
    try:
        import distributed  # noqa: F401
        import psutil
    except ImportError:
        print("sweep throughput: distributed not installed (pip install 'etkb[distributed]')")
        return
    from etkb.learner.studies.backend import map_tasks
    from etkb.learner.studies.sweep import grid, same_numbers

    tasks = grid(fields=[(8, 6)], configs=["default"], seeds=list(range(100, 100 + n_tasks)))
    me = psutil.Process()
    rates: dict[str, float] = {}
    rows: dict[str, list[dict[str, object]]] = {}
    setups = {"1 worker": (1, 1), "2 workers": (2, 1), "1 worker x 2 threads": (1, 2)}
    best: dict[str, float] = {}
    for name, (workers, threads) in [item for _ in range(rounds) for item in setups.items()]:
        with _cluster(workers, threads) as client:
            client.wait_for_workers(workers)
            client.run(_warm_worker)
            pids = [me.pid, *(int(p) for p in client.run(os.getpid).values())]
            load0 = os.getloadavg()[0]
            cpu0 = harness.cpu_seconds(pids)
            with harness.stopwatch() as sw:
                out = map_tasks(_timed_task, tasks, client=client, batch=0)
            secs = sw.wall
            cpu1 = harness.cpu_seconds(pids)
        used = {p: cpu1[p] - cpu0[p] for p in pids}
        rows[name] = [r for r, _, _ in out]
        thread_cpu = sum(c for _, _, c in out)
        worker_cpu = sum(used[p] for p in pids[1:])
        rates[name] = n_tasks / secs
        best[name] = max(best.get(name, 0.0), rates[name])
        ms = 1000.0 / n_tasks
        print(f"sweep, {name}: {n_tasks} runs (default learner, 8x6, to all-optimal) in "
              f"{secs:.2f} s = {rates[name]:.2f} runs/s (load average before {load0:.2f})")
        print(f"  CPU per run: the run's thread {thread_cpu * ms:.1f} ms, the rest of its worker "
              f"{(worker_cpu - thread_cpu) * ms:.1f} ms, scheduler+nannies+client "
              f"{used[me.pid] * ms:.1f} ms; cores busy: runs {thread_cpu / secs:.2f}, all "
              f"{(worker_cpu + used[me.pid]) / secs:.2f} of {os.cpu_count()}")
        if name == "1 worker x 2 threads" and rounds > 1:
            print(f"  this round: 2 workers / 1 worker = "
                  f"{rates['2 workers'] / rates['1 worker']:.2f}x")
    for name in setups:
        if not same_numbers(rows["1 worker"], rows[name]):
            raise SystemExit(f"the sweep on {name} did not give the numbers of 1 worker")
    load = os.getloadavg()
    of = f"best of {rounds} rounds, " if rounds > 1 else ""
    print(f"sweep throughput 2 workers / 1 worker = {best['2 workers'] / best['1 worker']:.2f}x"
          f"  ({of}target >= 1.8x on {os.cpu_count()} cores; load average {load[0]:.2f} "
          f"{load[1]:.2f} {load[2]:.2f})")
    print(f"sweep throughput 1 worker x 2 threads / 1 worker = "
          f"{best['1 worker x 2 threads'] / best['1 worker']:.2f}x  (the alternative: one "
          "process, the GIL shared)")
    print()


@contextlib.contextmanager
def _cluster(workers: int, threads: int) -> Iterator[Any]:
    """The sweep's own local cluster (:func:`etkb.learner.studies.backend.session`) for one thread
    per worker; else the same settings with ``threads`` threads in each worker."""
    from etkb.learner.studies.backend import _QUIET, session

    if threads == 1:
        with session(workers=workers) as client:
            yield client
        return
    import dask
    from distributed import Client, LocalCluster

    with dask.config.set(_QUIET), LocalCluster(
            n_workers=workers, threads_per_worker=threads, processes=True,
            dashboard_address=":0", silence_logs=40) as cluster, Client(cluster) as client:
        yield client


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=80_000,
                    help="episodes for the compiled loop (the others play fewer, see below)")
    ap.add_argument("--repeats", type=int, default=15,
                    help="rounds of compiled vs minimal (the best of each is kept)")
    ap.add_argument("--sweep-tasks", type=int, default=40,
                    help="runs per sweep-throughput measurement (0 skips it)")
    ap.add_argument("--sweep-rounds", type=int, default=1,
                    help="rounds of the sweep set-ups taking turns (the best of each is kept)")
    args = ap.parse_args()
    mdp = HalfFieldMDP()
    with harness.stopwatch() as warm_up:
        bench_compiled(mdp, 10)  # load (or compile) the cached JIT
    warm = warm_up.wall
    n = args.episodes
    compiled_vs_minimal(mdp, n, args.repeats)
    if args.sweep_tasks:
        sweep_throughput(args.sweep_tasks, args.sweep_rounds)
    runs: list[tuple[str, int, Callable[[], tuple[int, float] | str]]] = [
        ("compiled", n, lambda: bench_compiled(mdp, n)),
        ("plain", max(1, n // 80), lambda: bench_compiled(mdp, max(1, n // 80), False)),
        ("careful-py", max(1, n // 4), lambda: bench_careful(mdp, max(1, n // 4))),
        ("textbook-py", max(1, n // 80), lambda: bench_textbook(mdp, max(1, n // 80))),
        ("mushroom", max(1, n // 16), lambda: bench_mushroom(mdp, max(1, n // 16))),
    ]
    print(f"JIT load/compile before timing: {warm:.2f} s")
    rates: dict[str, float] = {}
    for name, episodes, fn in runs:
        res = fn()
        if isinstance(res, str):
            print(f"{name:12s} {res}")
            continue
        steps, secs = res
        rates[name] = steps / secs
        print(f"{name:12s} {episodes:>7d} episodes {steps:>9d} steps {secs:8.3f} s "
              f"{rates[name]:>14,.0f} steps/s")
    print()
    base = rates["compiled"]
    for name, rate in rates.items():
        if name != "compiled":
            print(f"compiled / {name:12s} = {base / rate:>10,.1f}x")


if __name__ == "__main__":
    main()

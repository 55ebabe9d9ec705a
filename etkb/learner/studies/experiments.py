"""The paper's learning experiments (Section 4, Figures 3 and 4) and the all-optimal study.

* :func:`figure3` — the timeline: cumulative episodes against cumulative steps.
* :func:`figure4` — % optimal (:func:`etkb.learner.algorithm.values.percent_optimal`) against
  episodes, one curve per number of steps 1..5, several seeds with a band.
* :func:`optimal_study` — per configuration and number of steps, the episode at
  which the greedy policy first becomes all-optimal and whether it stays so.
* :func:`run_to_optimal` — one run on any field, played until its greedy policy is
  all-optimal and has stayed so for as long again: episodes and seconds.

The pipeline's stage 1-2 (:mod:`etkb.stages.learning`) runs them with the learned
rules and the comparison with Tables 2-17.

Every function writes CSV and PNG files under ``out`` and returns plain numbers.
"""

from __future__ import annotations

import csv
import io
import json
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ...files import atomic_figure, atomic_write
from ...progress import SILENT, Reporter
from ...validate import whole
from ..algorithm import core
from ..algorithm.agents import MAX_EPISODES, Agent, AgentConfig
from ..algorithm.mdp import HalfFieldMDP
from ..algorithm.values import value_iteration

__all__ = ["PAPER", "GLIE_Q_LAMBDA", "GLIE_SARSA", "DEFAULT", "GLIE_SARSA_VISITS", "CONFIGS",
           "figure3", "figure4", "optimal_study", "first_all_optimal", "write_csv",
           "run_to_optimal", "OptimalRun", "MAX_SEEDS"]

MAX_SEEDS = 10_000
"""The most seeds of one Figure 4 (each a run of ``episodes``, its curve kept)."""

PAPER = AgentConfig()
"""The paper's set-up: SARSA(lambda), epsilon 0.1 and alpha 0.1 constant, 4 steps."""

GLIE_Q_LAMBDA = AgentConfig(algorithm="q_lambda", alpha=1.0, epsilon=1.0, epsilon_decay=0.001)
"""Watkins Q(lambda), 4 steps, with a GLIE schedule: epsilon = 1 / (1 + episode / 1000).

Tuned on the 4 x 4 field, where it is all-optimal in every run; the per-episode
decay does not scale to bigger fields (docs/learning.md). alpha = 1 copies the
target, which is exact only for one-step updates: with a longer trace a later
optimistic correction is passed back along it and can leave an action below Q*."""

GLIE_SARSA = AgentConfig(epsilon=0.3, epsilon_decay=0.001, alpha=0.3)
"""SARSA(lambda) with epsilon = 0.3 / (1 + episode / 1000): GLIE, constant alpha.

It freezes below all-optimal: alpha and epsilon both decay per episode, so an
action damaged by a noisy update and rarely taken is never repaired."""

DEFAULT = AgentConfig(algorithm="q_lambda", n_steps=1, alpha=1.0, epsilon=1.0,
                      epsilon_schedule="visits", epsilon_power=0.5)
"""The default learner, chosen by measurement on 4x4, 6x5, 8x6 and 10x7 (docs/learning.md).

One-step Q-learning (Watkins Q(lambda) with a one-pair trace), alpha = 1 (exact
for one-step updates on this deterministic model: every value stays an upper
bound of Q* and reaches it) and a per-state exploration rate
``N(s)^-0.5``, which keeps rarely visited states exploring on any field size."""

GLIE_SARSA_VISITS = AgentConfig(algorithm="sarsa_lambda", n_steps=4, alpha=1.0,
                                alpha_schedule="visits", epsilon=1.0,
                                epsilon_schedule="visits", epsilon_power=0.05)
"""SARSA(lambda), 4 steps, with the schedule that makes it converge.

epsilon(s) = N(s)^-0.05 and a per-pair alpha = 1/N(s, a): an action damaged by a
noisy update is repaired at full rate the next time it is tried, and every state
keeps exploring long enough for it to be tried. Chosen by measurement on 4 x 4
(docs/learning.md): all-optimal and staying in 20 of 20 runs, where N(s)^-0.1
reached 14 of 20 in the same budget and a per-pair alpha = N(s, a)^-0.8 or lower
fewer still."""

CONFIGS: dict[str, AgentConfig] = {"default": DEFAULT, "paper": PAPER,
                                   "glie-q-lambda": GLIE_Q_LAMBDA, "glie-sarsa": GLIE_SARSA,
                                   "glie-sarsa-visits": GLIE_SARSA_VISITS}
"""The named configurations the command line offers (``--config``)."""


@dataclass(frozen=True)
class AllOptimal:
    """When one run's greedy policy first became all-optimal, and whether it stayed."""

    episode: int | None
    """the first scored episode at 100 % optimal (None: never)"""
    stays: bool
    """it stayed at 100 % at every later scoring point"""
    final_percent: float


def first_all_optimal(eval_episodes: np.ndarray, eval_percent: np.ndarray) -> AllOptimal:
    """Read :class:`AllOptimal` off a run's scoring points."""
    hit = np.flatnonzero(eval_percent >= 100.0)
    final = float(eval_percent[-1]) if eval_percent.size else float("nan")
    if hit.size == 0:
        return AllOptimal(None, False, final)
    i = int(hit[0])
    return AllOptimal(int(eval_episodes[i]), bool(np.all(eval_percent[i:] >= 100.0)), final)


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_csv(path: Path, header: Sequence[str], rows: Sequence[Sequence[object]]) -> None:
    """Write a CSV file atomically (a temporary file beside it, then a rename)."""
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(header)
    w.writerows(rows)
    write_atomic(path, buf.getvalue())


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename: never half a file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, text)


def save_figure(fig: Any, path: Path) -> None:
    """Save a matplotlib figure atomically, as PNG."""
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_figure(fig, path, dpi=120)


# -- Figure 3 ------------------------------------------------------------------


def figure3(out: Path, *, seed: int = 0, episodes: int = 80_000, config: AgentConfig = PAPER,
            mdp: HalfFieldMDP | None = None, progress: Reporter = SILENT) -> dict[str, Any]:
    """The timeline of Figure 3: ``figure3.csv`` (episode, steps, cumulative steps) and PNG."""
    mdp = mdp or HalfFieldMDP()
    agent = Agent(mdp, config, np.random.default_rng(seed), counts=False)
    with progress.bar(episodes, "Figure 3") as update:
        stats = agent.run(episodes, on_block=update)
    cum = np.cumsum(stats.steps)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "figure3.csv", ["episode", "steps", "cumulative_steps"],
               list(zip(stats.episodes.tolist(), stats.steps.tolist(), cum.tolist(),
                        strict=True)))
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(cum, stats.episodes, lw=1.2)
    ax.set_xlabel("cumulative steps")
    ax.set_ylabel("cumulative episodes")
    ax.set_title(f"Figure 3: timeline ({_named(config)[0]}, {config.n_steps} steps, seed {seed})")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / "figure3.png")
    plt.close(fig)
    early = float(np.mean(stats.steps[: max(1, episodes // 100)]))
    late = float(np.mean(stats.steps[-max(1, episodes // 100):]))
    return {"episodes": episodes, "steps": int(cum[-1]) if cum.size else 0,
            "mean_steps_first_1pct": early, "mean_steps_last_1pct": late,
            "csv": "figure3.csv", "png": "figure3.png"}


def _named(config: AgentConfig) -> tuple[str, str]:
    """The algorithm and its exploration as the captions write them (``SARSA(λ)``,
    ``ε 0.1``), never the configuration's identifier (``sarsa_lambda``)."""
    algorithm, _, eps, *_ = config.describe().split(", ")
    return algorithm, eps.replace("eps ", "ε ")


# -- Figure 4 ------------------------------------------------------------------


def figure4(out: Path, *, seeds: Sequence[int] = tuple(range(20)), episodes: int = 80_000,
            config: AgentConfig = PAPER, n_steps: Sequence[int] = (1, 2, 3, 4, 5),
            eval_every: int = 100, mdp: HalfFieldMDP | None = None, name: str = "figure4",
            progress: Reporter = SILENT) -> dict[str, Any]:
    """% optimal against episodes per number of steps; ``<name>.csv``, ``<name>_optimal.csv``, PNG.

    The curve is the mean over ``seeds``, the band their minimum to maximum.
    """
    if not seeds:
        raise ValueError("seeds must name at least one seed, actual value: ()")
    whole(len(seeds), "the number of seeds", high=MAX_SEEDS)
    whole(episodes, "episodes", low=1)
    whole(eval_every, "eval_every", low=1, high=episodes, unit="of episodes (a point of "
          "the curve needs one score)")
    mdp = mdp or HalfFieldMDP()
    q_star = value_iteration(mdp, config.gamma)
    curves: dict[int, np.ndarray] = {}
    marks: dict[int, list[AllOptimal]] = {}
    x = np.arange(eval_every, episodes + 1, eval_every)
    with progress.bar(len(n_steps) * len(seeds) * episodes, name) as update:
        for n in n_steps:
            cfg = replace(config, n_steps=n)
            runs = []
            marks[n] = []
            for seed in seeds:
                agent = Agent(mdp, cfg, np.random.default_rng([seed, n]), counts=False)
                st = agent.run(episodes, eval_every=eval_every, q_star=q_star, on_block=update)
                runs.append(st.eval_percent)
                marks[n].append(first_all_optimal(st.eval_episodes, st.eval_percent))
            curves[n] = np.vstack(runs)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for n, c in curves.items():
        for j, ep in enumerate(x.tolist()):
            col = c[:, j]
            rows.append([n, ep, float(col.mean()), float(col.min()), float(col.max())])
    write_csv(out / f"{name}.csv", ["n_steps", "episode", "mean_percent", "min_percent",
                                     "max_percent"], rows)
    write_csv(out / f"{name}_optimal.csv",
               ["n_steps", "seed", "first_all_optimal_episode", "stays", "final_percent"],
               [[n, s, m.episode if m.episode is not None else "", m.stays, m.final_percent]
                for n in n_steps for s, m in zip(seeds, marks[n], strict=True)])
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for n, c in curves.items():
        line, = ax.plot(x, c.mean(axis=0), lw=1.3, label=f"{n} step{'s' * (n != 1)}")
        ax.fill_between(x, c.min(axis=0), c.max(axis=0), color=line.get_color(), alpha=0.15)
    ax.set_xlabel("episodes")
    ax.set_ylabel("% optimal (greedy policy vs Q*)")
    ax.set_title(f"Figure 4: {', '.join(_named(config))}, {len(seeds)} seeds")
    ax.set_ylim(0, 101)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", title="line: mean; band: min-max over seeds",
              title_fontsize="small")
    fig.tight_layout()
    save_figure(fig, out / f"{name}.png")
    plt.close(fig)
    return {"name": name, "config": asdict(config), "episodes": episodes, "seeds": list(seeds),
            "per_n_steps": {str(n): _summary(marks[n], curves[n]) for n in n_steps},
            "csv": f"{name}.csv", "optimal_csv": f"{name}_optimal.csv", "png": f"{name}.png"}


def _summary(marks: list[AllOptimal], curve: np.ndarray) -> dict[str, Any]:
    reached = [m.episode for m in marks if m.episode is not None]
    stayed = [m.episode for m in marks if m.episode is not None and m.stays]
    return {
        "runs": len(marks),
        "reached_all_optimal": len(reached),
        "stayed_all_optimal": len(stayed),
        "median_first_all_optimal": float(np.median(stayed)) if stayed else None,
        "max_first_all_optimal": max(stayed) if stayed else None,
        "final_percent_mean": float(curve[:, -1].mean()),
        "final_percent_min": float(curve[:, -1].min()),
    }


def optimal_study(out: Path, *, seeds: Sequence[int] = tuple(range(20)),
                  episodes: int = 80_000, glie_episodes: int = 20_000,
                  configs: dict[str, AgentConfig] | None = None, eval_every: int = 100,
                  progress: Reporter = SILENT) -> dict[str, Any]:
    """Figure 4 for each configuration of :data:`CONFIGS` (the paper's and the GLIE ones)."""
    configs = CONFIGS if configs is None else configs
    result = {}
    for key, cfg in configs.items():
        n_ep = episodes if key == "paper" else glie_episodes
        result[key] = figure4(out, seeds=seeds, episodes=n_ep, config=cfg,
                              eval_every=eval_every, name=f"figure4_{key}", progress=progress)
    write_atomic(out / "optimal_study.json", json.dumps(result, indent=2) + "\n")
    return result


# -- all-optimal on any field --------------------------------------------------


@dataclass(frozen=True)
class OptimalRun:
    """One run played until all-optimal (or its budget): what :func:`run_to_optimal` saw."""

    episode: int | None
    """the scored episode from which the greedy policy was all-optimal and stayed so
    until the end of the run (None: not reached within the budget)"""
    seconds: float | None
    """learning time to ``episode`` (scoring excluded; None when not reached)"""
    episodes_played: int
    steps: int
    """steps played to ``episode`` (all steps when not reached)"""
    final_percent: float
    """% optimal at the end of the run"""
    stays: bool
    """all-optimal from ``episode`` to the end, a run at least twice ``episode`` long"""


_WARM: set[tuple[bool, bool]] = set()


def _warm_jit(config: AgentConfig = DEFAULT) -> None:
    """Load (or compile) the cached learning loop ``config`` runs, once per process.

    numba compiles one loop per set of visit counters (see
    :func:`etkb.learner.algorithm.core.run_block`): the one ``config`` needs without
    ``etkb learn diagnose``'s counters is loaded here, before anything is timed.
    Loading it for every run cost a run 16 ms of building a 4 x 4 model, about a
    sixth of a sweep run's CPU time on 8 x 6.
    """
    key = (config.epsilon_schedule == "visits", config.alpha_schedule == "visits")
    if key not in _WARM:
        warm = replace(DEFAULT, epsilon_schedule="visits" if key[0] else "episode",
                       alpha_schedule="visits" if key[1] else "episode")
        Agent(HalfFieldMDP(), warm, np.random.default_rng(0), counts=False).run(1)
        _WARM.add(key)


def run_to_optimal(mdp: HalfFieldMDP, config: AgentConfig, seed: int, *,
                   max_episodes: int = 2_000_000, eval_every: int = 0,
                   q_star: np.ndarray | None = None) -> OptimalRun:
    """Play until the greedy policy is all-optimal, then as long again to check it stays.

    The policy is scored every ``eval_every`` episodes (0: about a tenth of the
    number of states, at least 100), against ``q_star`` (value iteration when not
    given). A run that reaches all-optimal at episode ``E`` goes on to episode
    ``2E``; if it drops meanwhile the search starts again. ``seed`` seeds the run
    (``numpy.random.default_rng(seed)``), so a run is the same wherever it runs.
    """
    from ..algorithm.values import Scorer

    whole(seed, "seed", low=0)
    whole(max_episodes, "max_episodes", low=1)  # played in blocks: memory stays constant
    whole(eval_every, "eval_every", low=0, high=MAX_EPISODES)
    if mdp.tables.starts.size == 0:
        raise ValueError("mdp has no state to start from (every home is blocked)")
    every = eval_every or max(100, int(mdp.tables.starts.size // 10))
    q_star = value_iteration(mdp, config.gamma) if q_star is None else q_star
    # A short job plays in plain Python and never starts numba; a long one moves to the
    # compiled loop (core.run_block_auto), which is loaded before a block is timed.
    score = Scorer(q_star, mdp.tables, compiled="auto")
    agent = Agent(mdp, config, np.random.default_rng(seed), counts=False, compiled="auto")
    learning = 0.0
    first: int | None = None
    at_first = (0.0, 0)
    percent = 0.0
    while agent.episodes_done < max_episodes:
        n = min(every, max_episodes - agent.episodes_done)
        if core.compiled_loaded() or core.tier_up_due():
            _warm_jit(config)
        t0 = time.perf_counter()
        agent.run(n)
        learning += time.perf_counter() - t0
        percent = score(agent.q)
        if percent >= 100.0:
            if first is None:
                first, at_first = agent.episodes_done, (learning, agent.steps_done)
            elif agent.episodes_done >= 2 * first:
                break
        else:
            first = None
    stays = first is not None and agent.episodes_done >= 2 * first
    if first is None:
        return OptimalRun(None, None, agent.episodes_done, agent.steps_done, percent, False)
    return OptimalRun(first, at_first[0], agent.episodes_done, at_first[1], percent, stays)

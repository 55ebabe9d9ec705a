"""Tabular agents with eligibility traces: SARSA(lambda), n-step SARSA, Watkins Q(lambda).

An :class:`Agent` owns its action-value table and its random stream; it plays
episodes on a :class:`~etkb.learner.algorithm.mdp.HalfFieldMDP` through the loop of
:mod:`etkb.learner.algorithm.core`, compiled (numba) or as plain Python, with identical results
(``compiled="auto"``: plain Python for a process's first steps, then compiled).

>>> import numpy as np
>>> from etkb.learner.algorithm.mdp import HalfFieldMDP
>>> agent = Agent(HalfFieldMDP(), AgentConfig(n_steps=4), np.random.default_rng(0), compiled=False)
>>> stats = agent.run(50)
>>> int(stats.episodes[-1]), agent.episodes_done
(50, 50)

Determinism: the same config, model and seed give the same table bit for bit; a
run checkpointed (:meth:`Agent.save`) and resumed (:meth:`Agent.load`) equals an
uninterrupted one, because the random stream's state is saved with the table.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from ...errors import EtkbError
from ...files import atomic_open
from ...validate import whole
from . import core
from .mdp import HalfFieldMDP, Rewards

__all__ = ["AgentConfig", "Agent", "RunStats", "CheckpointError", "ALGORITHMS", "TRACES",
           "SCHEDULES", "MAX_EPISODES", "MAX_STEPS"]

MAX_EPISODES = 10_000_000
"""The most episodes one :meth:`Agent.run` plays: it keeps each episode's length and
return (16 bytes an episode, 160 MB at the bound); a longer run is several calls."""
MAX_STEPS = 1_000_000
"""The largest ``n_steps`` and ``max_steps`` of an :class:`AgentConfig`: the loop's
trace buffers hold that many pairs (8 MB each at the bound)."""


class CheckpointError(EtkbError, ValueError):
    """A file that is not a checkpoint written by :meth:`Agent.save`."""

Algorithm = Literal["sarsa_lambda", "nstep_sarsa", "q_lambda"]
TraceKind = Literal["accumulating", "replacing"]
Schedule = Literal["episode", "visits"]
SCHEDULES = ("episode", "visits")
ALGORITHMS: dict[str, int] = {"sarsa_lambda": core.SARSA_LAMBDA, "nstep_sarsa": core.NSTEP_SARSA,
                              "q_lambda": core.Q_LAMBDA}
TRACES: dict[str, int] = {"accumulating": core.ACCUMULATING, "replacing": core.REPLACING}


def _number(name: str, value: object, lo: float, hi: float, *, lo_open: bool = False) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if ok:
        v = float(value)  # type: ignore[arg-type]
        ok = (lo < v if lo_open else lo <= v) and v <= hi
    if not ok:
        bound = f"({lo}, {hi}]" if lo_open else f"[{lo}, {hi}]"
        raise ValueError(f"{name} must be a number in {bound}, actual value: {value!r}")


@dataclass(frozen=True)
class AgentConfig:
    """Hyperparameters of an agent; the defaults are the paper's set-up (Section 4)."""

    algorithm: Algorithm = "sarsa_lambda"
    """``sarsa_lambda`` (Sutton & Barto 12.7), ``nstep_sarsa`` (7.2) or ``q_lambda``
    (Watkins, 12.10)"""
    trace: TraceKind = "replacing"
    """eligibility kind for the lambda methods: ``accumulating`` sums visits,
    ``replacing`` keeps the latest; n-step SARSA ignores it"""
    n_steps: int = 4
    """the paper's "number of steps": traces are truncated to the last ``n_steps``
    visited pairs (0 keeps the whole episode); for n-step SARSA, the n (>= 1).
    The paper's best is 4 (Figure 4)"""
    lam: float = 0.9
    """trace decay lambda in [0, 1]"""
    gamma: float = 1.0
    """discount factor in (0, 1]; episodes are short and always end, so undiscounted
    works (see :data:`etkb.learner.algorithm.values.DEFAULT_GAMMA` on the paper's "0.1")"""
    alpha: float = 0.1
    """step size at episode 0"""
    alpha_decay: float = 0.0
    """episode ``k`` uses ``alpha / (1 + alpha_decay * k)``; 0 keeps it constant"""
    epsilon: float = 0.1
    """exploration rate at episode 0 (the paper's 0.9 / 0.1 split, Section 4)"""
    epsilon_decay: float = 0.0
    """episode ``k`` uses ``epsilon / (1 + epsilon_decay * k)``; 0 keeps it constant,
    > 0 is a GLIE schedule (greedy in the limit, every action tried infinitely often)"""
    epsilon_schedule: Schedule = "episode"
    """``episode``: the rate above, the same in every state; ``visits``: a state
    visited ``N`` times (this visit included) explores with
    ``epsilon * N^-epsilon_power``, so rarely seen states keep exploring however
    long the run (a per-episode decay starves them on big fields)"""
    epsilon_power: float = 0.5
    """the exponent of the ``visits`` schedule, in [0, 1]; 0 keeps epsilon constant"""
    alpha_schedule: Schedule = "episode"
    """``episode``: the step size above for every pair; ``visits``: a pair taken
    ``N`` times is updated with ``alpha * N^-alpha_power`` (``1/N`` by default, the
    sample mean), so an action taken rarely still learns at full rate"""
    alpha_power: float = 1.0
    """the exponent of the ``visits`` step size, in [0, 1]"""
    max_steps: int = 1000
    """an episode longer than this is truncated (bootstrapped, not terminal)"""
    init_q: float = 0.0
    """initial action value; 0 is optimistic here (every reward is <= 0), which
    drives early exploration"""

    def __post_init__(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm must be one of {sorted(ALGORITHMS)}, "
                             f"actual value: {self.algorithm!r}")
        if self.trace not in TRACES:
            raise ValueError(f"trace must be 'accumulating' or 'replacing', "
                             f"actual value: {self.trace!r}")
        for name in ("n_steps", "max_steps"):
            whole(getattr(self, name), name, low=0, high=MAX_STEPS)
        if self.algorithm == "nstep_sarsa" and self.n_steps < 1:
            raise ValueError(f"n_steps must be >= 1 for nstep_sarsa, actual value: {self.n_steps}")
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, actual value: {self.max_steps}")
        _number("lam", self.lam, 0.0, 1.0)
        _number("gamma", self.gamma, 0.0, 1.0, lo_open=True)
        _number("alpha", self.alpha, 0.0, 1.0, lo_open=True)
        _number("epsilon", self.epsilon, 0.0, 1.0)
        _number("alpha_decay", self.alpha_decay, 0.0, float("inf"))
        _number("epsilon_decay", self.epsilon_decay, 0.0, float("inf"))
        _number("init_q", self.init_q, -float("inf"), float("inf"))
        for name in ("epsilon_schedule", "alpha_schedule"):
            if getattr(self, name) not in SCHEDULES:
                raise ValueError(f"{name} must be 'episode' or 'visits', "
                                 f"actual value: {getattr(self, name)!r}")
        _number("epsilon_power", self.epsilon_power, 0.0, 1.0)
        _number("alpha_power", self.alpha_power, 0.0, 1.0)
        if self.epsilon_schedule == "visits" and self.epsilon_decay:
            raise ValueError("epsilon_decay must be 0 with epsilon_schedule 'visits' (the "
                             f"rate decays per visit), actual value: {self.epsilon_decay!r}")
        if self.alpha_schedule == "visits" and self.alpha_decay:
            raise ValueError("alpha_decay must be 0 with alpha_schedule 'visits' (the step "
                             f"size decays per visit), actual value: {self.alpha_decay!r}")

    def loop_params(self) -> core.LoopParams:
        """This configuration as the numbers the learning loop reads."""
        return core.LoopParams(
            ALGORITHMS[self.algorithm], TRACES[self.trace], int(self.n_steps), float(self.lam),
            float(self.gamma), float(self.epsilon), float(self.epsilon_decay),
            float(self.alpha), float(self.alpha_decay), int(self.max_steps),
            float(self.epsilon_power) if self.epsilon_schedule == "visits" else -1.0,
            float(self.alpha_power) if self.alpha_schedule == "visits" else -1.0)

    def describe(self) -> str:
        """A one-line summary: algorithm, steps, and the two schedules."""
        alg = {"sarsa_lambda": "SARSA(λ)", "nstep_sarsa": "n-step SARSA",
               "q_lambda": "Q(λ)" if self.n_steps != 1 else "Q-learning"}[self.algorithm]
        if self.epsilon_schedule == "visits":
            eps = f"eps {self.epsilon:g}·N(s)^-{self.epsilon_power:g}"
        elif self.epsilon_decay:
            eps = f"eps {self.epsilon:g}/(1+{self.epsilon_decay:g}k)"
        else:
            eps = f"eps {self.epsilon:g}"
        if self.alpha_schedule == "visits":
            alpha = f"alpha {self.alpha:g}·N(s,a)^-{self.alpha_power:g}"
        elif self.alpha_decay:
            alpha = f"alpha {self.alpha:g}/(1+{self.alpha_decay:g}k)"
        else:
            alpha = f"alpha {self.alpha:g}"
        return f"{alg}, {self.n_steps} steps, {eps}, {alpha}"


@dataclass(frozen=True, eq=False)
class RunStats:
    """What one :meth:`Agent.run` call observed, one entry per episode."""

    episodes: np.ndarray
    """int64: global episode number (1-based) of each episode"""
    steps: np.ndarray
    """int64: steps each episode took"""
    returns: np.ndarray
    """float64: undiscounted return of each episode"""
    eval_episodes: np.ndarray
    """int64: the global episode numbers after which the greedy policy was scored"""
    eval_percent: np.ndarray
    """float64: the score (``percent_optimal``) at those points; empty without ``q_star``"""


class Agent:
    """A tabular agent on one model, with its table, its config and its random stream."""

    def __init__(self, mdp: HalfFieldMDP, config: AgentConfig = AgentConfig(),
                 rng: np.random.Generator | None = None, *,
                 compiled: bool | Literal["auto"] = True, counts: bool = True) -> None:
        """``compiled``: the loop numba compiled (True), the plain-Python one (False), or
        the plain one until the process has played enough steps for numba's start-up to
        pay (``"auto"``, :func:`etkb.learner.algorithm.core.run_block_auto`); the results
        are the same. ``counts`` False keeps only the visit counts the schedules read (none with
        per-episode schedules): the loop runs about 5 % faster, and
        :attr:`state_visits`, :attr:`pair_visits` and :attr:`last_tried` stay zero
        where nothing reads them (``etkb learn diagnose`` needs them all)."""
        if not isinstance(mdp, HalfFieldMDP):
            raise ValueError(f"mdp must be a HalfFieldMDP, actual value: {mdp!r}")
        if not isinstance(config, AgentConfig):
            raise ValueError(f"config must be an AgentConfig, actual value: {config!r}")
        if rng is None:
            rng = np.random.default_rng()
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, actual value: {rng!r}")
        self.mdp = mdp
        self.config = config
        self.compiled = compiled
        self.counts = bool(counts)
        self.tables = mdp.tables
        self._plain: core.PlainTables | None = None
        self.q = np.full((self.tables.n_states, self.tables.n_actions), float(config.init_q))
        # The loop's own stream, seeded once from the caller's Generator.
        self._rs = np.array([rng.integers(0, 2**63, dtype=np.int64)], dtype=np.uint64)
        self.episodes_done = 0
        self.steps_done = 0
        self.state_visits = np.zeros(self.tables.n_states, dtype=np.int64)
        """visits of each state in which an action was chosen"""
        self.pair_visits = np.zeros(self.q.shape, dtype=np.int64)
        """times each (state, action) pair was taken"""
        self.last_tried = np.zeros(self.q.shape, dtype=np.int64)
        """the episode (1-based) in which each pair was last taken; 0: never"""

    # -- learning ----------------------------------------------------------------

    def run(self, episodes: int, *, eval_every: int = 0, q_star: np.ndarray | None = None,
            on_block: Callable[[int], None] | None = None) -> RunStats:
        """Play ``episodes`` more episodes.

        With ``q_star`` and ``eval_every > 0`` the greedy policy is scored
        (:func:`etkb.learner.algorithm.values.percent_optimal`) after every ``eval_every``
        episodes; ``on_block(n)`` is called after each block of ``n`` episodes (a
        progress bar's ``update``). Splitting a run into several calls gives the
        same result as one call.
        """
        from .values import Scorer

        whole(episodes, "episodes", low=0, high=MAX_EPISODES)
        whole(eval_every, "eval_every", low=0)
        if eval_every and q_star is not None:
            block = eval_every
        elif on_block is not None:  # a progress bar moves every 10,000 episodes
            block = max(1, min(episodes, 10_000))
        else:  # one call of the compiled loop: each call costs its arguments' checks
            block = max(1, episodes)
        steps = np.zeros(episodes, dtype=np.int64)
        returns = np.zeros(episodes, dtype=np.float64)
        ev_ep: list[int] = []
        ev_pc: list[float] = []
        done = 0
        score = (Scorer(q_star, self.tables, compiled=self.compiled)
                 if q_star is not None else None)
        play = self._player()
        with np.errstate(over="ignore"):  # SplitMix64 relies on wrapping uint64 arithmetic
            while done < episodes:
                n = min(block, episodes - done)
                play(n, steps[done:done + n], returns[done:done + n])
                done += n
                if score is not None and eval_every and self.episodes_done % eval_every == 0:
                    ev_ep.append(self.episodes_done)
                    ev_pc.append(score(self.q))
                if on_block is not None:
                    on_block(n)
        first = self.episodes_done - episodes + 1
        return RunStats(np.arange(first, self.episodes_done + 1, dtype=np.int64), steps, returns,
                        np.array(ev_ep, dtype=np.int64), np.array(ev_pc, dtype=np.float64))

    def _player(self) -> Callable[[int, np.ndarray, np.ndarray], None]:
        """The loop, ready to play block after block: what it reads of the model, the
        config and the counters made once for a run, not once a block (a sweep scored
        every 50 episodes plays 100,000 blocks, each a few microseconds of learning)."""
        c = self.config
        fn = (core.run_block_auto if self.compiled == "auto" else
              core.run_block_jit if self.compiled else core.run_block)
        # Counters nothing reads go as None: numba compiles the loop without them.
        n_state = (self.state_visits if self.counts or c.epsilon_schedule == "visits"
                   else None)
        n_pair = self.pair_visits if self.counts or c.alpha_schedule == "visits" else None
        last = self.last_tried if self.counts else None
        state = core.LoopState(self.q, self._rs, n_state, n_pair, last)
        tables, params = core.LoopTables.of(self.tables), c.loop_params()

        # The plain loop's lists, made once for all the agent's blocks (its tables stay).
        plain: tuple[core.PlainTables, ...] = ()
        if self.compiled is not True:
            if self._plain is None:
                self._plain = core.PlainTables.of(tables)
            plain = (self._plain,)

        def play(n: int, out_steps: np.ndarray, out_returns: np.ndarray) -> None:
            total = fn(tables, params, state, self.episodes_done, n, out_steps, out_returns,
                       *plain)
            self.episodes_done += n
            self.steps_done += int(total)

        return play

    # -- checkpoints -------------------------------------------------------------

    def save(self, path: str | Path) -> Path:
        """Write a checkpoint (``.npz``): table, random-stream state, counters, config, model."""
        p = Path(path)
        meta = {"config": asdict(self.config), "episodes_done": self.episodes_done,
                "steps_done": self.steps_done, "counts": self.counts,
                "field": [self.mdp.field.width, self.mdp.field.height, list(self.mdp.field.goals)],
                "occupied": sorted(self.mdp.occupied), "rewards": self.mdp.rewards.as_dict()}
        with atomic_open(p, "wb") as fh:
            np.savez(fh, q=self.q, rs=self._rs, state_visits=self.state_visits,
                     pair_visits=self.pair_visits, last_tried=self.last_tried,
                     meta=np.array(json.dumps(meta)))
        return p

    @classmethod
    def load(cls, path: str | Path, *, compiled: bool = True) -> Agent:
        """Resume from a checkpoint written by :meth:`save`."""
        from ...field import Field

        try:
            with np.load(Path(path), allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                q = np.array(data["q"], dtype=np.float64)
                rs = np.array(data["rs"], dtype=np.uint64)
                counts = {k: np.array(data[k], dtype=np.int64)
                          for k in ("state_visits", "pair_visits", "last_tried") if k in data}
            width, height, goals = meta["field"]
            mdp = HalfFieldMDP(Field(width, height, tuple(goals)), frozenset(meta["occupied"]),
                               Rewards(**meta["rewards"]))
            config = AgentConfig(**meta["config"])
        except (KeyError, TypeError, ValueError, json.JSONDecodeError) as err:
            raise CheckpointError(f"{path}: not an agent checkpoint ({err})") from None
        agent = cls(mdp, config, np.random.default_rng(0), compiled=compiled,
                    counts=bool(meta.get("counts", True)))
        if q.shape != agent.q.shape or rs.shape != (1,):
            raise CheckpointError(f"{path}: holds a table of shape {q.shape}, the model needs "
                                  f"{agent.q.shape}")
        for k, v in counts.items():
            if v.shape != getattr(agent, k).shape:
                raise CheckpointError(f"{path}: {k} has shape {v.shape}, the model needs "
                                      f"{getattr(agent, k).shape}")
            setattr(agent, k, v)
        agent.q = q
        agent._rs = rs
        agent.episodes_done = int(meta["episodes_done"])
        agent.steps_done = int(meta["steps_done"])
        return agent

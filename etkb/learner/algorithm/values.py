"""The exact reference: optimal action values Q* by value iteration on the known model.

The MDP is deterministic and every non-goal reward is negative, so for any
discount ``0 < gamma <= 1`` value iteration converges; with ``gamma = 1`` it is a
shortest-path computation and the values are whole numbers (minus the number of
steps, -100 per step away from the ball). States from which no goal can be
reached (possible with obstacles) get ``-inf``, and so do the actions leading there.

``percent_optimal(Q)`` is the y-axis of the paper's Figure 4: the share of
non-terminal states in which every greedy action of ``Q`` is optimal under Q*.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from ...validate import number
from .mdp import HalfFieldMDP, Tables

__all__ = ["DEFAULT_GAMMA", "value_iteration", "greedy_values", "optimal_actions",
           "percent_optimal", "reachable", "Scorer"]

DEFAULT_GAMMA = 1.0
"""The discount the reference uses by default.

Section 4 says "discount rate 0.1" and then describes 0.9/0.1 as the exploit /
explore split of an epsilon-greedy policy, so 0.1 reads as the exploration rate.
Measured against Tables 2-17 (``etkb learn gamma-scan``), undiscounted values
(gamma = 1, whole-number returns) give the paper's ties; gamma = 0.1 makes the
agent so short-sighted that every move one step from the goal looks alike.
"""

_TOL = 1e-9


def reachable(tables: Tables) -> np.ndarray:
    """bool [S]: valid states from which some action sequence reaches a terminal state."""
    ok = tables.terminal & tables.valid
    while True:
        nxt = tables.next_state
        safe = np.where(nxt >= 0, nxt, 0)
        step = tables.valid & ~ok & np.any(tables.mask & ok[safe], axis=1)
        if not step.any():
            return ok
        ok = ok | step


def value_iteration(mdp: HalfFieldMDP | Tables, gamma: float = DEFAULT_GAMMA, *,
                    tol: float = 1e-12, max_iter: int = 100_000) -> np.ndarray:
    """Q* [S, A]: ``-inf`` for disallowed actions and for actions into dead ends.

    Terminal states have no actions (their row is all ``-inf``); their value is 0.
    """
    number(gamma, "gamma", low=0, high=1, low_open=True)
    t = mdp.tables if isinstance(mdp, HalfFieldMDP) else mdp
    live = reachable(t)
    nxt = np.where(t.next_state >= 0, t.next_state, 0)
    usable = t.mask & live[nxt] & ~t.terminal[:, None]
    v = np.zeros(t.n_states)
    v[~live] = -np.inf
    q = np.full((t.n_states, t.n_actions), -np.inf)
    for _ in range(max_iter):
        cont = np.where(t.terminal[nxt], 0.0, v[nxt])
        q_new = np.where(usable, t.reward + gamma * np.where(usable, cont, 0.0), -np.inf)
        v_new = np.where(live & ~t.terminal, q_new.max(axis=1), v)
        v_new[t.terminal] = 0.0
        finite = np.isfinite(v_new)
        delta = np.max(np.abs(v_new[finite] - v[finite])) if finite.any() else 0.0
        q, v = q_new, v_new
        if delta <= tol:
            break
    else:  # pragma: no cover - the model always converges
        raise RuntimeError(f"value iteration did not converge in {max_iter} sweeps")
    if gamma == 1.0:
        # Undiscounted values are sums of the (whole-number by default) rewards:
        # round away float noise so that ties are exact.
        q = np.where(np.isfinite(q), np.round(q, 9), q)
    return q


def greedy_values(q: np.ndarray, tables: Tables) -> np.ndarray:
    """V [S] = max over allowed actions (0 for terminal states, -inf for dead ends)."""
    masked = np.where(tables.mask, q, -np.inf)
    v = masked.max(axis=1)
    v[tables.terminal] = 0.0
    return v


def optimal_actions(q_star: np.ndarray, tables: Tables, tol: float = _TOL) -> np.ndarray:
    """bool [S, A]: the actions whose Q* equals the state's best value."""
    v = q_star.max(axis=1, keepdims=True)
    scale = np.maximum(1.0, np.abs(np.where(np.isfinite(v), v, 0.0)))
    return tables.mask & np.isfinite(q_star) & (q_star >= v - tol * scale)


class Scorer:
    """:func:`percent_optimal` against one fixed Q*, with the optimal actions precomputed."""

    def __init__(self, q_star: np.ndarray, tables: Tables, *,
                 compiled: bool | Literal["auto"] = False) -> None:
        """``compiled``: score with the learning loop's compiled twin (numba, for long
        sweeps); ``"auto"``: with it once this process has made the compiled loop
        (:func:`etkb.learner.algorithm.core.run_block_auto`). The scores are the same."""
        self.states = tables.starts[np.isfinite(q_star[tables.starts].max(axis=1))]
        self.mask = np.ascontiguousarray(tables.mask[self.states])
        self.bad = np.ascontiguousarray(self.mask & ~optimal_actions(q_star, tables)[self.states])
        self._fn = None
        self._auto = compiled == "auto"
        if compiled is True:
            from .core import score_greedy_jit

            self._fn = score_greedy_jit

    def __call__(self, q: np.ndarray) -> float:
        if self._fn is None and self._auto:
            from . import core

            if core.compiled_loaded():
                self._fn = core.score_greedy_jit
        if self._fn is not None:
            return float(self._fn(q, self.states, self.mask, self.bad))
        if self.states.size == 0:
            return 100.0
        qm = np.where(self.mask, q[self.states], -np.inf)
        greedy = qm == qm.max(axis=1, keepdims=True)
        return float(100.0 * (~np.any(greedy & self.bad, axis=1)).mean())


def percent_optimal(q: np.ndarray, q_star: np.ndarray, tables: Tables) -> float:
    """% of non-terminal states (goal in reach) whose greedy actions of ``q`` are all optimal.

    Greedy actions are the allowed actions with ``q`` equal to the state's maximum
    (exact float equality: a learned table rarely ties, and when it does every tied
    action must be optimal).
    """
    return Scorer(q_star, tables)(q)

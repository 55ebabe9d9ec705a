"""Why a learner is or is not all-optimal: exact soft-policy values and a run's wrong states.

Two questions the documentation answers with code:

* Does constant-epsilon SARSA fail because its fixed point, the values of the
  epsilon-greedy policy, has a non-optimal greedy policy (on-policy bias)?
  :func:`soft_policy_values` computes that fixed point exactly (policy iteration
  over epsilon-greedy policies, each evaluated by a sparse linear solve) and
  :func:`greedy_margin` says in how many states its greedy action is optimal and
  by how much it wins.
* If not, what is wrong at the end of a run? :func:`wrong_states` lists the
  states whose greedy action is not optimal, each action with its learned value,
  Q*, how often it was taken and in which episode it was last tried.

>>> from etkb.learner.algorithm.mdp import HalfFieldMDP
>>> from etkb.learner.algorithm.values import value_iteration
>>> mdp = HalfFieldMDP()
>>> q_eps = soft_policy_values(mdp, 0.1)
>>> m = greedy_margin(q_eps, value_iteration(mdp), mdp.tables)
>>> m.optimal_states, m.states, m.min_margin > 1.0
(230, 230, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...validate import number
from ..algorithm.mdp import HalfFieldMDP, Tables
from ..algorithm.values import optimal_actions, reachable

__all__ = ["below_q_star", "policy_value", "soft_policy_values", "greedy_margin", "Margin",
           "wrong_states", "WrongState", "ActionReport"]

_TIE = 1e-9


def _epsilon(epsilon: object) -> float:
    if isinstance(epsilon, bool) or not isinstance(epsilon, (int, float)) or not (
            0.0 <= float(epsilon) <= 1.0):
        raise ValueError(f"epsilon must be a number in [0, 1], actual value: {epsilon!r}")
    return float(epsilon)


def _usable(t: Tables) -> tuple[np.ndarray, np.ndarray]:
    """(live states, usable actions): the goal reachable, actions that keep it so."""
    live = reachable(t)
    nxt = np.where(t.next_state >= 0, t.next_state, 0)
    usable = t.mask & live[nxt] & ~t.terminal[:, None] & live[:, None]
    return live, usable


def _soft_policy(q: np.ndarray, usable: np.ndarray, epsilon: float) -> np.ndarray:
    """pi [S, A]: epsilon spread over the usable actions, the rest over the greedy ties."""
    qm = np.where(usable, q, -np.inf)
    best = qm.max(axis=1, keepdims=True)
    scale = np.maximum(1.0, np.abs(np.where(np.isfinite(best), best, 0.0)))
    greedy = usable & (qm >= best - _TIE * scale)
    n_use = usable.sum(axis=1, keepdims=True)
    n_greedy = greedy.sum(axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        pi = np.where(usable, epsilon / n_use, 0.0) + np.where(greedy, (1 - epsilon) / n_greedy,
                                                               0.0)
    return np.nan_to_num(pi)


def policy_value(mdp: HalfFieldMDP, q: np.ndarray, epsilon: float, *,
                 gamma: float = 1.0) -> np.ndarray:
    """Q^pi [S, A] of the epsilon-greedy policy of ``q``, exactly (a sparse linear solve).

    The policy takes each usable action (one from which the goal stays reachable)
    with probability ``epsilon / n`` and splits the rest evenly over the greedy
    actions of ``q``. Unusable actions get ``-inf``, terminal states 0.
    """
    from scipy.sparse import csr_matrix, identity
    from scipy.sparse.linalg import spsolve

    eps = _epsilon(epsilon)
    number(gamma, "gamma", low=0, high=1, low_open=True)
    t = mdp.tables
    q = np.asarray(q, dtype=np.float64)
    if q.shape != (t.n_states, t.n_actions):
        raise ValueError(f"q must have shape {(t.n_states, t.n_actions)}, actual value: "
                         f"{q.shape}")
    live, usable = _usable(t)
    pi = _soft_policy(q, usable, eps)
    inner = np.flatnonzero(live & ~t.terminal)
    where = np.full(t.n_states, -1, dtype=np.int64)
    where[inner] = np.arange(inner.size)
    rows, cols, vals = [], [], []
    rhs = np.zeros(inner.size)
    for a in range(t.n_actions):
        p = pi[inner, a]
        on = p > 0
        rhs[on] += p[on] * t.reward[inner[on], a]
        nxt = t.next_state[inner[on], a]
        go = where[nxt] >= 0  # a next state that is not terminal
        rows.append(np.flatnonzero(on)[go])
        cols.append(where[nxt[go]])
        vals.append(gamma * p[on][go])
    n = inner.size
    m = csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                   shape=(n, n))
    v_inner = np.atleast_1d(spsolve((identity(n, format="csr") - m).tocsc(), rhs))
    v = np.zeros(t.n_states)
    v[inner] = v_inner
    nxt = np.where(t.next_state >= 0, t.next_state, 0)
    cont = np.where(t.terminal[nxt], 0.0, v[nxt])
    return np.where(usable, t.reward + gamma * cont, -np.inf)


def soft_policy_values(mdp: HalfFieldMDP, epsilon: float, *, gamma: float = 1.0,
                       max_iter: int = 100) -> np.ndarray:
    """The fixed point of on-policy learning with constant ``epsilon``: Q of the best
    epsilon-greedy policy, by policy iteration (evaluate, make epsilon-greedy, repeat).

    Constant-epsilon SARSA with a step size that goes to zero converges to these values.
    """
    from ..algorithm.values import value_iteration

    q = value_iteration(mdp, gamma)
    _, usable = _usable(mdp.tables)
    prev = None
    for _ in range(max_iter):
        q = policy_value(mdp, q, epsilon, gamma=gamma)
        qm = np.where(usable, q, -np.inf)
        best = qm.max(axis=1, keepdims=True)
        greedy = usable & (qm >= best - _TIE * np.maximum(1.0, np.abs(
            np.where(np.isfinite(best), best, 0.0))))
        if prev is not None and np.array_equal(greedy, prev):
            return q
        prev = greedy
    raise RuntimeError(f"policy iteration did not settle in {max_iter} rounds")  # pragma: no cover


@dataclass(frozen=True)
class Margin:
    """How well the greedy policy of a table picks the optimal actions of Q*."""

    states: int
    """non-terminal states with the goal in reach"""
    optimal_states: int
    """states whose greedy actions (ties included) are all optimal under Q*"""
    min_margin: float
    """the smallest, over states, of (best value of an optimal action) minus (best value
    of a non-optimal action); positive means every greedy choice is optimal"""
    worst_state: tuple[int, int] | None
    """(robot, ball) of the state with the smallest margin"""


def greedy_margin(q: np.ndarray, q_star: np.ndarray, tables: Tables) -> Margin:
    """:class:`Margin` of ``q`` against ``q_star``; states where every action is optimal
    do not bound the margin."""
    states = tables.starts[np.isfinite(q_star[tables.starts].max(axis=1))]
    opt = optimal_actions(q_star, tables)[states]
    usable = tables.mask[states] & np.isfinite(q_star[states])
    qs = q[states]
    good = np.where(opt, qs, -np.inf).max(axis=1)
    bad = np.where(usable & ~opt, qs, -np.inf).max(axis=1)
    margin = good - bad
    n_ok = int(np.sum(margin > 0))
    finite = np.isfinite(margin)
    if not finite.any():
        return Margin(int(states.size), n_ok, float("inf"), None)
    i = int(np.argmin(np.where(finite, margin, np.inf)))
    size = int(np.sqrt(tables.n_states))
    worst = (int(states[i]) // size + 1, int(states[i]) % size + 1)
    return Margin(int(states.size), n_ok, float(margin[i]), worst)


@dataclass(frozen=True)
class ActionReport:
    """One allowed action of a wrong state."""

    action: int
    target: int
    """the home the action names (the robot's new home, or the ball's when dribbling)"""
    q: float
    q_star: float
    optimal: bool
    greedy: bool
    taken: int
    """times the pair was taken in the run"""
    last_tried: int
    """the episode (1-based) in which it was last taken; 0: never"""


@dataclass(frozen=True)
class WrongState:
    """A state whose greedy action is not optimal at the end of a run."""

    robot: int
    ball: int
    visits: int
    """visits of the state in which an action was chosen"""
    actions: tuple[ActionReport, ...]


def wrong_states(mdp: HalfFieldMDP, q: np.ndarray, q_star: np.ndarray,
                 state_visits: np.ndarray, pair_visits: np.ndarray,
                 last_tried: np.ndarray) -> list[WrongState]:
    """The states whose greedy actions of ``q`` include a non-optimal one, robot-major."""
    t = mdp.tables
    opt = optimal_actions(q_star, t)
    out = []
    for s in t.starts:
        s = int(s)
        if not np.isfinite(q_star[s].max()):
            continue
        allowed = np.flatnonzero(t.mask[s])
        row = q[s, allowed]
        greedy = allowed[row == row.max()]
        if all(opt[s, a] for a in greedy):
            continue
        r, b = mdp.state(s)
        acts = []
        for a in allowed:
            tr = mdp.transition(r, b, int(a))
            assert tr is not None
            acts.append(ActionReport(int(a), tr.target, float(q[s, a]), float(q_star[s, a]),
                                     bool(opt[s, a]), bool(a in greedy), int(pair_visits[s, a]),
                                     int(last_tried[s, a])))
        out.append(WrongState(r, b, int(state_visits[s]), tuple(acts)))
    return out


def below_q_star(q: np.ndarray, q_star: np.ndarray, tables: Tables, *, tol: float = 1e-6
                 ) -> dict[str, float | int]:
    """How many allowed actions of non-terminal states ``q`` values below Q*, and by how much.

    From an optimistic start (every value 0 here, above Q*), one-step updates with
    alpha = 1 on this deterministic model keep every value at or above Q*; an
    action below Q* is one a longer trace passed a later correction back to.
    """
    states = tables.starts[np.isfinite(q_star[tables.starts].max(axis=1))]
    use = tables.mask[states] & np.isfinite(q_star[states])
    gap = np.where(use, q_star[states] - q[states], 0.0)
    below = gap > tol
    return {"actions": int(use.sum()), "below_q_star": int(below.sum()),
            "max_below": float(gap.max()) if below.any() else 0.0}

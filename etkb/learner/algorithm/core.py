"""The learning loop, written once and run two ways: compiled by numba, or as plain Python.

:func:`run_block` plays ``n_episodes`` episodes on the flat tables of
:class:`etkb.learner.algorithm.mdp.Tables` and updates ``q`` in place. The same source is the
plain-Python path (``register_jitable`` functions run as ordinary Python when
called from Python) and, through :data:`run_block_jit`, the compiled one
(``@njit(cache=True)``: compiled once, then loaded from the on-disk cache).
Both consume the same random numbers in the same order, so they agree bit for bit.

Randomness comes from a SplitMix64 stream whose 64-bit state lives in a
one-element ``uint64`` array ``rs``; the caller seeds it from a
``numpy.random.Generator`` and keeps it between blocks, so a run split into
blocks (or checkpointed and resumed) draws exactly the numbers of one long run.

The updates follow Sutton & Barto (2018):

* SARSA(lambda), Section 12.7, with the eligibility of a pair ``(γλ)^k`` for a
  visit ``k`` steps ago: **accumulating** traces sum over visits, **replacing**
  traces keep only the latest visit (Section 12.3's ``e <- 1``). Traces are
  **truncated** to the last ``n_steps`` visited pairs, the paper's "number of
  steps" (Section 2-2-3 and Figure 4); ``n_steps = 0`` keeps the whole episode.
* Watkins Q(lambda), Section 12.10: the target is ``r + γ max Q(s', ·)`` and the
  traces are cut after an exploratory (non-greedy) action.
* n-step SARSA, Section 7.2.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit
from numba.extending import register_jitable

if TYPE_CHECKING:
    from .mdp import Tables

__all__ = ["SARSA_LAMBDA", "NSTEP_SARSA", "Q_LAMBDA", "ACCUMULATING", "REPLACING",
           "LoopTables", "LoopParams", "LoopState", "run_block", "run_block_jit", "next_u01",
           "score_greedy", "score_greedy_jit"]

SARSA_LAMBDA, NSTEP_SARSA, Q_LAMBDA = 0, 1, 2
ACCUMULATING, REPLACING = 0, 1


class LoopTables(NamedTuple):
    """What the loop reads of the model: the arrays of
    :class:`etkb.learner.algorithm.mdp.Tables` (``LoopTables.of(mdp.tables)``)."""

    next_state: np.ndarray
    """int64 [S, A]: the next state, -1 where the action is not allowed"""
    reward: np.ndarray
    """float64 [S, A]"""
    mask: np.ndarray
    """bool [S, A]: the action is allowed"""
    terminal: np.ndarray
    """bool [S]"""
    starts: np.ndarray
    """int64 [K]: the states an episode starts in, drawn uniformly"""

    @classmethod
    def of(cls, tables: Tables) -> LoopTables:
        """The loop's view of a :class:`~etkb.learner.algorithm.mdp.Tables`."""
        t = tables
        return cls(t.next_state, t.reward, t.mask, t.terminal, t.starts)


class LoopParams(NamedTuple):
    """The algorithm and its schedules, as numbers (an
    :class:`~etkb.learner.algorithm.agents.AgentConfig` gives them: ``loop_params()``)."""

    alg: int
    """:data:`SARSA_LAMBDA`, :data:`NSTEP_SARSA` or :data:`Q_LAMBDA`"""
    trace_kind: int
    """:data:`ACCUMULATING` or :data:`REPLACING`"""
    n_steps: int
    """pairs a trace keeps (0: the whole episode); n-step SARSA's n"""
    lam: float
    gamma: float
    eps0: float
    """episode ``k`` explores with ``eps0 / (1 + eps_decay * k)``"""
    eps_decay: float
    alpha0: float
    """episode ``k`` steps with ``alpha0 / (1 + alpha_decay * k)``"""
    alpha_decay: float
    max_steps: int
    """an episode is cut after this many steps"""
    eps_power: float
    """>= 0: the rate in a state visited N times is the episode's times ``N^-eps_power``"""
    alpha_power: float
    """>= 0: a pair taken N times steps with the episode's size times ``N^-alpha_power``"""


class LoopState(NamedTuple):
    """What the loop changes in place: the action values, the random stream, the counters.

    A counter nothing reads is None: numba then compiles a loop without it."""

    q: np.ndarray
    """float64 [S, A]"""
    rs: np.ndarray
    """uint64 [1]: the SplitMix64 state"""
    n_state: np.ndarray | None
    """int64 [S]: visits of each state in which an action was chosen"""
    n_pair: np.ndarray | None
    """int64 [S, A]: times each pair was taken"""
    last_pair: np.ndarray | None
    """int64 [S, A]: the episode (1-based) each pair was last taken in, 0: never"""

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2**-53


@register_jitable
def next_u01(rs: np.ndarray) -> float:
    """The next SplitMix64 draw as a float in [0, 1) (53 random bits)."""
    s = rs[0] + _GOLDEN
    rs[0] = s
    z = (s ^ (s >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    z = z ^ (z >> _S31)
    return float(z >> _S11) * _TO_UNIT


@register_jitable
def _max_q(q: np.ndarray, mask: np.ndarray, s: int) -> float:
    best = -np.inf
    for a in range(q.shape[1]):
        if mask[s, a] and q[s, a] > best:
            best = q[s, a]
    return best


@register_jitable
def _choose(q: np.ndarray, mask: np.ndarray, s: int, eps: float, rs: np.ndarray) -> int:
    """Epsilon-greedy over the allowed actions; greedy ties broken uniformly at random."""
    n_actions = q.shape[1]
    if next_u01(rs) < eps:
        k = 0
        for a in range(n_actions):
            if mask[s, a]:
                k += 1
        j = int(next_u01(rs) * k)
        for a in range(n_actions):
            if mask[s, a]:
                if j == 0:
                    return a
                j -= 1
    best = -np.inf
    nb = 0
    first = -1
    for a in range(n_actions):
        if mask[s, a]:
            v = q[s, a]
            if v > best:
                best = v
                nb = 1
                first = a
            elif v == best:
                nb += 1
    if nb == 1:
        return first
    j = int(next_u01(rs) * nb)
    for a in range(n_actions):
        if mask[s, a] and q[s, a] == best:
            if j == 0:
                return a
            j -= 1
    return first


@register_jitable
def _eps_at(s: int, eps: float, eps_power: float, n_state: np.ndarray | None) -> float:
    """Count a visit to ``s``; its exploration rate: the episode's, or ``eps * N(s)^-eps_power``.

    ``eps_power <= 0`` selects the episode's rate; otherwise the visit is counted
    first, so the first visit explores with ``eps``. ``n_state`` None (only with
    ``eps_power <= 0``) counts nothing.
    """
    if n_state is None:  # pruned by numba when compiling for None
        return eps
    n_state[s] += 1
    if eps_power <= 0.0:
        return eps
    return eps * float(n_state[s]) ** (-eps_power)


@register_jitable
def _nstep_sarsa_episode(q, next_state, reward, mask, terminal, s, eps, eps_power, alpha,
                         alpha_power, n, gamma, max_steps, rs, buf_s, buf_a, buf_r, n_state,
                         n_pair, last_pair, episode):
    """One episode of n-step SARSA (Sutton & Barto, Section 7.2); returns (steps, return)."""
    m = n + 1
    buf_s[0] = s
    buf_a[0] = _choose(q, mask, s, _eps_at(s, eps, eps_power, n_state), rs)
    big = max_steps + n + 2
    end = big  # T of the book; stays big until the episode ends
    truncated = False
    total = 0.0
    t = 0
    while True:
        if t < end:
            st = buf_s[t % m]
            at = buf_a[t % m]
            s2 = next_state[st, at]
            r = reward[st, at]
            total += r
            if n_pair is not None:
                n_pair[st, at] += 1
            if last_pair is not None:
                last_pair[st, at] = episode
            buf_s[(t + 1) % m] = s2
            buf_r[(t + 1) % m] = r
            if terminal[s2]:
                end = t + 1
            else:
                buf_a[(t + 1) % m] = _choose(q, mask, s2, _eps_at(s2, eps, eps_power, n_state),
                                             rs)
                if t + 1 >= max_steps:
                    end = t + 1
                    truncated = True
        tau = t - n + 1
        if tau >= 0:
            g = 0.0
            disc = 1.0
            last = tau + n if tau + n < end else end
            for i in range(tau + 1, last + 1):
                g += disc * buf_r[i % m]
                disc *= gamma
            if tau + n < end or truncated:
                g += disc * q[buf_s[last % m], buf_a[last % m]]
            ps = buf_s[tau % m]
            pa = buf_a[tau % m]
            step = alpha
            if n_pair is not None:
                if alpha_power >= 0.0:
                    step = alpha * float(n_pair[ps, pa]) ** (-alpha_power)
            q[ps, pa] += step * (g - q[ps, pa])
        if tau == end - 1:
            return end, total
        t += 1


def run_block(tables: LoopTables, params: LoopParams, state: LoopState, episode0: int,
              n_episodes: int, out_steps: np.ndarray, out_returns: np.ndarray) -> int:
    """Play ``n_episodes`` episodes (global numbers ``episode0 ...``); returns the steps taken.

    ``state`` is updated in place: the action values, the random stream, and each
    counter that is not None (``n_state`` is needed with ``params.eps_power >= 0``,
    ``n_pair`` with ``params.alpha_power >= 0``). Each episode's length and
    undiscounted return go to ``out_steps[i]``, ``out_returns[i]``.
    """
    p = params
    return _play(state.q, tables.next_state, tables.reward, tables.mask, tables.terminal,
                 tables.starts, p.alg, p.trace_kind, p.n_steps, p.lam, p.gamma, p.eps0,
                 p.eps_decay, p.alpha0, p.alpha_decay, p.max_steps, episode0, n_episodes,
                 state.rs, out_steps, out_returns, p.eps_power, p.alpha_power, state.n_state,
                 state.n_pair, state.last_pair)


@register_jitable
def _play(q, next_state, reward, mask, terminal, starts, alg, trace_kind, n_steps, lam, gamma,
          eps0, eps_decay, alpha0, alpha_decay, max_steps, episode0, n_episodes, rs, out_steps,
          out_returns, eps_power, alpha_power, n_state, n_pair, last_pair):
    """:func:`run_block` on the records' fields, one argument each.

    numba drops the code of a counter only where the counter is an argument typed None
    (its branch pruning reads argument types, not a record's fields), so the loop
    itself takes them one by one; :func:`run_block` is the interface.
    """
    cap = n_steps if n_steps > 0 else max_steps + 1
    # The lambda methods keep the last ``cap`` pairs, n-step SARSA ``n + 1``; exact-size
    # buffers (not slices) keep them contiguous for the compiled loop.
    size = cap if alg != NSTEP_SARSA else cap + 1
    buf_s = np.zeros(size, dtype=np.int64)
    buf_a = np.zeros(size, dtype=np.int64)
    buf_r = np.zeros(cap + 1, dtype=np.float64)
    n_starts = starts.shape[0]
    decay = gamma * lam
    per_pair = alpha_power >= 0.0
    steps_total = 0
    for i in range(n_episodes):
        k = episode0 + i
        eps = eps0 / (1.0 + eps_decay * k)
        alpha = alpha0 / (1.0 + alpha_decay * k)
        s = starts[int(next_u01(rs) * n_starts)]
        if alg == NSTEP_SARSA:
            t, total = _nstep_sarsa_episode(q, next_state, reward, mask, terminal, s, eps,
                                            eps_power, alpha, alpha_power, n_steps, gamma,
                                            max_steps, rs, buf_s, buf_a, buf_r, n_state, n_pair,
                                            last_pair, k + 1)
        else:
            # One episode of SARSA(lambda) or Watkins Q(lambda), written inline: a call
            # per episode passing this many arrays cost as much as the episode's steps.
            head = 0  # the slot the next pair goes to; the ring holds the last ``length``
            length = 0
            total = 0.0
            a = _choose(q, mask, s, _eps_at(s, eps, eps_power, n_state), rs)
            t = 0
            while True:
                s2 = next_state[s, a]
                r = reward[s, a]
                total += r
                t += 1
                if n_pair is not None:
                    n_pair[s, a] += 1
                if last_pair is not None:
                    last_pair[s, a] = k + 1
                buf_s[head] = s
                buf_a[head] = a
                head += 1
                if head == cap:
                    head = 0
                if length < cap:
                    length += 1
                done = terminal[s2]
                a2 = -1
                greedy = True
                if done:
                    target = r
                else:
                    a2 = _choose(q, mask, s2, _eps_at(s2, eps, eps_power, n_state), rs)
                    if alg == Q_LAMBDA:  # Watkins Q(lambda): bootstrap on the greedy value
                        best = _max_q(q, mask, s2)
                        greedy = q[s2, a2] == best
                        target = r + gamma * best
                    else:
                        target = r + gamma * q[s2, a2]
                delta = target - q[s, a]
                # Newest pair first: its eligibility is 1, then (γλ)^j for j steps back.
                w = 1.0
                p = head
                for j in range(length):
                    p = p - 1 if p > 0 else cap - 1
                    ps = buf_s[p]
                    pa = buf_a[p]
                    use = True
                    if trace_kind == REPLACING and j > 0:  # only the latest visit counts
                        m = head
                        for _ in range(j):
                            m = m - 1 if m > 0 else cap - 1
                            if buf_s[m] == ps and buf_a[m] == pa:
                                use = False
                                break
                    if use:
                        step = alpha
                        if n_pair is not None:
                            if per_pair:
                                step = alpha * float(n_pair[ps, pa]) ** (-alpha_power)
                        q[ps, pa] += step * delta * w
                    w *= decay
                if done or t >= max_steps:
                    break
                if alg == Q_LAMBDA and not greedy:
                    length = 0  # Watkins: an exploratory action cuts the traces
                s = s2
                a = a2
        out_steps[i] = t
        out_returns[i] = total
        steps_total += t
    return steps_total


run_block_jit = njit(cache=True, nogil=True)(run_block)
"""The compiled :func:`run_block` (numba, cached on disk after the first compile)."""


@register_jitable
def score_greedy(q: np.ndarray, states: np.ndarray, mask: np.ndarray, bad: np.ndarray) -> float:
    """% of ``states`` whose greedy actions of ``q`` (ties included) avoid every ``bad`` action.

    ``mask`` and ``bad`` are bool [len(states), A]: allowed actions, and allowed
    actions that are not optimal. The compiled twin of
    :class:`etkb.learner.algorithm.values.Scorer`.
    """
    n = states.shape[0]
    if n == 0:
        return 100.0
    good = 0
    for i in range(n):
        s = states[i]
        best = -np.inf
        for a in range(q.shape[1]):
            if mask[i, a] and q[s, a] > best:
                best = q[s, a]
        ok = True
        for a in range(q.shape[1]):
            if bad[i, a] and q[s, a] == best:
                ok = False
                break
        good += ok
    return 100.0 * (good / n)  # the order numpy uses: 100 * mean


score_greedy_jit = njit(cache=True, nogil=True)(score_greedy)
"""The compiled :func:`score_greedy`."""

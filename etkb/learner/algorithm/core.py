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

from collections.abc import Callable
from operator import itemgetter
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from .mdp import Tables

    run_block_jit: Callable[..., int]
    score_greedy_jit: Callable[..., float]

__all__ = ["SARSA_LAMBDA", "NSTEP_SARSA", "Q_LAMBDA", "ACCUMULATING", "REPLACING",
           "LoopTables", "LoopParams", "LoopState", "PlainTables", "run_block", "run_block_jit",
           "next_u01",
           "score_greedy", "score_greedy_jit", "run_block_auto", "PLAIN_STEPS", "tier_up_due",
           "compiled_loaded"]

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

_GOLDEN = 0x9E3779B97F4A7C15
_M1 = 0xBF58476D1CE4E5B9
_M2 = 0x94D049BB133111EB
_MASK = 0xFFFFFFFFFFFFFFFF
"""SplitMix64's constants as Python ints: numba types each as ``uint64`` (it is over
``2**63``), so its arithmetic wraps there, and the masks keep plain Python's ints to 64
bits; the two paths draw the same numbers."""
_TO_UNIT = 1.0 / 9007199254740992.0  # 2**-53


def next_u01(rs: Any) -> float:
    """The next SplitMix64 draw as a float in [0, 1) (53 random bits); ``rs[0]`` is the
    state (a ``uint64`` array, or a list holding an int)."""
    s = (rs[0] + _GOLDEN) & _MASK
    rs[0] = s
    z = ((s ^ (s >> 30)) * _M1) & _MASK
    z = ((z ^ (z >> 27)) * _M2) & _MASK
    z = z ^ (z >> 31)
    return float(z >> 11) * _TO_UNIT


def _max_q(q: Any, mask: Any, base: int, n_actions: int) -> float:
    best = -np.inf
    for a in range(n_actions):
        if mask[base + a] and q[base + a] > best:
            best = q[base + a]
    return best


def _choose(q: Any, mask: Any, base: int, n_actions: int, eps: float, rs: Any) -> int:
    """Epsilon-greedy over the allowed actions of the state whose row starts at ``base``
    (its number times ``n_actions``); greedy ties broken uniformly at random."""
    if next_u01(rs) < eps:
        k = 0
        for a in range(n_actions):
            if mask[base + a]:
                k += 1
        j = int(next_u01(rs) * k)
        for a in range(n_actions):
            if mask[base + a]:
                if j == 0:
                    return a
                j -= 1
    return _greedy(q, mask, base, n_actions, rs)


def _greedy(q: Any, mask: Any, base: int, n_actions: int, rs: Any) -> int:
    """The greedy action of :func:`_choose`: the allowed action of the highest value, ties
    broken uniformly at random."""
    best = -np.inf
    nb = 0
    first = -1
    for a in range(n_actions):
        if mask[base + a]:
            v = q[base + a]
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
        if mask[base + a] and q[base + a] == best:
            if j == 0:
                return a
            j -= 1
    return first


def _eps_at(s: int, eps: float, eps_power: float, n_state: Any) -> float:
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


def _nstep_sarsa_episode(q, next_state, reward, mask, terminal, n_actions, s, eps, eps_power,
                         alpha, alpha_power, n, gamma, max_steps, rs, buf_s, buf_a, buf_r,
                         n_state, n_pair, last_pair, episode):
    """One episode of n-step SARSA (Sutton & Barto, Section 7.2); returns (steps, return)."""
    m = n + 1
    buf_s[0] = s
    buf_a[0] = _choose(q, mask, s * n_actions, n_actions, _eps_at(s, eps, eps_power, n_state),
                       rs)
    big = max_steps + n + 2
    end = big  # T of the book; stays big until the episode ends
    truncated = False
    total = 0.0
    t = 0
    while True:
        if t < end:
            st = buf_s[t % m]
            pair = st * n_actions + buf_a[t % m]
            s2 = next_state[pair]
            r = reward[pair]
            total += r
            if n_pair is not None:
                n_pair[pair] += 1
            if last_pair is not None:
                last_pair[pair] = episode
            buf_s[(t + 1) % m] = s2
            buf_r[(t + 1) % m] = r
            if terminal[s2]:
                end = t + 1
            else:
                buf_a[(t + 1) % m] = _choose(q, mask, s2 * n_actions, n_actions,
                                             _eps_at(s2, eps, eps_power, n_state), rs)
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
                g += disc * q[buf_s[last % m] * n_actions + buf_a[last % m]]
            pp = buf_s[tau % m] * n_actions + buf_a[tau % m]
            step = alpha
            if n_pair is not None:
                if alpha_power >= 0.0:
                    step = alpha * float(n_pair[pp]) ** (-alpha_power)
            q[pp] += step * (g - q[pp])
        if tau == end - 1:
            return end, total
        t += 1


def _flat(a):
    """A 2-D array as a flat view of its rows, None as None (numba keeps the type None,
    so that a counter nothing reads is compiled out)."""
    if a is None:
        return None
    return a.reshape(-1)


def _run_arrays(tables: LoopTables, params: LoopParams, state: LoopState, episode0: int,
                n_episodes: int, out_steps: np.ndarray, out_returns: np.ndarray) -> int:
    """:func:`run_block` on the arrays themselves, for numba (:data:`run_block_jit`)."""
    p, t = params, tables
    cap = p.n_steps if p.n_steps > 0 else p.max_steps + 1
    # The lambda methods keep the last ``cap`` pairs, n-step SARSA ``n + 1``; exact-size
    # buffers (not slices) keep them contiguous for the compiled loop.
    size = cap if p.alg != NSTEP_SARSA else cap + 1
    return _play(state.q.reshape(-1), t.next_state.reshape(-1), t.reward.reshape(-1),
                 t.mask.reshape(-1), t.terminal, t.starts, t.next_state.shape[1], p.alg,
                 p.trace_kind, p.n_steps, p.lam, p.gamma, p.eps0, p.eps_decay, p.alpha0,
                 p.alpha_decay, p.max_steps, episode0, n_episodes, state.rs, out_steps,
                 out_returns, p.eps_power, p.alpha_power, state.n_state, _flat(state.n_pair),
                 _flat(state.last_pair), np.zeros(size, dtype=np.int64),
                 np.zeros(size, dtype=np.int64), np.zeros(cap + 1, dtype=np.float64))


class PlainTables:
    """The tables as the plain-Python loop reads them (``PlainTables.of(loop_tables)``):
    lists, whose items are read several times faster than an array's, and each state's
    allowed actions. Made once for the blocks of a run (:class:`etkb.learner.algorithm.
    agents.Agent` keeps it), not once a block. (A plain class: a ``NamedTuple`` costs a
    millisecond and a half at import.)"""

    __slots__ = ("next_state", "reward", "mask", "terminal", "starts", "actions", "values",
                 "n_actions")

    def __init__(self, next_state: list[int], reward: list[float], mask: list[bool],
                 terminal: list[bool], starts: list[int], actions: list[tuple[int, ...]],
                 values: list[Callable[[list[float]], tuple[float, ...]]],
                 n_actions: int) -> None:
        self.next_state = next_state
        self.reward = reward
        self.mask = mask
        self.terminal = terminal
        self.starts = starts
        self.actions = actions
        """each state's allowed actions, in order"""
        self.values = values
        """each state's reader of its allowed actions' values from the flat ``q`` (in C)"""
        self.n_actions = n_actions

    @classmethod
    def of(cls, tables: LoopTables) -> PlainTables:
        next_state, reward, mask, terminal, starts = (a.ravel().tolist() for a in tables)
        n_actions = int(tables.next_state.shape[1])
        actions = [tuple(a for a in range(n_actions) if mask[base + a])
                   for base in range(0, len(mask), n_actions)]
        values = [_reader([s * n_actions + a for a in acts]) for s, acts in enumerate(actions)]
        return cls(next_state, reward, mask, terminal, starts, actions, values, n_actions)


def _reader(pairs: list[int]) -> Callable[[list[float]], tuple[float, ...]]:
    """``lambda q: tuple(q[p] for p in pairs)``, as ``operator.itemgetter`` does it."""
    if not pairs:  # a state with no allowed action: never read (see _play_plain)
        return lambda q: ()
    if len(pairs) == 1:
        only = pairs[0]
        return lambda q: (q[only],)
    return itemgetter(*pairs)


def run_block(tables: LoopTables, params: LoopParams, state: LoopState, episode0: int,
              n_episodes: int, out_steps: np.ndarray, out_returns: np.ndarray,
              plain: PlainTables | None = None) -> int:
    """Play ``n_episodes`` episodes (global numbers ``episode0 ...``); returns the steps taken.

    ``state`` is updated in place: the action values, the random stream, and each
    counter that is not None (``n_state`` is needed with ``params.eps_power >= 0``,
    ``n_pair`` with ``params.alpha_power >= 0``). Each episode's length and
    undiscounted return go to ``out_steps[i]``, ``out_returns[i]``.

    This is the plain-Python path: the loop runs on Python lists (``plain``, the
    tables' :class:`PlainTables`, made here if not given), written back at the end;
    SARSA(lambda) and Watkins Q(lambda) by :func:`_play_plain`, n-step SARSA by
    :func:`_play`. :data:`run_block_jit` is the compiled one, on the arrays.
    """
    p = params
    t = PlainTables.of(tables) if plain is None else plain
    cap = p.n_steps if p.n_steps > 0 else p.max_steps + 1
    size = cap if p.alg != NSTEP_SARSA else cap + 1
    q = state.q.ravel().tolist()
    rs = [int(state.rs[0])]
    arrays = (state.n_state, state.n_pair, state.last_pair)
    n_state, n_pair, last_pair = counters = [None if c is None else c.ravel().tolist()
                                             for c in arrays]
    steps = [0] * n_episodes
    returns = [0.0] * n_episodes
    if p.alg == NSTEP_SARSA:
        total = _play(q, t.next_state, t.reward, t.mask, t.terminal, t.starts, t.n_actions,
                      p.alg, p.trace_kind, p.n_steps, p.lam, p.gamma, p.eps0, p.eps_decay,
                      p.alpha0, p.alpha_decay, p.max_steps, episode0, n_episodes, rs, steps,
                      returns, p.eps_power, p.alpha_power, n_state, n_pair, last_pair,
                      [0] * size, [0] * size, [0.0] * (cap + 1))
        state.q.flat[:] = q
    else:
        changed: set[int] = set()
        total = _play_plain(q, t, p, episode0, n_episodes, rs, steps, returns, n_state,
                            n_pair, last_pair, changed)
        # Only the values the block changed go back (a list of 2,000 floats made into an
        # array costs more than a short block's steps).
        if state.q.flags.c_contiguous:
            pairs = list(changed)
            state.q.reshape(-1)[pairs] = [q[i] for i in pairs]
        else:
            state.q.flat[:] = q
    state.rs[0] = rs[0]
    for array, values in zip(arrays, counters, strict=True):
        if array is not None:
            array.flat[:] = values
    out_steps[:n_episodes] = steps
    out_returns[:n_episodes] = returns
    return int(total)


_CHUNK = 4096
"""The most draws :func:`_play_plain` makes at once."""


def draws(state: int, count: int) -> list[float]:
    """The next ``count`` draws of :func:`next_u01` from the stream whose state is ``state``,
    made at once with numpy (SplitMix64's ``n``-th draw depends on ``state + n * golden``
    alone); the stream's state after them is ``(state + count * golden) % 2**64``."""
    s = np.uint64(state) + np.arange(1, count + 1, dtype=np.uint64) * np.uint64(_GOLDEN)
    z = (s ^ (s >> np.uint64(30))) * np.uint64(_M1)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(_M2)
    z = z ^ (z >> np.uint64(31))
    out: list[float] = ((z >> np.uint64(11)).astype(np.float64) * _TO_UNIT).tolist()
    return out


def _play_plain(q: list[float], t: PlainTables, p: LoopParams, episode0: int, n_episodes: int,
                rs: list[int], out_steps: list[int], out_returns: list[float],
                n_state: list[int] | None, n_pair: list[int] | None,
                last_pair: list[int] | None, changed: set[int]) -> int:
    """:func:`_play` for SARSA(lambda) and Watkins Q(lambda), written for the interpreter;
    each pair whose value it changes is added to ``changed``.

    The same updates in the same order, drawing the same numbers from the same stream,
    so that it plays exactly what :func:`_play` plays (tests compare the two). What
    differs is how: the random draws are made a few thousand at a time with numpy
    (:func:`draws`) and read from a list, each state's allowed actions are read from a
    list instead of the mask, and the greedy action's value, which Watkins' target needs,
    is taken from the choice that found it. A state with no allowed action, or whose best
    value is not above -inf (or is NaN), is left to :func:`_greedy` and :func:`_max_q`,
    whose scan decides such values as it always has.
    """
    next_state, reward, mask, terminal, starts = t.next_state, t.reward, t.mask, t.terminal, \
        t.starts
    actions, reader, n_actions = t.actions, t.values, t.n_actions
    alg, trace_kind, gamma, eps_power, alpha_power = p.alg, p.trace_kind, p.gamma, \
        p.eps_power, p.alpha_power
    cap = p.n_steps if p.n_steps > 0 else p.max_steps + 1
    one = cap == 1  # the trace is the pair just taken (times 1.0, which changes no bit)
    max_steps = p.max_steps
    watkins = alg == Q_LAMBDA
    replacing = trace_kind == REPLACING
    decay = gamma * p.lam
    per_pair = alpha_power >= 0.0 and n_pair is not None
    n_starts = len(starts)
    buf_s = [0] * cap
    buf_a = [0] * cap
    neg_inf = -np.inf
    start = rs[0]  # the stream's state before the first draw of the block
    made = 0  # draws made from it so far; ``pool`` holds the last ones
    pool: list[float] = []
    at = 0  # the next draw's place in ``pool``
    last = -2  # ``at`` beyond which fewer than three draws are left in ``pool``
    chunk = 256  # the next refill's draws: doubled each time up to _CHUNK (a short block
    # needs a few hundred)

    def refill() -> None:
        """At least three draws ahead in ``pool`` (a choice takes two at most)."""
        nonlocal pool, at, made, last, chunk
        pool = pool[at:] + draws((start + made * _GOLDEN) & _MASK, chunk)
        made += chunk
        chunk = min(2 * chunk, _CHUNK)
        at = 0
        last = len(pool) - 3

    def by_the_scan(fn: Any, *args: Any) -> Any:
        """``fn(..., rs)``, one of the reference functions that draw from ``rs``, on the
        stream where this block stands; the pool starts again after its draws."""
        nonlocal pool, at, made, start, last
        used = made - (len(pool) - at)
        rs[0] = (start + used * _GOLDEN) & _MASK
        out = fn(*args, rs)
        start, made, pool, at, last = rs[0], 0, [], 0, -2
        return out

    def choose(s: int, eps: float) -> tuple[int, float]:
        """:func:`_choose` on state ``s``: the action, and the best value when the choice
        was greedy (-inf when it explored: Watkins' target then asks :func:`_max_q`)."""
        nonlocal at
        if at > last:
            refill()
        acts = actions[s]
        if not acts:
            return by_the_scan(_choose, q, mask, s * n_actions, n_actions, eps), neg_inf
        u = pool[at]
        at += 1
        if u < eps:
            u = pool[at]
            at += 1
            return acts[int(u * len(acts))], neg_inf
        values = reader[s](q)
        best = max(values)
        if not best > neg_inf:  # -inf or NaN: the scan's own reading
            return by_the_scan(_greedy, q, mask, s * n_actions, n_actions), neg_inf
        ties = values.count(best)
        if ties == 1:
            return acts[values.index(best)], best
        j = int(pool[at] * ties)
        at += 1
        for a, v in zip(acts, values, strict=True):
            if v == best:
                if j == 0:
                    return a, best
                j -= 1
        return acts[values.index(best)], best  # not reached: j < ties

    def first_state() -> int:
        nonlocal at
        if at > last:
            refill()
        at += 1
        return starts[int(pool[at - 1] * n_starts)]

    steps_total = 0
    for i in range(n_episodes):
        k = episode0 + i
        eps = p.eps0 / (1.0 + p.eps_decay * k)
        alpha = p.alpha0 / (1.0 + p.alpha_decay * k)
        s = first_state()
        head = 0  # the slot the next pair goes to; the ring holds the last ``length``
        length = 0
        total = 0.0
        e = eps  # _eps_at's rate
        if n_state is not None:
            n_state[s] += 1
            if not eps_power <= 0.0:
                e = eps * float(n_state[s]) ** (-eps_power)
        a, _ = choose(s, e)
        steps = 0
        while True:
            pair = s * n_actions + a
            s2 = next_state[pair]
            r = reward[pair]
            total += r
            steps += 1
            if n_pair is not None:
                n_pair[pair] += 1
            if last_pair is not None:
                last_pair[pair] = k + 1
            if not one:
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
                e = eps
                if n_state is not None:
                    n_state[s2] += 1
                    if not eps_power <= 0.0:
                        e = eps * float(n_state[s2]) ** (-eps_power)
                a2, best = choose(s2, e)
                base2 = s2 * n_actions
                if watkins:  # bootstrap on the greedy value
                    if not best > neg_inf:
                        best = _max_q(q, mask, base2, n_actions)
                    greedy = q[base2 + a2] == best
                    target = r + gamma * best
                else:
                    target = r + gamma * q[base2 + a2]
            delta = target - q[pair]
            if one:  # a trace of one pair, the one just taken: its eligibility is 1
                if per_pair:
                    q[pair] += alpha * float(n_pair[pair]) ** (-alpha_power) * delta  # type: ignore[index]
                else:
                    q[pair] += alpha * delta
                changed.add(pair)
                if done or steps >= max_steps:
                    break
                s = s2
                a = a2
                continue
            # Newest pair first: its eligibility is 1, then (γλ)^j for j steps back.
            w = 1.0
            back_at = head
            for j in range(length):
                back_at = back_at - 1 if back_at > 0 else cap - 1
                ps = buf_s[back_at]
                pa = buf_a[back_at]
                if replacing and j > 0:  # only the latest visit counts
                    m = head
                    seen = False
                    for _ in range(j):
                        m = m - 1 if m > 0 else cap - 1
                        if buf_s[m] == ps and buf_a[m] == pa:
                            seen = True
                            break
                    if seen:
                        w *= decay
                        continue
                back = ps * n_actions + pa
                if per_pair:
                    q[back] += alpha * float(n_pair[back]) ** (-alpha_power) * delta * w  # type: ignore[index]
                else:
                    q[back] += alpha * delta * w
                changed.add(back)
                w *= decay
            if done or steps >= max_steps:
                break
            if watkins and not greedy:
                length = 0  # Watkins: an exploratory action cuts the traces
            s = s2
            a = a2
        out_steps[i] = steps
        out_returns[i] = total
        steps_total += steps
    rs[0] = (start + (made - (len(pool) - at)) * _GOLDEN) & _MASK  # the draws taken
    return steps_total


def _play(q, next_state, reward, mask, terminal, starts, n_actions, alg, trace_kind, n_steps,
          lam, gamma, eps0, eps_decay, alpha0, alpha_decay, max_steps, episode0, n_episodes,
          rs, out_steps, out_returns, eps_power, alpha_power, n_state, n_pair, last_pair,
          buf_s, buf_a, buf_r):
    """The loop of :func:`run_block`, on the records' fields, one argument each.

    The tables of state-action pairs are flat (pair ``s * n_actions + a``): a 1-D array
    for numba, a list for plain Python, indexed alike. numba drops the code of a counter
    only where the counter is an argument typed None (its branch pruning reads argument
    types, not a record's fields), so the loop takes them one by one.
    """
    cap = n_steps if n_steps > 0 else max_steps + 1
    n_starts = len(starts)
    decay = gamma * lam
    per_pair = alpha_power >= 0.0
    steps_total = 0
    for i in range(n_episodes):
        k = episode0 + i
        eps = eps0 / (1.0 + eps_decay * k)
        alpha = alpha0 / (1.0 + alpha_decay * k)
        s = starts[int(next_u01(rs) * n_starts)]
        if alg == NSTEP_SARSA:
            t, total = _nstep_sarsa_episode(q, next_state, reward, mask, terminal, n_actions, s,
                                            eps, eps_power, alpha, alpha_power, n_steps, gamma,
                                            max_steps, rs, buf_s, buf_a, buf_r, n_state, n_pair,
                                            last_pair, k + 1)
        else:
            # One episode of SARSA(lambda) or Watkins Q(lambda), written inline: a call
            # per episode passing this many arrays cost as much as the episode's steps.
            head = 0  # the slot the next pair goes to; the ring holds the last ``length``
            length = 0
            total = 0.0
            a = _choose(q, mask, s * n_actions, n_actions, _eps_at(s, eps, eps_power, n_state),
                        rs)
            t = 0
            while True:
                pair = s * n_actions + a
                s2 = next_state[pair]
                r = reward[pair]
                total += r
                t += 1
                if n_pair is not None:
                    n_pair[pair] += 1
                if last_pair is not None:
                    last_pair[pair] = k + 1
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
                    base2 = s2 * n_actions
                    a2 = _choose(q, mask, base2, n_actions, _eps_at(s2, eps, eps_power, n_state),
                                 rs)
                    if alg == Q_LAMBDA:  # Watkins Q(lambda): bootstrap on the greedy value
                        best = _max_q(q, mask, base2, n_actions)
                        greedy = q[base2 + a2] == best
                        target = r + gamma * best
                    else:
                        target = r + gamma * q[base2 + a2]
                delta = target - q[pair]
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
                        back = ps * n_actions + pa
                        step = alpha
                        if n_pair is not None:
                            if per_pair:
                                step = alpha * float(n_pair[back]) ** (-alpha_power)
                        q[back] += step * delta * w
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


PLAIN_STEPS = 200_000
"""Steps a process plays with the plain-Python loop before :func:`run_block_auto` makes the
compiled one. numba's start-up (its import, its typing and target contexts, the loop
loaded from the disk cache: about 0.7 s of CPU) is paid back after some 250,000 steps
(about 3 µs a step in plain Python, 0.15 µs compiled), so a short job never pays it and a
long one loses at most about 0.6 s."""

_plain_played = 0
"""Steps this process has played through :func:`run_block_auto` in plain Python."""


def run_block_auto(tables: LoopTables, params: LoopParams, state: LoopState, episode0: int,
                   n_episodes: int, out_steps: np.ndarray, out_returns: np.ndarray,
                   plain: PlainTables | None = None) -> int:
    """:func:`run_block` until this process has played :data:`PLAIN_STEPS` steps with it (or
    has made the compiled loop for another reason), then :data:`run_block_jit`. Both draw
    the same numbers in the same order, so a run is the same whichever loop plays it.
    ``plain``: as :func:`run_block`'s."""
    global _plain_played
    if tier_up_due() or _COMPILED:
        return int(_compile()["run_block_jit"](tables, params, state, episode0, n_episodes,
                                               out_steps, out_returns))
    steps = run_block(tables, params, state, episode0, n_episodes, out_steps, out_returns,
                      plain)
    _plain_played += steps
    return steps


def tier_up_due() -> bool:
    """:func:`run_block_auto` has played its :data:`PLAIN_STEPS` and will make the compiled
    loop next (a caller that times its blocks makes it first, untimed)."""
    return not _COMPILED and _plain_played >= PLAIN_STEPS


_COMPILED: dict[str, Any] = {}


def _compile() -> dict[str, Any]:
    """numba's versions, made on first use (importing numba and loading the loop from its
    disk cache take about 0.7 s of CPU: a process that never asks pays nothing)."""
    if not _COMPILED:
        from numba import njit
        from numba.extending import register_jitable

        for fn in (next_u01, _max_q, _choose, _greedy, _eps_at, _nstep_sarsa_episode, _flat,
                   _play):
            register_jitable(fn)  # registered for the compiled callers; returned unchanged
        _COMPILED["run_block_jit"] = njit(cache=True, nogil=True)(_run_arrays)
        _COMPILED["score_greedy_jit"] = njit(cache=True, nogil=True)(score_greedy)
    return _COMPILED


def compiled_loaded() -> bool:
    """Whether this process has made the compiled loop (and so imported numba)."""
    return bool(_COMPILED)


def __getattr__(name: str) -> Any:
    if name in ("run_block_jit", "score_greedy_jit"):
        return _compile()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

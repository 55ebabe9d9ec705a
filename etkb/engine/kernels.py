"""The engine's compiled loops: filling a condition's outcome table, and the batch API.

Both are plain Python over numpy arrays, compiled by numba on first use (and cached
on disk), so importing the engine stays quick and the code still runs without numba.

Occupancy in the batch loop is an array of 64-bit words per query: bit ``(h - 1) % 64``
of word ``(h - 1) // 64`` is set when home ``h`` is occupied, so a field of any size
fits (a 10 x 7 field takes two words).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["fill_table", "decide_batch"]


def _fill_table_py(n_patterns, r_occ, r_free, r_start, r_none, c_bit, c_out,  # type: ignore[no-untyped-def]  # noqa: E501
                   table):
    """The outcome of every occupancy pattern of one condition's relevant homes.

    Pattern ``p`` sets bit ``j`` when the ``j``-th relevant home is occupied; the rules
    (most specific first) and their scans are written in those same bits. The first
    rule whose condition holds decides; its first scan step whose home is free gives
    the outcome (``r_none`` when every one is occupied); -1 when no rule holds.
    """
    n_rules = r_occ.shape[0]
    for p in range(n_patterns):
        res = -1
        for k in range(n_rules):
            occ = r_occ[k]
            if (occ & p) == occ and (r_free[k] & p) == 0:
                res = r_none[k]
                for c in range(r_start[k], r_start[k + 1]):
                    if (c_bit[c] & p) == 0:
                        res = c_out[c]
                        break
                break
        table[p] = res


def _decide_batch_py(r, b, m, size, stride, p_kind, p_first, p_last, homes, p_table,  # type: ignore[no-untyped-def]  # noqa: E501
                     tables, r_occ, r_free, r_start, r_none, c_home, c_out, o_robot, o_ball,
                     o_legal, o_goal, o_rule, o_tier, n_outcomes, out, out_robot, out_ball,
                     out_legal, out_goal, out_rule, out_tier, bad):
    """The batch loop: check, look up (a table, or a short scan), copy the outcome out.

    ``p_kind`` per (robot, ball): 0 no rule, 1 a table over the homes
    ``homes[p_first:p_last]`` starting at ``tables[p_table]``, 2 a scan of the rules
    ``p_first:p_last``. ``bad`` receives ``(kind, index)`` of the first bad entry:
    1 robot off the field, 2 ball off the field, 4 mask bits past the field. (A robot
    on the ball's home finds no rule, and an obstacle on the robot's or the ball's own
    home is left out: they are facts of the continuous world, see ``Engine.decide``.)
    """
    one = np.uint64(1)
    words = m.shape[1]
    top = size - 64 * (words - 1)  # bits used in the last word
    high = np.uint64(0) if top >= 64 else ~((one << np.uint64(top)) - one)
    for i in range(r.shape[0]):
        robot = r[i]
        ball = b[i]
        if robot < 1 or robot > size:
            bad[0], bad[1] = 1, i
            return
        if ball < 1 or ball > size:
            bad[0], bad[1] = 2, i
            return
        if m[i, words - 1] & high:
            bad[0], bad[1] = 4, i
            return
        rb, bb = robot - 1, ball - 1
        p = robot * stride + ball
        kind = p_kind[p]
        res = -1
        if kind == 1:
            index = 0
            first = p_first[p]
            for j in range(first, p_last[p]):
                h = homes[j] - 1
                if h != rb and h != bb and (m[i, h >> 6] >> np.uint64(h & 63)) & one:
                    index |= 1 << (j - first)
            res = tables[p_table[p] + index]
        elif kind == 2:
            for k in range(p_first[p], p_last[p]):
                holds = True
                for w in range(words):
                    occ = r_occ[k, w]
                    mw = m[i, w]
                    if w == rb >> 6:
                        mw &= ~(one << np.uint64(rb & 63))
                    if w == bb >> 6:
                        mw &= ~(one << np.uint64(bb & 63))
                    if (occ & mw) != occ or (r_free[k, w] & mw) != 0:
                        holds = False
                        break
                if holds:
                    res = r_none[k]
                    for c in range(r_start[k], r_start[k + 1]):
                        h = c_home[c] - 1
                        if h < 0 or h == rb or h == bb \
                                or not (m[i, h >> 6] >> np.uint64(h & 63)) & one:
                            res = c_out[c]
                            break
                    break
        out[i] = res
        at = n_outcomes if res < 0 else res
        out_robot[i] = o_robot[at]
        out_ball[i] = o_ball[at]
        out_legal[i] = o_legal[at]
        out_goal[i] = o_goal[at]
        out_rule[i] = o_rule[at]
        out_tier[i] = o_tier[at]


_compiled: dict[str, Callable[..., None]] = {}


def _jit(name: str, fn: Callable[..., None]) -> Callable[..., None]:
    compiled = _compiled.get(name)
    if compiled is None:
        try:
            import numba
        except ImportError:  # pragma: no cover - numba is a dependency; stay usable
            compiled = fn
        else:
            compiled = numba.njit(cache=True, nogil=True)(fn)
        _compiled[name] = compiled
    return compiled


def fill_table(*args: object) -> None:
    """:func:`_fill_table_py`, compiled on first use."""
    _jit("fill", _fill_table_py)(*args)


def decide_batch(*args: object) -> None:
    """:func:`_decide_batch_py`, compiled on first use."""
    _jit("batch", _decide_batch_py)(*args)

"""The engine's compiled loops: filling a condition's outcome table, and the batch API.

Both are plain Python over numpy arrays, compiled by numba on first use (and cached
on disk), so importing the engine stays quick and the code still runs without numba.
Their arguments are named records (:class:`BatchLayout`, :class:`BatchOut`), which
numba compiles as tuples of arrays.

Occupancy in the batch loop is an array of 64-bit words per query: bit ``(h - 1) % 64``
of word ``(h - 1) // 64`` is set when home ``h`` is occupied, so a field of any size
fits (a 10 x 7 field takes two words).

What a row reads is kept small whatever the number of rules: the pair's entry (one
row of :attr:`BatchLayout.pairs`), a 256-entry look-up per byte of occupancy its table
reads (which turns the byte into the pattern's bits at once), one 2-byte entry of the
pattern table (when every table has fewer than 65,536 distinct outcomes), and one
16-byte record of the outcome it reaches. The records hold only the outcomes some
pattern or scan can reach, not every outcome of every rule (at 200,000 rules on the
4 x 4 field, 226,000 of 919,000), and the loop looks the records up in blocks of rows,
so the memory waits of a block overlap.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

__all__ = ["BatchLayout", "BatchOut", "fill_table", "decide_batch", "pack_record", "KIND",
           "FIRST", "LAST", "START", "BASE"]

# The columns of BatchLayout.pairs, one row per (robot, ball).
KIND, FIRST, LAST, START, BASE = 0, 1, 2, 3, 4
"""kind (0 no rule, 1 a table, 2 a scan); the table's byte look-ups ``FIRST:LAST`` or
the scanned rules ``FIRST:LAST``; the table's first entry in ``tables``; its first
record."""

BLOCK = 256
"""Rows whose records are looked up together (their cache misses overlap)."""


def pack_record(outcome: np.ndarray, rule: np.ndarray, robot_to: np.ndarray,
                ball_to: np.ndarray, tier: np.ndarray, legal: np.ndarray,
                goal: np.ndarray) -> np.ndarray:
    """Records of 4 int32: outcome, rule, ``robot_to + 1 | (ball_to + 1) << 16``,
    ``tier + 1 | legal << 16 | goal << 17`` (-1 stands for None in each)."""
    rec = np.zeros((len(outcome), 4), dtype=np.int32)
    rec[:, 0] = outcome
    rec[:, 1] = rule
    rec[:, 2] = (robot_to.astype(np.int32) + 1) | ((ball_to.astype(np.int32) + 1) << 16)
    rec[:, 3] = ((tier.astype(np.int32) + 1) | (legal.astype(np.int32) << 16)
                 | (goal.astype(np.int32) << 17))
    return rec


class BatchLayout(NamedTuple):
    """An engine laid out for the batch loop (see the module doc)."""

    pairs: np.ndarray
    """``(stride * stride, 5)`` int64, per (robot, ball): KIND, FIRST, LAST, START, BASE"""
    lut_byte: np.ndarray
    """int64, per byte look-up: which byte of a row's occupancy it reads (8 per word)"""
    lut: np.ndarray
    """``(look-ups, 256)`` uint16: a byte's value as the bits of the table's pattern"""
    tables: np.ndarray
    """uint16 or int32: per pattern, its outcome's record less the pair's BASE"""
    r_occ: np.ndarray
    """``(rules, words)`` uint64: the occupied homes each scanned rule's condition names"""
    r_free: np.ndarray
    """``(rules, words)`` uint64: the free homes each scanned rule's condition names"""
    r_start: np.ndarray
    """int64: each scanned rule's first scan step (one entry past the last rule)"""
    r_none: np.ndarray
    """int32: each scanned rule's record when every step is blocked"""
    c_home: np.ndarray
    """int64: the home each scan step needs free (0: always legal)"""
    c_out: np.ndarray
    """int32: each scan step's record"""
    records: np.ndarray
    """``(reachable outcomes + 1, 4)`` int32 (:func:`pack_record`); row 0 is no rule"""


class BatchOut(NamedTuple):
    """The batch loop's output columns, one entry per query."""

    outcome: np.ndarray
    robot_to: np.ndarray
    ball_to: np.ndarray
    legal: np.ndarray
    goal: np.ndarray
    rule: np.ndarray
    tier: np.ndarray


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


def _decide_batch_py(r, b, m, size, stride, t, out, bad):  # type: ignore[no-untyped-def]
    """The batch loop: check, look up (a table, or a short scan), copy the record out.

    ``t`` is a :class:`BatchLayout`, ``out`` a :class:`BatchOut`. ``bad`` receives
    ``(kind, index)`` of the first bad entry: 1 robot off the field, 2 ball off the
    field, 4 mask bits past the field. (A robot on the ball's home finds no rule, and
    an obstacle on the robot's or the ball's own home is left out: they are facts of
    the continuous world, see ``Engine.decide``.) Rows go in blocks of :data:`BLOCK`:
    first each row's record number, then the records, so their memory waits overlap.
    """
    one = np.uint64(1)
    byte = np.uint64(255)
    words = m.shape[1]
    top = size - 64 * (words - 1)  # bits used in the last word
    high = np.uint64(0) if top >= 64 else ~((one << np.uint64(top)) - one)
    pairs = t.pairs
    lut = t.lut
    lut_byte = t.lut_byte
    tables = t.tables
    records = t.records
    o_outcome, o_rule, o_robot, o_ball = out.outcome, out.rule, out.robot_to, out.ball_to
    o_tier, o_legal, o_goal = out.tier, out.legal, out.goal
    n = r.shape[0]
    ats = np.empty(BLOCK, dtype=np.int64)
    for start in range(0, n, BLOCK):
        stop = min(start + BLOCK, n)
        for i in range(start, stop):
            robot = np.int64(r[i])
            ball = np.int64(b[i])
            if robot < 1 or robot > size:
                bad[0], bad[1] = 1, i
                return
            if ball < 1 or ball > size:
                bad[0], bad[1] = 2, i
                return
            if m[i, words - 1] & high:
                bad[0], bad[1] = 4, i
                return
            p = robot * stride + ball
            kind = pairs[p, KIND]
            at = 0
            if kind == 1:
                index = 0
                for j in range(pairs[p, FIRST], pairs[p, LAST]):
                    k = lut_byte[j]
                    index |= lut[j, (m[i, k >> 3] >> np.uint64((k & 7) * 8)) & byte]
                at = pairs[p, BASE] + np.int64(tables[pairs[p, START] + index])
            elif kind == 2:
                rb, bb = robot - 1, ball - 1
                for k in range(pairs[p, FIRST], pairs[p, LAST]):
                    holds = True
                    for w in range(words):
                        occ = t.r_occ[k, w]
                        mw = m[i, w]
                        if w == rb >> 6:
                            mw &= ~(one << np.uint64(rb & 63))
                        if w == bb >> 6:
                            mw &= ~(one << np.uint64(bb & 63))
                        if (occ & mw) != occ or (t.r_free[k, w] & mw) != 0:
                            holds = False
                            break
                    if holds:
                        at = t.r_none[k]
                        for c in range(t.r_start[k], t.r_start[k + 1]):
                            h = t.c_home[c] - 1
                            if h < 0 or h == rb or h == bb \
                                    or not (m[i, h >> 6] >> np.uint64(h & 63)) & one:
                                at = t.c_out[c]
                                break
                        break
            ats[i - start] = at
        for i in range(start, stop):
            at = ats[i - start]
            o_outcome[i] = records[at, 0]
            o_rule[i] = records[at, 1]
            moved = records[at, 2]
            o_robot[i] = (moved & 0xFFFF) - 1
            o_ball[i] = (moved >> 16) - 1
            how = records[at, 3]
            o_tier[i] = (how & 0xFFFF) - 1
            o_legal[i] = (how >> 16) & 1
            o_goal[i] = (how >> 17) & 1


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


def decide_batch(r: np.ndarray, b: np.ndarray, m: np.ndarray, size: int, stride: int,
                 layout: BatchLayout, out: BatchOut, bad: np.ndarray) -> None:
    """:func:`_decide_batch_py`, compiled on first use."""
    _jit("batch", _decide_batch_py)(r, b, m, size, stride, layout, out, bad)

"""How many traces a row summarises: the paper's count rule and its count column.

The count column of Tables 2-17 (``(2×1)+(3×2×1)=8``) says how many of the 761
traces of Section 4 a row stands for. The rule that reproduces the paper's total is

    count = (number of ball homes) × (sum over tie groups of k!)

or just the number of ball homes when the trace has no tie. The number of distinct
orderings a row allows would be the *product* of the k!, not their sum;
:func:`orderings` gives it beside the paper's figure.

A count expression written in the paper's shape also says which tie groups the row
had: ``(2×1)+(3×2×1)+(2×1)`` means groups of 2, 3 and 2 homes. :func:`implied_split`
reads that back, and :func:`split_ties` applies it to a trace whose adjacent
underlines the PDF merged (row 66: ``<u>11-10-7-9-5-3-2</u>-1`` is
``<u>11-10</u>-<u>7-9-5</u>-<u>3-2</u>-1``).

>>> from etkb.lang.parser import parse_trace, parse_rule
>>> paper_count(parse_trace("<u>6-5</u>-2"), balls=4)
8
>>> implied_split(parse_rule("rule: robot 6 ball 15 -> 1 count (2×1)+(3×2×1)+(2×1)=10").count.expr)
Split(balls=1, groups=(2, 3, 2))
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..validate import whole
from .syntax import Block, Count, Expr, Group, Num, Product, Sum, Tie, Trace, evaluate

__all__ = [
    "Split", "paper_count", "orderings", "evaluate", "tie_sizes", "implied_split",
    "split_ties", "count_expression", "canonical_count",
]


@dataclass(frozen=True, slots=True)
class Split:
    """What a count expression says about its row: ball homes and tie-group sizes."""

    balls: int
    """How many ball homes the row merges (the ``(1+1)`` factor; 1 when absent)."""
    groups: tuple[int, ...]
    """The size of each tie group, in printed order; empty when the row has no tie."""


def _check_balls(balls: int) -> None:
    whole(balls, "balls", low=1)


def tie_sizes(trace: Trace) -> tuple[int, ...]:
    """The size of each tie group of ``trace``, in printed order."""
    return tuple(len(t.members) for t in trace.ties())


def paper_count(trace: Trace, balls: int = 1) -> int:
    """The paper's count rule: ``balls × Σ k!`` over the tie groups, or ``balls``."""
    _check_balls(balls)
    sizes = tie_sizes(trace)
    if not sizes:
        return balls
    return balls * sum(math.factorial(k) for k in sizes)


def orderings(trace: Trace, balls: int = 1) -> int:
    """The number of distinct orderings the row allows: ``balls × Π k!``."""
    _check_balls(balls)
    return balls * math.prod(math.factorial(k) for k in tie_sizes(trace))


# -- reading a count expression ----------------------------------------------


def _strip(e: Expr) -> Expr:
    while isinstance(e, Group):
        e = e.inner
    return e


def _factorial_size(e: Expr) -> int | None:
    """``3×2×1`` -> 3, ``2×1`` -> 2; anything else -> None."""
    e = _strip(e)
    if not isinstance(e, Product):
        return None
    values = []
    for f in e.factors:
        f = _strip(f)
        if not isinstance(f, Num):
            return None
        values.append(f.value)
    k = len(values)
    return k if k >= 2 and values == list(range(k, 0, -1)) else None


def _groups(e: Expr) -> tuple[int, ...] | None:
    """A sum of factorial chains (or one chain) -> the chain sizes."""
    e = _strip(e)
    terms = e.terms if isinstance(e, Sum) else (e,)
    sizes = []
    for t in terms:
        k = _factorial_size(t)
        if k is None:
            return None
        sizes.append(k)
    return tuple(sizes)


def _ones(e: Expr) -> int | None:
    """``1+1+1`` -> 3, ``1`` -> 1; anything else -> None."""
    e = _strip(e)
    terms = e.terms if isinstance(e, Sum) else (e,)
    if all(isinstance(_strip(t), Num) and _strip(t).value == 1 for t in terms):  # type: ignore[union-attr]
        return len(terms)
    return None


def implied_split(expr: Expr | Count | None) -> Split | None:
    """The ball count and tie groups a count expression is written to mean.

    Understands the shapes the paper prints: ``1``, ``1+1+1+1`` (ball homes, no
    tie), ``3×2×1`` and ``(2×1)+(3×2×1)`` (tie groups), and
    ``(1+1)×(2×1)`` (ball homes times tie groups). Returns None for any other
    shape, and for a bare total other than 1, whose meaning is not written down.
    """
    if isinstance(expr, Count):
        if expr.expr is None:
            return Split(1, ()) if expr.total == 1 else None
        expr = expr.expr
    if expr is None:
        return None
    balls = _ones(expr)
    if balls is not None:
        return Split(balls, ())
    groups = _groups(expr)
    if groups is not None:
        return Split(1, groups)
    e = _strip(expr)
    if isinstance(e, Product) and len(e.factors) == 2:
        balls = _ones(e.factors[0])
        groups = _groups(e.factors[1])
        if balls is not None and groups is not None and isinstance(_strip(e.factors[0]), Sum):
            return Split(balls, groups)
    return None


# -- applying a split --------------------------------------------------------


def _partition(sizes: tuple[int, ...], groups: tuple[int, ...]) -> list[tuple[int, ...]] | None:
    """Cut ``groups`` into consecutive runs whose sums are ``sizes``, or None."""
    runs: list[tuple[int, ...]] = []
    i = 0
    for size in sizes:
        run: list[int] = []
        while i < len(groups) and sum(run) < size:
            run.append(groups[i])
            i += 1
        if sum(run) != size:
            return None
        runs.append(tuple(run))
    return runs if i == len(groups) else None


def split_ties(trace: Trace, groups: tuple[int, ...]) -> Trace | None:
    """Cut the tie groups of ``trace`` into the ``groups`` sizes, where that is a cut.

    Each printed tie must split into consecutive groups (a merged underline is
    undone, nothing is moved or invented); returns None when ``groups`` is not such
    a refinement of the printed ties, and ``trace`` itself when they already agree.
    """
    sizes = tie_sizes(trace)
    if sizes == tuple(groups):
        return trace
    runs = _partition(sizes, tuple(groups))
    if runs is None:
        return None
    cuts = iter(runs)

    def cut(tie: Tie) -> list[Tie]:
        out, start = [], 0
        for k in next(cuts):
            out.append(Tie(tie.members[start:start + k]))
            start += k
        return out

    items: list = []
    for item in trace.items:
        if isinstance(item, Tie):
            items.extend(cut(item))
        elif isinstance(item, Block):
            sub: list = []
            for s in item.items:
                sub.extend(cut(s) if isinstance(s, Tie) else [s])
            items.append(Block(tuple(sub)))
        else:
            items.append(item)
    return Trace(tuple(items))


# -- writing a count ---------------------------------------------------------


def _chain(k: int) -> Expr:
    # A tie of one home is 1! = 1, written as the number (a one-factor product
    # would print the same and parse back as the number).
    return Num(1) if k <= 1 else Product(tuple(Num(v) for v in range(k, 0, -1)))


def count_expression(balls: int, groups: tuple[int, ...]) -> Expr | None:
    """The expression in the paper's shape, or None when the total is just ``1``.

    ``(3, ())`` -> ``1+1+1``; ``(1, (2,))`` -> ``2×1``; ``(1, (2, 3))`` ->
    ``(2×1)+(3×2×1)``; ``(2, (2,))`` -> ``(1+1)×(2×1)``.
    """
    _check_balls(balls)
    if not groups:
        return None if balls == 1 else Sum(tuple(Num(1) for _ in range(balls)))
    ties: Expr = (_chain(groups[0]) if len(groups) == 1
                  else Sum(tuple(Group(_chain(k)) for k in groups)))
    if balls == 1:
        return ties
    return Product((Group(Sum(tuple(Num(1) for _ in range(balls)))), Group(ties)))


def canonical_count(trace: Trace, balls: int = 1) -> Count:
    """The count column the paper's rule gives ``trace`` over ``balls`` ball homes."""
    groups = tie_sizes(trace)
    return Count(paper_count(trace, balls), count_expression(balls, groups))

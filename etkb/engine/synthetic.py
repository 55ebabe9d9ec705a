"""Many occupancy-conditioned rules, generated: what the scale tests and benchmarks load.

Finer obstacle-aware learning gives each (robot, ball) many rules, one per layout of
the obstacles around it. :func:`occupancy_rules` makes such a rule set of any size
for any field, reproducibly from a seed, shaped like the rules
:class:`etkb.decide.learning.LearningDecider` stores:

* every (robot, ball) gets a general rule first: a ranking of its candidate homes
  (the robot's neighbours when it walks to the ball, the ball's when it dribbles);
* then rules of specificity 1, 2, 3 ... over a random order of the pair's other
  homes: at specificity ``k`` every occupied/free assignment of the first ``k``
  homes, each with its own ranking of the candidates. Rules of equal specificity
  are mutually exclusive (they disagree on some home), so the set is free of the
  linter's E402 ambiguity and the most specific matching rule is always unique.

>>> from etkb.field import Field
>>> rules = occupancy_rules(Field(), 2000, seed=0)
>>> len(rules), rules[0].condition.specificity, max(r.condition.specificity for r in rules)
(2000, 0, 3)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..field import Field
from ..lang.counting import canonical_count
from ..lang.syntax import Condition, Home, Rule, Tie, Trace

__all__ = ["occupancy_rules"]


def occupancy_rules(field: Field, n: int, *, seed: int = 0,
                    pairs: Sequence[tuple[int, int]] | None = None) -> list[Rule]:
    """``n`` rules spread evenly over ``pairs`` (robot, ball), by default every one of ``field``.

    See the module doc for their shape.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ValueError(f"n must be a non-negative number of rules, actual value: {n!r}")
    rng = np.random.default_rng(seed)
    if pairs is None:
        pairs = [(r, b) for r in field.homes for b in field.homes if r != b]
    for robot, ball in pairs:
        field.check(robot, "robot")
        if field.check(ball, "ball") == robot:
            raise ValueError(f"pairs must put the ball on another home than the robot, "
                             f"actual value: {(robot, ball)!r}")
    per_pair, extra = divmod(n, len(pairs))
    out: list[Rule] = []
    for i, (robot, ball) in enumerate(pairs):
        want = per_pair + (1 if i < extra else 0)
        out.extend(_pair_rules(field, robot, ball, want, rng))
    return out


def _pair_rules(field: Field, robot: int, ball: int, want: int,
                rng: np.random.Generator) -> list[Rule]:
    if field.adjacent(robot, ball):
        candidates = sorted(set(field.neighbours(ball)) - {robot})
    else:
        candidates = sorted(set(field.neighbours(robot)) - {ball})
    others = [h for h in field.homes if h not in (robot, ball)]
    order = [int(h) for h in rng.permutation(others)]
    rules: list[Rule] = []
    k = 0
    while len(rules) < want:
        if k > len(order):
            raise ValueError(f"n is more rules than robot {robot} ball {ball} can hold")
        homes = order[:k]
        for pattern in range(1 << k):
            if len(rules) == want:
                break
            occupied = tuple(sorted(h for j, h in enumerate(homes) if pattern >> j & 1))
            free = tuple(sorted(h for j, h in enumerate(homes) if not pattern >> j & 1))
            open_homes = [h for h in candidates if h not in occupied]
            if not open_homes:
                open_homes = candidates
            trace = _ranking(open_homes, rng)
            rules.append(Rule(Condition(robot, (ball,), occupied, free), trace, None,
                              canonical_count(trace, 1)))
        k += 1
    return rules


def _ranking(homes: list[int], rng: np.random.Generator) -> Trace:
    """A random ranking of ``homes``; sometimes the first two are tied."""
    order = [int(h) for h in rng.permutation(homes)]
    if len(order) >= 2 and rng.random() < 0.3:
        return Trace((Tie((Home(order[0]), Home(order[1]))), *(Home(h) for h in order[2:])))
    return Trace(tuple(Home(h) for h in order))

"""Exact obstacle-aware rules: where reading the obstacle-free traces is not optimal.

The paper reads traces learned on the empty field with the obstacles in view (the
first tier with a free home; inside a tie the free homes right to left, Section 4)
and claims this steers around obstacles without new learning. It is optimal in most
situations, not all (:mod:`etkb.learner.studies.obstacles`). This module finds every
situation where it is not, for every layout of up to ``k`` rivals, and writes the
exact answer as occupancy-conditioned rules that the engine prefers to the general
rule (the most specific matching rule decides, :mod:`etkb.engine.core`):

1. **Solve** (the heavy part, chunked into tasks for :func:`etkb.learner.studies.backend.map_tasks`,
   serially or on Dask): for every layout ``L`` of at most ``k`` blocked homes, value
   iteration on the MDP with ``L`` blocked gives, for every state ``(robot, ball)`` not
   on ``L``, the set of optimal actions; the base rules' engine gives the decision
   the reading makes there.
2. **Cover** (one task per robot home): for each ``(robot, ball)``, the layouts where
   the decision is not optimal are covered by a **decision tree** over "home ``h``
   occupied / free" tests. A leaf where the reading is optimal on every layout stores
   nothing; any other leaf stores one rule whose condition is the leaf's tests and
   whose trace puts first a move that is optimal on every layout of the leaf. Leaves
   of a tree exclude each other (two leaves differ in some home, occupied in one and
   free in the other), so no two stored rules clash, and a layout of no stored
   leaf falls through to the general rule. Each stored condition is then made
   **irredundant**: a test is dropped when, with the engine's "most specific rule
   wins" reading and without an equally specific rule that could match alongside
   (the linter's E402), every layout still gets an optimal move.
3. **Check**: the engine over the base rules and the new rules decides every layout
   of every condition, and each decision is compared with the exact optimum;
   :func:`build_exact` refuses to return rules that fail it.

The trace of a stored rule ranks every neighbour: the candidates by their exact
value with the leaf's occupied homes blocked (the chosen move scanned first inside
its tier), then the homes the condition names occupied, so that with more rivals
than ``k`` the rule still reads sensibly.

>>> from etkb.field import Field
>>> result = build_exact(Field(3, 3, (2,)), max_rivals=2)
>>> result.check["optimal"] == result.check["decisions"], len(result.rules) > 0
(True, True)
"""

from __future__ import annotations

import hashlib
import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from dataclasses import field as dc_field
from typing import Any

import numpy as np

from ...engine.core import Engine, EngineRule, destination_tiers
from ...field import Field
from ...lang.counting import canonical_count
from ...lang.parser import parse_rule_file
from ...lang.printer import format_rule_file
from ...lang.syntax import Condition, Rule, RuleFile, Trace
from ...progress import SILENT, Reporter
from ...validate import whole
from ..algorithm.compress import compress, learned_traces, rule_file
from ..algorithm.extract import Tier, _order_key, candidate_values, rank, trace_from_tiers
from ..algorithm.mdp import HalfFieldMDP, Rewards, check_learnable, free_tables
from ..algorithm.values import optimal_actions, value_iteration
from ..studies.backend import map_tasks, session

__all__ = ["ExactResult", "build_exact", "layouts", "count_layouts",
           "obstacle_free_rules", "exact_engine", "ANY", "DEFAULT_CHUNK", "MAX_ENTRIES"]

ANY = 0xFF
"""The optimal-action mask of a state from which no goal can be reached: any move."""

DEFAULT_CHUNK = 64
"""Layouts solved per task."""

MAX_ENTRIES = 100_000_000
"""The most (layout, state) pairs a precompute holds: about 1 GB of its tables (18
bytes each). Past it the job is refused up front rather than exhausting memory."""


def count_layouts(n_homes: int, max_rivals: int) -> int:
    """Layouts of 0 .. ``max_rivals`` blocked homes among ``n_homes``."""
    return sum(math.comb(n_homes, j) for j in range(max_rivals + 1))


def layouts(field: Field, max_rivals: int) -> list[tuple[int, ...]]:
    """Every set of at most ``max_rivals`` blocked homes: by size, then in order."""
    return [c for j in range(max_rivals + 1) for c in itertools.combinations(field.homes, j)]


def obstacle_free_rules(field: Field, rewards: Rewards | None = None) -> RuleFile:
    """The rules learned on the empty field (``etkb learn rules``), as a rule file."""
    mdp = HalfFieldMDP(check_learnable(field), frozenset(), rewards or Rewards())
    return rule_file(compress(learned_traces(mdp, value_iteration(mdp))), field)


def exact_engine(base: RuleFile, exact: RuleFile | Sequence[Rule], field: Field) -> Engine:
    """The engine over ``base`` with the exact rules added after it.

    This is how a decider uses the rules as a lever: the exact rules name occupied
    or free homes, so where they hold they beat the base's general rules.
    """
    rules = exact.rules if isinstance(exact, RuleFile) else tuple(exact)
    engine = Engine.from_rule_file(base, field)
    where = exact.path if isinstance(exact, RuleFile) else None
    return engine.extended(EngineRule(r, where, r.span.line if r.span else None)
                           for r in rules)


# -- phase 1: solve every layout -------------------------------------------------

_ENGINES: dict[tuple[str, int, int, tuple[int, ...]], tuple[Engine, np.ndarray]] = {}
"""One engine per base rule text and field in each process (tasks reuse it)."""


def _engine_for(text: str, f: Field) -> tuple[Engine, np.ndarray]:
    key = (hashlib.sha256(text.encode()).hexdigest(), f.width, f.height, tuple(f.goals))
    got = _ENGINES.get(key)
    if got is None:
        engine = Engine.from_rule_file(parse_rule_file(text), f)
        got = _ENGINES[key] = (engine, _action_table(f))
    return got


def _action_table(f: Field) -> np.ndarray:
    """int8 [n+1, n+1]: the action moving from home to neighbour target, -1 otherwise."""
    mdp = HalfFieldMDP(f)
    n = f.size
    out = np.full((n + 1, n + 1), -1, dtype=np.int8)
    for h in f.homes:
        for a in range(mdp.n_actions):
            t = mdp._shift(h, a)
            if t is not None:
                out[h, t] = a
    return out


@dataclass(frozen=True)
class _SolveTask:
    field: Field
    rewards: Rewards
    base: str
    layouts: tuple[tuple[int, ...], ...]


def _decided_actions(engine: Engine, actions: np.ndarray, robots: np.ndarray,
                     balls: np.ndarray, mask: int) -> np.ndarray:
    """The engine's move at each (robot, ball) under ``mask`` as an action (-1: none)."""
    d = engine.decide_batch(robots, balls, mask)
    ball_to = d.ball_to.astype(np.int64)
    robot_to = d.robot_to.astype(np.int64)
    dribble = ball_to >= 0
    mover = np.where(dribble, balls, robots)
    target = np.where(dribble, ball_to, robot_to)
    out = np.where(d.legal & (target > 0), actions[mover, np.maximum(target, 0)], -1)
    return out.astype(np.int8)


def _solve_chunk(task: _SolveTask) -> tuple[np.ndarray, ...]:
    """For each layout: optimal-action masks, base actions, V* and Q* of the base action.

    Arrays are [layouts, homes²]; a state that is no decision (not valid, or the
    ball already in a goal home next to the robot) has mask 0 and action -2.
    """
    f = task.field
    engine, actions = _engine_for(task.base, f)
    n_states = f.size ** 2
    c = len(task.layouts)
    opt = np.zeros((c, n_states), dtype=np.uint8)
    base = np.full((c, n_states), -2, dtype=np.int8)
    vstar = np.full((c, n_states), np.nan, dtype=np.float32)
    qbase = np.full((c, n_states), np.nan, dtype=np.float32)
    weights = (1 << np.arange(8, dtype=np.uint16)).astype(np.uint16)
    free = free_tables(f, task.rewards)
    for i, occ in enumerate(task.layouts):
        t = free.blocked(occ)
        q = value_iteration(t)
        states = t.starts
        best = np.max(np.where(t.mask[states], q[states], -np.inf), axis=1)
        good = optimal_actions(q, t)[states]
        packed = (good.astype(np.uint16) * weights).sum(axis=1).astype(np.uint8)
        packed = np.where(np.isfinite(best), packed, ANY).astype(np.uint8)
        opt[i, states] = packed
        robots = (states // f.size + 1).astype(np.int64)
        balls = (states % f.size + 1).astype(np.int64)
        mask = sum(1 << (h - 1) for h in occ)
        acts = _decided_actions(engine, actions, robots, balls, mask)
        base[i, states] = acts
        vstar[i, states] = best
        qb = np.where(acts >= 0, q[states, np.maximum(acts, 0)], -np.inf)
        qbase[i, states] = qb
    return opt, base, vstar, qbase


@dataclass
class _Solved:
    layouts: list[tuple[int, ...]]
    opt: np.ndarray
    base: np.ndarray
    vstar: np.ndarray
    qbase: np.ndarray

    def good(self) -> np.ndarray:
        """bool [layouts, states]: the base decision is optimal (or nothing is)."""
        b = self.base.astype(np.int64)
        hit = (self.opt.astype(np.int64) >> np.maximum(b, 0)) & 1
        return (self.opt == ANY) | ((b >= 0) & (hit == 1))


def _solve_all(f: Field, rewards: Rewards, base_text: str, max_rivals: int, *, chunk: int,
               client: Any, progress: Reporter) -> _Solved:
    every = layouts(f, max_rivals)
    tasks = [_SolveTask(f, rewards, base_text, tuple(every[i:i + chunk]))
             for i in range(0, len(every), chunk)]
    parts = map_tasks(_solve_chunk, tasks, client=client, progress=progress,
                      label=f"solving {len(every):,} layouts")
    return _Solved(every, *(np.concatenate([p[j] for p in parts]) for j in range(4)))


# -- phase 2: cover each condition's bad layouts with a tree ---------------------------


@dataclass(frozen=True)
class _CoverTask:
    field: Field
    rewards: Rewards
    robot: int
    max_rivals: int
    has_base: tuple[bool, ...]
    """per ball home (index ball - 1): the base has a general rule for robot, ball"""
    ids: tuple[np.ndarray, ...]
    """per ball home: indices (into the layouts) of the layouts free of robot and ball"""
    opt: tuple[np.ndarray, ...]
    good: tuple[np.ndarray, ...]
    base: tuple[np.ndarray, ...]
    vstar: tuple[np.ndarray, ...]
    qbase: tuple[np.ndarray, ...]
    layouts: tuple[tuple[int, ...], ...]


@dataclass
class _Leaf:
    occupied: tuple[int, ...]
    free: tuple[int, ...]
    action: int
    rows: np.ndarray
    """the rows (into the condition's layouts) of the leaf"""


def _cover(m: np.ndarray, opt: np.ndarray, good: np.ndarray, rows: np.ndarray,
           occupied: tuple[int, ...], free: tuple[int, ...], forbidden: set[int],
           must_split: bool, out: list[_Leaf]) -> None:
    """Split ``rows`` until each leaf is all-good (nothing stored) or shares a move."""
    bad = int((~good[rows]).sum())
    if bad == 0:
        return
    miss = np.array([int((((opt[rows] >> a) & 1) == 0).sum()) for a in range(8)])
    if not must_split and miss.min() == 0:
        out.append(_Leaf(occupied, free, int(np.argmin(miss)), rows))
        return
    sub = m[rows]
    n = len(rows)
    n_occ = sub.sum(axis=0)
    notopt = np.stack([((opt[rows] >> a) & 1) == 0 for a in range(8)], axis=1).astype(np.int64)
    miss_occ = sub.T.astype(np.int64) @ notopt        # [homes, 8]
    bad_occ = sub.T.astype(np.int64) @ (~good[rows]).astype(np.int64)
    miss_free = miss[None, :] - miss_occ
    bad_free = bad - bad_occ
    best: tuple[float, int] | None = None
    for h in range(1, m.shape[1]):
        if h in forbidden or n_occ[h] == 0 or n_occ[h] == n:
            continue
        score = 0.0
        for b_, mi in ((bad_occ[h], miss_occ[h]), (bad_free[h], miss_free[h])):
            lo = int(mi.min())
            cost = 0 if b_ == 0 else (1 if lo == 0 else 2)
            score += cost + min(int(b_), lo) / (n + 1)
        if best is None or score < best[0]:
            best = (score, h)
    if best is None:  # pragma: no cover - a single layout always shares a move
        raise RuntimeError("no split separates the layouts of one condition")
    h = best[1]
    inside = sub[:, h]
    taken = forbidden | {h}
    _cover(m, opt, good, rows[inside], tuple(sorted((*occupied, h))), free, taken, False, out)
    _cover(m, opt, good, rows[~inside], occupied, tuple(sorted((*free, h))), taken, False, out)


def _scan(f: Field, rule: Rule, robot: int, ball: int, actions: np.ndarray
          ) -> tuple[tuple[int, int], ...]:
    """The engine's scan of a rule: (action, home that must be free, 0 for none)."""
    out = []
    for tier in destination_tiers(f, rule, robot, ball):
        for t in reversed(tier):
            mover, target = (ball, t.ball_to) if t.ball_to is not None else (robot, t.robot_to)
            out.append((int(actions[mover, target]), t.must_be_free or 0))
            if t.must_be_free is None:
                return tuple(out)
    return tuple(out)


def _reading(m: np.ndarray, scan: tuple[tuple[int, int], ...]) -> np.ndarray:
    """int [rows]: the action a rule's scan gives on each layout (-1: none)."""
    out = np.full(m.shape[0], -1, dtype=np.int64)
    todo = np.ones(m.shape[0], dtype=bool)
    for a, home in scan:
        ok = todo & (~m[:, home] if home else True)
        out[ok] = a
        todo &= ~ok
    return out


def _compatible(a: tuple[tuple[int, ...], tuple[int, ...]],
                b: tuple[tuple[int, ...], tuple[int, ...]]) -> bool:
    """Some occupancy satisfies both conditions (the linter's test)."""
    return not (set(a[0]) & set(b[1])) and not (set(b[0]) & set(a[1]))


def _exact_everywhere(m: np.ndarray, opt: np.ndarray, good: np.ndarray,
                      conds: list[tuple[tuple[int, ...], tuple[int, ...]]],
                      readings: list[np.ndarray]) -> bool:
    """The engine's reading (most specific matching rule, else the base) is optimal."""
    n = m.shape[0]
    spec = np.full(n, -1, dtype=np.int64)
    chosen = np.full(n, -2, dtype=np.int64)
    for (occ, free), act in zip(conds, readings, strict=True):
        match = np.ones(n, dtype=bool)
        for h in occ:
            match &= m[:, h]
        for h in free:
            match &= ~m[:, h]
        s = len(occ) + len(free)
        win = match & (s > spec)
        spec[win] = s
        chosen[win] = act[win]
    fell = chosen == -2
    hit = (opt.astype(np.int64) >> np.maximum(chosen, 0)) & 1
    ok = np.where(fell, good, (opt == ANY) | ((chosen >= 0) & (hit == 1)))
    return bool(ok.all())


def _no_clash(conds: list[tuple[tuple[int, ...], tuple[int, ...]]], traces: list[Trace],
              i: int) -> bool:
    """Rule ``i`` meets no equally specific, compatible rule with another trace."""
    si = len(conds[i][0]) + len(conds[i][1])
    for j, c in enumerate(conds):
        if j != i and (set(c[0]), set(c[1])) == (set(conds[i][0]), set(conds[i][1])):
            return False  # the same condition twice
        if j != i and len(c[0]) + len(c[1]) == si and traces[j] != traces[i] \
                and _compatible(c, conds[i]):
            return False
    return True


def _trace_for(mdp_free: HalfFieldMDP, f: Field, rewards: Rewards, robot: int, ball: int,
               occupied: tuple[int, ...], action: int, cache: dict[tuple[int, ...], Any]
               ) -> Trace:
    """The leaf's trace: exact ranking with ``occupied`` blocked, ``action`` scanned first."""
    mdp = HalfFieldMDP(f, frozenset(occupied), rewards)
    q = cache.get(occupied)
    if q is None:
        q = cache[occupied] = value_iteration(free_tables(f, rewards).blocked(occupied))
    values = candidate_values(mdp, q, robot, ball)
    dribble = f.adjacent(robot, ball)
    mover = ball if dribble else robot
    target = mdp._shift(mover, action)
    assert target is not None and target in values
    tiers = list(rank(mdp, values, robot, ball))
    chosen = values[target]
    first = next(i for i, t in enumerate(tiers) if target in t.targets)
    if first == 0:
        rest = tuple(h for h in tiers[0].targets if h != target)
        tiers[0] = Tier(tiers[0].value, (*rest, target))  # right to left: scanned first
    else:  # no goal in reach with these homes blocked: the move the tree chose goes first
        tiers[first] = Tier(tiers[first].value,
                            tuple(h for h in tiers[first].targets if h != target))
        tiers = [Tier(chosen, (target,)), *(t for t in tiers if t.targets)]
    blocked = [t.target for t in mdp_free.transitions(robot, ball) if t.target in occupied]
    if blocked:
        key = sorted(blocked, key=lambda h: _order_key(mdp, robot, ball, h))
        tiers.append(Tier(-math.inf, tuple(key)))
    return trace_from_tiers(tiers, robot, ball, dribble)


def _homes_text(homes: Sequence[int]) -> str:
    return " ".join(map(str, homes)) if homes else "none"


def _value_text(v: float) -> str:
    return "no goal" if not math.isfinite(v) else f"{v:g}"


def _cover_robot(task: _CoverTask) -> list[dict[str, Any]]:
    """The exact rules of one robot home, one dict per rule, by ball home."""
    f, robot = task.field, task.robot
    actions = _action_table(f)
    mdp_free = HalfFieldMDP(f, frozenset(), task.rewards)
    cache: dict[tuple[int, ...], Any] = {}
    out: list[dict[str, Any]] = []
    for ball in f.homes:
        ids = task.ids[ball - 1]
        if ball == robot or ids.size == 0:
            continue
        opt, good = task.opt[ball - 1], task.good[ball - 1]
        if good.all():
            continue
        rows_layouts = [task.layouts[i] for i in ids]
        m = np.zeros((len(ids), f.size + 1), dtype=bool)
        for r, occ in enumerate(rows_layouts):
            m[r, list(occ)] = True
        leaves: list[_Leaf] = []
        forbidden = {robot, ball}
        _cover(m, opt, good, np.arange(len(ids)), (), (), forbidden, task.has_base[ball - 1],
               leaves)
        conds = [(lf.occupied, lf.free) for lf in leaves]
        traces = [_trace_for(mdp_free, f, task.rewards, robot, ball, lf.occupied, lf.action,
                           cache) for lf in leaves]
        scans = [_scan(f, Rule(Condition(robot, (ball,), c[0], c[1]), t), robot, ball, actions)
                 for c, t in zip(conds, traces, strict=True)]
        readings = [_reading(m, s) for s in scans]
        if not _exact_everywhere(m, opt, good, conds, readings):  # pragma: no cover
            raise RuntimeError(f"the cover of robot {robot} ball {ball} is not exact")
        # Drop every test the reading does not need (irredundant conditions).
        for i in range(len(conds)):
            for lit in [("o", h) for h in conds[i][0]] + [("f", h) for h in conds[i][1]]:
                occ, free = conds[i]
                if task.has_base[ball - 1] and len(occ) + len(free) == 1:
                    break  # a rule with no test would clash with the general rule
                trial = ((tuple(h for h in occ if h != lit[1]), free) if lit[0] == "o"
                         else (occ, tuple(h for h in free if h != lit[1])))
                conds[i] = trial
                if not (_no_clash(conds, traces, i)
                        and _exact_everywhere(m, opt, good, conds, readings)):
                    conds[i] = (occ, free)
        bad = ~good
        for lf, (occ, free), trace in zip(leaves, conds, traces, strict=True):
            rows = lf.rows[bad[lf.rows]]
            first = int(rows[0])
            gi = int(ids[first])
            layout = task.layouts[gi]
            b_act = int(task.base[ball - 1][first])
            mover = ball if f.adjacent(robot, ball) else robot
            b_to = mdp_free._shift(mover, b_act) if b_act >= 0 else None
            b_value = _value_text(float(task.qbase[ball - 1][first]))
            reading = ("the reading has no move" if b_to is None else
                       f"the reading takes {b_to} ({b_value})")
            best_here = float(task.vstar[ball - 1][first])
            target = mdp_free._shift(mover, lf.action)
            reason = (f" exact: with {_homes_text(layout)} occupied {reading}, {target} is "
                      f"optimal ({_value_text(best_here)}); {len(rows)} of {len(lf.rows)} "
                      f"layouts of up to {task.max_rivals} rivals")
            out.append({"robot": robot, "ball": ball, "occupied": occ, "free": free,
                        "trace": trace, "reason": reason, "bad": int(len(rows)),
                        "layouts": int(len(lf.rows))})
    return out


# -- the whole precompute ------------------------------------------------------------


@dataclass
class ExactResult:
    """What :func:`build_exact` made: the rules, their file, and what they achieve."""

    field: Field
    max_rivals: int
    rules: tuple[Rule, ...]
    rule_file: RuleFile
    text: str
    """the rule file as written (plain notation of conditions, paper ties)"""
    stats: list[dict[str, Any]]
    """per number of rivals 0 .. k: decisions, optimal by the reading, optimal with the rules"""
    check: dict[str, Any]
    seconds: dict[str, float] = dc_field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        return {"field": f"{self.field.width}x{self.field.height}",
                "goals": list(self.field.goals), "max_rivals": self.max_rivals,
                "layouts": count_layouts(self.field.size, self.max_rivals),
                "rules": len(self.rules), "bytes": len(self.text.encode()),
                "by_rivals": self.stats, "check": self.check, "seconds": self.seconds}


def _decision_stats(solved: _Solved, ok: np.ndarray, f: Field, k: int) -> list[dict[str, Any]]:
    good = solved.good()
    live = (solved.opt != 0) & (solved.opt != ANY)  # decisions with a goal in reach
    sizes = np.array([len(L) for L in solved.layouts])
    out = []
    for j in range(k + 1):
        rows = sizes == j
        n = int(live[rows].sum())
        out.append({"rivals": j, "decisions": n,
                    "reading_optimal": int((good & live)[rows].sum()),
                    "exact_optimal": int((ok & live)[rows].sum())})
    return out


def _check(engine: Engine, solved: _Solved, f: Field) -> np.ndarray:
    """bool [layouts, states]: the engine's decision is optimal (or no goal is in reach)."""
    actions = _action_table(f)
    ok = np.ones(solved.opt.shape, dtype=bool)
    for i, occ in enumerate(solved.layouts):
        states = np.flatnonzero(solved.opt[i])
        if states.size == 0:
            continue
        robots = (states // f.size + 1).astype(np.int64)
        balls = (states % f.size + 1).astype(np.int64)
        acts = _decided_actions(engine, actions, robots, balls, sum(1 << (h - 1) for h in occ))
        o = solved.opt[i, states].astype(np.int64)
        hit = (o >> np.maximum(acts.astype(np.int64), 0)) & 1
        ok[i, states] = (o == ANY) | ((acts >= 0) & (hit == 1))
    return ok


def build_exact(field: Field, max_rivals: int, base: RuleFile | None = None, *,
                rewards: Rewards | None = None, workers: int = 0, scheduler: str | None = None,
                chunk: int = DEFAULT_CHUNK, progress: Reporter = SILENT,
                base_name: str | None = None) -> ExactResult:
    """The exact obstacle-aware rules over ``base`` for every layout of up to ``max_rivals``.

    ``base`` is the rule file whose right-to-left reading is checked (default: the
    rules learned on the empty field, :func:`obstacle_free_rules`); it must be written
    for ``field`` and hold general rules only. ``workers`` and ``scheduler`` run the
    tasks on Dask (:func:`etkb.learner.studies.backend.map_tasks`); the rules are the same
    however they run. Raises ``ValueError`` naming the bad argument.
    """
    check_learnable(field)
    whole(max_rivals, "max_rivals", low=1, high=field.size - 2)
    entries = count_layouts(field.size, max_rivals) * field.size ** 2
    if entries > MAX_ENTRIES:
        raise ValueError(f"max_rivals must be smaller on a {field.width}x{field.height} field: "
                         f"{count_layouts(field.size, max_rivals):,} layouts of "
                         f"{field.size ** 2:,} states exceed {MAX_ENTRIES:,} entries, actual "
                         f"value: {max_rivals}")
    whole(chunk, "chunk", low=1)
    rewards = rewards or Rewards()
    if base is None:
        base = obstacle_free_rules(field, rewards)
        base_name = base_name or "the rules learned on the empty field"
    if not isinstance(base, RuleFile):
        raise ValueError(f"base must be a RuleFile, actual value: {base!r}")
    header = base.header
    if header is not None and (header.width, header.height) != (field.width, field.height):
        raise ValueError(f"base must be written for the field {field.width}x{field.height}, "
                         f"actual value: a rule file for {header.width}x{header.height}")
    specific = [r for r in base.rules if r.condition.specificity]
    if specific:
        raise ValueError("base must hold general rules only (no occupied or free homes), "
                         f"actual value: {len(specific)} occupancy-conditioned rules")
    base_text = format_rule_file(base, "plain")
    seconds: dict[str, float] = {}
    with session(workers=workers, scheduler=scheduler) as client:
        rules = _solve_and_cover(field, rewards, base, base_text, max_rivals, chunk, client,
                                 progress, seconds)
    return _finish(field, rewards, base, base_text, base_name, max_rivals, rules, seconds)


def _solve_and_cover(field: Field, rewards: Rewards, base: RuleFile, base_text: str,
                     max_rivals: int, chunk: int, client: Any, progress: Reporter,
                     seconds: dict[str, float]) -> tuple[_Solved, tuple[Rule, ...]]:
    t0 = time.perf_counter()
    solved = _solve_all(field, rewards, base_text, max_rivals, chunk=chunk, client=client,
                        progress=progress)
    seconds["solve"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    good = solved.good()
    covered = {(r.condition.robot, b) for r in base.rules for b in r.condition.balls}
    n = field.size
    tasks = []
    for robot in field.homes:
        ids, opts, goods, bases, vs, qs, has = [], [], [], [], [], [], []
        for ball in field.homes:
            s = (robot - 1) * n + (ball - 1)
            rows = np.flatnonzero(solved.opt[:, s] != 0)
            ids.append(rows)
            opts.append(solved.opt[rows, s])
            goods.append(good[rows, s])
            bases.append(solved.base[rows, s])
            vs.append(solved.vstar[rows, s])
            qs.append(solved.qbase[rows, s])
            has.append((robot, ball) in covered)
        tasks.append(_CoverTask(field, rewards, robot, max_rivals, tuple(has), tuple(ids),
                                tuple(opts), tuple(goods), tuple(bases), tuple(vs), tuple(qs),
                                tuple(solved.layouts)))
    made = map_tasks(_cover_robot, tasks, client=client, progress=progress,
                     label="covering conditions")
    seconds["cover"] = time.perf_counter() - t0
    rules = tuple(Rule(Condition(d["robot"], (d["ball"],), tuple(d["occupied"]),
                                 tuple(d["free"])), d["trace"], None,
                       canonical_count(d["trace"], 1), d["reason"])
                  for part in made for d in part)
    return solved, rules


def _finish(field: Field, rewards: Rewards, base: RuleFile, base_text: str,
            base_name: str | None, max_rivals: int,
            made: tuple[_Solved, tuple[Rule, ...]], seconds: dict[str, float]) -> ExactResult:
    solved, rules = made
    t0 = time.perf_counter()
    engine = exact_engine(base, rules, field)
    ok = _check(engine, solved, field)
    seconds["check"] = time.perf_counter() - t0
    stats = _decision_stats(solved, ok, field, max_rivals)
    live = (solved.opt != 0) & (solved.opt != ANY)
    check = {"decisions": int(live.sum()), "optimal": int((ok & live).sum())}
    if check["optimal"] != check["decisions"]:  # pragma: no cover - the cover is checked above
        raise RuntimeError(f"the exact rules leave {check['decisions'] - check['optimal']} "
                           "decisions not optimal")
    rf = _exact_file(field, max_rivals, rules, base_name or base.path or "the base rules",
                     base_text, stats)
    text = format_rule_file(rf, "paper")
    return ExactResult(field, max_rivals, rules, rf, text, stats, check, seconds)


def _exact_file(f: Field, k: int, rules: tuple[Rule, ...], base_name: str, base_text: str,
                stats: list[dict[str, Any]]) -> RuleFile:
    digest = hashlib.sha256(base_text.encode()).hexdigest()[:16]
    header = [
        f"Exact obstacle-aware rules on the {f.width}x{f.height} half field, for every "
        f"layout of up to {k} rivals.",
        f"Base: {base_name} (plain text sha256 {digest}...), read right to left.",
        "Each rule holds where that reading is not optimal; its condition is a leaf",
        "of a tree of occupied/free tests, made irredundant, and the most specific",
        "matching rule decides. Exact values: value iteration with the homes blocked,",
        "undiscounted; goal 0, step -1, away -100. The comment is the rule's reason.",
        f"Regenerate: etkb learn exact --field {f.width}x{f.height} --max-rivals {k} "
        "--base BASE -o FILE",
    ]
    for s in stats:
        n = s["decisions"]
        rivals = f"{s['rivals']} rival" + ("" if s["rivals"] == 1 else "s")
        header.append(f"{rivals}: {n} decisions, reading optimal "
                      f"{s['reading_optimal']} ({100 * s['reading_optimal'] / max(n, 1):.2f}%), "
                      f"with these rules {s['exact_optimal']}")
    header.append(f"{len(rules)} rules")
    return rule_file(rules, f, tuple(header))

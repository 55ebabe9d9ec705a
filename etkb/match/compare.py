"""The engine against the baselines over many seeded matches (paper: Section 4, fourth stage).

The paper claims "online experience and high decision-making power in the face of
new situations". :func:`compare` measures it: every decider kind plays the same
seeded matches (match ``k`` of a comparison from ``seed`` plays seed ``seed + k``,
so ``etkb match --seed <seed + k>`` replays it), and each row of the result gives

- the goal rate (goals per finished attack) and goals per match;
- ticks to goal (mean and median over the goals);
- collisions: entries of a robot of ours into a home another agent occupied,
  per match;
- knowledge-base hits and misses, the misses that were loops (the knowledge
  base's traces brought a robot back to a situation of the same attack, under
  the same occupancy) and the rules learned on them, every rule learned, and
  the decisions with no legal move (``holds``);
- the loops closed off the ball (a robot without it walking round the same homes
  while the ball stays; no miss).

The ``kb`` decider keeps one knowledge base through the whole series, as a robot
that learns while it plays would: the misses of match 1 are hits in match 2. The
comparison reports how the knowledge base grew. With ``workers`` > 1 the matches
run in worker processes: the ``kb`` decider's in order in one task (each match
learns from the ones before it), every other kind's in chunks of matches, which
share nothing, so the results are those of a serial run.
"""

from __future__ import annotations

import json
import math
import multiprocessing as mp
import os
import statistics
import tempfile
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..files import OutputFolder, atomic_write
from ..validate import whole
from .play import DECIDERS, KINDS, RuleSource, config_rules, play_match, rule_sources, rules_for
from .sim import ENDINGS, MatchConfig, MatchResult

__all__ = ["DeciderSummary", "Comparison", "compare", "compare_all", "summarise",
           "comparison_table", "comparison_markdown", "write_comparison", "rate_interval",
           "versus_line", "MAX_MATCHES"]

MAX_WORKERS = 256
"""The most worker processes of one comparison: a machine's cores, not a cluster's."""
MAX_MATCHES = 100_000
"""The most matches per decider and line-up of one comparison: every match's result is
kept for the pooled interval, and a series of ``kb`` plays in one process."""


@dataclass(frozen=True)
class DeciderSummary:
    """One decider kind over the matches of a comparison."""

    decider: str
    matches: int
    attacks: int
    goals: int
    goal_rate: float
    """goals per finished attack"""
    goals_per_match: float
    ticks_to_goal_mean: float | None
    ticks_to_goal_median: float | None
    collisions_per_match: float
    collisions: int
    decisions: int
    hits: int
    misses: int
    learned: int
    holds: int
    endings: dict[str, int]
    kb_rules_before: int | None = None
    kb_rules_after: int | None = None
    seconds: float = 0.0
    """wall time of this decider's matches"""
    loops: int = 0
    """the misses that were loops"""
    loops_learned: int = 0
    """the rules learned on a loop (part of ``learned``)"""
    goal_rate_interval: tuple[float, float] = (0.0, 0.0)
    """95% interval of the goal rate (:func:`rate_interval`, over the matches)"""
    offball_loops: int = 0
    """loops closed off the ball (no misses; :attr:`MatchResult.offball_loops`)"""
    offball_waits: int = 0
    """decisions that waited to break a loop off the ball (the ``offball`` lever)"""
    learn_waits: int = 0
    """learning off the tick (the ``background`` lever): results not ready at their tick,
    waited for (the only number of a row that depends on the machine's speed)"""


def rate_interval(goals: Sequence[int], attacks: Sequence[int], z: float = 1.96
                  ) -> tuple[float, float]:
    """The 95% interval of a goal rate pooled over matches (``sum goals / sum attacks``).

    The attacks of one match are not independent draws (they share a knowledge base
    state and a match's layouts), so the interval treats the match as the unit: the
    ratio estimator's standard error over matches, by the delta method,
    ``sqrt(sum (g_i - r a_i)^2 / (n (n - 1))) / mean(a)``, and ``r -+ z`` of it.

    >>> rate_interval([1, 0, 1, 1], [2, 2, 2, 2])
    (0.13, 0.62)
    """
    n = len(goals)
    total = sum(attacks)
    if n < 2 or total == 0:
        return (0.0, 0.0) if total == 0 else (sum(goals) / total,) * 2
    r = sum(goals) / total
    mean_a = total / n
    s2 = sum((g - r * a) ** 2 for g, a in zip(goals, attacks, strict=True)) / (n * (n - 1))
    half = z * math.sqrt(s2) / mean_a
    return (round(max(0.0, r - half), 6), round(min(1.0, r + half), 6))


def summarise(decider: str, results: Sequence[MatchResult], *, kb_before: int | None = None,
              kb_after: int | None = None, learned: int = 0, seconds: float = 0.0,
              loops_learned: int = 0, learn_waits: int = 0) -> DeciderSummary:
    """Pool the results of one decider's matches."""
    n = len(results)
    attacks = sum(r.attacks for r in results)
    goals = sum(r.goals for r in results)
    ttg = [t for r in results for t in r.ticks_to_goal]
    collisions = sum(r.collisions for r in results)
    endings: dict[str, int] = {e: sum(r.endings.get(e, 0) for r in results) for e in ENDINGS}
    return DeciderSummary(
        decider=decider, matches=n, attacks=attacks, goals=goals,
        goal_rate=goals / attacks if attacks else 0.0,
        goals_per_match=goals / n if n else 0.0,
        ticks_to_goal_mean=statistics.fmean(ttg) if ttg else None,
        ticks_to_goal_median=float(statistics.median(ttg)) if ttg else None,
        collisions_per_match=collisions / n if n else 0.0, collisions=collisions,
        decisions=sum(r.decisions for r in results), hits=sum(r.hits for r in results),
        misses=sum(r.misses for r in results), learned=learned,
        holds=sum(r.holds for r in results), endings=endings,
        kb_rules_before=kb_before, kb_rules_after=kb_after, seconds=seconds,
        loops=sum(r.loops for r in results), loops_learned=loops_learned,
        goal_rate_interval=rate_interval([r.goals for r in results],
                                         [r.attacks for r in results]),
        offball_loops=sum(r.offball_loops for r in results),
        offball_waits=sum(r.offball_waits for r in results), learn_waits=learn_waits,
    )


@dataclass(frozen=True)
class Comparison:
    """The deciders side by side over the same seeded matches."""

    seed: int
    matches: int
    config: MatchConfig
    rows: tuple[DeciderSummary, ...]
    seconds: float
    scenario: str = ""
    learned_rules: tuple[str, ...] = field(default=())
    """the rules the ``kb`` decider learned, in the order it learned them (plain text)"""

    def row(self, decider: str) -> DeciderSummary:
        for r in self.rows:
            if r.decider == decider:
                return r
        raise KeyError(decider)

    def as_dict(self) -> dict[str, Any]:
        return {"seed": self.seed, "matches": self.matches, "scenario": self.scenario,
                "config": self.config.as_dict(), "seconds": round(self.seconds, 3),
                "rows": [asdict(r) for r in self.rows], "learned_rules": list(self.learned_rules)}


# -- running -------------------------------------------------------------------

_COUNTER: Any = None

_ENGINES: dict[Any, Any] = {}
"""The ``engine`` decider's engines of the comparison being played, by field, rules and
situations: made once, before its pool forks (the workers inherit them), instead of once
a chunk of matches; emptied when the comparison ends, so that a rule file changed between
two comparisons is read again."""


def _init_worker(counter: Any) -> None:
    global _COUNTER
    _COUNTER = counter


@dataclass(frozen=True)
class _Part:
    """What one task played: some consecutive matches of one decider kind."""

    results: tuple[MatchResult, ...]
    learned: tuple[str, ...]
    kb_before: int | None
    kb_after: int | None
    n_learned: int
    n_loops: int
    seconds: float
    n_waits: int = 0


def _run_chunk(kind: str, seed: int, first: int, count: int, config: MatchConfig,
               rules: RuleSource | None, loops: bool = True) -> _Part:
    """Play matches ``first .. first + count - 1`` of a comparison with one decider kind."""
    from ..decide.learning import LearningDecider
    from .play import open_match_kb

    grid = config.pitch.grid

    start = time.perf_counter()
    results: list[MatchResult] = []
    learned: tuple[str, ...] = ()
    with tempfile.TemporaryDirectory() as tmp:
        source: Any = None
        kb = None
        if kind == "kb":
            kb = open_match_kb(Path(tmp) / "kb.sqlite", rules, grid,
                               situations=config.situations)
            source = LearningDecider(kb, defer=config.navigation.learn_defer)
        elif kind == "engine":
            source = _engine_for(grid, rules, config.situations)
        before = len(kb) if kb is not None else None
        for k in range(first, first + count):
            run = play_match(seed + k, decider=kind, config=config, source=source, record=False,
                             loops=loops)
            results.append(run.result)
            learned += tuple(e["rule"] for e in run.learned if e["rule"])
            if _COUNTER is not None:
                with _COUNTER.get_lock():
                    _COUNTER.value += 1
        after = len(kb) if kb is not None else None
        n_learned = n_loops = n_waits = 0
        if isinstance(source, LearningDecider):
            source.close()
            n_learned, n_loops, n_waits = source.learned, source.loops_learned, source.waits
        if kb is not None:
            kb.close()
    return _Part(tuple(results), learned, before, after, n_learned, n_loops,
                 time.perf_counter() - start, n_waits)


def _engine_for(grid: Any, rules: RuleSource | None, situations: frozenset[str]) -> Any:
    """The engine of :data:`_ENGINES` for these rules, or one made now."""
    from .play import match_engine

    try:
        return _ENGINES[grid, rules, situations]
    except (KeyError, TypeError):  # not made before the pool, or rules that do not hash
        return match_engine(grid, rules, situations=situations)


def _pooled(kind: str, parts: Sequence[_Part]) -> tuple[DeciderSummary, tuple[str, ...]]:
    """One kind's summary from its parts, in match order."""
    results = [r for p in parts for r in p.results]
    learned = tuple(t for p in parts for t in p.learned)
    return summarise(kind, results, kb_before=parts[0].kb_before, kb_after=parts[-1].kb_after,
                     learned=sum(p.n_learned for p in parts),
                     seconds=sum(p.seconds for p in parts),
                     loops_learned=sum(p.n_loops for p in parts),
                     learn_waits=sum(p.n_waits for p in parts)), learned


def _chunks(kind: str, matches: int, workers: int) -> list[tuple[int, int]]:
    """``(first, count)`` of each task of one kind: the whole series for ``kb``."""
    if kind == "kb" or workers <= 1:
        return [(0, matches)]
    size = max(1, -(-matches // (4 * workers)))  # a few chunks per worker: they even out
    return [(first, min(size, matches - first)) for first in range(0, matches, size)]


def compare(matches: int = 1000, *, seed: int = 0, config: MatchConfig | None = None,
            deciders: Sequence[str] = KINDS, rules: RuleSource | None = None,
            workers: int | None = None, scenario: str = "",
            progress: Callable[[int], None] | None = None, loops: bool = True) -> Comparison:
    """Play ``matches`` seeded matches with every decider kind and pool the results.

    ``progress(n)`` is told of finished matches (all kinds together, ``matches *
    len(deciders)`` in all). ``workers`` defaults to the machine's CPUs; 1 plays
    everything in this process. The results do not depend on it (see the module
    doc). ``loops=False`` plays the ``kb`` decider without counting a loop of its
    traces as a miss.
    """
    return compare_all(matches, [(scenario, config or MatchConfig(ticks=200))], seed=seed,
                       deciders=deciders, rules=rules, workers=workers, progress=progress,
                       loops=loops)[0]


def compare_all(matches: int, configs: Sequence[tuple[str, MatchConfig]], *, seed: int = 0,
                deciders: Sequence[str] = KINDS, rules: RuleSource | None = None,
                workers: int | None = None, progress: Callable[[int], None] | None = None,
                loops: bool = True) -> list[Comparison]:
    """:func:`compare` for each ``(scenario, config)``, every comparison's matches in one
    pool of ``workers`` processes.

    Each comparison is the one :func:`compare` gives alone; sharing the pool keeps
    the workers busy to the end (the ``kb`` series of one comparison plays while the
    other kinds of every comparison fill the other workers). A comparison's
    ``seconds`` is the time from the start until its last match was played.
    """
    whole(matches, "matches", low=1, high=MAX_MATCHES)
    whole(seed, "seed", low=0)
    if workers is not None:
        whole(workers, "workers", low=1, high=MAX_WORKERS)
    for kind in deciders:
        if kind not in DECIDERS:
            raise ValueError(f"deciders must be among {', '.join(DECIDERS)}, actual value: "
                             f"{kind!r}")
    # Checked against the field once, here; the rules learned for a field are made once
    # and handed to the workers with their tasks.
    resolved: list[RuleSource | None] = []
    for _, config in configs:
        grid = config.pitch.grid
        if "kb" in deciders:
            from ..learner.algorithm.mdp import check_learnable

            check_learnable(grid)  # the kb decider learns on the field: refuse one it cannot
        found: RuleSource | None = None
        if "kb" in deciders or "engine" in deciders:
            found = rules_for(grid, config_rules(config, rules))
        given: RuleSource | None = None
        if found is not None:
            # Paths as text for the workers; several files stay several, in order.
            texts = tuple(str(r) if isinstance(r, (str, Path)) else r
                          for r in rule_sources(found))
            given = texts if isinstance(found, tuple) else texts[0]
        resolved.append(given)
    if workers is None:
        workers = os.cpu_count() or 1
    try:
        if "engine" in deciders:
            from .play import match_engine

            for c, (_, config) in enumerate(configs):
                key = (config.pitch.grid, resolved[c], config.situations)
                try:
                    if key not in _ENGINES:
                        _ENGINES[key] = match_engine(key[0], key[1], situations=key[2])
                except TypeError:  # rules that do not hash: each chunk makes its engine
                    pass
        return _compare_all(matches, configs, seed, deciders, resolved, workers, progress,
                            loops)
    finally:
        _ENGINES.clear()


def _compare_all(matches: int, configs: Sequence[tuple[str, MatchConfig]], seed: int,
                 deciders: Sequence[str], resolved: list[RuleSource | None], workers: int,
                 progress: Callable[[int], None] | None, loops: bool) -> list[Comparison]:
    """:func:`compare_all` once its arguments are checked and the engines made."""
    start = time.perf_counter()
    # (comparison, kind, first, count): the kb series first, the longest tasks.
    tasks = [(c, kind, first, count) for c in range(len(configs)) for kind in deciders
             for first, count in _chunks(kind, matches, workers)]
    tasks.sort(key=lambda t: t[1] != "kb")
    parts: dict[tuple[int, str], list[_Part]] = {}
    finished: dict[int, float] = {}
    if workers <= 1 or len(tasks) == 1:
        for c, (_, config) in enumerate(configs):
            for kind in deciders:
                parts[c, kind] = [_in_process(kind, seed, matches, config, resolved[c],
                                              progress, loops)]
            finished[c] = time.perf_counter() - start
    else:
        ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
        counter = ctx.Value("i", 0)
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                 initializer=_init_worker, initargs=(counter,)) as pool:
            # The chunks fill the other workers while the kb series play.
            futures = [(c, kind, pool.submit(_run_chunk, kind, seed, first, count,
                                             configs[c][1], resolved[c], loops))
                       for c, kind, first, count in tasks]
            told = 0
            while not all(f.done() for _, _, f in futures):
                time.sleep(0.05)
                told = _tell(progress, counter.value, told)
                for c in range(len(configs)):
                    if c not in finished and all(f.done() for d, _, f in futures if d == c):
                        finished[c] = time.perf_counter() - start
            _tell(progress, counter.value, told)
            # Each kind's chunks in match order: tasks were made in that order.
            for c, kind, f in sorted(futures, key=lambda t: (t[0], t[1] != "kb")):
                parts.setdefault((c, kind), []).append(f.result())
        for c in range(len(configs)):
            finished.setdefault(c, time.perf_counter() - start)
    out: list[Comparison] = []
    for c, (scenario, config) in enumerate(configs):
        pooled = {kind: _pooled(kind, parts[c, kind]) for kind in deciders}
        rows = tuple(pooled[k][0] for k in deciders)
        learned = pooled["kb"][1] if "kb" in pooled else ()
        out.append(Comparison(seed, matches, config, rows, finished[c], scenario, learned))
    return out


def _tell(progress: Callable[[int], None] | None, done: int, told: int) -> int:
    if progress is not None and done > told:
        progress(done - told)
    return max(done, told)


def _in_process(kind: str, seed: int, matches: int, config: MatchConfig,
                rules: RuleSource | None,
                progress: Callable[[int], None] | None, loops: bool = True) -> _Part:
    """:func:`_run_chunk` of every match in this process, counting matches into ``progress``."""
    global _COUNTER
    _COUNTER = None if progress is None else _Tally(progress)
    try:
        return _run_chunk(kind, seed, 0, matches, config, rules, loops)
    finally:
        _COUNTER = None


class _Tally:
    """Quacks like ``multiprocessing.Value`` for in-process runs: tells ``progress`` at once."""

    def __init__(self, progress: Callable[[int], None]) -> None:
        self._progress = progress
        self._value = 0

    def get_lock(self) -> Any:
        from contextlib import nullcontext

        return nullcontext()

    @property
    def value(self) -> int:
        return self._value

    @value.setter
    def value(self, v: int) -> None:
        self._progress(v - self._value)
        self._value = v


# -- the table -----------------------------------------------------------------


def _fmt(value: float | None, digits: int = 1) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def comparison_table(cmp: Comparison) -> str:
    """The comparison as a Markdown table, one row per decider."""
    head = ("| decider | goal rate (goals/attack) | goals/match | ticks to goal (mean, median) "
            "| collisions/match | KB hits | KB misses | of them loops (rules learned) "
            "| rules learned | holds | attacks ended by tackle / save / wide / timeout "
            "| loops off the ball |")
    lines = [head, "|" + " --- |" * 12]
    for r in cmp.rows:
        e = r.endings
        growth = "—"
        if r.kb_rules_before is not None:
            growth = f"{r.learned} ({r.kb_rules_before} → {r.kb_rules_after} rules)"
        lines.append(
            f"| {r.decider} | {r.goal_rate:.3f} | {r.goals_per_match:.2f} | "
            f"{_fmt(r.ticks_to_goal_mean)}, {_fmt(r.ticks_to_goal_median, 0)} | "
            f"{r.collisions_per_match:.2f} | {r.hits if r.decider == 'kb' else '—'} | "
            f"{r.misses if r.decider == 'kb' else '—'} | "
            f"{f'{r.loops} ({r.loops_learned})' if r.decider == 'kb' else '—'} | {growth} | "
            f"{r.holds} | {e['tackle']} / {e['save']} / {e['wide']} / {e['timeout']} | "
            f"{r.offball_loops if r.decider == 'kb' else '—'} |")
    return "\n".join(lines)


def versus_line(cmp: Comparison, decider: str = "kb", baseline: str = "straight") -> str:
    """``kb`` against ``straight`` in one line: goal rates with their 95% intervals, ratio.

    Empty when the comparison lacks either.
    """
    names = {r.decider for r in cmp.rows}
    if decider not in names or baseline not in names:
        return ""
    a, b = cmp.row(decider), cmp.row(baseline)
    ratio = f"{a.goal_rate / b.goal_rate:.2f}" if b.goal_rate else "—"
    (al, ah), (bl, bh) = a.goal_rate_interval, b.goal_rate_interval
    apart = "do not overlap" if al > bh or bl > ah else "overlap"
    return (f"{decider} {a.goal_rate:.3f} [{al:.3f}, {ah:.3f}] against {baseline} "
            f"{b.goal_rate:.3f} [{bl:.3f}, {bh:.3f}] goals per attack (95% intervals, "
            f"which {apart}): {decider} / {baseline} = {ratio}")


def comparison_markdown(results: list[Comparison], command: str) -> str:
    """Every line-up's table, with the command that makes them."""
    parts = [f"`{command}`", ""]
    for c in results:
        rivals = ", ".join(c.config.rivals)
        mode = c.config.navigation.mode
        where = "" if mode == "paper" else (
            f", mode {mode}" if mode != "custom"
            else f", levers {', '.join(sorted(c.config.navigation.levers))}")
        parts += [f"**{c.scenario}** ({rivals}; {c.matches} matches of {c.config.ticks} ticks"
                  f"{where}, {c.seconds:.1f} s)", "", comparison_table(c), ""]
        vs = versus_line(c)
        if vs and mode != "paper":
            parts += [vs, ""]
    return "\n".join(parts).rstrip()


def write_comparison(out: Path, results: Sequence[Comparison], command: str) -> None:
    """``comparison.json`` and ``comparison.md`` in ``out``: the tables and what made them."""
    with OutputFolder(out):
        atomic_write(out / "comparison.json", json.dumps(
            {"command": command, "comparisons": [c.as_dict() for c in results]}, indent=2) + "\n")
        atomic_write(out / "comparison.md", comparison_markdown(list(results), command) + "\n")

"""Our traces against the paper's Tables 2-17, row by row, with every disagreement classed.

For each condition (robot, ball) a row of the paper covers, the paper's trace and
ours are both read as ranked tiers of destination homes (:func:`etkb.lang.tiers.tiers`).
Three agreements are measured:

* **top-1** — the paper's first home is one of our best homes;
* **pairwise** — for every pair of homes both traces rank, the relation (better,
  tied, worse) is the same. Where the robot is next to the ball the paper marks no
  ties (it prints the best homes, then one descending block), so there a pair
  counts as agreeing when our order does not contradict the printed one;
* **tie structure** — the tiers, as an ordered list of sets, are identical (for a
  dribbling condition: the homes before the block are exactly our best tier).

The paper's ties are read from the corrected tables (:func:`etkb.lang.paper.load_paper_rules`
with ``corrected=True``): where the PDF merged adjacent underlines, the count column
says where the groups split.

Every condition whose tie structure differs from ours gets one class, the first
that applies:

``pdf-glitch``           the printed underlines disagree, the count column's split agrees
``paper-duplicate``      the condition has two rows that disagree (rows 206 and 208)
``paper-incomplete``     the paper's trace omits candidate homes or names non-candidates
``paper-asymmetry``      the paper's trace for the left-right mirror condition, mirrored,
                         differs from this one; a symmetric model (ours is) can match at
                         most one of the two
``model-difference``     none of the above

The paper's asymmetry sets a ceiling: of each mirror pair of conditions whose paper
traces disagree (mirrored), a symmetric model matches at most one, and of two rows
for one condition at most one; the ceiling is the best such a model can do.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from dataclasses import field as dc_field
from pathlib import Path
from typing import Any

from ...field import Field
from ...files import atomic_write
from ...lang.counting import implied_split
from ...lang.paper import load_paper_rules
from ...lang.printer import format_trace
from ...lang.syntax import Block, Rule, Tie, Trace
from ...lang.tiers import tiers as trace_tiers
from ...lang.transform import mirror_tiers
from ..algorithm.extract import extract_trace
from ..algorithm.mdp import HalfFieldMDP, Rewards
from ..algorithm.values import value_iteration

__all__ = ["ConditionResult", "Comparison", "compare", "write_report", "model_scan", "CLASSES"]

CLASSES = ("pdf-glitch", "paper-duplicate", "paper-incomplete", "paper-asymmetry",
           "model-difference")

Tiers = tuple[tuple[int, ...], ...]


@dataclass(frozen=True)
class ConditionResult:
    """One condition of one paper row, compared."""

    row: int
    robot: int
    ball: int
    kind: str
    """``apart``, ``dribble`` or ``goal``"""
    paper: Trace
    paper_printed: Trace
    ours: Trace
    top1: bool
    pairs: int
    pairs_agree: int
    ties: bool
    printed_ties: bool
    cls: str | None
    """the disagreement's class (None when the tie structure agrees)"""


def _sets(t: Tiers) -> tuple[frozenset[int], ...]:
    return tuple(frozenset(x) for x in t)


def _rank(t: Tiers) -> dict[int, int]:
    return {h: i for i, tier in enumerate(t) for h in tier}


def _pairwise(paper: Tiers, ours: Tiers, strict_paper: bool) -> tuple[int, int]:
    pr, orr = _rank(paper), _rank(ours)
    common = sorted(set(pr) & set(orr))
    n = agree = 0
    for a, b in itertools.combinations(common, 2):
        n += 1
        p = (pr[a] > pr[b]) - (pr[a] < pr[b])
        o = (orr[a] > orr[b]) - (orr[a] < orr[b])
        if strict_paper:
            agree += o == 0 or o == p
        else:
            agree += o == p
    return n, agree


def _structure(paper: Tiers, ours: Tiers, dribble: bool) -> bool:
    if dribble:
        return bool(paper) and bool(ours) and set(paper[0]) == set(ours[0])
    return _sets(paper) == _sets(ours)


def _paper_tiers(trace: Trace, robot: int, dribble: bool) -> Tiers:
    t = trace_tiers(trace, robot)
    if not dribble:
        return t
    # Dribbling rows: the homes printed before the block are the best tier.
    head = [i for i in trace.items if not isinstance(i, Block)]
    n_head = sum(len(x.members) if isinstance(x, Tie) else 1 for x in head)
    flat = [h for tier in t for h in tier]
    return (tuple(flat[:n_head]),) + tuple((h,) for h in flat[n_head:])


def _count_consistent(rule: Rule, paper: Tiers, ours: Tiers) -> bool:
    """The PDF lost an underline that the count column still records (row 2: ``6-2-5``,
    count ``2×1``): the printed order is ours and our tie sizes are the count's."""
    split = implied_split(rule.count) if rule.count is not None else None
    if split is None or tuple(len(t) for t in paper if len(t) > 1) == split.groups:
        return False
    flat_paper = [h for t in paper for h in t]
    flat_ours = [h for t in ours for h in t]
    if sorted(flat_paper) != sorted(flat_ours):
        return False
    sizes = tuple(len(t) for t in ours if len(t) > 1)
    # Same order up to the order inside our ties.
    pos = {h: i for i, h in enumerate(flat_paper)}
    runs = [sorted(pos[h] for h in t) for t in ours]
    contiguous = all(r == list(range(r[0], r[0] + len(r))) for r in runs)
    ordered = all(a[-1] < b[0] for a, b in zip(runs, runs[1:], strict=False))
    return sizes == split.groups and contiguous and ordered


@dataclass
class Comparison:
    """Every compared condition, plus what the paper leaves out."""

    field: Field
    results: list[ConditionResult]
    uncovered: list[tuple[int, int, str]]
    """conditions with no paper row, and our trace for them"""
    duplicates: list[tuple[int, int, tuple[int, ...]]]
    """conditions named by more than one row: (robot, ball, rows)"""
    ceiling_apart: int
    params: dict[str, Any] = dc_field(default_factory=dict)

    def of_kind(self, kind: str) -> list[ConditionResult]:
        return [r for r in self.results if r.kind == kind]

    def headline(self) -> dict[str, Any]:
        apart, dribble, goal = (self.of_kind(k) for k in ("apart", "dribble", "goal"))

        def frac(rs: list[ConditionResult], attr: str) -> str:
            return f"{sum(getattr(r, attr) for r in rs)}/{len(rs)}"

        def pairs(rs: list[ConditionResult]) -> str:
            return f"{sum(r.pairs_agree for r in rs)}/{sum(r.pairs for r in rs)}"

        classes = {c: sum(r.cls == c for r in apart) for c in CLASSES}
        return {
            "apart_top1": frac(apart, "top1"), "apart_pairwise": pairs(apart),
            "apart_ties_exact": frac(apart, "ties"),
            "apart_ties_exact_printed_underlines": frac(apart, "printed_ties"),
            "apart_ceiling": f"{self.ceiling_apart}/{len(apart)}",
            "apart_disagreement_classes": classes,
            "dribble_top1": frac(dribble, "top1"), "dribble_pairwise_not_contradicted":
                pairs(dribble), "dribble_best_tier_exact": frac(dribble, "ties"),
            "goal_conditions_agree": frac(goal, "ties"),
            "uncovered_conditions": len(self.uncovered),
            "duplicate_conditions": len(self.duplicates),
        }


def compare(mdp: HalfFieldMDP | None = None, gamma: float = 1.0) -> Comparison:
    """Compare the exact traces of ``mdp`` (default: the paper's model) with Tables 2-17."""
    mdp = mdp or HalfFieldMDP()
    f = mdp.field
    q = value_iteration(mdp, gamma)
    corrected = [r for r in load_paper_rules(corrected=True).rules if r.id is not None]
    printed = {r.id: r for r in load_paper_rules(corrected=False).rules}
    by_cond: dict[tuple[int, int], list[Rule]] = {}
    for rule in corrected:
        for b in rule.condition.balls:
            by_cond.setdefault((rule.condition.robot, b), []).append(rule)
    ours_cache: dict[tuple[int, int], tuple[Trace, Tiers]] = {}

    def ours(robot: int, ball: int) -> tuple[Trace, Tiers]:
        if (robot, ball) not in ours_cache:
            trace, tiers = extract_trace(mdp, q, robot, ball)
            ours_cache[(robot, ball)] = (trace, tuple(t.targets for t in tiers))
        return ours_cache[(robot, ball)]

    results = []
    for rule in corrected:
        robot = rule.condition.robot
        for ball in rule.condition.balls:
            if not mdp.valid(robot, ball):
                continue
            our_trace, our_t = ours(robot, ball)
            p_print = printed[rule.id].trace
            if mdp.terminal(robot, ball):
                ok = rule.trace.is_goal
                results.append(ConditionResult(rule.id or 0, robot, ball, "goal", rule.trace,
                                               p_print, our_trace, ok, 0, 0, ok, ok,
                                               None if ok else "model-difference"))
                continue
            dribble = mdp.adjacent(robot, ball)
            pt = _paper_tiers(rule.trace, robot, dribble)
            pp = _paper_tiers(p_print, robot, dribble)
            top1 = bool(pt) and bool(our_t) and pt[0][0] in our_t[0]
            n, agree = _pairwise(pt, our_t, strict_paper=dribble)
            ties = _structure(pt, our_t, dribble)
            if not ties and not dribble:
                ties = _count_consistent(rule, pt, our_t)
            printed_ties = _structure(pp, our_t, dribble)
            cls = None
            if not ties:
                cls = _classify(mdp, rule, ball, pt, pp, our_t, dribble, by_cond)
            elif not printed_ties:
                cls = "pdf-glitch"
            results.append(ConditionResult(rule.id or 0, robot, ball,
                                           "dribble" if dribble else "apart", rule.trace,
                                           p_print, our_trace, top1, n, agree, ties,
                                           printed_ties, cls))
    covered = set(by_cond)
    uncovered = [(r, b, format_trace(ours(r, b)[0])) for r, b in mdp.states()
                 if (r, b) not in covered]
    duplicates = [(r, b, tuple(x.id or 0 for x in rules)) for (r, b), rules in by_cond.items()
                  if len(rules) > 1]
    # Ceiling: the best a left-right symmetric model can do. For each condition and
    # its mirror image, try every tie structure a row of the pair prints (mirrored
    # where needed) and keep the one that matches most of the pair's rows.
    apart = [x for x in results if x.kind == "apart"]
    rules_by_id = {r.id: r for r in corrected}

    def matches(x: ConditionResult, tiers: Tiers) -> bool:
        own = _paper_tiers(x.paper, x.robot, False)
        return _sets(own) == _sets(tiers) or _count_consistent(rules_by_id[x.row], own, tiers)

    at: dict[tuple[int, int], list[ConditionResult]] = {}
    for x in apart:
        at.setdefault((x.robot, x.ball), []).append(x)
    ceiling = 0
    done: set[tuple[int, int]] = set()
    for key, xs in at.items():
        mk = (f.mirror(key[0]), f.mirror(key[1]))
        if key in done:
            continue
        done.update({key, mk})
        ys = at.get(mk, [])
        options = [_paper_tiers(x.paper, x.robot, False) for x in xs]
        options += [mirror_tiers(f, _paper_tiers(y.paper, y.robot, False)) for y in ys]
        ceiling += max(sum(matches(x, t) for x in xs)
                       + sum(matches(y, mirror_tiers(f, t)) for y in ys) for t in options)
    return Comparison(f, results, uncovered, duplicates, ceiling,
                      {"gamma": gamma, **mdp.rewards.as_dict()})


def _classify(mdp: HalfFieldMDP, rule: Rule, ball: int, pt: Tiers, pp: Tiers, ours: Tiers,
              dribble: bool, by_cond: dict[tuple[int, int], list[Rule]]) -> str:
    f = mdp.field
    robot = rule.condition.robot
    if len(by_cond[(robot, ball)]) > 1:
        return "paper-duplicate"
    cand = set(mdp.candidates(robot, ball))
    named = [h for tier in pt for h in tier]
    if set(named) != cand or len(named) != len(set(named)):
        return "paper-incomplete"
    mk = (f.mirror(robot), f.mirror(ball))
    if mk in by_cond:
        other = _paper_tiers(by_cond[mk][0].trace, mk[0], dribble)
        if not _structure(pt, mirror_tiers(f, other), dribble):
            return "paper-asymmetry"
    return "model-difference"


def model_scan(gammas: Sequence[float] = (0.1, 0.5, 0.9, 0.99, 1.0),
               metrics: Sequence[str] = ("euclidean", "chebyshev", "manhattan"),
               dribble: Sequence[str] = ("never", "separation")) -> list[dict[str, Any]]:
    """The headline agreement for each discount, away-metric and dribbling rule."""
    out = []
    for g, m, d in itertools.product(gammas, metrics, dribble):
        mdp = HalfFieldMDP(rewards=Rewards(metric=m, dribble_away=d))  # type: ignore[arg-type]
        out.append({"gamma": g, "metric": m, "dribble_away": d, **compare(mdp, g).headline()})
    return out


# -- the report ----------------------------------------------------------------


def _cell(t: Trace) -> str:
    return format_trace(t, "plain").replace("|", "\\|")


def write_report(c: Comparison, path: Path, *, scan: list[dict[str, Any]] | None = None,
                 command: str = "etkb learn reproduction") -> Path:
    """Write the Markdown report (``docs/reproduction.md``)."""
    h = c.headline()
    lines = [
        "# Reproduction of Tables 2-17",
        "",
        f"Generated by `{command}`; do not edit by hand. Our traces come from exact",
        "values (value iteration on the half-field MDP of `etkb.learner.algorithm.mdp`,",
        f"undiscounted), with the model parameters {c.params}.",
        "See `docs/learning.md` for the model and `learner/studies/reproduction.py` for the",
        "definitions of the agreements and classes.",
        "",
        "## Summary",
        "",
        "| measure | value |",
        "| --- | --- |",
    ]
    for k, v in h.items():
        if k != "apart_disagreement_classes":
            lines.append(f"| {k.replace('_', ' ')} | {v} |")
    lines += ["", "Disagreements with the printed tie structure, robot apart from the ball, "
              "by class:", "", "| class | conditions |", "| --- | --- |"]
    lines += [f"| {k} | {v} |" for k, v in h["apart_disagreement_classes"].items()]
    dr = c.of_kind("dribble")
    dr_cls: dict[str, int] = {}
    for r in dr:
        if r.cls:
            dr_cls[r.cls] = dr_cls.get(r.cls, 0) + 1
    lines += ["", "Dribbling conditions whose best tier differs, by class: "
              + (", ".join(f"{k} {v}" for k, v in sorted(dr_cls.items())) or "none") + "."]
    if scan:
        lines += ["", "## Model scan", "",
                  "The same agreements for other discounts, away-metrics and dribbling rules",
                  "(`etkb learn reproduction --scan`).", "",
                  "| gamma | metric | dribble away | apart top-1 | apart pairwise | apart ties "
                  "| dribble top-1 | dribble pairwise | dribble best tier |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for s in scan:
            lines.append(f"| {s['gamma']} | {s['metric']} | {s['dribble_away']} | "
                         f"{s['apart_top1']} | {s['apart_pairwise']} | {s['apart_ties_exact']} | "
                         f"{s['dribble_top1']} | {s['dribble_pairwise_not_contradicted']} | "
                         f"{s['dribble_best_tier_exact']} |")
    lines += ["", "## Conditions without a row", "",
              "| robot | ball | our trace |", "| --- | --- | --- |"]
    lines += [f"| {r} | {b} | `{t}` |" for r, b, t in c.uncovered]
    lines += ["", "## Conditions with two rows", ""]
    lines += [f"- robot {r}, ball {b}: rows {', '.join(map(str, rows))}"
              for r, b, rows in c.duplicates] or ["- none"]
    lines += ["", "## Row by row", "",
              "Paper traces as corrected by the errata (plain notation: `[a-b]` is a tie).",
              "", "| row | robot | ball | kind | paper | ours | top-1 | pairs | ties | class |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in c.results:
        mark = "yes" if r.ties else "no"
        lines.append(f"| {r.row} | {r.robot} | {r.ball} | {r.kind} | `{_cell(r.paper)}` | "
                     f"`{_cell(r.ours)}` | {'yes' if r.top1 else 'no'} | "
                     f"{r.pairs_agree}/{r.pairs} | {mark} | {r.cls or ''} |")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, "\n".join(lines) + "\n")
    return path


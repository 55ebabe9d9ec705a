"""Stage 2 of the paper: every condition's trace, compressed into rows of a rule file.

:func:`learned_traces` gives the trace of every condition ``(robot, ball)`` of a
model from exact values; :func:`compress` merges, for each robot home, the ball
homes whose traces are identical into one row (Tables 2-17 do this: row 1, robot
1, ball ``3-4-7-8``), with the count column by the paper's rule
(:func:`etkb.lang.counting.canonical_count`); :func:`expand` undoes it. So
``expand(compress(traces)) == traces`` for any set of traces.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ...field import Field
from ...lang.counting import canonical_count, paper_count
from ...lang.syntax import Blank, Comment, Condition, Entry, FieldHeader, Rule, RuleFile, Trace
from .extract import extract_trace
from .mdp import HalfFieldMDP

__all__ = ["learned_traces", "compress", "expand", "rule_file", "totals"]

Traces = Mapping[tuple[int, int], Trace]


def learned_traces(mdp: HalfFieldMDP, q: np.ndarray, *, exact: bool = True
                   ) -> dict[tuple[int, int], Trace]:
    """``{(robot, ball): trace}`` for every state of ``mdp`` with at least one move or a goal."""
    out: dict[tuple[int, int], Trace] = {}
    for r, b in mdp.states():
        if not mdp.terminal(r, b) and not mdp.transitions(r, b):
            continue
        out[(r, b)] = extract_trace(mdp, q, r, b, exact=exact)[0]
    return out


def compress(traces: Traces) -> tuple[Rule, ...]:
    """One rule per (robot, distinct trace): ball homes ascending, rows numbered from 1.

    Rows are ordered by robot home, then by their first ball home.
    """
    groups: dict[tuple[int, Trace], list[int]] = {}
    for (robot, ball), trace in traces.items():
        groups.setdefault((robot, trace), []).append(ball)
    ordered = sorted(((robot, tuple(sorted(balls)), trace)
                      for (robot, trace), balls in groups.items()),
                     key=lambda x: (x[0], x[1]))
    return tuple(Rule(Condition(robot, balls), trace, i + 1, canonical_count(trace, len(balls)))
                 for i, (robot, balls, trace) in enumerate(ordered))


def expand(rules: RuleFile | tuple[Rule, ...]) -> dict[tuple[int, int], Trace]:
    """``{(robot, ball): trace}`` from rows; a condition named twice raises ``ValueError``."""
    rows = rules.rules if isinstance(rules, RuleFile) else rules
    out: dict[tuple[int, int], Trace] = {}
    for rule in rows:
        for ball in rule.condition.balls:
            key = (rule.condition.robot, ball)
            if key in out:
                raise ValueError(f"rules must name each condition once, actual value: robot "
                                 f"{key[0]} ball {key[1]} twice")
            out[key] = rule.trace
    return out


def totals(rules: tuple[Rule, ...], field: Field | None = None) -> dict[str, int]:
    """Rows, conditions and traces by the paper's count rule (its 211 rows and 761 traces).

    With ``field``, also ``traces_paper_convention``: the count Tables 2-17 would
    print, where a dribbling row marks no ties and counts 1 per ball home.
    """
    out = {"rows": len(rules), "conditions": sum(len(r.condition.balls) for r in rules),
           "traces": sum(r.count.total if r.count else 1 for r in rules)}
    if field is not None:
        n = 0
        for r in rules:
            for b in r.condition.balls:
                dribble = field.adjacent(r.condition.robot, b)
                n += 1 if dribble or r.trace.is_goal else paper_count(r.trace, 1)
        out["traces_paper_convention"] = n
    return out


def rule_file(rules: tuple[Rule, ...], field: Field, header: tuple[str, ...] = ()) -> RuleFile:
    """A rule file: comment lines, the field header, then one paragraph per robot home."""
    entries: list[Entry] = [Comment(" " + line if line else "") for line in header]
    entries.append(FieldHeader(field.width, field.height, tuple(field.goals)))
    robot = None
    for rule in rules:
        if rule.condition.robot != robot:
            robot = rule.condition.robot
            entries.append(Blank())
            entries.append(Comment(f" the robot in place home {robot}"))
        entries.append(rule)
    return RuleFile(tuple(entries))

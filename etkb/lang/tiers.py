"""A trace as ranked tiers of destination homes: what ``etkb show`` prints and the engine reads.

Each tie group is one tier and every other step a tier of one, in printed order
(blocks opened). A plain home is where the robot goes (ball apart) or where the
ball goes (robot next to it); a joint move ``a<>b`` is the swap, so the ball goes
to the robot's home. ``Goal`` has no tiers.

>>> from etkb.lang.parser import parse_trace
>>> tiers(parse_trace("2<>6-(3-[7-11])"), robot=2)
((2,), (3,), (7, 11))
>>> tiers(parse_trace("Goal"), robot=1)
()
"""

from __future__ import annotations

from .printer import format_trace
from .syntax import Home, Joint, Pass, Rule, RuleFile, Step, Trace

__all__ = ["destination", "tiers", "rule_tiers", "rule_records"]


def destination(step: Step, robot: int) -> int:
    """The home a step sends the ball or robot to (a joint: the robot's home; a pass:
    the teammate's home)."""
    if isinstance(step, Home):
        return step.number
    if isinstance(step, Joint):
        return robot
    if isinstance(step, Pass):
        return step.second
    raise TypeError(f"step must be a Home, a Joint or a Pass, actual value: {step!r}")


def tiers(trace: Trace, robot: int) -> tuple[tuple[int, ...], ...]:
    """The ranked tiers of ``trace`` for a robot on home ``robot``."""
    if trace.is_goal:
        return ()
    return tuple(tuple(destination(s, robot) for s in tier) for tier in trace.ranked())


def rule_tiers(rule: Rule) -> tuple[tuple[int, ...], ...]:
    """The ranked tiers of a rule's trace, for the rule's own robot home."""
    return tiers(rule.trace, rule.condition.robot)


def rule_records(rule_file: RuleFile) -> list[dict[str, object]]:
    """One JSON-ready record per rule: what ``etkb show --json`` prints."""
    records: list[dict[str, object]] = []
    for rule in rule_file.rules:
        c = rule.condition
        record: dict[str, object] = {
            "id": rule.id,
            "line": rule.span.line if rule.span else None,
            "robot": c.robot,
            "balls": list(c.balls),
            "occupied": list(c.occupied),
            "free": list(c.free),
            "contested": c.contested,
            "teammates": list(c.teammates),
            "trace": format_trace(rule.trace, "plain"),
            "tiers": [list(t) for t in rule_tiers(rule)],
            "goal": rule.trace.is_goal,
            "count": rule.count.total if rule.count else None,
        }
        records.append(record)
    return records

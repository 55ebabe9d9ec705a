"""What the engine answers: a :class:`Decision` (the move, the rule that fired, and why),
and the :class:`EngineRule` it came from."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

from ..files import display_path, openable_path
from ..lang.printer import format_condition, format_trace
from ..lang.syntax import Rule

__all__ = ["Decision", "EngineRule", "Move", "decision_without_rule"]

Move = Literal["walk", "dribble", "joint", "pass", "goal", "none"]


@dataclass(frozen=True)
class EngineRule:
    """A rule as the engine holds it: the rule, where it was written, and a reference.

    ``ref`` is opaque to the engine; a knowledge base puts its rule id there so that a
    decision can be traced back to its provenance.
    """

    rule: Rule
    file: str | None = None
    line: int | None = None
    ref: int | None = None


@dataclass(frozen=True, eq=False)
class Decision:
    """The answer to one query: the move, the rule that fired, and why.

    ``robot_to`` is where the robot goes (``None`` when there is no legal move);
    ``ball_to`` is where the ball goes, ``None`` when the robot moves without it; for a
    pass (``move == "pass"``) the teammate's home, the robot staying where it is.
    ``goal`` is true for a ``Goal`` trace (the ball lies in a goal home next to the
    robot: score). ``tier`` is the index (from 0) of the tier that gave the move;
    ``skipped`` the occupied homes passed over before it, in scanning order.

    An engine builds each possible decision once and returns the same object for
    every query that leads to it, so decisions compare by identity.
    """

    robot: int
    ball: int
    legal: bool
    robot_to: int | None
    ball_to: int | None
    goal: bool
    scores: bool
    """the move scores: a ``Goal`` trace, or the ball dribbled into a goal home"""
    move: Move
    rule: Rule | None
    source: tuple[str | None, int | None] | None
    tier: int | None
    skipped: tuple[int, ...]
    ref: int | None = None
    index: int = field(default=-1, repr=False)
    """The outcome's number inside its engine (what the batch API returns)."""
    _tiers: tuple[tuple[int, ...], ...] = field(default=(), repr=False)
    _why_none: str = field(default="", repr=False)

    @property
    def on_ball(self) -> bool:
        """The robot stands on the ball's home: a rule ``robot B ball B`` answers it,
        else it is a fact of the continuous world with no move."""
        return self.robot == self.ball

    @property
    def pass_to(self) -> int | None:
        """The teammate's home the ball is passed to (``None``: the move is no pass)."""
        return self.ball_to if self.move == "pass" else None

    @property
    def contested(self) -> bool:
        """The rule that fired is a contested rule (the caller said the ball is contested)."""
        return self.rule is not None and self.rule.condition.contested

    @property
    def rule_id(self) -> int | None:
        """The row number of the rule that fired (``None`` for anonymous or no rule)."""
        return None if self.rule is None else self.rule.id

    def _repr_html_(self) -> str:
        """In a notebook: the move in bold, then the explanation (a decision does not
        know its field; ``engine.picture(decision, occupied)`` draws it)."""
        from html import escape

        head = (f"{self.move}: the robot to {self.robot_to}"
                + (f", the ball to {self.ball_to}" if self.ball_to is not None else "")
                if self.legal else "no legal move")
        return (f"<div><b>{escape(head)}</b><pre>{escape(self.explanation)}</pre></div>")

    @cached_property
    def explanation(self) -> str:
        """Why this move: the condition matched, the tier chosen, homes skipped, ties."""
        return _explain(self)

    def as_dict(self) -> dict[str, object]:
        """A JSON-ready summary (the CLI's ``--json``).

        ``tier`` counts from 1, as the explanation does (the attribute counts from 0);
        ``row`` is the rule's row number in its file (null for a rule written
        ``rule:``, as learned rules are), ``kb_rule`` its knowledge-base id (null
        outside a knowledge base); ``file`` is a path that opens from here.
        """
        file, line = self.source if self.source else (None, None)
        return {
            "robot": self.robot, "ball": self.ball, "legal": self.legal,
            "robot_to": self.robot_to, "ball_to": self.ball_to, "goal": self.goal,
            "scores": self.scores,
            "move": self.move, "row": self.rule_id, "kb_rule": self.ref,
            "condition": None if self.rule is None else format_condition(self.rule.condition),
            "trace": None if self.rule is None else format_trace(self.rule.trace, "plain"),
            "file": None if file is None else openable_path(display_path(file)), "line": line,
            "tier": None if self.tier is None else self.tier + 1, "skipped": list(self.skipped),
            "explanation": self.explanation,
        }


def _name(rule: Rule) -> str:
    return "rule" if rule.id is None else f"row {rule.id}"


def _explain(d: Decision) -> str:
    if d.robot == d.ball and d.rule is None:
        return (f"the robot stands on the ball's home {d.ball}: the discrete model has no such "
                f"situation and no rule names it; read the robot as beside the ball (its "
                f"previous or nearest neighbour home) and decide again")
    if d.rule is None:
        return (f"no rule for robot {d.robot} ball {d.ball}: no legal move "
                f"(the knowledge base has no condition for this situation)")
    where = ""
    if d.source and d.source[0] is not None:

        shown = openable_path(display_path(d.source[0]))
        where = f" ({shown}:{d.source[1]})" if d.source[1] else f" ({shown})"
    elif d.ref is not None:
        where = f" (knowledge-base rule {d.ref})"
    cond = format_condition(d.rule.condition)
    lines = [f"condition: {cond} matched {_name(d.rule)}{where}"]
    if d.rule.condition.contested:
        lines.append("  the ball is contested, so this contested rule beats every rule "
                     "without the word")
    spec = d.rule.condition.specificity
    mates = d.rule.condition.teammates
    if mates:
        lines.append(f"  teammates stand on {', '.join(map(str, mates))}, so this rule beats "
                     f"every rule naming fewer teammates")
    if spec:
        lines.append(f"  the rule names {spec} occupancy fact(s), so it beats a general rule")
    lines.append(f"trace: {format_trace(d.rule.trace, 'paper')}")  # as the rule files write it
    if d.skipped:
        lines.append("skipped as occupied: " + ", ".join(map(str, d.skipped)))
    if not d.legal:
        lines.append(f"no legal move: {d._why_none}")
        return "\n".join(lines)
    assert d.tier is not None
    tier = d._tiers[d.tier] if d.tier < len(d._tiers) else ()
    if d.move == "goal":
        lines.append(f"tier 1 (Goal): the ball lies in goal home {d.ball}; score")
        return "\n".join(lines)
    if d.move == "pass":
        lines.append(f"tier {d.tier + 1}: pass {d.ball}>{d.ball_to}: the robot kicks the ball "
                     f"from {d.ball} to the teammate on {d.ball_to} and stays in home "
                     f"{d.robot_to}; no obstacle stands on the lane")
        return "\n".join(lines)
    if d.move == "joint":
        lines.append(f"tier {d.tier + 1}: joint move {d.robot}<>{d.ball}: the ball goes to "
                     f"{d.ball_to}, the robot to {d.robot_to}")
    elif d.move == "dribble" and d.robot == d.ball:
        lines.append(f"tier {d.tier + 1}: the robot stands on the ball's home, so it dribbles "
                     f"the ball to {d.ball_to} and stays in home {d.robot_to}, beside it")
    elif d.move == "dribble":
        lines.append(f"tier {d.tier + 1}: the robot is next to the ball, so it dribbles the ball "
                     f"to {d.ball_to} and takes the ball's home {d.robot_to}")
    else:
        lines.append(f"tier {d.tier + 1}: the robot walks to {d.robot_to}")
    if d.scores:
        lines.append(f"the ball enters goal home {d.ball_to}: this move scores")
    if len(tier) > 1:
        target = d.ball_to if d.move == "dribble" else d.robot_to
        order = " then ".join(map(str, reversed(tier)))
        lines.append(f"tie: {'-'.join(map(str, tier))} have equal cumulative reward; scanning "
                     f"right to left ({order}), {target} is the first empty home")
    return "\n".join(lines)




def decision_without_rule(robot: int, ball: int) -> Decision:
    """The decision for a robot and ball no rule answers: no legal move."""
    return Decision(robot=robot, ball=ball, legal=False, robot_to=None, ball_to=None,
                    goal=False, scores=False, move="none", rule=None, source=None,
                    tier=None, skipped=())



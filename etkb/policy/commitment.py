"""A decision kept until it is carried out or no longer valid: one rule for every world.

Deciding afresh every tick loops in a continuous world: a diagonal walk clips a
third home (the walk from 9 toward 6 passes through 10), and each clipped home
brings a new decision that sends the robot back (match 42 of ``docs/match.md``). A
:class:`Commitment` keeps the decision; :meth:`Commitment.over` says why it ends:

- a walk reaches its home, the ball leaves the home it was in when the walk began,
  the walk's home fills, or the robot gets the ball;
- a dribble brings the ball into its home, its home fills, or the robot loses the
  ball;
- a shot is kicked and the ball is away; a chase is re-aimed and a hold decided
  again at once;
- it has run for ``max_age`` ticks.

What differs between worlds is a :class:`CommitmentRules` record, one preset each
(:data:`COMMITMENTS`): the own match, where possession is exact, ends a dribble
when possession changes and a dribble to a point (no home) at once, after
40 ticks; rcssserver, where the ball leaves the foot on every dribble kick, ends a
dribble when the ball is more than 4 m away, keeps a dribble to a point, after
60 cycles. The own match keeps walks and dribbles when the ``commit`` lever is on;
the simulator client keeps every decision, always.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

from ..validate import number, whole
from .choice import Choice

__all__ = ["CommitmentRules", "Commitment", "COMMITMENTS"]


@dataclass(frozen=True)
class CommitmentRules:
    """How long a world keeps a decision (see the module doc)."""

    max_age: int
    """a commitment this many ticks old is decided again"""
    lost_at: float | None = None
    """a dribble ends when the ball is farther than this from the robot, metres;
    ``None``: when possession changes (a walk then ends too)"""
    keeps_point_dribble: bool = False
    """whether a dribble toward a point (no home to reach) is kept"""

    def __post_init__(self) -> None:
        whole(self.max_age, "max_age", low=1)
        if self.lost_at is not None:
            number(self.lost_at, "lost_at", low=0)


COMMITMENTS: dict[str, CommitmentRules] = {
    "match": CommitmentRules(max_age=40),
    "rcss": CommitmentRules(max_age=60, lost_at=4.0, keeps_point_dribble=True),
}
"""The rules of each world: the own match's ``commit`` lever, the simulator client's plan."""


@dataclass
class Commitment:
    """A decision being carried out (see the module doc)."""

    choice: Choice
    made: int
    """the tick it was made"""
    robot: int
    """the robot's home then"""
    ball: int
    """the ball's home then"""
    occupied: tuple[int, ...] = ()
    """the occupied homes then"""
    has_ball: bool = False
    """whether the robot had the ball then"""
    kicked: bool = False
    """a shot: the kick has been sent"""

    def over(self, now: int, rules: CommitmentRules, *, robot: int, robot_home: int, ball: int,
             has_ball: bool, taken: Collection[int], ball_dist: float) -> str | None:
        """Why the commitment ends at tick ``now`` (``None``: keep carrying it out).

        ``robot`` is the robot's home as the decider reads it, ``robot_home`` the one it
        stands in; ``taken`` the homes a target must not be in; ``ball_dist`` the
        ball's distance from the robot, metres.
        """
        c = self.choice
        if now - self.made >= rules.max_age:
            return "too old"
        if rules.lost_at is None and has_ball != self.has_ball:
            return "possession changed"
        if c.kind == "move":
            if c.robot_to is None or robot == c.robot_to or robot_home == c.robot_to:
                return "reached"
            if ball != self.ball:
                return "the ball moved"
            if c.robot_to in taken:
                return "target taken"
            if has_ball and rules.lost_at is not None:
                return "on the ball"
            return None
        if c.kind == "dribble":
            if rules.lost_at is None and not has_ball:
                return "lost the ball"
            if c.ball_to is None:
                if not rules.keeps_point_dribble:
                    return "no home"
            elif ball == c.ball_to:
                return "reached"
            elif c.ball_to in taken:
                return "target taken"
            if rules.lost_at is not None and ball_dist > rules.lost_at:
                return "lost the ball"
            return None
        if c.kind == "shoot":
            return "kicked" if self.kicked and ball_dist > 2.0 else None
        if c.kind == "chase":
            return "re-aim"  # a run at the ball is re-aimed every tick
        return "hold"  # no legal move: decide again next tick

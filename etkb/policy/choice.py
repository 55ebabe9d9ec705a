"""What a robot sees and what it chooses: the records every world and every decider share.

A world (the own match, the rcssserver client, any other) turns its state into a
:class:`View` each tick, asks a :class:`Decider` for a :class:`Choice` and carries
the choice out in its continuous world. The kinds of a choice:

- ``move``: run toward the centre of ``robot_to`` (the engine's move off the ball);
- ``dribble``: take the ball and carry it toward the centre of ``ball_to`` (or,
  for a decider that ignores the homes, toward ``point``);
- ``shoot``: take the ball and kick it at the goal (at ``point`` when given);
- ``chase``: run at the ball (or at ``point``, where it will be met);
- ``hold``: stay (no legal move);
- ``pass``: kick the ball to a teammate: the one on home ``ball_to`` (a rule's pass
  step, ``b>t``), or at ``point`` (a world's own lever, the football game's ``pass``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

__all__ = ["Kind", "KINDS", "View", "Choice", "Decider", "DeciderBase"]

Kind = Literal["move", "dribble", "shoot", "chase", "hold", "pass"]
KINDS: tuple[Kind, ...] = ("move", "dribble", "shoot", "chase", "hold", "pass")


@dataclass(frozen=True, slots=True)
class View:
    """What one of our robots sees at the start of a tick."""

    robot: int
    """the robot's place home, as the engine reads it (never the ball's home: a robot on
    it is read beside it, :func:`etkb.control.read_robot_home`)"""
    ball: int
    """the ball's place home"""
    occupied: tuple[int, ...]
    """homes of every other agent, sorted, without the robot's and the ball's homes"""
    position: tuple[float, float]
    """the robot's position, metres"""
    ball_position: tuple[float, float]
    """the ball's position, metres"""
    has_ball: bool
    """whether this robot carries the ball"""
    obstacles: tuple[tuple[float, float], ...] = ()
    """positions of the agents counted as obstacles (every other agent but, by default,
    the keeper), metres; read by the navigation mode only"""
    rivals: tuple[tuple[float, float], ...] = ()
    """positions of the rivals other than the keeper, metres"""
    keeper: tuple[float, float] | None = None
    """the rival keeper's position, if there is one"""
    contested: bool = False
    """the ball is contested (a rival at it): set by the navigation mode's
    ``contested-rules`` lever, and passed to the knowledge base, whose contested
    rules then decide"""
    on_ball: tuple[int, ...] | None = None
    """set by the navigation mode's ``on-ball`` lever when the robot carries the ball on
    the ball's home and did not bring it from a neighbour home
    (:func:`etkb.control.carried_in`): the occupied homes of the reading on the ball
    (``robot`` = ``ball``; every other agent's home but the ball's), for the rules of the
    robot on the ball's home"""
    teammates: tuple[int, ...] = ()
    """homes of the robot's teammates, sorted, without the robot's and the ball's homes
    (also among ``occupied``): the rules naming teammates hold where they stand, and
    their pass steps go to them"""


@dataclass(frozen=True, slots=True)
class Choice:
    """A decision carried into the continuous world, with where it came from."""

    kind: Kind
    robot_to: int | None = None
    """the home the robot goes to (the engine's ``robot_to``)"""
    ball_to: int | None = None
    """the home the robot dribbles the ball to"""
    point: tuple[float, float] | None = None
    """a continuous target, for deciders that ignore the homes"""
    rule: str = ""
    """the rule that fired (``file:line`` or an id), or the baseline's name"""
    note: str = ""
    """why, in words (for deciders without an engine decision behind them)"""
    kb: Literal["hit", "miss", "loop", ""] = ""
    """for a knowledge-base decider: answered from the KB, or learned on a miss (``loop``:
    a miss because the KB's answer would have gone round a loop again)"""
    decision: Any = field(default=None, compare=False, repr=False)
    """the engine's decision behind the choice, whose explanation is written on demand"""

    safe: bool = False
    """the safe move a decider plays while it learns a miss (re-aimed every cycle, never
    kept as a commitment)"""

    @property
    def explanation(self) -> str:
        """Why, in words: the engine's explanation (built only when asked for) or the note."""
        if self.decision is not None:
            return str(self.decision.explanation)
        return self.note


class Decider(Protocol):
    """Chooses one robot's move for one tick: everything a world reads of a decider.

    :class:`DeciderBase` gives every member but :meth:`choose` and ``name`` a default.
    """

    name: str
    avoids_occupied: bool
    """whether the robot, moving in the continuous world, steers around occupied homes"""

    def choose(self, view: View) -> Choice:
        """The move for ``view``."""
        ...

    def reset(self) -> None:
        """A new attack (or episode) begins: forget its history."""
        ...

    def close(self) -> None:
        """The play is over: stop any worker, store what is pending."""
        ...

    @property
    def offball_loops(self) -> int:
        """Loops this robot closed off the ball (:class:`~etkb.policy.deciders.EngineDecider`)."""
        ...

    @property
    def offball_waits(self) -> int:
        """Ticks this robot waited, off the ball, to break such a loop."""
        ...

    @property
    def learned(self) -> int:
        """Rules the decider learned while playing."""
        ...

    @property
    def learn_seconds(self) -> Sequence[float]:
        """The wall time of each rule learned while playing, seconds."""
        ...


class DeciderBase:
    """The defaults of a :class:`Decider`: it avoids occupied homes, keeps no history,
    learns nothing and counts no loop off the ball. Subclasses give ``name`` and
    ``choose``."""

    name: str = "decider"
    avoids_occupied: bool = True
    offball_loops: int = 0
    offball_waits: int = 0
    learned: int = 0
    learn_seconds: Sequence[float] = ()

    def choose(self, view: View) -> Choice:
        raise NotImplementedError

    def reset(self) -> None:
        """A new attack: nothing to forget."""

    def close(self) -> None:
        """Nothing to stop."""

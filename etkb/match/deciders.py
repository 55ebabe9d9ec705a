"""How our robots choose a move each tick: the engine, and the two baselines.

Every decider answers one call, ``choose(view) -> Choice``. The :class:`View` is
what a robot knows at the start of a tick: the place homes of the discrete model
(its own, the ball's, the occupied ones) and the continuous positions behind them.
A :class:`Choice` says what to do in the continuous world:

- ``move``: run toward the centre of ``robot_to`` (the engine's move off the ball);
- ``dribble``: take the ball and carry it toward the centre of ``ball_to`` (or,
  for the straight baseline, toward ``point``);
- ``shoot``: take the ball and kick it at the goal;
- ``chase``: run at the ball (the straight baseline off the ball);
- ``hold``: stay (no legal move).

Deciders that reason in homes (the engine, the random legal mover) also steer
around occupied homes on the way (``avoids_occupied``): a straight run from one
home's centre to a diagonal neighbour's would clip the homes beside them.

The deciders:

- :class:`EngineDecider`: the paper's way. The inference engine (or a
  knowledge-base decider that learns on a miss) answers ``decide(robot, ball,
  occupied)`` and the decision is carried out.
- :class:`StraightDecider`: straight to the ball, then straight at the goal,
  ignoring every obstacle; shoots from a goal home, as the engine's ``Goal`` does.
- :class:`RandomDecider`: a uniformly random legal move of the discrete model
  (a free neighbour home off the ball; a free neighbour of the ball's home, or the
  goal from a goal home, on the ball). The draw is kept while the situation
  (robot, ball, occupied homes) stays the same, so the robot does not jitter
  inside a home.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np

from ..decide.learning import AttackHistory
from ..field import Field

__all__ = ["View", "Choice", "Decider", "EngineDecider", "StraightDecider", "RandomDecider",
           "Kind", "reset_for_attack"]

Kind = Literal["move", "dribble", "shoot", "chase", "hold"]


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

    @property
    def explanation(self) -> str:
        """Why, in words: the engine's explanation (built only when asked for) or the note."""
        if self.decision is not None:
            return str(self.decision.explanation)
        return self.note


class Decider(Protocol):
    """Chooses one robot's move for one tick."""

    name: str
    avoids_occupied: bool
    """whether the robot, moving in the continuous world, steers around occupied homes"""

    def choose(self, view: View) -> Choice:
        """The move for ``view``."""
        ...


def reset_for_attack(decider: object) -> None:
    """Tell a decider that a new attack begins (deciders that keep no history ignore it)."""
    reset = getattr(decider, "reset", None)
    if reset is not None:
        reset()


def _rule_name(decision: Any) -> str:
    """A short, stable name for the rule behind a decision.

    ``file:line`` for a rule from a file, else ``row N``, else ``kb rule N`` (a rule
    learned into a knowledge base, by its id there).
    """
    source = getattr(decision, "source", None)
    if source and source[0] is not None:
        file = str(source[0]).replace("\\", "/").rsplit("/", 1)[-1]
        return f"{file}:{source[1]}" if source[1] else file
    rule = getattr(decision, "rule", None)
    if rule is None:
        return ""
    if getattr(rule, "id", None) is not None:
        return f"row {rule.id}"
    ref = getattr(decision, "ref", None)
    return f"kb rule {ref}" if ref is not None else "rule"


class EngineDecider:
    """Carries out the decisions of an inference engine or a learning KB decider.

    ``source`` is anything with ``decide(robot, ball, occupied) -> Decision``
    (``legal``, ``robot_to``, ``ball_to``, ``goal``, ``rule``, ``explanation``).
    When the source counts hits and misses (``hits``/``misses`` attributes, as a
    decider that learns on a miss does), each choice is marked ``hit`` or ``miss``
    by whether the miss counter moved, ``loop`` when its ``loop_misses`` did.

    ``loops``: keep this robot's :class:`~etkb.decide.learning.AttackHistory` and pass it to
    the source (a :class:`~etkb.decide.learning.LearningDecider`), so that a trace that
    brings the robot back to where it has been in the attack is a miss;
    :meth:`reset` starts a new attack. One decider per robot, then. The history
    covers the robot's play on the ball only: off it (``view.has_ball`` false) the
    chain is interrupted and the source decides without it.

    Off the ball a second history, of the robot's play off the ball, finds the loops
    there (the robot's walks go round the same homes while the ball stays in its
    home: robot 2 ball 11 walks to 5, robot 5 ball 11 back to 2). They are counted
    (``offball_loops``), and are no miss: the robot's walk does not make the attack
    go on or stall, and a rule learned on it stores nothing that scores (docs/match.md,
    "Loops"). With ``offball`` the loop is broken: the robot waits where it is
    (``hold``) while its situation (its home, the ball's, the occupancy, possession)
    stays the one that closed the loop; a wait asks the source nothing (neither a hit
    nor a miss).
    """

    def __init__(self, source: Any, name: str = "engine", *, loops: bool = False,
                 offball: bool = False) -> None:
        if not callable(getattr(source, "decide", None)):
            raise ValueError(f"source must have a decide(robot, ball, occupied) method, "
                             f"actual value: {source!r}")
        self.source = source
        self.name = name
        self.avoids_occupied = True
        self._counts = hasattr(source, "misses")
        self._loops = self._counts and hasattr(source, "loop_misses")
        self._history: AttackHistory | None = None
        if loops:
            if not self._loops:
                raise ValueError(f"source must learn on a loop (a LearningDecider) for "
                                 f"loops=True, actual value: {source!r}")
            self._history = AttackHistory()
        self._offball_history = AttackHistory() if self._history is not None else None
        self._break_offball = bool(offball)
        self._waiting: tuple[int, int, tuple[int, ...]] | None = None
        self.offball_found: list[tuple[tuple[int, int], ...]] = []
        """each loop closed off the ball, its ``(robot, ball)`` situations (first = last)"""
        self.offball_waits = 0
        """ticks this robot waited, off the ball, to break such a loop (``offball``)"""
        self._cache: dict[tuple[Any, str], Choice] = {}

    def reset(self) -> None:
        """A new attack: forget where the robot has been."""
        if self._history is not None:
            self._history.clear()
        if self._offball_history is not None:
            self._offball_history.clear()
        self._waiting = None

    def choose(self, view: View) -> Choice:
        misses = self.source.misses if self._counts else 0
        loops = self.source.loop_misses if self._loops else 0
        # Only a contested view says so: a source without the word is asked as before.
        kw: dict[str, Any] = {"contested": True} if view.contested else {}
        if self._history is not None and not view.has_ball:
            # Off the ball the robot's trace cannot make the attack go on or stall: a
            # teammate carries the ball (this robot waits or walks where the carrier's
            # moves take it), or a shot is on its way. Its coming and going is no miss;
            # its own history off the ball finds where it goes round in circles.
            self._history.interrupt()
            waiting = self._offball(view)
            if waiting is not None:
                return waiting
            d = self.source.decide(view.robot, view.ball, view.occupied, **kw)
            assert self._offball_history is not None
            self._offball_history.follow(d.robot_to, d.ball_to, d.ball)
        elif self._history is not None:
            self._waiting = None
            if self._offball_history is not None:
                self._offball_history.interrupt()
            d = self.source.decide(view.robot, view.ball, view.occupied, history=self._history,
                                   **kw)
        else:
            d = self.source.decide(view.robot, view.ball, view.occupied, **kw)
        kb: Literal["hit", "miss", "loop", ""] = ""
        if self._counts:
            kb = "miss" if self.source.misses != misses else "hit"
            if self._loops and self.source.loop_misses != loops:
                kb = "loop"
        # An engine answers with the same Decision objects again and again: one Choice
        # each (the dict holds the decisions, so their identities stay theirs).
        key = (d, kb)
        choice = self._cache.get(key)
        if choice is None:
            choice = self._cache[key] = self._carry_out(d, kb)
        return choice

    @property
    def offball_loops(self) -> int:
        """Loops closed off the ball (each situation once an attack)."""
        return len(self.offball_found)

    def _offball(self, view: View) -> Choice | None:
        """Off the ball: note the situation; the wait that breaks a loop, if one is on."""
        here = (view.robot, view.ball, view.occupied)
        if self._waiting is not None:
            if here == self._waiting:
                self.offball_waits += 1
                return _WAIT
            self._waiting = None
        assert self._offball_history is not None
        loop = self._offball_history.observe(view.robot, view.ball, view.occupied)
        if loop is None:
            return None
        self.offball_found.append(loop)
        if not self._break_offball:
            return None
        self._waiting = here
        self._offball_history.follow(None, None, view.ball)  # it stays: no new situation
        self.offball_waits += 1
        return _WAIT

    @staticmethod
    def _carry_out(d: Any, kb: Literal["hit", "miss", "loop", ""]) -> Choice:
        rule = _rule_name(d)
        if not d.legal:
            return Choice("hold", rule=rule, kb=kb, decision=d)
        if d.goal:
            return Choice("shoot", rule=rule, kb=kb, decision=d)
        if d.ball_to is not None:
            return Choice("dribble", robot_to=d.robot_to, ball_to=d.ball_to, rule=rule, kb=kb,
                          decision=d)
        return Choice("move", robot_to=d.robot_to, rule=rule, kb=kb, decision=d)


_WAIT = Choice("hold", rule="off-ball loop",
               note="off the ball its walks go round a loop while the ball stays: it waits "
                    "for the ball to move")


class StraightDecider:
    """Straight to the ball, then straight at the goal centre; obstacles ignored."""

    name = "straight"
    avoids_occupied = False

    def __init__(self, field: Field, goal_point: tuple[float, float]) -> None:
        self.goals = frozenset(field.goals)
        self.goal_point = goal_point

    def choose(self, view: View) -> Choice:
        if not view.has_ball:
            return Choice("chase", point=view.ball_position, rule="straight",
                          note="run straight at the ball")
        if view.ball in self.goals:
            return Choice("shoot", rule="straight", note="the ball is in a goal home: shoot")
        return Choice("dribble", point=self.goal_point, rule="straight",
                      note="carry the ball straight at the goal centre")


class RandomDecider:
    """A uniformly random legal move of the discrete model, redrawn when the situation changes.

    Keeps one memory, so each robot needs its own instance.
    """

    name = "random"
    avoids_occupied = True

    def __init__(self, field: Field, rng: np.random.Generator) -> None:
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy Generator, actual value: {rng!r}")
        self.field = field
        self.rng = rng
        self.goals = frozenset(field.goals)
        self._last: tuple[tuple[int, int, tuple[int, ...]], Choice] | None = None

    def choose(self, view: View) -> Choice:
        # One decider per robot: its memory is that robot's last situation and draw.
        key = (view.robot, view.ball, view.occupied)
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        choice = self._draw(view)
        self._last = (key, choice)
        return choice

    def _draw(self, view: View) -> Choice:
        blocked = set(view.occupied)
        if self.field.adjacent(view.robot, view.ball):
            options: list[int | None] = [h for h in sorted(self.field.neighbours(view.ball))
                                         if h not in blocked]
            if view.ball in self.goals:
                options.append(None)  # None stands for the shot
            if not options:
                return Choice("hold", rule="random", note="no legal move")
            pick = options[int(self.rng.integers(len(options)))]
            if pick is None:
                return Choice("shoot", rule="random", note="random legal move: the goal")
            return Choice("dribble", robot_to=view.ball, ball_to=pick, rule="random",
                          note=f"random legal move: dribble to {pick}")
        free = sorted(h for h in self.field.neighbours(view.robot) if h not in blocked)
        if not free:
            return Choice("hold", rule="random", note="no legal move")
        to = free[int(self.rng.integers(len(free)))]
        return Choice("move", robot_to=to, rule="random", note=f"random legal move: to {to}")

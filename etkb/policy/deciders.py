"""The deciders every world can play: the engine, and the baselines.

Every decider answers one call, ``choose(view) -> Choice`` (:mod:`etkb.policy.choice`).
Deciders that reason in homes (the engine, the random legal mover) also steer
around occupied homes on the way (``avoids_occupied``): a straight run from one
home's centre to a diagonal neighbour's would clip the homes beside them.

- :class:`EngineDecider`: the paper's way. The inference engine (or a
  knowledge-base decider that learns on a miss) answers ``decide(robot, ball,
  occupied)`` and the decision is carried out.
- :class:`StraightDecider`: straight to the ball, then straight at the goal,
  ignoring every obstacle; shoots from a goal home, as the engine's ``Goal`` does.
- :class:`HeuristicDecider`: the straight runner carried out with the levers of the
  world's mode (a shot from range on a clear line, the evasive carry, ...): the
  strongest baseline with the knowledge base's continuous skills and none of its rules.
- :class:`RandomDecider`: a uniformly random legal move of the discrete model
  (a free neighbour home off the ball; a free neighbour of the ball's home, or the
  goal from a goal home, on the ball). The draw is kept while the situation
  (robot, ball, occupied homes) stays the same, so the robot does not jitter
  inside a home.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from ..decide.learning import AttackHistory
from ..field import Field
from .choice import Choice, DeciderBase, View

if TYPE_CHECKING:
    from ..engine.decision import Decision

__all__ = ["EngineDecider", "StraightDecider", "HeuristicDecider", "RandomDecider"]


def _rule_name(decision: Decision) -> str:
    """A short, stable name for the rule behind a decision.

    ``file:line`` for a rule from a file, else ``row N``, else ``kb rule N`` (a rule
    learned into a knowledge base, by its id there).
    """
    source = decision.source
    if source and source[0] is not None:
        file = str(source[0]).replace("\\", "/").rsplit("/", 1)[-1]
        return f"{file}:{source[1]}" if source[1] else file
    rule = decision.rule
    if rule is None:
        return ""
    if rule.id is not None:
        return f"row {rule.id}"
    return f"kb rule {decision.ref}" if decision.ref is not None else "rule"


class EngineDecider(DeciderBase):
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
        self.offball_loops = 0
        """loops closed off the ball (each situation once an attack)"""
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
        # Only a contested view says so: a source without the word is asked as before;
        # so with teammates, where they stand.
        kw: dict[str, Any] = {"contested": True} if view.contested else {}
        if view.teammates:
            kw["teammates"] = view.teammates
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
        self.offball_loops += 1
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
        if d.move == "pass":
            return Choice("pass", robot_to=d.robot_to, ball_to=d.ball_to, rule=rule, kb=kb,
                          decision=d)
        if d.ball_to is not None:
            return Choice("dribble", robot_to=d.robot_to, ball_to=d.ball_to, rule=rule, kb=kb,
                          decision=d)
        return Choice("move", robot_to=d.robot_to, rule=rule, kb=kb, decision=d)


_WAIT = Choice("hold", rule="off-ball loop",
               note="off the ball its walks go round a loop while the ball stays: it waits "
                    "for the ball to move")


class StraightDecider(DeciderBase):
    """Straight to the ball, then straight at the goal centre; obstacles ignored."""

    name = "straight"
    avoids_occupied = False

    def __init__(self, field: Field, goal_point: tuple[float, float]) -> None:
        self.goals = frozenset(field.goals)
        self.goal_point = goal_point
        # A choice is a frozen record: the two that do not depend on the view, made once.
        self._shoot = Choice("shoot", rule=self.name, note="the ball is in a goal home: shoot")
        self._dribble = Choice("dribble", point=goal_point, rule=self.name,
                               note="carry the ball straight at the goal centre")

    def choose(self, view: View) -> Choice:
        if not view.has_ball:
            return Choice("chase", point=view.ball_position, rule=self.name,
                          note="run straight at the ball")
        if view.ball in self.goals:
            return self._shoot
        return self._dribble


class HeuristicDecider(StraightDecider):
    """The straight runner, which every world carries out with its mode's levers.

    It chooses as :class:`StraightDecider` does; the difference is the world's: the
    straight baseline plays the same in every mode, the heuristic plays the levers
    (in the own match :class:`etkb.match.navigation.NavigationDecider` wraps it, in the
    simulator :func:`etkb.rcss.navigation.navigate` steers it), so that it has every
    continuous skill the knowledge base's decisions are carried out with.
    """

    name = "heuristic"


class RandomDecider(DeciderBase):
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

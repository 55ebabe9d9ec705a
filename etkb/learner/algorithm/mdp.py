"""The half-field MDP of the paper's Sections 3 and 4, for any field and obstacle set.

A state is ``(robot, ball)``: the robot's home and the ball's home, never the same
home. Actions are the eight king-move directions (:data:`DIRECTIONS`):

* robot **apart** from the ball (not a neighbour): the robot moves one home in that
  direction, onto a free home (the ball's home is never a neighbour, so it cannot
  be entered);
* robot **next to** the ball: the robot dribbles the ball one home in that
  direction, onto a free home, and takes the ball's old home itself. Pushing the
  ball onto the robot's own home is the joint swap ``a<>b`` of the paper's tables.

"Free" means on the field and not occupied by an obstacle (rival, teammate, fixed
obstacle). The episode ends when the ball lies in a goal home with the robot next
to it. Every dribble that puts the ball into a goal satisfies that (the robot takes
the ball's old home, a neighbour), so for every transition this is the paper's "the
ball reaches the goal by reaching place homes 2 and 3". The one difference is a
*start* state with the ball already in a goal home and the robot apart: the paper
gives such conditions a movement trace (Table 2 row 1: robot 1, ball 3 ->
``2-6-5``), so the robot must first reach the ball; next to it the condition is the
paper's ``Goal``.

Rewards (Section 4: goal 0, each step -1, moving away from the ball -100) are a
:class:`Rewards` value. The reward of a transition is

* ``goal`` when it ends the episode (the goal reward replaces the others);
* otherwise ``away`` when the robot moves away from the ball (``away`` *replaces*
  the step reward, it is not added to it);
* otherwise ``step``.

"Away" is a strict increase of the distance between the centres of the robot's
home and the ball's home, under ``Rewards.metric`` (Euclidean by default: measured
against Tables 2-17 it reproduces them best). While dribbling, the robot and the
ball both move; ``Rewards.dribble_away`` says how that is judged (see there).

The model is also compiled to flat numpy arrays (:class:`Tables`) for value
iteration and the compiled agents.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from dataclasses import field as dc_field
from functools import cached_property, lru_cache
from typing import Literal

import numpy as np

from ...field import DEFAULT_FIELD, Field

__all__ = [
    "DIRECTIONS", "Rewards", "HalfFieldMDP", "Tables", "Transition",
    "DribbleAway", "Metric", "MAX_HOMES", "check_learnable", "free_tables",
]

MAX_HOMES = 150
"""The largest field the learner takes, in homes: its tables hold homes² states
(22,350 at 150 homes, built in about 0.1 s); a bigger field is refused up front
rather than exhausting time and memory."""


def check_learnable(field: Field) -> Field:
    """Return ``field`` if the learner can use it, else raise ``ValueError`` saying why."""
    if not isinstance(field, Field):
        raise ValueError(f"field must be an etkb Field, actual value: {field!r}")
    if field.size > MAX_HOMES:
        raise ValueError(f"field must have at most {MAX_HOMES} homes for the learner (its "
                         f"tables hold homes² states), actual value: {field.width}x"
                         f"{field.height} = {field.size} homes")
    return field

DIRECTIONS: tuple[tuple[int, int], ...] = (
    (-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1),
)
"""Action ``k`` moves one home by ``DIRECTIONS[k] = (d_row, d_column)``.

Row 0 is the goal row, so action 0 is "towards the goal line"; then clockwise.
"""

Metric = Literal["euclidean", "chebyshev", "manhattan"]
DribbleAway = Literal["separation", "never"]


@dataclass(frozen=True)
class Rewards:
    """The reward function's parameters, with the paper's values (Section 4) as defaults."""

    goal: float = 0.0
    """reward of the transition that ends the episode (the paper's "target house", 0)"""
    step: float = -1.0
    """reward of every other transition (the paper's "each step", -1)"""
    away: float = -100.0
    """reward of a transition that moves the robot away from the ball (-100); it
    replaces ``step``, it is not added to it"""
    metric: Metric = "euclidean"
    """distance between home centres used to judge "away"; Euclidean reproduces
    Tables 2-17 best, Chebyshev and Manhattan come close"""
    dribble_away: DribbleAway = "never"
    """how "away" is judged while dribbling: ``"never"`` (default) treats every
    dribble as staying with the ball, since the robot steps into the ball's old
    home; ``"separation"`` penalises a dribble after which robot and ball stand
    strictly further apart than before (a diagonal push from an orthogonal
    contact). The paper does not say; measured against the dribbling rows of Tables
    2-17 ``"never"`` agrees far better (rows 46, 104, 129 put a separating push in
    the best tier), see ``docs/reproduction.md``"""

    lengths: tuple[float, float] | None = None
    """the continuous size of a home, ``(depth, width)`` in metres (a pitch's
    ``cell_length`` and ``cell_width``): a step then costs ``step`` times the length of
    the mover's step between home centres over the depth (on the simulator's 4 x 4
    field a step toward the goal 1, a sideways one 1.30, a diagonal one 1.64), the
    world's metric; ``None`` (default): every step costs ``step``, as in the paper"""
    shots: tuple[float, ...] | None = None
    """one value per home (home ``h`` at index ``h - 1``): a goal scored by a dribble
    from home ``h`` into a goal home is worth ``goal + shots[h - 1]`` (the chance that
    the continuous world's shot scores from about there, times what a goal is worth);
    ``None`` (default): every goal is worth ``goal``, as in the paper"""

    def __post_init__(self) -> None:
        for name in ("goal", "step", "away"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or value != value:
                raise ValueError(f"{name} must be a number, actual value: {value!r}")
        if self.metric not in ("euclidean", "chebyshev", "manhattan"):
            raise ValueError("metric must be 'euclidean', 'chebyshev' or 'manhattan', "
                             f"actual value: {self.metric!r}")
        if self.dribble_away not in ("separation", "never"):
            raise ValueError("dribble_away must be 'separation' or 'never', "
                             f"actual value: {self.dribble_away!r}")
        if self.lengths is not None:
            lengths = _numbers(self.lengths, "lengths")
            if len(lengths) != 2 or min(lengths) <= 0 or not all(map(math.isfinite, lengths)):
                raise ValueError("lengths must be a home's (depth, width), two positive "
                                 f"metres, actual value: {self.lengths!r}")
            object.__setattr__(self, "lengths", lengths)
        if self.shots is not None:
            shots = _numbers(self.shots, "shots")
            if not all(map(math.isfinite, shots)):
                raise ValueError(f"shots must be finite numbers, actual value: {self.shots!r}")
            object.__setattr__(self, "shots", shots)

    def step_cost(self, d_row: int, d_col: int) -> float:
        """The reward of a step by ``(d_row, d_col)`` homes that neither ends the episode
        nor moves away from the ball: ``step``, or with :attr:`lengths` ``step`` per
        home depth of its continuous length."""
        if self.lengths is None:
            return float(self.step)
        depth, width = self.lengths
        return float(self.step) * math.hypot(d_row * depth, d_col * width) / depth

    def goal_value(self, home: int, d_row: int = -1, d_col: int = 0) -> float:
        """The reward of a goal scored by a step of ``(d_row, d_col)`` homes from ``home``
        (the ball's home before it): ``goal``, plus :meth:`shot_value`, plus
        :meth:`last_step`."""
        return float(self.goal) + self.shot_value(home) + self.last_step(d_row, d_col)

    def shot_value(self, home: int) -> float:
        """``shots[home - 1]`` with :attr:`shots`, else 0."""
        if self.shots is None:
            return 0.0
        if not 1 <= home <= len(self.shots):
            raise ValueError(f"home must be 1..{len(self.shots)} (one shot value a home), "
                             f"actual value: {home!r}")
        return self.shots[home - 1]

    def last_step(self, d_row: int, d_col: int) -> float:
        """What a goal's step of ``(d_row, d_col)`` homes costs beyond a step toward the
        goal: 0 without :attr:`lengths` (the goal's reward replaces the step's, as in
        the paper); with them a diagonal or sideways last step costs its extra length."""
        if self.lengths is None:
            return 0.0
        return self.step_cost(d_row, d_col) - float(self.step)

    def as_dict(self) -> dict[str, object]:
        out: dict[str, object] = {"goal": self.goal, "step": self.step, "away": self.away,
                                  "metric": self.metric, "dribble_away": self.dribble_away}
        if self.lengths is not None:  # the paper's rewards keep the paper's five keys
            out["lengths"] = list(self.lengths)
        if self.shots is not None:
            out["shots"] = list(self.shots)
        return out


def _numbers(values: object, name: str) -> tuple[float, ...]:
    if not isinstance(values, Iterable) or isinstance(values, str):
        raise ValueError(f"{name} must be a sequence of numbers, actual value: {values!r}")
    out: tuple[object, ...] = tuple(values)
    numbers = tuple(v for v in out if isinstance(v, (int, float)) and not isinstance(v, bool))
    if len(numbers) != len(out):
        raise ValueError(f"{name} must be a sequence of numbers, actual value: {values!r}")
    return tuple(float(v) for v in numbers)


@dataclass(frozen=True)
class Transition:
    """One deterministic transition of the model."""

    state: tuple[int, int]
    action: int
    next_state: tuple[int, int]
    reward: float
    terminal: bool
    away: bool
    dribble: bool
    """True when the robot was next to the ball and moved it"""

    @property
    def target(self) -> int:
        """The home the action names: the robot's new home, or the ball's when dribbling."""
        return self.next_state[1] if self.dribble else self.next_state[0]


@dataclass(frozen=True)
class HalfFieldMDP:
    """The deterministic half-field MDP on ``field`` with ``occupied`` homes blocked."""

    field: Field = DEFAULT_FIELD
    occupied: frozenset[int] = frozenset()
    rewards: Rewards = dc_field(default_factory=Rewards)

    def __post_init__(self) -> None:
        if not isinstance(self.field, Field):
            raise ValueError(f"field must be an etkb Field, actual value: {self.field!r}")
        occ = frozenset(self.occupied)
        for h in occ:
            self.field.check(h, "occupied")
        object.__setattr__(self, "occupied", occ)
        if not isinstance(self.rewards, Rewards):
            raise ValueError(f"rewards must be a Rewards, actual value: {self.rewards!r}")
        shots = self.rewards.shots
        if shots is not None and len(shots) != self.field.size:
            raise ValueError(f"rewards.shots must hold one value per home ({self.field.size}), "
                             f"actual value: {len(shots)} values")

    # -- states ----------------------------------------------------------------

    @property
    def n_homes(self) -> int:
        return self.field.size

    @property
    def n_states(self) -> int:
        """Size of the flat state index, ``homes**2`` (pairs with robot == ball unused)."""
        return self.field.size ** 2

    @property
    def n_actions(self) -> int:
        return len(DIRECTIONS)

    def index(self, robot: int, ball: int) -> int:
        """The flat index of ``(robot, ball)``."""
        return (robot - 1) * self.field.size + (ball - 1)

    def state(self, index: int) -> tuple[int, int]:
        """``(robot, ball)`` of a flat index."""
        r, b = divmod(int(index), self.field.size)
        return r + 1, b + 1

    def free(self, home: int) -> bool:
        return home not in self.occupied

    def valid(self, robot: int, ball: int) -> bool:
        """A state of the model: both on free homes, not the same home."""
        return (self.field.contains(robot) and self.field.contains(ball) and robot != ball
                and self.free(robot) and self.free(ball))

    def check_state(self, robot: object, ball: object) -> tuple[int, int]:
        r = self.field.check(robot, "robot")
        b = self.field.check(ball, "ball")
        if r == b:
            raise ValueError(f"robot and ball must be on different homes, actual value: {r}")
        for name, h in (("robot", r), ("ball", b)):
            if h in self.occupied:
                raise ValueError(f"{name} must be on a free home, actual value: {h} is occupied")
        return r, b

    def adjacent(self, robot: int, ball: int) -> bool:
        return self.field.adjacent(robot, ball)

    def terminal(self, robot: int, ball: int) -> bool:
        """The ball lies in a goal home with the robot next to it (the paper's ``Goal``)."""
        return ball in self.field.goals and self.field.adjacent(robot, ball)

    def states(self) -> Iterable[tuple[int, int]]:
        """Every valid state, robot-major."""
        for r in self.field.homes:
            for b in self.field.homes:
                if self.valid(r, b):
                    yield r, b

    # -- dynamics --------------------------------------------------------------

    def _shift(self, home: int, action: int) -> int | None:
        row, col = self.field.cell(home)
        dr, dc = DIRECTIONS[action]
        rr, cc = row + dr, col + dc
        if 0 <= rr < self.field.height and 0 <= cc < self.field.width:
            return self.field.home(rr, cc)
        return None

    def action_to(self, home: int, target: int) -> int:
        """The action that moves one home from ``home`` to its neighbour ``target``."""
        for a in range(len(DIRECTIONS)):
            if self._shift(home, a) == target:
                return a
        raise ValueError(f"target must be a neighbour of home {home}, actual value: {target!r}")

    def transition(self, robot: int, ball: int, action: int) -> Transition | None:
        """The result of ``action`` in ``(robot, ball)``, or None when it is not allowed."""
        if not self.valid(robot, ball) or self.terminal(robot, ball):
            return None
        if not (isinstance(action, (int, np.integer)) and 0 <= action < len(DIRECTIONS)):
            raise ValueError(f"action must be 0..{len(DIRECTIONS) - 1}, actual value: {action!r}")
        dribble = self.adjacent(robot, ball)
        mover = ball if dribble else robot
        target = self._shift(mover, int(action))
        if target is None or not self.free(target):
            return None
        if dribble:
            new_robot, new_ball = ball, target
        else:
            new_robot, new_ball = target, ball
        away = self._away(robot, ball, new_robot, new_ball, dribble)
        terminal = self.terminal(new_robot, new_ball)
        rw = self.rewards
        dr, dc = DIRECTIONS[int(action)]
        reward = rw.goal_value(ball, dr, dc) if terminal else (rw.away if away else
                                                               rw.step_cost(dr, dc))
        return Transition((robot, ball), int(action), (new_robot, new_ball), float(reward),
                          terminal, away, dribble)

    def _away(self, robot: int, ball: int, new_robot: int, new_ball: int, dribble: bool) -> bool:
        if dribble and self.rewards.dribble_away == "never":
            return False
        d = self.field.distance
        m = self.rewards.metric
        # A strict increase: equal distances (sideways moves) are not "away".
        return d(new_robot, new_ball, m) > d(robot, ball, m) + 1e-12

    def transitions(self, robot: int, ball: int) -> tuple[Transition, ...]:
        """Every allowed transition from ``(robot, ball)``, in action order."""
        out = []
        for a in range(len(DIRECTIONS)):
            t = self.transition(robot, ball, a)
            if t is not None:
                out.append(t)
        return tuple(out)

    def candidates(self, robot: int, ball: int) -> tuple[int, ...]:
        """The homes the actions name: robot's free neighbours, or the ball's when next to it."""
        return tuple(t.target for t in self.transitions(robot, ball))

    # -- compiled form ---------------------------------------------------------

    @cached_property
    def tables(self) -> Tables:
        """The compiled model; with obstacles, derived from the obstacle-free model's
        tables (:meth:`Tables.blocked`, equal to building them, and far faster)."""
        if self.occupied:
            return free_tables(self.field, self.rewards).blocked(self.occupied)
        return Tables.build(self)


@lru_cache(maxsize=16)
def free_tables(field: Field, rewards: Rewards) -> Tables:
    """The obstacle-free model's tables, built once per field and rewards in a process."""
    return HalfFieldMDP(field, frozenset(), rewards).tables


@dataclass(frozen=True, eq=False)
class Tables:
    """The model as flat arrays, indexed ``[state, action]`` (state = :meth:`HalfFieldMDP.index`).

    ``next_state`` is -1 where ``mask`` is false. ``starts`` lists the states an
    episode may start in: valid and not terminal.
    """

    n_states: int
    n_actions: int
    next_state: np.ndarray
    """int64 [S, A]: the next state's index, -1 for a disallowed action"""
    reward: np.ndarray
    """float64 [S, A]: the transition's reward, 0 where disallowed"""
    mask: np.ndarray
    """bool [S, A]: the action is allowed"""
    terminal: np.ndarray
    """bool [S]: the state ends the episode (next-state terminal => episode over)"""
    valid: np.ndarray
    """bool [S]: the index is a state of the model"""
    starts: np.ndarray
    """int64 [K]: valid non-terminal states, ascending"""

    @classmethod
    def build(cls, mdp: HalfFieldMDP) -> Tables:
        """The tables of ``mdp``: :meth:`HalfFieldMDP.transition` for every state and action,
        computed for all of them at once with numpy (a test checks it equals the
        transition-by-transition reading)."""
        check_learnable(mdp.field)
        return cls._build(mdp.field, mdp.occupied, mdp.rewards)

    @classmethod
    def _build(cls, field: Field, occupied: Iterable[int], rewards: Rewards) -> Tables:
        width, n = field.width, field.size
        S, A = n * n, len(DIRECTIONS)
        home = np.arange(n)
        row, col = home // width, home % width
        free = np.ones(n, dtype=np.bool_)
        free[[h - 1 for h in occupied]] = False
        goal = np.zeros(n, dtype=np.bool_)
        goal[[g - 1 for g in field.goals]] = True
        robot, ball = np.repeat(home, n), np.tile(home, n)  # state = robot * n + ball

        def adjacent(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            return ((a != b) & (np.abs(row[a] - row[b]) <= 1)
                    & (np.abs(col[a] - col[b]) <= 1))

        def distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            dx = np.abs(col[a] - col[b]).astype(np.float64)
            dy = np.abs(row[a] - row[b]).astype(np.float64)
            if rewards.metric == "euclidean":
                return np.hypot(dx, dy)
            return np.maximum(dx, dy) if rewards.metric == "chebyshev" else dx + dy

        valid = (robot != ball) & free[robot] & free[ball]
        if rewards.shots is not None and len(rewards.shots) != n:
            raise ValueError(f"rewards.shots must hold one value per home ({n}), actual "
                             f"value: {len(rewards.shots)} values")
        scored = np.array([float(rewards.goal) + rewards.shot_value(h) for h in field.homes],
                          dtype=np.float64)
        dribble = adjacent(robot, ball)
        term = valid & goal[ball] & dribble
        mover = np.where(dribble, ball, robot)
        before = distance(robot, ball)
        nxt = np.full((S, A), -1, dtype=np.int64)
        rew = np.zeros((S, A), dtype=np.float64)
        for a, (dr, dc) in enumerate(DIRECTIONS):
            rr, cc = row[mover] + dr, col[mover] + dc
            on = (rr >= 0) & (rr < field.height) & (cc >= 0) & (cc < width)
            target = np.where(on, rr * width + cc, 0)
            ok = valid & ~term & on & free[target]
            new_robot = np.where(dribble, ball, target)
            new_ball = np.where(dribble, target, ball)
            # A strict increase: equal distances (sideways moves) are not "away".
            away = distance(new_robot, new_ball) > before + 1e-12
            if rewards.dribble_away == "never":
                away &= ~dribble
            ends = goal[new_ball] & adjacent(new_robot, new_ball)
            reward = np.where(ends, scored[ball] + rewards.last_step(dr, dc),
                              np.where(away, float(rewards.away), rewards.step_cost(dr, dc)))
            nxt[:, a] = np.where(ok, new_robot * n + new_ball, -1)
            rew[:, a] = np.where(ok, reward, 0.0)
        mask = nxt >= 0
        starts = np.flatnonzero(valid & ~term).astype(np.int64)
        for arr in (nxt, rew, mask, term, valid, starts):
            arr.setflags(write=False)
        return cls(S, A, nxt, rew, mask, term, valid, starts)

    @classmethod
    def by_transitions(cls, mdp: HalfFieldMDP) -> Tables:
        """The same tables read one :meth:`HalfFieldMDP.transition` at a time: the slow,
        plain definition :meth:`build` is checked against."""
        S, A = mdp.n_states, mdp.n_actions
        nxt = np.full((S, A), -1, dtype=np.int64)
        rew = np.zeros((S, A), dtype=np.float64)
        term = np.zeros(S, dtype=np.bool_)
        valid = np.zeros(S, dtype=np.bool_)
        for r, b in mdp.states():
            s = mdp.index(r, b)
            valid[s] = True
            term[s] = mdp.terminal(r, b)
            for t in mdp.transitions(r, b):
                nxt[s, t.action] = mdp.index(*t.next_state)
                rew[s, t.action] = t.reward
        mask = nxt >= 0
        starts = np.flatnonzero(valid & ~term).astype(np.int64)
        return cls(S, A, nxt, rew, mask, term, valid, starts)

    def blocked(self, occupied: Iterable[int]) -> Tables:
        """These tables with the ``occupied`` homes blocked as well.

        Blocking a home only removes states (robot or ball on it) and moves (into
        it): a move's reward depends only on where robot and ball stand before and
        after it. So ``HalfFieldMDP(f).tables.blocked(occ)`` equals
        ``Tables.build(HalfFieldMDP(f, occ))`` (a test checks it), without the
        per-state Python loop.
        """
        size = math.isqrt(self.n_states)
        free = np.ones(size + 1, dtype=np.bool_)
        for h in occupied:
            if isinstance(h, bool) or not isinstance(h, (int, np.integer)) or not 1 <= h <= size:
                raise ValueError(f"occupied must be homes 1..{size}, actual value: {h!r}")
            free[int(h)] = False
        robot_ok = np.repeat(free[1:], size)
        ball_ok = np.tile(free[1:], size)
        valid = self.valid & robot_ok & ball_ok
        term = self.terminal & valid
        safe = np.where(self.next_state >= 0, self.next_state, 0)
        mask = self.mask & valid[:, None] & valid[safe]
        nxt = np.where(mask, self.next_state, -1)
        rew = np.where(mask, self.reward, 0.0)
        starts = np.flatnonzero(valid & ~term).astype(np.int64)
        for arr in (nxt, rew, mask, term, valid, starts):
            arr.setflags(write=False)
        return Tables(self.n_states, self.n_actions, nxt, rew, mask, term, valid, starts)

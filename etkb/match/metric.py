"""Rules learned in the own match's metric: step costs by length, goals by the shot's chance.

The grid MDP of the paper's Section 4 costs every step the same and values a goal from
any goal home the same, so many home walks tie for the shortest, and the engine may
take a wide one (a diagonal where a straight step does as well). On the simulator's
half field a home is 13.1 m deep and 17 m across, and a shot's chance depends on
where it is taken from (:class:`etkb.match.navigation.ShotModel`). This module gives
the learner the world's reading of both:

- :func:`world_rewards`: :class:`~etkb.learner.algorithm.mdp.Rewards` whose step costs
  the continuous length of the mover's step between home centres (in home depths),
  and/or whose goal is worth ``goal_worth`` times the chance that a shot scores from
  the centre of the home the ball is dribbled into a goal home from;
- :func:`straight_ties`: a trace's tie groups ordered so that the engine, which scans
  a tie right to left, tries first the home whose step is closest to the straight
  line (a dribble's to the goal centre, a walk's to the ball), then the next;
- :func:`metric_rules`: the whole rule file, value iteration on those rewards, each
  condition's ranked trace (ties ordered as asked), compressed as stage 2 does.
"""

from __future__ import annotations

import functools
import math
import textwrap
from typing import TYPE_CHECKING, Literal

from ..field import Field
from ..lang.syntax import Block, Goal, Home, Item, Joint, Pass, RuleFile, Step, Tie, Trace
from ..mapping.geometry import HalfField
from .physics import Physics

if TYPE_CHECKING:
    from ..learner.algorithm.mdp import Rewards

__all__ = ["TIE_ORDERS", "TieOrder", "world_rewards", "straight_ties", "metric_rules",
           "world_rules", "GOAL_WORTH", "METRIC_MARK"]

METRIC_MARK = "# Rules learned in the own match's metric"
"""the first line of every file :func:`metric_rules` makes (what ``etkb learn metric``
overwrites, and nothing else)"""

TieOrder = Literal["learned", "straight"]
TIE_ORDERS: tuple[TieOrder, ...] = ("learned", "straight")
"""``learned``: the learner's order (nearest the ball, or the goal, printed first);
``straight``: :func:`straight_ties`"""

GOAL_WORTH = 6.0
"""A goal's worth in home depths of carry with ``shots`` (a 13.1 m step of the 4 x 4
field is some 17 ticks of dribbling, about a sixth of a goal at the navigation
mode's rate of some 0.66 goals in 70 ticks an attack)"""


def world_rewards(pitch: HalfField, physics: Physics | None = None, *, lengths: bool = True,
                  shots: bool = False, goal_worth: float = GOAL_WORTH) -> Rewards:
    """The paper's rewards (goal 0, step -1, away -100) in ``pitch``'s metric: with
    ``lengths`` a step costs its continuous length in home depths; with ``shots`` a goal
    is worth ``goal_worth`` times the chance of a shot from the centre of the home the
    ball comes from (:class:`~etkb.match.navigation.ShotModel` on ``physics``)."""
    from ..learner.algorithm.mdp import Rewards
    from ..validate import number

    number(goal_worth, "goal_worth", low=0)
    values: tuple[float, ...] | None = None
    if shots:
        from .navigation import ShotModel

        model = ShotModel(pitch, physics or Physics())
        values = tuple(goal_worth * model.chance(*pitch.centre(h)) for h in pitch.grid.homes)
    size = (pitch.cell_length, pitch.cell_width) if lengths else None
    return Rewards(lengths=size, shots=values)


def _angle(start: tuple[float, float], step: tuple[float, float],
           aim: tuple[float, float]) -> float:
    a = math.atan2(step[1] - start[1], step[0] - start[0])
    b = math.atan2(aim[1] - start[1], aim[0] - start[0])
    return abs(math.remainder(a - b, math.tau))


def straight_ties(trace: Trace, pitch: HalfField, robot: int, ball: int) -> Trace:
    """``trace`` with each tie group ordered so that its rightmost home (the one the
    engine tries first) is the step closest in heading to the straight line: the
    ball's to the goal centre when the robot is next to the ball (a dribble; a joint
    moves the ball to the robot's home), the robot's to the ball's centre otherwise.
    Ranks are unchanged; only the order inside a tie, which carries no value, is.

    >>> from etkb.lang.parser import parse_trace
    >>> from etkb.mapping.geometry import RCSS
    >>> from etkb.lang.printer import format_trace
    >>> format_trace(straight_ties(parse_trace("<u>2-3</u>-(1<>6-7)"), RCSS, 1, 6))
    '<u>3-2</u>-(1<>6-7)'
    """
    grid = pitch.grid
    dribble = grid.adjacent(robot, ball)
    start = pitch.centre(ball if dribble else robot)
    aim = pitch.goal_centre if dribble else pitch.centre(ball)

    def where(step: Step) -> tuple[float, float]:
        if isinstance(step, Joint):
            return pitch.centre(robot)
        if isinstance(step, Pass):
            return pitch.centre(step.second)
        return pitch.centre(step.number)

    def order(item: Item) -> Item:
        if isinstance(item, Tie):
            # farthest from the line first, the closest last: the engine scans right to left
            return Tie(tuple(sorted(item.members, key=lambda s: (
                -round(_angle(start, where(s), aim), 9), _rank(s)))))
        if isinstance(item, Block):
            return Block(tuple(order(i) for i in item.items))  # type: ignore[misc]
        return item

    if any(isinstance(i, Goal) for i in trace.items):
        return trace
    return Trace(tuple(order(i) for i in trace.items))


def _rank(step: Step) -> int:
    return step.number if isinstance(step, Home) else step.second if isinstance(step, Pass) \
        else step.first


def metric_rules(pitch: HalfField, physics: Physics | None = None, *, lengths: bool = True,
                 shots: bool = False, goal_worth: float = GOAL_WORTH,
                 ties: TieOrder = "learned", command: str = "") -> RuleFile:
    """The rule file of ``pitch``'s field learned on :func:`world_rewards` (value
    iteration, undiscounted), each condition's trace ranked from the exact values, its
    ties ordered by ``ties`` (:data:`TIE_ORDERS`), compressed into rows; the header says
    how it was made (``command``: the command line that regenerates it)."""
    from ..learner.algorithm.compress import compress, learned_traces, rule_file, totals
    from ..learner.algorithm.mdp import HalfFieldMDP, check_learnable
    from ..learner.synthesis.solve import solve

    if ties not in TIE_ORDERS:
        raise ValueError(f"ties must be one of {', '.join(TIE_ORDERS)}, actual value: "
                         f"{ties!r}")
    field: Field = check_learnable(pitch.grid)
    rewards = world_rewards(pitch, physics, lengths=lengths, shots=shots,
                            goal_worth=goal_worth)
    mdp = HalfFieldMDP(field, frozenset(), rewards)
    traces = learned_traces(mdp, solve(mdp))
    if ties == "straight":
        traces = {(r, b): straight_ties(t, pitch, r, b) for (r, b), t in traces.items()}
    rows = compress(traces)
    t = totals(rows, field)
    steps = ("a step costs its length between home centres in home depths "
             f"({pitch.cell_length:.3g} m deep, {pitch.cell_width:.3g} m across; a last step "
             "its length beyond a straight one)" if lengths else "every step -1")
    goal = (f"a goal is worth {goal_worth:g} times the chance of a shot from the centre of the "
            "home the ball comes from (the own match's shot model)" if shots
            else "every goal 0")
    tie = ("the step closest to the straight line (a dribble's to the goal, a walk's to the "
           "ball) is tried first" if ties == "straight"
           else "in the learner's order (equal returns)")
    header = (
        f"{METRIC_MARK[2:]} on the {field.width}x{field.height} half field",
        "(paper stages 1-2): exact values, value iteration, undiscounted, where",
        *textwrap.wrap(f"{steps}; {goal}; moving away from the ball -100. Ties: {tie}.", 88),
        *((f"Regenerate: {command}",) if command else ()),
        f"{t['rows']} rows, {t['conditions']} conditions.")
    return rule_file(rows, field, header)


@functools.lru_cache(maxsize=4)
def world_rules(pitch: HalfField) -> RuleFile:
    """The rules of the ``metric-rules`` lever for ``pitch``'s field: :func:`metric_rules`
    with steps costed by their length and the straight tie order (what ``etkb learn
    metric --ties straight`` writes), made once per pitch in a process."""
    w, h = pitch.grid.width, pitch.grid.height
    return metric_rules(pitch, ties="straight", command=f"etkb learn metric --field {w}x{h} "
                        f"--steps length --ties straight -o rules/learned/{w}x{h}-metric.etr")

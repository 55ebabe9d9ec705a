"""The navigation mode in the game: the levers that change how a decision is carried out.

The ``paper`` mode carries the knowledge base's decisions out as the paper's homes
say. The ``navigation`` mode keeps the rules and turns on levers (:data:`LEVERS`),
each measured alone and together in ``docs/football.md``:

``reading``
    the reading of the robot on the ball's home is kept while it stays there
    (:class:`etkb.control.StickyReading`);
``shoot``
    with the ball within :attr:`Levers.shot_range` of the goal centre and no field
    player of theirs within :attr:`Levers.clearance` of the line to the shot's aim,
    the robot shoots (the rules' ``Goal`` waits for a goal home, 13.6 m deep here);
``race``
    off the ball, with a rival within :attr:`Levers.contest_radius` of the ball, a
    walk toward a home becomes a run straight at the ball: walking home by home
    loses the race for it;
``evade``
    a dribble with a rival within :attr:`Levers.evade_radius` of the ball is carried
    around it (:func:`etkb.control.evasive_point`), the rival assumed to run at the
    ball;
``smooth``
    a dribble of the knowledge base is carried out as a smoothed path: the rules'
    trace from here is followed on (:func:`ball_way`: the ball's homes the engine's
    next decisions take it through, to the goal), and the ball is carried straight
    at the farthest of them it can reach on a line that crosses no occupied home and
    passes no field player of theirs within :attr:`Levers.clearance` (the shot's
    aim when the trace ends in a goal), instead of home by home;
``keeper-shot``
    a shot is taken only where it beats their keeper by the keeper model of
    :mod:`etkb.control.keeper` (the ball's roll against the keeper's reach, with the
    game's numbers, :data:`GAME_SHOT`), at the point of the goal mouth the keeper is
    farthest from reaching (:func:`etkb.control.keeper.best_shot`): the ``shoot``
    lever's shot, and the rules' own;
``intercept``
    off the ball, a run at the ball goes to where our player meets it
    (:func:`meeting_point`: the first step at which the ball's way, a loose ball
    rolling on with its speed kept :attr:`Levers.roll_decay` a step, one a player
    carries going on at its speed, comes within our player's sprint of it), instead of
    :data:`etkb.football.act.LEAD` steps of the ball's motion ahead of it;
``set-piece``
    a set piece of ours (a goal kick, a free kick, a corner, a throw-in, a penalty: the
    game waits for its taker to kick, and kicks for it after 20 steps) is taken at once
    by our player when it is the taker (:func:`taking`): the rules' shot is shot (but from
    a throw-in), any other choice of theirs is carried out as a pass to the teammate with
    a clear lane whose way from the ball is nearest the choice's (:func:`set_piece_pass`);
``pass``
    a carrier whose way to the goal is blocked (a field player of theirs within
    :attr:`Levers.block_radius` of the ball, ahead of it and near the line to the
    shot's aim) passes to the teammate on the attacked half with a clear lane from the
    ball and the clearest line from itself to the goal (:func:`pass_target`). This is a
    lever of how a decision is carried out, in this world only; a rule's own pass step
    (``b>t``, docs/language.md) is carried out by :func:`etkb.football.act.command_for`.

The levers are those of the policy's registry (:mod:`etkb.policy.levers`) that the
``football`` world plays; the modes are the registry's. Every decider but
``scripted`` and ``builtin`` plays with the same levers (the heuristic "with the
same levers" of the navigation issue). A lever of one's own registered there for this
world plays here as in the other worlds: its ``read`` hook changes the view the decider
reads (:func:`read`), its ``decide`` hook decides instead of the levers above, and its
``carry`` hook changes the choice last (:func:`navigate`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any

from ..control import evasive_point, line_clear, shot_aim
from ..control.geometry import point_segment_distance
from ..control.keeper import ShotPhysics, best_shot
from ..mapping.geometry import HalfField
from ..policy import Choice, View
from ..policy.levers import MODES as POLICY_MODES
from ..policy.levers import check_levers, lever_names, mode_levers, own_hooks
from ..policy.way import ball_way
from .adapter import Situation
from .observation import NOBODY, THEIRS

__all__ = ["LEVERS", "MODES", "Levers", "navigate", "read", "ball_way", "pass_target", "GAME_SHOT",
           "shot_aims", "meeting_point", "set_piece_pass", "taking", "SET_PIECES", "TAKER_REACH"]

LEVERS: tuple[str, ...] = lever_names("football")

GAME_SHOT = ShotPhysics(ball_speed=2.1, ball_decay=0.96, keeper_speed=0.77, catch_reach=1.5,
                        reaction=1)
"""The game's shot against its keeper, in metres a step, read off the recorded episodes
(``tests/data/football_episodes.json.gz``): a shot leaves the foot at 2.1-3.4 m a step and
keeps 0.95-0.97 of its speed a step; their keeper runs at up to 0.77 m a step. The
slowest shot seen is the model's, and the reach (1.5 m) is a keeper's dive."""


@dataclass(frozen=True)
class Levers:
    """Which levers are on, and their parameters (see the module doc)."""

    on: frozenset[str] = frozenset()
    shot_range: float = 22.0
    """metres from the goal centre within which the robot shoots on a clear line"""
    clearance: float = 1.5
    """no field player of theirs this near the shot's line, metres"""
    contest_radius: float = 6.0
    """a rival this near a ball no one of ours has makes it a race, metres"""
    evade_radius: float = 6.0
    """a dribble evades the rivals this near the ball, metres"""
    evade_safe: float = 2.0
    evade_horizon: int = 8
    dribble_speed: float = 0.7
    """metres a step the carrier runs (sprinting, about 7 m/s)"""
    rival_speed: float = 0.7
    shot: ShotPhysics = GAME_SHOT
    """the keeper model's numbers (``keeper-shot``)"""
    keeper_margin: float = 0.0
    """``keeper-shot`` shoots when the keeper stays at least this short of the ball's
    path, metres (negative: a shot the model gives the keeper by that much)"""
    block_radius: float = 8.0
    """``pass``: a field player of theirs this near the ball, ahead of it, blocks the way"""
    block_clearance: float = 3.0
    """``pass``: ... when it stands this near the line from the ball to the shot's aim"""
    pass_lane: float = 2.0
    """``pass``: no player of theirs this near the lane from the ball to the teammate"""
    pass_range: tuple[float, float] = (4.0, 35.0)
    """``pass``: the teammates this far from the ball, metres"""
    pass_slack: float = 3.0
    """``pass``: a teammate at most this much farther from the shot's aim than the ball"""
    receive_reach: float = 2.0
    """``pass``: off the ball, a ball rolling to within this of our player is waited for"""
    run_speed: float = 0.75
    """``intercept``: metres a step our player sprints off the ball (the recorded episodes'
    top speed, reached about 15 steps from a standstill)"""
    meet_reach: float = 1.0
    """``intercept``: the ball this near our player is met, metres"""
    roll_decay: float = 0.943
    """``intercept``: the share of its speed a loose ball on the ground keeps a step (the
    recorded episodes: 0.94-0.943)"""
    meet_horizon: int = 40
    """``intercept``: a ball not met within this many steps is run at where its way is then"""

    reads: tuple[Callable[[View], View], ...] = field(init=False, repr=False, compare=False)
    """the read hooks of the levers of one's own among ``on`` (:mod:`etkb.policy.levers`)"""
    decides: tuple[Callable[[View], Choice | None], ...] = field(init=False, repr=False,
                                                                 compare=False)
    carries: tuple[Callable[[View, Choice], Choice], ...] = field(init=False, repr=False,
                                                                  compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "on", frozenset(self.on))
        check_levers(self.on, "football")
        for name, hook in (("reads", "read"), ("decides", "decide"), ("carries", "carry")):
            object.__setattr__(self, name, tuple(own_hooks(self.on, hook)))  # type: ignore[arg-type]

    @classmethod
    def of(cls, names: tuple[str, ...] | list[str]) -> Levers:
        return cls(frozenset(names))

    @property
    def reading(self) -> bool:
        return "reading" in self.on

    @property
    def mode(self) -> str:
        for name, levers in MODES.items():
            if levers.on == self.on:
                return name
        return "custom"


MODES: dict[str, Levers] = {name: Levers(mode_levers(name, "football")) for name in POLICY_MODES}


def _crosses(pitch: HalfField, a: tuple[float, float], b: tuple[float, float],
             blocked: frozenset[int]) -> bool:
    """Whether the line ``a``-``b``, sampled every 2 m or so, enters a ``blocked`` home
    (:func:`etkb.control.onto` and :func:`etkb.control.cell_of` written out without a
    call: this runs on most steps with the ball)."""
    if not blocked:
        return False
    n = max(2, int(math.hypot(b[0] - a[0], b[1] - a[1]) / 2.0))
    length, half = pitch.length, pitch.width / 2
    cl, cw = pitch.cell_length, pitch.cell_width
    width, last_row, last_col = pitch.grid.width, pitch.grid.height - 1, pitch.grid.width - 1
    ax, ay, dx, dy = a[0], a[1], b[0] - a[0], b[1] - a[1]
    for k in range(1, n + 1):
        t = k / n
        x = ax + t * dx
        x = 0.0 if x < 0.0 else length if x > length else x
        y = ay + t * dy
        y = -half if y < -half else half if y > half else y
        row = int((length - x) / cl)
        col = int((y + half) / cw)
        if (last_row if row > last_row else row) * width + (
                last_col if col > last_col else col) + 1 in blocked:
            return True
    return False


@lru_cache(maxsize=64)
def _way(engine: Any, pitch: HalfField, ball: int, ball_to: int, occupied: tuple[int, ...]
         ) -> tuple[tuple[tuple[int | None, tuple[float, float] | None], ...], str,
                    frozenset[int]]:
    """The rules' way of a dribble from ``ball`` to ``ball_to`` (:func:`ball_way`), farthest
    home first, each with its centre (None: the goal); its words; and the homes a straight
    line must not cross. Asked once for the many steps a dribble is carried out: the same
    homes ask the same engine the same (an engine is never changed; one that learns is a
    new one)."""
    way = (ball_to, *ball_way(engine, ball, ball_to, occupied))
    return (tuple((h, None if h is None else pitch.centre(h)) for h in reversed(way)),
            "-".join(str(h or "goal") for h in way), frozenset(occupied) - {ball})


def _smoothed(choice: Choice, s: Situation, pitch: HalfField, levers: Levers, engine: Any,
              aim: tuple[float, float]) -> Choice:
    v = s.view
    if choice.ball_to is None:
        return choice
    homes, words, blocked = _way(engine, pitch, v.ball, choice.ball_to, v.occupied)
    ball = v.ball_position
    for home, centre in homes:
        target = aim if centre is None else centre
        # a rival at the ball's back is the race's business, not the way's
        d = math.hypot(target[0] - ball[0], target[1] - ball[1])
        start = ball if d <= 2.0 else (ball[0] + 2.0 * (target[0] - ball[0]) / d,
                                       ball[1] + 2.0 * (target[1] - ball[1]) / d)
        if line_clear(start, target, v.rivals, levers.clearance) and not _crosses(
                pitch, ball, target, blocked):
            if home == choice.ball_to:
                return choice
            return replace(choice, point=target, note=f"the rules' way {words}, carried "
                                                      f"straight at {home or 'the goal'}")
    return choice


def shot_aims(pitch: HalfField, n: int = 7, inside: float = 0.6) -> tuple[tuple[float, float],
                                                                          ...]:
    """``n`` points of the goal mouth, ``inside`` metres within the posts.

    >>> [y for _, y in shot_aims(HalfField(goal_width=7.32), n=3)]
    [-3.06, 0.0, 3.06]
    """
    half = max(pitch.goal_width / 2 - inside, 0.0)
    return tuple((pitch.length, round(-half + 2 * half * k / (n - 1), 6)) for k in range(n))


def _blocked(ball: tuple[float, float], aim: tuple[float, float],
             rivals: tuple[tuple[float, float], ...], levers: Levers) -> bool:
    return any(math.hypot(r[0] - ball[0], r[1] - ball[1]) <= levers.block_radius
               and r[0] > ball[0] and point_segment_distance(r, ball, aim)
               <= levers.block_clearance for r in rivals)


def pass_target(s: Situation, pitch: HalfField, levers: Levers,
                aim: tuple[float, float] | None = None) -> tuple[float, float] | None:
    """The teammate a carrier whose way is blocked passes to (see ``pass`` in the module
    doc), or None: the way is open, or no teammate on the attacked half has a clear lane
    from the ball and a line to the goal clearer than the carrier's. ``aim``: the shot's
    aim (:func:`etkb.control.shot_aim` of their keeper), when the caller has it."""
    v = s.view
    ball = v.ball_position
    if aim is None:
        aim = shot_aim(pitch, v.keeper[1] if v.keeper is not None else None)
    if not _blocked(ball, aim, v.rivals, levers):
        return None
    theirs = v.rivals + ((v.keeper,) if v.keeper is not None else ())
    lo, hi = levers.pass_range

    def openness(p: tuple[float, float]) -> float:
        return min((point_segment_distance(r, p, aim) for r in v.rivals), default=math.inf)

    mine = openness(ball)
    to_goal = math.hypot(aim[0] - ball[0], aim[1] - ball[1]) + levers.pass_slack
    best: tuple[float, tuple[float, float]] | None = None
    for mate in s.frame.teammates:
        d = math.hypot(mate[0] - ball[0], mate[1] - ball[1])
        if mate[0] < 0.0 or not lo <= d <= hi \
                or math.hypot(aim[0] - mate[0], aim[1] - mate[1]) > to_goal \
                or not line_clear(ball, mate, theirs, levers.pass_lane):
            continue
        o = openness(mate)
        if o > max(mine, levers.block_clearance) and (best is None or o > best[0]):
            best = (o, mate)
    return None if best is None else best[1]


def coming(s: Situation, reach: float) -> bool:
    """Whether the ball, no one's, rolls toward our player and passes within ``reach`` of it
    (a pass on its way: the receiver waits for it rather than running back at it)."""
    f = s.frame
    if f.owner_team != -1:
        return False
    dx, dy = f.ball_direction
    speed = math.hypot(dx, dy)
    mx, my = f.me[0] - f.ball[0], f.me[1] - f.ball[1]
    if speed < 0.2 or mx * dx + my * dy <= 0:
        return False
    return abs(mx * dy - my * dx) / speed <= reach


SET_PIECES = frozenset({2, 3, 4, 5, 6})
"""the game modes of a set piece the taker kicks: goal kick, free kick, corner, throw-in,
penalty"""
THROW_IN = 5
"""the game mode of a throw-in (the game lets its taker pass, not shoot)"""
TAKER_REACH = 3.0
"""metres from the ball the game stands the taker of a set piece (2.3 m at a free kick; a
player of the other side stands 9 m off)"""


def taking(s: Situation) -> bool:
    """Whether our player takes a set piece now: the game is in one, and the ball, no one
    of theirs holding it, lies within :data:`TAKER_REACH` of our player."""
    f = s.frame
    return f.game_mode in SET_PIECES and f.owner_team != THEIRS and s.ball_dist <= TAKER_REACH


def set_piece_pass(s: Situation, pitch: HalfField, levers: Levers,
                   toward: tuple[float, float]) -> tuple[float, float] | None:
    """The teammate a set piece is passed to: of those :attr:`Levers.pass_range` from the
    ball on a lane no player of theirs is within :attr:`Levers.pass_lane` of, the one
    whose way from the ball turns least from the way to ``toward`` (where the rules'
    choice takes the ball); None when no teammate has such a lane."""
    f = s.frame
    bx, by = f.ball[0], f.ball[1]
    lo, hi = levers.pass_range
    heading = math.atan2(toward[1] - by, toward[0] - bx)
    best: tuple[float, tuple[float, float]] | None = None
    for mate in f.teammates:
        d = math.hypot(mate[0] - bx, mate[1] - by)
        if not lo <= d <= hi or not line_clear((bx, by), mate, f.theirs, levers.pass_lane):
            continue
        turn = abs(math.remainder(math.atan2(mate[1] - by, mate[0] - bx) - heading, math.tau))
        if best is None or turn < best[0]:
            best = (turn, mate)
    return None if best is None else best[1]


def meeting_point(s: Situation, levers: Levers) -> tuple[float, float]:
    """Where our player, sprinting :attr:`Levers.run_speed` a step, first meets the ball (see
    ``intercept`` in the module doc): the ball's place ``t`` steps on, the first ``t`` at
    which it is within :attr:`Levers.meet_reach` plus ``t`` steps' sprint of our player;
    where its way is after :attr:`Levers.meet_horizon` steps when no step is."""
    f = s.frame
    x, y = f.me
    px, py = f.ball[0], f.ball[1]
    vx, vy = f.ball_direction
    decay = levers.roll_decay if f.owner_team == NOBODY else 1.0
    reach, speed = levers.meet_reach, levers.run_speed
    for t in range(levers.meet_horizon + 1):
        if math.hypot(px - x, py - y) <= reach + speed * t:
            break
        px, py = px + vx, py + vy
        vx, vy = vx * decay, vy * decay
    return (px, py)


def read(s: Situation, levers: Levers) -> Situation:
    """``s`` with its view as the read hooks of the levers of one's own among ``levers``
    change it (``s`` itself when there are none)."""
    for hook in levers.reads:
        s = replace(s, view=hook(s.view))
    return s


def navigate(choice: Choice, s: Situation, pitch: HalfField, levers: Levers,
             engine: Any = None) -> Choice:
    """The choice to carry out this step, with ``levers`` (``engine``: the rules the
    decider asks, for ``smooth``): the first choice a decide hook of a lever of one's own
    makes, else the library's levers' (see the module doc); then the carry hooks of the
    levers of one's own, in the registry's order."""
    for decide in levers.decides:
        own = decide(s.view)
        if own is not None:
            choice = own
            break
    else:
        choice = _navigate(choice, s, pitch, levers, engine)
    for carry in levers.carries:
        choice = carry(s.view, choice)
    return choice


def _set_piece(choice: Choice, s: Situation, pitch: HalfField, levers: Levers) -> Choice:
    f = s.frame
    if choice.kind == "shoot" and f.game_mode != THROW_IN:
        return choice
    if choice.point is not None:
        toward = choice.point
    elif choice.ball_to is not None:
        toward = pitch.centre(choice.ball_to)
    else:
        toward = pitch.goal_centre
    mate = set_piece_pass(s, pitch, levers, toward)
    if mate is None:  # no clear lane: the nearest teammate, as the game's own kick would
        mate = min(f.teammates, key=lambda p: math.hypot(p[0] - f.ball[0], p[1] - f.ball[1]),
                   default=None)
    if mate is None:
        return choice
    return Choice("pass", point=mate, rule="navigation: set piece", kb=choice.kb,
                  decision=choice.decision, note="our set piece: pass it on at once")


def _navigate(choice: Choice, s: Situation, pitch: HalfField, levers: Levers,
              engine: Any) -> Choice:
    if not levers.on:
        return choice
    v = s.view
    bx, by = v.ball_position
    if "set-piece" in levers.on and taking(s):
        return _set_piece(choice, s, pitch, levers)
    if not v.has_ball:
        if "pass" in levers.on and coming(s, levers.receive_reach):
            return Choice("hold", rule="navigation: receive", kb=choice.kb,
                          note="the ball rolls to our player: wait for it")
        if "race" in levers.on and choice.kind == "move" and any(
                math.hypot(r[0] - bx, r[1] - by) <= levers.contest_radius for r in v.rivals):
            choice = Choice("chase", rule="navigation: contested ball", kb=choice.kb,
                            note="a rival is near the ball: run straight at it")
        if "intercept" in levers.on and choice.kind in ("chase", "dribble", "shoot", "pass"):
            return replace(choice, kind="chase", point=meeting_point(s, levers),
                           note="run to where the ball is met")
        return choice
    aim = plain = shot_aim(pitch, v.keeper[1] if v.keeper is not None else None)
    beats = True
    if "keeper-shot" in levers.on and v.keeper is not None:
        found = best_shot((bx, by), shot_aims(pitch), [v.keeper], levers.shot)
        if found is not None:
            aim, outlook = found
            beats = outlook.reaches and outlook.margin >= levers.keeper_margin
        if choice.kind == "shoot":
            return replace(choice, point=aim)
    if "shoot" in levers.on and choice.kind != "shoot" and beats \
            and math.hypot(aim[0] - bx, aim[1] - by) <= levers.shot_range \
            and line_clear((bx, by), aim, v.rivals, levers.clearance):
        return Choice("shoot", point=aim, rule="navigation: shoot", kb=choice.kb,
                      note=f"a clear line within {levers.shot_range:g} m of the goal: shoot")
    if "pass" in levers.on and choice.kind in ("dribble", "shoot"):
        mate = pass_target(s, pitch, levers, plain)
        if mate is not None:
            return Choice("pass", point=mate, rule="navigation: pass", kb=choice.kb,
                          note="the way to the goal is blocked: pass to the free teammate")
    if "smooth" in levers.on and choice.kind == "dribble" and engine is not None \
            and choice.decision is not None:
        choice = _smoothed(choice, s, pitch, levers, engine, aim)
    if "evade" in levers.on and choice.kind == "dribble":
        near = [r for r in v.rivals if math.hypot(r[0] - bx, r[1] - by) <= levers.evade_radius]
        if near:
            target = choice.point if choice.point is not None else (
                pitch.centre(choice.ball_to) if choice.ball_to is not None
                else pitch.goal_centre)
            point = evasive_point((bx, by), target, near, speed=levers.dribble_speed,
                                  rival_speed=levers.rival_speed, safe=levers.evade_safe,
                                  horizon=levers.evade_horizon, length=pitch.length,
                                  half_width=pitch.width / 2)
            return replace(choice, point=point, ball_to=None,
                           note=f"carries the ball around a rival (toward home "
                                f"{choice.ball_to})")
    return choice

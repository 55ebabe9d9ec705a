"""The levers of the navigation policy: each one declared once, with its hook and its worlds.

The paper's fourth stage reads the continuous world as place homes and carries the
knowledge base's decisions out one home at a time (the ``paper`` mode, no lever).
A *lever* changes how a world is read or how a decision is made or carried out,
and keeps the knowledge base and its rules. Each lever has one **hook**:

``read``
    it changes the :class:`~etkb.policy.View` the decider reads;
``decide``
    it decides before the rules, or instead of them, or keeps a decision;
``carry``
    it changes how a :class:`~etkb.policy.Choice` is carried out.

and names the **worlds** that play it (``match``: the own match; ``rcss``: the
rcssserver client; ``football``: Google Research Football). A world plays the levers
of a mode that it has and refuses a lever asked for by name that it does not have.
Its parameters are the world's parameter record
(:class:`etkb.match.navigation.Navigation`, :class:`etkb.rcss.navigation.RcssNavigation`,
each with named presets, and :class:`etkb.football.navigation.Levers`).

:data:`MODES` are named sets of levers, defined here only. A lever of one's own is
one :func:`register` call (a test does it in a few lines): with a ``read``,
``decide`` or ``carry`` function, every world listed plays it, and ``etkb match
--lever``, ``etkb rcss play --lever`` and ``etkb football play --lever`` offer it.

This module imports nothing heavy: the command line reads it for ``--lever``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:
    from .choice import Choice, View

__all__ = ["Hook", "World", "WORLDS", "Lever", "LEVERS", "MODES", "register", "unregister",
           "lever_names", "mode_levers", "levers_for", "mode_of", "check_levers", "own_hooks"]

Hook = Literal["read", "decide", "carry"]
World = Literal["match", "rcss", "football"]
WORLDS: tuple[World, ...] = ("match", "rcss", "football")

ReadHook = Callable[["View"], "View"]
DecideHook = Callable[["View"], "Choice | None"]
CarryHook = Callable[["View", "Choice"], "Choice"]


@dataclass(frozen=True)
class Lever:
    """One lever: its name, its hook, what it does, and the worlds that play it.

    A lever of the library is carried out by each world's own code (``where``); a
    lever of one's own gives the function of its hook, which every world listed calls:
    ``read(view) -> view`` before the decider, ``decide(view) -> choice | None``
    before the rules (``None``: the rules decide), ``carry(view, choice) -> choice``
    after them.
    """

    name: str
    hook: Hook
    doc: str
    worlds: frozenset[World] = frozenset(WORLDS)
    where: str = ""
    """where a lever of the library is carried out (a module or class)"""
    read: ReadHook | None = None
    decide: DecideHook | None = None
    carry: CarryHook | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or not all(
                c.isalnum() or c == "-" for c in self.name):
            raise ValueError(f"name must be a word of letters, digits and '-', "
                             f"actual value: {self.name!r}")
        if self.hook not in ("read", "decide", "carry"):
            raise ValueError(f"hook must be one of read, decide, carry, actual value: "
                             f"{self.hook!r}")
        object.__setattr__(self, "worlds", frozenset(self.worlds))
        unknown = sorted(set(self.worlds) - set(WORLDS))
        if not self.worlds or unknown:
            raise ValueError(f"worlds must be among {', '.join(WORLDS)}, actual value: "
                             f"{sorted(self.worlds)}")
        given = [h for h in ("read", "decide", "carry") if getattr(self, h) is not None]
        if given and given != [self.hook]:
            raise ValueError(f"a {self.hook} lever gives its {self.hook} function only, "
                             f"actual value: {', '.join(given)}")

    @property
    def own(self) -> bool:
        """Whether the lever brings its own hook function (not one of the library's)."""
        return getattr(self, self.hook) is not None


LEVERS: dict[str, Lever] = {}
"""Every lever, by name, in the order ``docs/levers.md`` lists them."""


def register(lever: Lever) -> Lever:
    """Add ``lever`` to :data:`LEVERS` (a ``ValueError`` if its name is taken)."""
    if not isinstance(lever, Lever):
        raise ValueError(f"lever must be a Lever, actual value: {lever!r}")
    if lever.name in LEVERS or lever.name in MODES:
        raise ValueError(f"lever: the name {lever.name!r} is taken")
    LEVERS[lever.name] = lever
    return lever


def unregister(name: str) -> None:
    """Remove a lever of one's own (those of the library stay)."""
    lever = LEVERS.get(name)
    if lever is None or not lever.own:
        raise ValueError(f"name must be a lever registered with its own hook, actual value: "
                         f"{name!r}")
    del LEVERS[name]


_MATCH: frozenset[World] = frozenset({"match"})
_RCSS: frozenset[World] = frozenset({"rcss"})
_FOOTBALL: frozenset[World] = frozenset({"football"})

for _lever in (
    Lever("reading", "read",
          "the reading of a robot on the ball's home is kept while the robot stays on it, "
          "the ball stays in its home and possession does not change "
          "(etkb.control.StickyReading); it no longer flips between two neighbours from one "
          "tick to the next", where="etkb.control.StickyReading"),
    Lever("commit", "decide",
          "a decision is kept until it is carried out or no longer valid "
          "(etkb.policy.Commitment: a walk until the robot is in its home, a dribble until "
          "the ball is in its home, ending when its target fills, the ball leaves the home "
          "it was in, possession changes, or after commit_ticks); the knowledge base is asked "
          "again only then. The simulator client keeps every decision in every mode.",
          _MATCH, "etkb.match.navigation.NavigationDecider"),
    Lever("shoot", "decide",
          "the carrier shoots when the line from the ball to the shot's aim is clear of "
          "obstacles and a shot from there is likely to score: in the own match at least "
          "shot_chance by the match's own physics (ShotModel); in the simulator within "
          "shot_range of the most open point of the goal mouth; in the football game within "
          "shot_range of the shot's aim on a line no field player of theirs is near",
          where="NavigationDecider (match), etkb.rcss.navigation.navigate (rcss), "
                "etkb.football.navigation.navigate (football)"),
    Lever("geometry", "read",
          "occupancy from positions: a candidate home of the move is blocked when an "
          "obstacle stands within centre_radius of its centre or within path_radius of the "
          "line to it, as well as when an obstacle stands in it",
          _MATCH, "etkb.control.geometric_blocked"),
    Lever("contested", "decide",
          "a rival within contest_radius of the ball makes it contested: the carrier then "
          "shoots from contest_chance on (a tackle is near, so a lower chance beats keeping "
          "the ball)", _MATCH, "NavigationDecider"),
    Lever("evade", "carry",
          "a carrier with a rival within evade_radius of the ball carries it around the "
          "rival: the dribble keeps its target home, and its heading is the one nearest the "
          "target's on which a rival running at the ball stays out of tackling reach over "
          "the next evade_horizon ticks (etkb.control.evasive_point)",
          where="NavigationDecider (match), navigate (rcss and football)"),
    Lever("contested-rules", "read",
          "a rival within contest_radius of the ball makes the ball contested as a fact the "
          "knowledge base reads (View.contested): its contested rules, learned by the race "
          "model and added to the knowledge base when the match starts, then decide",
          _MATCH, "NavigationDecider"),
    Lever("on-ball", "read",
          "the carrier standing on the ball's home, unless it brought the ball there from a "
          "neighbour home, is read as on it (robot B ball B), every other agent's home but "
          "the ball's occupied, and the rules of the robot on the ball's home decide; where "
          "none gives a legal move the robot is read beside the ball",
          _MATCH, "etkb.match.sim.Match, NavigationDecider"),
    Lever("offball", "decide",
          "a robot off the ball whose walks go round a loop while the ball stays in its home "
          "waits where it is until its situation changes (the loop is counted in every mode)",
          _MATCH, "etkb.policy.EngineDecider"),
    Lever("background", "decide",
          "learning on a miss runs off the tick: the robot plays the safe move and the rule "
          "is stored learn_ticks ticks after the miss, whatever the machine's speed "
          "(the simulator client learns in the background in every mode)",
          _MATCH, "etkb.decide.learning.LearningDecider"),
    Lever("free-run", "decide",
          "where the straight way from the ball to the shot's aim (on the ball) or from the "
          "robot to the ball (off it) enters no home an obstacle stands in, the robot runs "
          "it straight instead of home by home; elsewhere the rules decide",
          _MATCH, "NavigationDecider"),
    Lever("unstick", "decide",
          "a carrier whose ball has gone less than 2 m in its last 10 ticks (the carry goes "
          "back and forth at a home's border) shoots from contest_chance on, on a clear line",
          _MATCH, "NavigationDecider"),
    Lever("passed", "decide",
          "a kept dribble (commit) ends once the ball is in a home of the rules' way beyond "
          "the dribble's own home (a smoothed line cut past that home, which the ball then "
          "never enters), and the rules decide again from there",
          _MATCH, "NavigationDecider"),
    Lever("metric-rules", "decide",
          "on a field other than the paper's 4 x 4 (which plays Tables 2-17) and with no rule "
          "file given, the knowledge base starts from the rules learned in the world's "
          "metric instead of the even-step grid's: value iteration with a step costing its "
          "length between home centres and each tie ordered so that the step closest to the "
          "straight line is tried first (etkb learn metric)",
          _MATCH, "etkb.match.metric.world_rules"),
    Lever("foresight", "read",
          "occupancy from where the rivals will be: an obstacle whose last step ran at the "
          "ball (a chaser) is read in each home that step, continued for the ticks the robot "
          "needs to reach the home (at most foresight_ticks), ends in, not in the home it is "
          "leaving; every other obstacle in the home it stands in",
          _MATCH, "NavigationDecider"),
    Lever("ahead", "carry",
          "the evasive carry (evade) tries the headings that go toward the goal, or across, "
          "before any that goes away from it (more than 90 degrees off the line from the "
          "ball to the goal)", _MATCH, "NavigationDecider"),
    Lever("race", "carry",
          "off the ball, with a rival near it (within contest_radius, or no farther from it "
          "than the robot plus contest_margin), a walk toward a home beside the ball becomes "
          "a run straight at where the robot meets the ball, when that way crosses no "
          "occupied home but the ball's (in the football game: a walk with a rival within "
          "contest_radius of the ball becomes a run at the ball)", _RCSS | _FOOTBALL,
          "navigate, etkb.rcss.act.Act (rcss); etkb.football.navigation.navigate"),
    Lever("intercept", "carry",
          "off the ball, a run at the ball goes to where the player meets it: the first step "
          "at which the ball's way (a loose ball rolling on, its speed kept roll_decay a "
          "step; a carried one going on at its speed) comes within the player's sprint of "
          "it, instead of a fixed few steps of the ball's motion ahead of it",
          _FOOTBALL, "etkb.football.navigation.navigate"),
    Lever("set-piece", "carry",
          "a set piece of ours (goal kick, free kick, corner, throw-in, penalty) whose taker "
          "the player is, is kicked at once: the rules' shot is shot (not from a throw-in), "
          "any other choice is carried out as a pass to the teammate with a clear lane whose "
          "way from the ball turns least from the choice's (the game itself waits for the taker, "
          "then kicks a short pass for it)",
          _FOOTBALL, "etkb.football.navigation.navigate"),
    Lever("blocked-shot", "carry",
          "the rules' own shot (the Shoot of a goal home) on a line a rival stands near "
          "becomes a carry at the goal's most open point until a line is clear",
          _RCSS, "navigate"),
    Lever("guard", "carry",
          "every command passes the guard last, so the robot never coasts into a home a "
          "rival holds (the ball's aside)", _RCSS, "etkb.rcss.guard"),
    Lever("smooth", "carry",
          "a dribble of the rules is carried out as a smoothed path: the rules' way from here "
          "is followed on (the ball's homes of the engine's next decisions, to the goal), and "
          "the ball is carried straight at the farthest of them a clear line reaches (the "
          "shot's aim when the way ends in a goal), instead of home by home; in the own match "
          "at the farthest centre of the way's homes, or point of the edge between two of "
          "them, that neither the ball's nor the robot's line passes an occupied home to "
          "reach (etkb.policy.way)",
          _FOOTBALL | _MATCH, "etkb.football.navigation.navigate, NavigationDecider (match)"),
    Lever("keeper-shot", "decide",
          "a shot is taken only where the ball beats the keeper to its path by the keeper "
          "model (etkb.control.keeper: the ball's roll against the keeper's reach, with the "
          "game's numbers), aimed at the point of the goal mouth the keeper is farthest from "
          "reaching", _FOOTBALL, "etkb.football.navigation.navigate"),
    Lever("pass", "carry",
          "a carrier whose way to the goal is blocked by a rival near the ball passes to the "
          "teammate with a clear lane from the ball and the clearest line to the goal (a "
          "lever of how a decision is carried out; a rule's own pass step, b>t, is carried "
          "out without it)", _FOOTBALL, "etkb.football.navigation.navigate"),
):
    LEVERS[_lever.name] = _lever

MODES: dict[str, frozenset[str]] = {
    "paper": frozenset(),
    "navigation": frozenset({"reading", "commit", "shoot", "evade", "offball", "background",
                             "race", "blocked-shot", "guard", "smooth", "pass", "unstick",
                             "passed", "metric-rules", "ahead"}),
}
"""The named modes: the paper-faithful reading (no lever) and the levers kept (each
world plays those of them it has)."""


def lever_names(world: World | None = None) -> tuple[str, ...]:
    """The levers of ``world`` (every lever without one), in :data:`LEVERS` order."""
    return tuple(n for n, lv in LEVERS.items() if world is None or world in lv.worlds)


def mode_levers(mode: str, world: World) -> frozenset[str]:
    """The levers ``world`` plays in the named ``mode``."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, actual value: {mode!r}")
    return frozenset(n for n in MODES[mode] if n in LEVERS and world in LEVERS[n].worlds)


def levers_for(world: World, mode: str = "paper", levers: Iterable[str] | None = None
               ) -> frozenset[str]:
    """The levers ``world`` plays: exactly ``levers`` when given, else the mode's.

    A lever given by name that ``world`` does not play is a ``ValueError`` naming it
    and the world's levers.
    """
    if world not in WORLDS:
        raise ValueError(f"world must be one of {', '.join(WORLDS)}, actual value: {world!r}")
    if levers is None:
        return mode_levers(mode, world)
    if isinstance(levers, str):
        raise ValueError(f"levers must be a collection of lever names, actual value: "
                         f"{levers!r}")
    chosen = frozenset(levers)
    check_levers(chosen, world)
    return chosen


def check_levers(levers: Iterable[str], world: World) -> None:
    """A ``ValueError`` naming every lever of ``levers`` that ``world`` does not play."""
    bad = sorted(n for n in levers if n not in LEVERS or world not in LEVERS[n].worlds)
    if bad:
        raise ValueError(f"levers must be among {', '.join(lever_names(world))} in the "
                         f"{world} world, actual value: {', '.join(bad)}")


def mode_of(levers: frozenset[str], world: World) -> str:
    """The named mode ``world`` plays with exactly ``levers``, or ``custom``."""
    for name in MODES:
        if mode_levers(name, world) == levers:
            return name
    return "custom"


def own_hooks(levers: Iterable[str], hook: Hook) -> list[Any]:
    """The hook functions of the levers of one's own among ``levers``, in registry order."""
    chosen = set(levers)
    return [getattr(lv, hook) for n, lv in LEVERS.items()
            if n in chosen and getattr(lv, hook) is not None]

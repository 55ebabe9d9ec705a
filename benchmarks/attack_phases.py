"""Where an attack's ticks go: the phases of the striker's attacks, kb and heuristic.

    python benchmarks/attack_phases.py --matches 60 --seed 7000 [--rivals zones ...] [--lever ...]
        [--rules FILE] [--field WxH]

plays ``--matches`` seeded matches of 200 ticks per line-up with the knowledge base
(``kb``) and the straight runner with the same levers (``heuristic``), in the
navigation mode (or with exactly the levers named), and prints per decider and
line-up, over the attacks that ended in a goal:

- ``touch``: ticks from the kick-off until the striker first has the ball;
- ``carry``: ticks the striker has the ball until the shot; ``flight``: the shot's
  ticks to the goal line;
- ``gain``: metres the ball went toward the goal line per carrying tick (the carrier's
  top speed is the dribble speed, 0.75 m/tick); ``speed``: metres the ball went per
  carrying tick, any way; ``detour``: the carry's path length over
  the straight distance from its start to the shot; ``turning``: the carrier's changes
  of heading over the carry, degrees; ``back``: carrying ticks the ball went back
  (away from the goal line, more than 0.1 m);
- ``slow``: carrying ticks the ball went less than half the dribble speed (turns,
  standing, steering round a home); ``held``: carrying ticks with a ``hold`` or a choice
  kept from an earlier tick (a commitment) whose ball barely moved;
- ``decisions``: fresh decisions per attack (choices not kept from an earlier tick);
- the shot's distance to the goal centre and its angle off the goal's axis (degrees);
- and over every finished attack: goals per attack and ticks per attack.

Tuning seeds only (7000 on); the docs' seeds (1000 on) are for the final tables.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from etkb.decide.learning import LearningDecider  # noqa: E402
from etkb.field import DEFAULT_FIELD, Field  # noqa: E402
from etkb.match.navigation import Navigation, navigation_mode  # noqa: E402
from etkb.match.play import SCENARIOS, build_deciders, config_rules, open_match_kb  # noqa: E402
from etkb.match.sim import Match, MatchConfig  # noqa: E402
from etkb.policy import Choice, View  # noqa: E402
from etkb.policy.rules import match_pitch  # noqa: E402

SLOW = 0.5
"""a carrying tick whose ball goes less than this fraction of the dribble speed is slow"""


class _Watch:
    """The striker's decider, with each tick's view and choice kept for the phase count."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.name = inner.name
        self.avoids_occupied = inner.avoids_occupied
        self.last: tuple[View, Choice, bool] | None = None

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def reset(self) -> None:
        self.inner.reset()

    def choose(self, view: View) -> Choice:
        kept = getattr(self.inner, "kept", 0)
        choice = self.inner.choose(view)
        self.last = (view, choice, getattr(self.inner, "kept", 0) > kept)
        return choice


@dataclass
class _Attack:
    ticks: int = 0
    touch: int | None = None
    carry: int = 0
    flight: int = 0
    slow: int = 0
    held: int = 0
    decisions: int = 0
    path: float = 0.0
    back: int = 0
    turn: float = 0.0
    heading: float | None = None
    start: tuple[float, float] | None = None
    shot: tuple[float, float] | None = None


@dataclass
class Phases:
    """The phases of one decider's goals in one line-up."""

    goals: list[_Attack] = field(default_factory=list)
    attacks: int = 0
    ticks: int = 0
    collisions: int = 0
    matches: int = 0

    def row(self, name: str, goal_x: float) -> list[str]:
        g = self.goals

        def mean(f: Any) -> float:
            return statistics.fmean(f(a) for a in g) if g else float("nan")

        def gain(a: _Attack) -> float:
            return (a.shot[0] - a.start[0]) / a.carry if a.carry and a.shot and a.start else 0.0

        def speed(a: _Attack) -> float:
            return a.path / a.carry if a.carry else 0.0

        def detour(a: _Attack) -> float:
            d = math.dist(a.start, a.shot) if a.start and a.shot else 0.0
            return a.path / d if d > 0 else 1.0

        def dist(a: _Attack) -> float:
            return math.dist(a.shot, (goal_x, 0.0)) if a.shot else 0.0

        def angle(a: _Attack) -> float:
            return abs(math.degrees(math.atan2(a.shot[1], goal_x - a.shot[0]))) if a.shot else 0.0

        def total(a: _Attack) -> int:
            return a.ticks

        return [name, f"{self.goals_per_match:.2f}", f"{len(g) / max(self.attacks, 1):.3f}",
                f"{self.ticks / max(self.attacks, 1):.1f}", f"{mean(total):.1f}",
                f"{mean(lambda a: a.touch or 0):.1f}", f"{mean(lambda a: a.carry):.1f}",
                f"{mean(lambda a: a.flight):.1f}", f"{mean(gain):.2f}", f"{mean(speed):.2f}",
                f"{mean(detour):.2f}", f"{mean(lambda a: a.turn):.0f}",
                f"{mean(lambda a: a.back):.1f}",
                f"{mean(lambda a: a.slow):.1f}", f"{mean(lambda a: a.held):.1f}",
                f"{mean(lambda a: a.decisions):.1f}", f"{mean(dist):.1f}", f"{mean(angle):.0f}",
                str(self.collisions)]

    @property
    def goals_per_match(self) -> float:
        return len(self.goals) / max(self.matches, 1)


HEADER = ["decider", "goals/match", "goals/attack", "ticks/attack", "ticks to goal", "touch",
          "carry", "flight", "gain m/tick", "speed m/tick", "detour", "turning °", "back", "slow",
          "held", "decisions", "shot dist m", "shot angle °", "collisions"]


def play(kind: str, line_up: str, nav: Navigation, matches: int, seed: int,
         rules: Path | None = None, field: Field = DEFAULT_FIELD) -> Phases:
    """``matches`` seeded matches of ``kind`` against ``line_up`` on ``field``'s homes,
    their goals' phases (the knowledge base filled from ``rules``, the field's default
    without)."""
    config = MatchConfig(ticks=200, rivals=SCENARIOS[line_up], navigation=nav,
                         pitch=match_pitch(field))
    sp = config.physics
    out = Phases(matches=matches)
    with tempfile.TemporaryDirectory() as tmp:
        source: Any = None
        kb = None
        if kind == "kb":
            kb = open_match_kb(Path(tmp) / "kb.sqlite", config_rules(config, rules),
                               config.pitch.grid,
                               situations=config.situations)
            source = LearningDecider(kb, defer=nav.learn_defer)
        for k in range(matches):
            deciders = build_deciders(kind, config=config, seed=seed + k, source=source)
            watch = _Watch(deciders[0])
            deciders[0] = watch
            learning = source if isinstance(source, LearningDecider) and source.defer else None
            match = Match(deciders, seed=seed + k, config=config, record=False,
                          on_tick=learning.advance if learning is not None else None)
            attack, shot_tick = _Attack(), None
            for _ in range(config.ticks):
                number, goals = match.attack, match.goals
                match.step()
                assert watch.last is not None
                view, choice, kept = watch.last
                bx0, by0 = view.ball_position  # after the kick-off of the tick
                attack.ticks += 1
                if not kept and choice.kind not in ("shoot", "hold"):
                    attack.decisions += 1
                if view.has_ball:
                    if attack.touch is None:
                        attack.touch, attack.start = attack.ticks - 1, (bx0, by0)
                    if choice.kind == "shoot":
                        attack.shot, shot_tick = (bx0, by0), attack.ticks
                    else:
                        attack.carry += 1
                        moved = math.dist((bx0, by0), (match.ball.x, match.ball.y))
                        attack.path += moved
                        me = match.ours[0]
                        step = (me.x - view.position[0], me.y - view.position[1])
                        if match.ball.x < bx0 - 0.1:
                            attack.back += 1
                        if attack.heading is not None and math.hypot(*step) > 1e-6:
                            turn = math.atan2(step[1], step[0]) - attack.heading
                            attack.turn += abs(math.degrees(
                                math.atan2(math.sin(turn), math.cos(turn))))
                        if math.hypot(*step) > 1e-6:
                            attack.heading = math.atan2(step[1], step[0])
                        if moved < SLOW * sp.dribble_speed:
                            attack.slow += 1
                            if choice.kind == "hold" or kept:
                                attack.held += 1
                if match.attack != number:  # the attack ended this tick
                    if match.goals != goals:
                        if shot_tick is not None:
                            attack.flight = attack.ticks - shot_tick
                        out.goals.append(attack)
                    out.attacks += 1
                    out.ticks += attack.ticks
                    attack, shot_tick = _Attack(), None
            out.collisions += match.collisions
        if isinstance(source, LearningDecider):
            if source.defer:
                source.settle()
            source.close()
        if kb is not None:
            kb.close()
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--matches", type=int, default=60)
    ap.add_argument("--seed", type=int, default=7000)
    ap.add_argument("--rivals", action="append", choices=sorted(SCENARIOS))
    ap.add_argument("--decider", action="append", choices=("kb", "heuristic"))
    ap.add_argument("--lever", action="append", help="exactly these levers (default: the mode's)")
    ap.add_argument("--rules", type=Path, default=None,
                    help="the knowledge base's rule file (default: the field's)")
    ap.add_argument("--field", default="4x4", help="the place homes, WxH (default: 4x4)")
    args = ap.parse_args(argv)
    width, height = (int(v) for v in args.field.lower().split("x"))
    field = Field(width, height)
    nav = navigation_mode("navigation", args.lever)
    goal_x = MatchConfig().pitch.length
    print(f"{args.matches} matches from seed {args.seed}, 200 ticks, levers: "
          f"{', '.join(sorted(nav.levers))}; field {args.field}, rules: "
          f"{args.rules or 'the field default'}; per goal (means) unless said")
    print("| line-up | " + " | ".join(HEADER) + " |")
    print("| --- " * (len(HEADER) + 1) + "|")
    for line_up in args.rivals or ["zones", "mixed", "press"]:
        for kind in args.decider or ["kb", "heuristic"]:
            phases = play(kind, line_up, nav, args.matches, args.seed, args.rules, field)
            print(f"| {line_up} | " + " | ".join(phases.row(kind, goal_x)) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

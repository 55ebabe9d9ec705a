"""What a world gives the policy, and the policy played on any world that gives it.

A world is anything with a robot of ours, a ball and a half field: the own match
(:mod:`etkb.match`), the rcssserver client (:mod:`etkb.rcss`), a game of another
simulator, or a few lines of a test. It implements :class:`World`:

- ``pitch``: the field's geometry (:class:`~etkb.mapping.geometry.HalfField`, metres,
  the attacked goal at ``x = pitch.length``) and, as ``pitch.grid``, the field of
  place homes the knowledge base reasons in;
- :meth:`World.scene`: where the robot, the ball, the teammates, the rivals and
  the rival keeper are, and who has the ball (a :class:`Scene`);
- the commands it accepts: :meth:`World.walk_to`, :meth:`World.dribble_to` and
  :meth:`World.shoot_at` a point, :meth:`World.pass_to` a teammate,
  :meth:`World.hold`. One command a tick; the world moves the robot as its own
  physics says.

:class:`PolicyPlayer` is the policy on such a world: each tick it reads the scene
into a :class:`~etkb.policy.View` (the place homes of the robot, the ball and the
other agents, the robot on the ball's home read beside it as
:func:`etkb.control.read_robot_home` says), asks its decider, keeps the choice as a
:class:`~etkb.policy.Commitment` under the world's :class:`~etkb.policy.CommitmentRules`,
and carries it out as one command: a walk to the target home's centre, stepping
around occupied homes; a dribble toward the target home's centre (or the choice's
point); a shot at the choice's point or inside the far post from the keeper
(:func:`etkb.control.shot_aim`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, Protocol

from ..control import BallTrack, cell_of, onto, read_robot_home, shot_aim, steer, target_point
from ..mapping.geometry import HalfField
from .choice import Choice, Decider, View
from .commitment import COMMITMENTS, Commitment, CommitmentRules

__all__ = ["Point", "Scene", "World", "PolicyPlayer"]

Point = tuple[float, float]


@dataclass(frozen=True, slots=True)
class Scene:
    """A world at the start of a tick, in metres (the half field's frame)."""

    robot: Point
    """our robot's position"""
    ball: Point
    """the ball's position"""
    possession: Literal["robot", "mate", "rival", "none"]
    """who has the ball: our robot, a teammate, a rival, or no one"""
    mates: tuple[Point, ...] = ()
    """our other robots' positions"""
    rivals: tuple[Point, ...] = ()
    """the rivals other than the keeper"""
    keeper: Point | None = None
    """the rival keeper, if there is one"""

    @property
    def has_ball(self) -> bool:
        return self.possession == "robot"


class World(Protocol):
    """What a world gives the policy (see the module doc)."""

    pitch: HalfField

    def scene(self) -> Scene:
        """Where everyone is now."""
        ...

    def walk_to(self, point: Point) -> None:
        """Run toward ``point`` this tick (without the ball)."""
        ...

    def dribble_to(self, point: Point) -> None:
        """Carry the ball toward ``point`` this tick."""
        ...

    def shoot_at(self, point: Point) -> None:
        """Kick the ball at ``point`` (a point of the goal mouth)."""
        ...

    def pass_to(self, mate: int) -> None:
        """Pass the ball to teammate ``mate`` (an index of :attr:`Scene.mates`)."""
        ...

    def hold(self) -> None:
        """Stay this tick."""
        ...


class PolicyPlayer:
    """The policy played on a :class:`World`: read, decide, keep, carry out (module doc).

    ``step`` is the distance the robot covers in a tick, metres (the waypoint of a
    walk around an occupied home is one such step ahead); ``keeper_occupies``: the
    keeper's home counts as occupied, as the paper's obstacles do not by default.
    """

    def __init__(self, decider: Decider, pitch: HalfField, *,
                 commitment: CommitmentRules = COMMITMENTS["match"], step: float = 1.0,
                 keeper_occupies: bool = False) -> None:
        if not isinstance(pitch, HalfField):
            raise ValueError(f"pitch must be a HalfField, actual value: {pitch!r}")
        if not isinstance(step, int | float) or isinstance(step, bool) or not step > 0:
            raise ValueError(f"step must be a number > 0, actual value: {step!r}")
        self.decider = decider
        self.pitch = pitch
        self.field = pitch.grid
        self.centres = [pitch.centre(h) for h in self.field.homes]
        self.rules = commitment
        self.step = float(step)
        self.keeper_occupies = keeper_occupies
        self.track = BallTrack()
        self.tick = 0
        self.kept: Commitment | None = None
        self.choices: list[Choice] = []
        """every choice carried out, one a tick"""

    def reset(self) -> None:
        """A new attack: no kept decision, no ball history, the decider's forgotten."""
        self.track.reset()
        self.kept = None
        self.decider.reset()

    def view(self, scene: Scene) -> View:
        """The scene read as the knowledge base reads a world."""
        def home(x: float, y: float) -> int:
            return cell_of(self.pitch, *onto(self.pitch, x, y))

        ball_home = home(*scene.ball)
        self.track.update(ball_home)
        robot = home(*scene.robot)
        if robot == ball_home:
            robot = read_robot_home(self.field, self.centres, ball_home, x=scene.robot[0],
                                    y=scene.robot[1], carrier=scene.has_ball,
                                    ball_from=self.track.came_from)
        others = list(scene.mates) + list(scene.rivals)
        if self.keeper_occupies and scene.keeper is not None:
            others.append(scene.keeper)
        occupied = tuple(sorted({h for h in (home(*p) for p in others)
                                 if h != robot and h != ball_home}))
        return View(robot, ball_home, occupied, scene.robot, scene.ball, scene.has_ball,
                    tuple(others), tuple(scene.rivals), scene.keeper)

    def play(self, world: World) -> Choice:
        """One tick on ``world``: the choice carried out (a command sent)."""
        self.tick += 1
        scene = world.scene()
        view = self.view(scene)
        choice = self._decide(view, scene)
        self._carry_out(world, choice, view, scene)
        self.choices.append(choice)
        return choice

    def _decide(self, view: View, scene: Scene) -> Choice:
        if self.kept is not None:
            why = self.kept.over(self.tick, self.rules, robot=view.robot,
                                 robot_home=cell_of(self.pitch, *scene.robot), ball=view.ball,
                                 has_ball=view.has_ball, taken=view.occupied,
                                 ball_dist=math.dist(scene.robot, scene.ball))
            if why is None:
                return self.kept.choice
            self.kept = None
        choice = self.decider.choose(view)
        if choice.kind in ("move", "dribble") and not choice.safe:
            self.kept = Commitment(choice, self.tick, view.robot, view.ball, view.occupied,
                                   has_ball=view.has_ball)
        return choice

    def _carry_out(self, world: World, choice: Choice, view: View, scene: Scene) -> None:
        if choice.kind == "hold":
            world.hold()
        elif choice.kind == "move" and choice.robot_to is not None:
            world.walk_to(self._waypoint(scene.robot, target_point(self.centres, choice.robot_to),
                                         view.occupied))
        elif choice.kind == "chase" or not scene.has_ball:
            world.walk_to(choice.point if choice.point is not None else scene.ball)
        elif choice.kind == "shoot":
            keeper_y = scene.keeper[1] if scene.keeper is not None else None
            world.shoot_at(choice.point if choice.point is not None
                           else shot_aim(self.pitch, keeper_y))
        else:
            world.dribble_to(target_point(self.centres, choice.ball_to, choice.point))

    def _waypoint(self, at: Point, to: Point, occupied: Sequence[int]) -> Point:
        """``to``, or a step toward it that enters no occupied home."""
        if not self.decider.avoids_occupied or not occupied:
            return to
        dx, dy = to[0] - at[0], to[1] - at[1]
        d = math.hypot(dx, dy)
        if d <= self.step:
            return to
        ahead = (at[0] + dx / d * self.step, at[1] + dy / d * self.step)
        here, there = cell_of(self.pitch, *at), cell_of(self.pitch, *ahead)
        if there == here or there not in occupied:
            return to
        return steer(self.pitch, at[0], at[1], to[0], to[1], self.step, here,
                     frozenset(occupied))

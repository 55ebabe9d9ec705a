"""A world in a few lines plays the policy: the adapter interface is all it needs."""

from __future__ import annotations

import math

from etkb.mapping.geometry import RCSS
from etkb.policy import EngineDecider, PolicyPlayer, Scene, StraightDecider
from etkb.policy.rules import match_engine


class Corridor:
    """A toy world: the robot moves 1 m a tick, takes the ball within 1 m, and a shot
    from within 20 m of the goal centre scores; one rival stands still."""

    pitch = RCSS

    def __init__(self, rival: tuple[float, float]) -> None:
        self.robot, self.ball, self.rival = (10.0, 0.0), (14.0, 0.0), rival
        self.goal = False
        self.commands: list[str] = []

    def scene(self) -> Scene:
        near = math.dist(self.robot, self.ball) <= 1.0
        return Scene(self.robot, self.ball, "robot" if near else "none", rivals=(self.rival,),
                     keeper=(51.5, 0.0))

    def _toward(self, p: tuple[float, float]) -> tuple[float, float]:
        d = math.dist(self.robot, p)
        k = min(1.0, d) / d if d else 0.0
        return (self.robot[0] + (p[0] - self.robot[0]) * k,
                self.robot[1] + (p[1] - self.robot[1]) * k)

    def walk_to(self, point: tuple[float, float]) -> None:
        self.commands.append("walk")
        self.robot = self._toward(point)

    def dribble_to(self, point: tuple[float, float]) -> None:
        self.commands.append("dribble")
        self.robot = self._toward(point)
        self.ball = self._toward(point)

    def shoot_at(self, point: tuple[float, float]) -> None:
        self.commands.append("shoot")
        self.goal = math.dist(self.ball, (RCSS.length, 0.0)) <= 20.0

    def pass_to(self, mate: int) -> None:  # no teammates here
        raise AssertionError("no teammate to pass to")

    def hold(self) -> None:
        self.commands.append("hold")


def _play(world: Corridor, player: PolicyPlayer, ticks: int = 200) -> None:
    for _ in range(ticks):
        if "shoot" in world.commands:
            return
        player.play(world)


def test_the_knowledge_base_plays_a_world_of_a_few_lines_and_scores_around_a_rival():
    world = Corridor(rival=(30.0, 0.0))
    player = PolicyPlayer(EngineDecider(match_engine(RCSS.grid)), RCSS)
    _play(world, player)
    assert world.goal and world.commands[-1] == "shoot"
    assert {"walk", "dribble"} <= set(world.commands)
    # the rules' walk goes home by home and keeps each decision until it is carried out
    assert any(c.kind == "dribble" and c.ball_to is not None for c in player.choices)
    assert len({id(c) for c in player.choices}) < len(player.choices)


def test_the_straight_runner_plays_the_same_world_through_the_same_interface():
    world = Corridor(rival=(30.0, 20.0))
    _play(world, PolicyPlayer(StraightDecider(RCSS.grid, RCSS.goal_centre), RCSS))
    assert world.goal and world.commands[0] == "walk" and "dribble" in world.commands

"""Will a shot beat the keeper? The ball's roll against the keeper's reach, cycle by cycle.

A shot is worth taking when the ball reaches the goal line before the keeper can
reach its path, not when the goal is near and the line looks clear. This module is
that test, in pure geometry and physics, for any world whose ball slows by a factor
each step and whose keeper runs at a top speed and catches within a reach (the
simulator's ``server_param`` and ``player_type`` give all of them,
:meth:`ShotPhysics.from_server`; the own match can give its own).

The model, for a ball kicked at ``ball_speed`` toward ``aim`` on the goal line:

- after ``t`` steps the ball has rolled ``ball_speed * (1 - decay**t) / (1 - decay)``
  along the line of the shot, so it crosses the goal line at the first ``t`` where
  that reaches the distance to ``aim`` (and never, if ``ball_speed / (1 - decay)``
  falls short);
- the keeper sees the kick ``reaction`` steps late, then runs straight at the
  ball's place at ``keeper_speed`` and catches within ``catch_reach``: by step ``t``
  it covers ``catch_reach + keeper_speed * max(0, t - reaction)``;
- the shot's **margin** is the least, over the steps before the ball crosses, of
  the keeper's distance to the ball less what it covers by then. A positive margin
  means the keeper cannot reach the ball's path in time, whatever way it runs.

The model flatters the keeper (it runs at top speed from the first step, in the
best direction, and the ball is caught anywhere, not only inside its penalty area),
so a shot it allows is a shot the keeper cannot stop on this model's physics.

>>> p = ShotPhysics()
>>> far = shot_margin((30.0, 0.0), (52.5, 6.0), (51.5, 0.0), p)   # 22 m: the keeper gets there
>>> far.reaches and far.margin < 0
True
>>> near = shot_margin((45.0, -5.0), (52.5, -6.0), (51.5, 3.0), p)  # 8 m to the far post
>>> near.reaches and near.margin > 0, near.cycles
(True, 3)
>>> shot_margin((0.0, 0.0), (52.5, 0.0), (51.5, 0.0), p).reaches  # it stops short
False
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ..validate import number, whole

__all__ = ["ShotPhysics", "ShotOutlook", "shot_margin", "best_shot"]


@dataclass(frozen=True)
class ShotPhysics:
    """The numbers of the model; the defaults are rcssserver 19's default player type."""

    ball_speed: float = 2.7
    """the ball's speed right after the kick, per step (``ball_accel_max``)"""
    ball_decay: float = 0.94
    """the ball's speed is multiplied by this every step (``ball_decay``)"""
    keeper_speed: float = 1.0
    """the keeper's top speed per step: ``dash_power_rate * max_power / (1 - player_decay)``
    of its type, at most ``player_speed_max``"""
    catch_reach: float = math.hypot(1.2, 0.5)
    """how far from its body the keeper catches: the far corner of the catchable area
    (``catchable_area_l`` long, ``catchable_area_w`` wide)"""
    reaction: int = 1
    """steps before the keeper moves (it sees the kick a step after it)"""

    def __post_init__(self) -> None:
        for name in ("ball_speed", "keeper_speed", "catch_reach"):
            number(getattr(self, name), name, low=0, finite=True)
        number(self.ball_decay, "ball_decay", low=0, high=1, high_open=True)
        whole(self.reaction, "reaction", low=0, high=100)

    @classmethod
    def from_server(cls, server_param: Mapping[str, object],
                    keeper_type: Mapping[str, object] | None = None,
                    ball_speed: float | None = None) -> ShotPhysics:
        """The numbers rcssserver reports (``server_param``, the keeper's ``player_type``),
        each the default where it did not say; ``ball_speed`` the kick's (at most the
        server's ``ball_accel_max`` and ``ball_speed_max``)."""
        t = keeper_type or {}

        def num(name: str, default: float, where: Mapping[str, object] = server_param
                ) -> float:
            v = where.get(name, server_param.get(name, default))
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                return default
            return float(v)

        top = min(num("ball_accel_max", 2.7), num("ball_speed_max", 3.0))
        speed = top if ball_speed is None else min(max(ball_speed, 0.0), top)
        decay = num("ball_decay", 0.94)
        run = num("dash_power_rate", 0.006, t) * num("maxpower", 100.0) \
            / max(1.0 - num("player_decay", 0.4, t), 1e-6)
        keeper = min(run, num("player_speed_max", 1.05, t))
        reach = math.hypot(num("catchable_area_l", 1.2), num("catchable_area_w", 1.0) / 2)
        return cls(speed, min(max(decay, 0.0), 0.999), max(keeper, 0.0), max(reach, 0.0))


@dataclass(frozen=True)
class ShotOutlook:
    """What :func:`shot_margin` found."""

    reaches: bool
    """the ball gets to the goal line at all"""
    cycles: int
    """steps until it crosses the line (0 when it does not reach it)"""
    margin: float
    """metres the keeper stays short of the ball's path at its nearest (negative: it
    gets there; ``-inf`` when the ball does not reach the line)"""

    @property
    def beats_keeper(self) -> bool:
        """True when the ball reaches the line and the keeper cannot reach its path."""
        return self.reaches and self.margin > 0


MAX_STEPS = 200
"""A roll longer than this many steps is taken as not reaching the line"""


def shot_margin(ball: tuple[float, float], aim: tuple[float, float],
                keeper: tuple[float, float], physics: ShotPhysics) -> ShotOutlook:
    """The outlook of a shot from ``ball`` at ``aim`` (a point of the goal line) against a
    keeper at ``keeper`` (see the module doc). Bounded: at most :data:`MAX_STEPS` steps."""
    bx, by = ball
    dx, dy = aim[0] - bx, aim[1] - by
    dist = math.hypot(dx, dy)
    if dist < 1e-9:
        return ShotOutlook(True, 0, math.inf)
    ux, uy = dx / dist, dy / dist
    v, decay = physics.ball_speed, physics.ball_decay
    if v <= 0 or v / (1 - decay) <= dist:
        return ShotOutlook(False, 0, -math.inf)
    kx, ky = keeper
    margin = math.inf
    rolled = 0.0
    speed = v
    for t in range(1, MAX_STEPS + 1):
        rolled = min(rolled + speed, dist)
        speed *= decay
        px, py = bx + ux * rolled, by + uy * rolled
        covered = physics.catch_reach + physics.keeper_speed * max(0, t - physics.reaction)
        margin = min(margin, math.hypot(px - kx, py - ky) - covered)
        if rolled >= dist:
            return ShotOutlook(True, t, margin)
    return ShotOutlook(False, 0, -math.inf)


def best_shot(ball: tuple[float, float], aims: Sequence[tuple[float, float]],
              keepers: Sequence[tuple[float, float]], physics: ShotPhysics
              ) -> tuple[tuple[float, float], ShotOutlook] | None:
    """The aim of ``aims`` with the largest margin against every keeper of ``keepers``
    (the first on a tie), and its outlook; None when ``aims`` is empty.

    >>> aims = [(52.5, y) for y in (0.0, -6.0, 6.0)]
    >>> aim, outlook = best_shot((45.0, -5.0), aims, [(51.5, 3.0)], ShotPhysics())
    >>> aim, outlook.beats_keeper
    ((52.5, -6.0), True)
    """
    best: tuple[tuple[float, float], ShotOutlook] | None = None
    for aim in aims:
        outs = [shot_margin(ball, aim, k, physics) for k in keepers]
        worst = min(outs, key=lambda o: o.margin) if outs else shot_margin(
            ball, aim, (math.inf, math.inf), physics)
        if best is None or worst.margin > best[1].margin:
            best = (aim, worst)
    return best

"""The runner's clients against a scripted server: one list of datagrams per step.

The trainer and the player are etkb's own classes, with every datagram of a step
parsed and handed to them as the real transport does (a malformed one counted and
dropped); their commands are kept instead of sent. The messages are written from
the protocol: upstream's coach serializer (``serializercoachstdv14.cpp``) for
``see_global``, its referee's play modes for ``hear``.
"""

from __future__ import annotations

from typing import Any

from etkb.mapping.geometry import RCSS
from etkb.mapping.grid import GridMapper
from etkb.rcss import protocol as P
from etkb.rcss.deciders import build_decider
from etkb.rcss.player import Player
from etkb.rcss.runner import TEAM, RunResult, Scenario, _Game
from etkb.rcss.trainer import Trainer


class Sent:
    """A connection that keeps what the client sends."""

    def __init__(self) -> None:
        self.sent: list[str] = []
        self.malformed = 0
        self.last_malformed = ""
        self.errors: list[tuple[str, str]] = []
        self.warnings: list[tuple[str, str]] = []

    def send(self, text: str) -> None:
        self.sent.append(text)

    def close(self) -> None:
        pass


def scripted(client: Any, steps: list[list[bytes | str]]) -> Any:
    """``client`` reading ``steps`` (each step's datagrams, its think implied)."""
    client.conn.close()
    client.conn = Sent()
    it = iter(steps)

    def pump(timeout: float) -> bool:
        if client.think_pending:
            return True
        datagrams = next(it, None)
        if datagrams is None:
            return False
        for d in datagrams:
            try:
                msg = P.parse(d)
            except P.ProtocolError as exc:
                client.conn.malformed += 1
                client.conn.last_malformed = str(exc)
                continue
            client.handle(msg)
        client.think_pending = True
        return True

    client.pump = pump
    return client


def see_global(t: int, ball: tuple[float, float], me: tuple[float, float, float],
               *others: str) -> str:
    """A trainer's ``see_global`` (the left team's frame): the ball, our player 1, others."""
    return (f"(see_global {t} ((g l) -52.5 0) ((g r) 52.5 0) ((b) {ball[0]} {ball[1]} 0 0)"
            f' ((p "{TEAM}" 1) {me[0]} {me[1]} 0 0 {me[2]} 0)' + "".join(" " + o for o in others)
            + ")")


def referee(t: int, call: str) -> str:
    return f"(hear referee {t} {call})"


def game(trainer_steps: list[list[bytes | str]], *, side: str = "l",
         player_steps: list[list[bytes | str]] | None = None, **scenario: Any
         ) -> tuple[_Game, Trainer, Player]:
    """A runner's game (the straight decider) over the scripted steps."""
    trainer = scripted(Trainer(port=6001), trainer_steps)
    player = scripted(Player(TEAM), player_steps or [[] for _ in trainer_steps])
    player.state.side, player.state.unum = side, 1
    decider, _ = build_decider("straight", RCSS)
    run = RunResult(Scenario(decider="straight", **scenario))
    g = _Game(run.scenario, trainer, player, [], decider, GridMapper(RCSS, outside="clip"),
              RCSS, run, False)
    return g, trainer, player


def attack(*events: list[str], others: tuple[str, ...] = (),
           ball: tuple[float, float] = (30.0, 0.0),
           me: tuple[float, float, float] = (20.0, 5.0, 0.0)) -> list[list[bytes | str]]:
    """The trainer's steps of one episode: before the placement, play_on, then one step per
    entry of ``events`` (the referee's calls of that step), the world unchanged (in the
    left frame: for a right-side player give it as the server would)."""
    steps: list[list[bytes | str]] = [[see_global(0, ball, me, *others)],
                                      [referee(1, "play_on"), see_global(1, ball, me, *others)]]
    for i, calls in enumerate(events, start=2):
        steps.append([*(referee(i, c) for c in calls), see_global(i, ball, me, *others)])
    return steps

"""The trainer (offline coach): the scenario's hand on the field.

It connects to the trainer port (6001 by default; the server must run with
``server::coach=true``), turns on ``(eye on)`` so that it gets ``see_global`` every
step and a ``(think)`` to answer in synch mode, and places the ball and players
with ``move``, restores stamina with ``recover`` and sets the play mode with
``change_mode``. Global coordinates are the left team's frame (see ``docs/rcss.md``).

The trainer's ``move`` of a player takes ``x y body vx vy``; the ball's ``x y dir vx vy``
(four numbers for the ball are refused as ``illegal_command_form``).
"""

from __future__ import annotations

import math

from .protocol import ErrorReply, Hear, Init, Message, Ok, SeeGlobal, Think
from .transport import Connection, await_think

__all__ = ["Trainer"]


def _num(value: float, name: str) -> str:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, actual value: {value!r}")
    return f"{float(value):.4f}".rstrip("0").rstrip(".")


class Trainer:
    """One trainer connection (synch mode: answer each ``think`` with :meth:`done`)."""

    def __init__(self, *, host: str = "127.0.0.1", port: int = 6001, version: int = 15,
                 record: bool = False) -> None:
        from .player import check_version

        self.version = check_version(version)
        self.conn = Connection(host, port, name="trainer", record=record)
        self.world: SeeGlobal | None = None
        self.hears: list[Hear] = []
        """the referee's and the players' words since the last :meth:`done`"""
        self.play_mode = "before_kick_off"
        self.think_pending = False
        self._queue: list[str] = []

    def connect(self, timeout: float = 5.0) -> None:
        """``(init (version V))``, then ``(eye on)`` and ``(ear on)``, each acknowledged."""
        self.conn.send(f"(init (version {self.version}))")
        reply = self.conn.wait_for(lambda m: isinstance(m, Init | ErrorReply), timeout,
                                   also=self.handle)
        if isinstance(reply, ErrorReply):
            raise ConnectionError(f"the server refused the trainer: {reply.text} (is "
                                  f"server::coach=true set, and no other trainer connected?)")
        for what in ("eye", "ear"):
            self.conn.send(f"({what} on)")
            self.conn.wait_for(lambda m, w=what: isinstance(m, Ok) and m.command == w,  # type: ignore[misc]
                               timeout, also=self.handle)

    def handle(self, msg: Message) -> None:
        """Keep what a message says."""
        if isinstance(msg, SeeGlobal):
            self.world = msg
        elif isinstance(msg, Think):
            self.think_pending = True
        elif isinstance(msg, Hear):
            self.hears.append(msg)
            if msg.mode is not None and not msg.message.startswith(("goal_", "yellow_",
                                                                    "red_")):
                self.play_mode = msg.mode

    def pump(self, timeout: float) -> bool:
        """Read until a ``think`` is pending or ``timeout`` s pass; True if pending."""
        if self.think_pending:
            return True
        if not await_think(self.conn, self.handle, timeout):
            return False
        self.think_pending = True
        return True

    # -- commands (queued, sent by done) -------------------------------------------

    def move_ball(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0) -> None:
        """Put the ball at ``(x, y)`` with velocity ``(vx, vy)``."""
        # The ball's move takes x y [dir [vx vy]]: the direction is there, unused.
        self._queue.append(f"(move (ball) {_num(x, 'x')} {_num(y, 'y')} 0 "
                           f"{_num(vx, 'vx')} {_num(vy, 'vy')})")

    def move_player(self, team: str, unum: int, x: float, y: float, body: float = 0.0) -> None:
        """Put a player at ``(x, y)`` facing ``body`` degrees, at rest."""
        from .player import check_team

        check_team(team)
        if isinstance(unum, bool) or not isinstance(unum, int) or not 1 <= unum <= 11:
            raise ValueError(f"unum must be a uniform number 1..11, actual value: {unum!r}")
        self._queue.append(f"(move (player {team} {unum}) {_num(x, 'x')} {_num(y, 'y')} "
                           f"{_num(body, 'body')} 0 0)")

    def recover(self) -> None:
        """Restore every player's stamina, effort and recovery."""
        self._queue.append("(recover)")

    def change_mode(self, mode: str) -> None:
        """Set the play mode (``play_on``, ``before_kick_off``...)."""
        from .protocol import PLAY_MODES

        if mode not in PLAY_MODES:
            raise ValueError(f"mode must be a play mode of the server, actual value: {mode!r}")
        self._queue.append(f"(change_mode {mode})")

    def send_now(self) -> None:
        """Send the queued commands without ending the step."""
        for text in self._queue:
            self.conn.send(text)
        self._queue.clear()

    def done(self) -> None:
        """Send the queued commands, then ``(done)``; forget the hears of this step."""
        self.send_now()
        self.conn.send("(done)")
        self.think_pending = False
        self.hears.clear()

    def bye(self) -> None:
        """Close the connection (the server answers a trainer's ``bye`` with an error,
        so none is sent; the server frees the trainer slot when its socket goes quiet
        only at its end, which is fine for one scenario per server run)."""
        self.conn.close()

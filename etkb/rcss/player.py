"""A player client in synch mode: connect, keep what the server says, answer ``think``.

The player does not decide anything itself: whoever drives it (the scenario
runner, a rival's loop) reads :attr:`Player.body`, :attr:`Player.see` and
:attr:`Player.play_mode`, queues commands with :meth:`Player.command`, and calls
:meth:`Player.done` once per ``(think)``, which sends the queued commands and then
``(done)`` (synch mode: the server steps as soon as every client has said ``done``).

Protocol versions 15 to 19 are accepted. From version 18 on the server is always
in ``synch_see`` (it says ``(ok synch_see)`` unasked); before that the player asks
for it, so that it gets one ``see`` per cycle, before that cycle's ``think``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .protocol import (
    ChangePlayerType,
    ErrorReply,
    Hear,
    Init,
    Message,
    PlayerParam,
    PlayerType,
    See,
    SenseBody,
    ServerParam,
    Think,
)
from .transport import Connection, ServerGone, await_think

__all__ = ["Player", "PlayerState", "VERSIONS", "check_version", "check_team"]

VERSIONS = range(15, 20)
"""The protocol versions this package speaks."""


def check_version(version: object) -> int:
    """Return ``version`` if it is a protocol version 15..19, else raise ``ValueError``."""
    if isinstance(version, bool) or not isinstance(version, int) or version not in VERSIONS:
        raise ValueError(f"version must be a protocol version 15..19, actual value: {version!r}")
    return version


def check_team(team: object) -> str:
    """Return ``team`` if the server accepts it as a team name, else raise ``ValueError``."""
    if not isinstance(team, str) or not 1 <= len(team) <= 15 \
            or not all(c.isalnum() or c in "_-" for c in team):
        raise ValueError(f"team must be 1-15 letters, digits, '_' or '-', actual value: {team!r}")
    return team


@dataclass
class PlayerState:
    """What the server last told a player."""

    side: str | None = None
    unum: int | None = None
    play_mode: str = "before_kick_off"
    time: int = 0
    body: SenseBody | None = None
    see: See | None = None
    hears: list[Hear] = field(default_factory=list)
    """this cycle's hears (cleared by :meth:`Player.done`)"""
    server_param: dict[str, int | float | str] = field(default_factory=dict)
    player_param: dict[str, int | float | str] = field(default_factory=dict)
    player_types: dict[int, dict[str, int | float | str]] = field(default_factory=dict)
    thinks: int = 0
    """``(think)`` messages received so far"""


class Player:
    """One player connection (see the module doc).

    ``skip``: message kinds not to read (``{"see", "sense_body"}`` for a player that
    takes its world from the trainer); they are only checked for their shape.
    """

    def __init__(self, team: str, *, host: str = "127.0.0.1", port: int = 6000,
                 version: int = 15, goalie: bool = False, record: bool = False,
                 skip: frozenset[str] = frozenset()) -> None:
        self.team = check_team(team)
        self.version = check_version(version)
        self.goalie = bool(goalie)
        self.conn = Connection(host, port, name=f"player {team}", record=record, skip=skip)
        self.state = PlayerState()
        self._queue: list[str] = []
        self.think_pending = False

    # -- the session -------------------------------------------------------------

    def connect(self, timeout: float = 5.0, *, synch_see: bool = True) -> Init:
        """Send ``init`` and wait for the server's ``(init side unum mode)``.

        Raises :class:`~etkb.rcss.transport.ServerGone` on silence, and
        ``ConnectionError`` naming the server's refusal (an ``error`` reply).
        """
        goalie = " (goalie)" if self.goalie else ""
        self.conn.send(f"(init {self.team} (version {self.version}){goalie})")
        reply = self.conn.wait_for(lambda m: isinstance(m, Init | ErrorReply), timeout,
                                   also=self.handle)
        if not isinstance(reply, Init):
            raise ConnectionError(f"the server refused player {self.team}: "
                                  f"{getattr(reply, 'text', reply)}")
        self.state.side, self.state.unum = reply.side, reply.unum
        self.state.play_mode = reply.play_mode or self.state.play_mode
        if synch_see and self.version < 18:
            self.conn.send("(synch_see)")
        return reply

    def handle(self, msg: Message) -> None:
        """Keep what a message says (the runner calls this for each message it reads)."""
        s = self.state
        if isinstance(msg, Think):
            self.think_pending = True
            s.thinks += 1
        elif isinstance(msg, SenseBody):
            s.body, s.time = msg, msg.time
        elif isinstance(msg, See):
            s.see = msg
        elif isinstance(msg, Hear):
            s.hears.append(msg)
            if msg.mode is not None and not msg.message.startswith("goal_"):
                s.play_mode = msg.mode
        elif isinstance(msg, ServerParam):
            s.server_param = msg.params
        elif isinstance(msg, PlayerParam):
            s.player_param = msg.params
        elif isinstance(msg, PlayerType):
            s.player_types[msg.id] = msg.params
        elif isinstance(msg, ChangePlayerType):
            pass

    def pump(self, timeout: float) -> bool:
        """Read messages until a ``think`` is pending or ``timeout`` s pass; True if pending."""
        if self.think_pending:
            return True
        if not await_think(self.conn, self.handle, timeout):
            return False
        self.think_pending = True
        self.state.thinks += 1
        return True

    def command(self, text: str) -> None:
        """Queue one command for this cycle (sent by :meth:`done`)."""
        self._queue.append(text)

    def done(self) -> None:
        """Send this cycle's commands, then ``(done)``; forget this cycle's hears."""
        for text in self._queue:
            self.conn.send(text)
        self._queue.clear()
        self.conn.send("(done)")
        self.think_pending = False
        self.state.hears.clear()

    def bye(self) -> None:
        """Leave the server (``(bye)``) and close the socket; safe to call twice."""
        try:
            if self.conn.sock.fileno() >= 0:
                self.conn.send("(bye)")
        except (ServerGone, OSError):
            pass
        self.conn.close()


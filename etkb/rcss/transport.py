"""One UDP connection to rcssserver: send commands, receive typed messages.

The first datagram (``init``) goes to the server's well-known port (6000 for
players, 6001 for the trainer). The server answers from a new port, and every
later command must go there: :class:`Connection` switches its peer to the source
address of the first reply. Commands are sent with their trailing NUL byte.

:meth:`Connection.receive` returns a typed message (:mod:`etkb.rcss.protocol`), or
``None`` on timeout; a malformed datagram raises :class:`~etkb.rcss.protocol.ProtocolError`
with the datagram kept on the error (``.datagram``), so a client can count it and go on.
"""

from __future__ import annotations

import select
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from .protocol import ErrorReply, Message, ProtocolError, Think, WarningReply, parse

__all__ = ["Connection", "Transcript", "ServerGone", "MAX_DATAGRAM", "drain", "await_think"]

MAX_DATAGRAM = 16384
"""Large enough for the biggest server datagram (``server_param`` is about 4 kB)."""


class ServerGone(ConnectionError):
    """The server stopped answering (its port is closed, or nothing came in time)."""


@dataclass
class Transcript:
    """The datagrams of one connection, in order: ``(direction, cycle, text)``.

    ``cycle`` is whatever the owner set in :attr:`cycle` when the datagram passed.
    Kept only when asked for (it costs memory on long runs).
    """

    name: str
    entries: list[tuple[str, int, str]] = field(default_factory=list)
    cycle: int = 0


class Connection:
    """A UDP socket talking to one server port, with the peer switch after ``init``.

    ``host``/``port`` name the server's well-known port. ``on_reply`` (optional)
    is told of every ``error`` and ``warning`` the server sends, with the command
    last sent, so that a client can count refused commands.
    """

    def __init__(self, host: str, port: int, *, name: str = "client",
                 record: bool = False, skip: frozenset[str] = frozenset(),
                 on_reply: Callable[[str, ErrorReply | WarningReply], None] | None = None
                 ) -> None:
        if not isinstance(host, str) or not host:
            raise ValueError(f"host must be a host name or address, actual value: {host!r}")
        if isinstance(port, bool) or not isinstance(port, int) or not 0 < port < 65536:
            raise ValueError(f"port must be a UDP port 1..65535, actual value: {port!r}")
        self.name = name
        try:
            infos = socket.getaddrinfo(host, port, socket.AF_INET, socket.SOCK_DGRAM)
        except socket.gaierror as exc:
            raise ValueError(f"host must be a host name or address, actual value: {host!r} "
                             f"({exc})") from None
        address = infos[0][4]
        self.server: tuple[str, int] = (str(address[0]), int(address[1]))
        self.peer: tuple[str, int] = self.server
        self._switched = False
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("", 0))
        self.sock.setblocking(False)
        self.transcript = Transcript(name) if record else None
        self.on_reply = on_reply
        self.skip = frozenset(skip)
        """message kinds returned unread (:class:`~etkb.rcss.protocol.Skipped`)"""
        self.last_sent = ""
        self._since: list[str] = []
        self.sent = 0
        self.received = 0
        self.errors: list[tuple[str, str]] = []
        """``(commands, error text)`` of every ``error`` reply: the commands sent since
        the datagram before it (the server answers at once, so one of those was refused)"""
        self.warnings: list[tuple[str, str]] = []
        self.malformed = 0
        self.last_malformed = ""
        """the parser's word on the last malformed datagram (why it was dropped)"""

    # -- sending -----------------------------------------------------------------

    def send(self, command: str) -> None:
        """Send one command (its NUL is added) to the server's current port for us."""
        data = command.encode("utf-8") + b"\0"
        try:
            self.sock.sendto(data, self.peer)
        except OSError as exc:
            raise ServerGone(f"{self.name}: cannot send to {self.peer[0]}:{self.peer[1]}: "
                             f"{exc}") from None
        self.last_sent = command
        self._since.append(command)
        self.sent += 1
        if self.transcript is not None:
            self.transcript.entries.append(("send", self.transcript.cycle, command))

    # -- receiving ---------------------------------------------------------------

    def fileno(self) -> int:
        return self.sock.fileno()

    def receive_raw(self, timeout: float | None) -> bytes | None:
        """The next datagram's bytes, or ``None`` when none came within ``timeout`` s."""
        try:
            data, addr = self.sock.recvfrom(MAX_DATAGRAM)
        except BlockingIOError:
            if timeout is not None and timeout <= 0:
                return None
            ready, _, _ = select.select([self.sock], [], [], timeout)
            if not ready:
                return None
            try:
                data, addr = self.sock.recvfrom(MAX_DATAGRAM)
            except BlockingIOError:
                return None
            except ConnectionRefusedError:
                raise ServerGone(f"{self.name}: the server refused the datagram "
                                 f"(no server at {self.peer[0]}:{self.peer[1]})") from None
        except ConnectionRefusedError:
            raise ServerGone(f"{self.name}: the server refused the datagram "
                             f"(no server at {self.peer[0]}:{self.peer[1]})") from None
        if not self._switched and addr[0] == self.server[0]:
            self.peer = (addr[0], addr[1])
            self._switched = True
        self.received += 1
        return data

    def receive(self, timeout: float | None = None) -> Message | None:
        """The next message, or ``None`` on timeout; ``ProtocolError`` if it is malformed."""
        data = self.receive_raw(timeout)
        if data is None:
            return None
        if self.transcript is not None:
            text = data.rstrip(b"\0").decode("utf-8", "replace")
            self.transcript.entries.append(("recv", self.transcript.cycle, text))
        try:
            msg = parse(data, self.skip)
        except ProtocolError as exc:
            self.malformed += 1
            self.last_malformed = str(exc)
            exc.datagram = data  # type: ignore[attr-defined]
            raise
        if isinstance(msg, ErrorReply | WarningReply):
            sent = " ".join(self._since) or self.last_sent
            (self.errors if isinstance(msg, ErrorReply) else self.warnings).append(
                (sent, msg.text))
            if self.on_reply is not None:
                self.on_reply(sent, msg)
        else:
            self._since.clear()
        return msg

    def wait_for(self, accept: Callable[[Message], bool], timeout: float,
                 also: Callable[[Message], None] | None = None) -> Message:
        """Receive until ``accept(message)``; hand every other message to ``also``.

        Raises :class:`ServerGone` when nothing acceptable came within ``timeout`` s.
        Malformed datagrams are counted (:attr:`malformed`) and skipped.
        """
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise ServerGone(f"{self.name}: no answer from the server at "
                                 f"{self.peer[0]}:{self.peer[1]} within {timeout:g} s")
            try:
                msg = self.receive(left)
            except ProtocolError:
                continue
            if msg is None:
                continue
            if accept(msg):
                return msg
            if also is not None:
                also(msg)

    def close(self) -> None:
        """Close the socket (no ``bye`` is sent; see the clients for that)."""
        self.sock.close()

    def __enter__(self) -> Connection:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def drain(conn: Connection, handle: Callable[[Message], None]) -> int:
    """Hand every datagram already waiting on ``conn`` to ``handle``; how many there were.

    In synch mode a client must act on the latest step. Thinks the server sent while
    the client was busy elsewhere (connecting another client, say) belong to steps the
    server has already given up waiting for; answering each of them would put every
    later command one step late. So after a ``think`` the clients read what else is
    already there, keep the newest state, and answer once.
    """
    n = 0
    while True:
        try:
            msg = conn.receive(0)
        except ProtocolError:
            n += 1
            continue
        if msg is None:
            return n
        handle(msg)
        n += 1


def await_think(conn: Connection, handle: Callable[[Message], None], timeout: float) -> bool:
    """Hand messages to ``handle`` until a ``think`` comes or ``timeout`` s pass, then
    :func:`drain` what else is waiting; False when the server has gone."""
    try:
        conn.wait_for(lambda m: isinstance(m, Think), timeout, also=handle)
    except ServerGone:
        return False
    drain(conn, handle)
    return True

"""A UDP stand-in for rcssserver that answers with a recorded session's server datagrams.

It listens on a well-known port like the server. The first datagram (the client's
``init``) is answered from a *second* socket on a new port, as the real server
does; from then on the stub plays the recorded ``recv`` datagrams in order and,
after each ``(think)``, waits for the client's ``(done)`` before going on (a ``(bye)``
instead ends it: the client has left). It keeps what the client sent, and on which
port, so that tests can check both. :func:`server` pairs two of them on consecutive
ports, as the server's player and trainer ports are.
"""

from __future__ import annotations

import socket
import threading
from dataclasses import dataclass, field

_STOP = b"\0stop"
"""what :meth:`Stub.close` sends itself to end a wait (no client sends a leading NUL)"""


@dataclass
class Stub:
    script: list[bytes]
    """the server's datagrams, in order"""
    timeout: float = 5.0
    port_wanted: int = 0
    """the well-known port to listen on (0: any free one)"""
    well_known: socket.socket = field(init=False)
    dedicated: socket.socket = field(init=False)
    received: list[tuple[str, bytes]] = field(default_factory=list)
    """``(port kind, datagram)`` of everything the client sent: ``init`` or ``dedicated``"""
    finished: bool = False
    left: bool = False
    """the client said ``(bye)`` before the script's end"""
    error: str = ""
    stopped: bool = False
    """:meth:`close` ended the stub while it waited"""

    def __post_init__(self) -> None:
        self.well_known = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.well_known.bind(("127.0.0.1", self.port_wanted))
        self.dedicated = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.dedicated.bind(("127.0.0.1", 0))
        self.well_known.settimeout(self.timeout)
        self.dedicated.settimeout(self.timeout)
        self.thread = threading.Thread(target=self._run, daemon=True)

    @property
    def port(self) -> int:
        return int(self.well_known.getsockname()[1])

    def start(self) -> Stub:
        self.thread.start()
        return self

    def _run(self) -> None:
        try:
            data, client = self.well_known.recvfrom(65536)
            self.received.append(("init", data))
            for datagram in self.script:
                self.dedicated.sendto(datagram, client)
                if datagram == b"(think)\0":
                    while True:  # wait for this step's (done); keep the commands before it
                        reply, _ = self.dedicated.recvfrom(65536)
                        self.received.append(("dedicated", reply))
                        if reply == b"(done)\0":
                            break
                        if reply == b"(bye)\0":
                            self.left = True
                            return
                        if reply == _STOP:
                            self.stopped = True
                            return
            self.finished = True
        except OSError as exc:
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            self._drain()

    def _drain(self) -> None:
        # Anything else the client sent (its bye) on either port.
        if self.stopped:
            return
        for sock, kind in ((self.dedicated, "dedicated"), (self.well_known, "init")):
            sock.settimeout(0.2)
            try:
                while True:
                    data, _ = sock.recvfrom(65536)
                    if data == _STOP:
                        return
                    self.received.append((kind, data))
            except OSError:
                pass

    def close(self) -> None:
        if self.thread.is_alive():  # wake a stub still waiting for a (done) that never comes
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as wake:
                wake.sendto(_STOP, self.dedicated.getsockname())
        self.thread.join(self.timeout + 1)
        self.well_known.close()
        self.dedicated.close()


def server(player: list[bytes], trainer: list[bytes], timeout: float = 5.0
           ) -> tuple[Stub, Stub]:
    """A player stub on a free port ``P`` and a trainer stub on ``P + 1``, both started."""
    for _ in range(50):
        first = Stub(player, timeout)
        try:
            if first.port > 65533:  # the trainer's and the coach's ports must fit above
                raise OSError("too high")
            second = Stub(trainer, timeout, port_wanted=first.port + 1)
        except OSError:  # P + 1 is taken: try another pair
            first.well_known.close()
            first.dedicated.close()
            continue
        return first.start(), second.start()
    raise OSError("no two consecutive free UDP ports on 127.0.0.1")

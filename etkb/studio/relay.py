"""The editor's language-server messages, carried to a real ``etkb lsp`` process.

A page cannot start a process; the studio starts one ``etkb lsp`` per page that
connects (a :class:`Session`) and carries its JSON-RPC messages both ways: what the
page posts is framed (``Content-Length``) and written to the server's standard input,
what the server writes is unframed and queued for the page's event stream. The
language server is the one editors use (docs/editors.md): the page's diagnostics are
``etkb lint``'s.
"""

from __future__ import annotations

import queue
import secrets
import subprocess
import sys
import threading
from collections.abc import Sequence
from typing import IO

__all__ = ["Session", "Sessions", "read_message"]

MAX_MESSAGE = 64 * 1024 * 1024
"""The largest message carried either way (a whole 8 MB rule file, JSON-escaped, fits)."""


def read_message(stream: IO[bytes]) -> bytes | None:
    """One message of a ``Content-Length`` framed stream; None at its end."""
    length = None
    while True:
        line = stream.readline(1024)
        if not line:
            return None
        if line in (b"\r\n", b"\n"):
            break
        name, _, value = line.partition(b":")
        if name.strip().lower() == b"content-length":
            length = int(value.strip())
    if length is None or not 0 <= length <= MAX_MESSAGE:
        return None
    body = stream.read(length)
    return body if len(body) == length else None


class Session:
    """One page's language server: a process, and the messages it wrote, in order."""

    def __init__(self, command: Sequence[str]) -> None:
        self.id = secrets.token_urlsafe(16)
        self.messages: queue.Queue[bytes | None] = queue.Queue()
        self._lock = threading.Lock()
        self.process = subprocess.Popen(list(command), stdin=subprocess.PIPE,
                                        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        self._reader = threading.Thread(target=self._read, name=f"lsp-{self.id[:6]}",
                                        daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.process.stdout is not None
        try:
            while (body := read_message(self.process.stdout)) is not None:
                self.messages.put(body)
        except (OSError, ValueError):
            pass
        self.messages.put(None)  # the server ended: the page's stream ends too

    def send(self, body: bytes) -> bool:
        """Write one message to the server; False when the server has ended."""
        if self.process.stdin is None:
            return False
        with self._lock:
            try:
                self.process.stdin.write(b"Content-Length: %d\r\n\r\n" % len(body) + body)
                self.process.stdin.flush()
            except (OSError, ValueError):
                return False
        return True

    def close(self) -> None:
        """End the server: its standard input closed, then terminated if it lingers."""
        with self._lock:
            try:
                if self.process.stdin is not None:
                    self.process.stdin.close()
            except OSError:
                pass
        try:
            self.process.wait(timeout=2)
        except subprocess.TimeoutExpired:
            self.process.terminate()
            try:
                self.process.wait(timeout=2)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


class Sessions:
    """The studio's live sessions, at most ``limit`` at once (each one is a process)."""

    def __init__(self, command: Sequence[str] | None = None, limit: int = 4) -> None:
        self.command = list(command or [sys.executable, "-m", "etkb", "lsp"])
        self.limit = limit
        self._lock = threading.Lock()
        self._open: dict[str, Session] = {}

    def start(self) -> Session | None:
        """A new session; None when ``limit`` are open already."""
        with self._lock:
            if len(self._open) >= self.limit:
                return None
            session = Session(self.command)
            self._open[session.id] = session
            return session

    def get(self, session_id: str) -> Session | None:
        with self._lock:
            return self._open.get(session_id)

    def end(self, session: Session) -> None:
        with self._lock:
            self._open.pop(session.id, None)
        session.close()

    def end_all(self) -> None:
        with self._lock:
            sessions = list(self._open.values())
            self._open.clear()
        for session in sessions:
            session.close()

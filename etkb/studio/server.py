"""The studio's local HTTP server: the page, its editor bundle, the language-server
relay and the decide endpoint, on 127.0.0.1 only.

Routes: ``GET /`` the page (the rule text and its URI embedded), ``GET /static/NAME``
the bundle built by ``make studio``, ``GET /lsp/events`` a server-sent event stream
that starts a language server (:class:`~etkb.studio.relay.Session`) and carries what
it writes, ``POST /lsp?session=ID`` one message to it, ``POST /decide`` the decision
of the posted text (:func:`~etkb.studio.decide.decide_text`).

A page of another site must not drive it: requests whose ``Host`` is not this
server's address (DNS rebinding) and posts whose ``Origin`` is another site's are
refused, and posts are JSON, which a plain HTML form cannot send.
"""

from __future__ import annotations

import json
import queue
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlparse

from ..lang.parser import MAX_FILE_BYTES
from .decide import decide_text
from .relay import MAX_MESSAGE, Session, Sessions

__all__ = ["StudioServer", "bundle_path", "BUILD_HINT"]

HOST = "127.0.0.1"

BUILD_HINT = ("the studio's editor is not built: run `make studio` in etkb's source tree "
              "(it needs node and npm; it bundles CodeMirror from npm into etkb/studio/static/)")
"""What ``etkb studio`` says, in one line, when the bundle is missing."""

STATIC = ("studio.js",)
"""The files ``make studio`` writes into ``static/``, the only ones served from there."""

KEEPALIVE = 15.0
"""Seconds between the event stream's keep-alive comments: a page that has gone is
noticed at the next one, and its language server ended."""


def bundle_path() -> Path:
    """Where the editor bundle lives (it exists once ``make studio`` has run)."""
    return Path(str(resources.files(__package__) / "static" / "studio.js"))


def _page(state: dict[str, Any]) -> bytes:
    template = (resources.files(__package__) / "page.html").read_text(encoding="utf-8")
    data = json.dumps(state).replace("<", "\\u003c").replace(">", "\\u003e")
    return template.replace("{{STATE}}", data).encode("utf-8")


class StudioServer(ThreadingHTTPServer):
    """The studio's server for one rule text (``text``, shown under ``uri``)."""

    daemon_threads = True
    allow_reuse_address = False  # a port in use is an error, not shared

    def __init__(self, text: str, uri: str, name: str, port: int = 0,
                 sessions: Sessions | None = None) -> None:
        super().__init__((HOST, port), _Handler)
        self.state = {"text": text, "uri": uri, "name": name}
        self.sessions = sessions or Sessions()
        self.stopping = threading.Event()

    @property
    def port(self) -> int:
        return int(self.server_address[1])

    @property
    def url(self) -> str:
        return f"http://{HOST}:{self.port}/"

    def allowed_hosts(self) -> set[str]:
        return {f"{HOST}:{self.port}", f"localhost:{self.port}"}

    def close(self) -> None:
        """Stop serving and end every language server started."""
        self.stopping.set()
        self.sessions.end_all()
        self.server_close()


class _Handler(BaseHTTPRequestHandler):
    server: StudioServer
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - the base's name
        pass  # a quiet terminal: the command prints its one address line

    # -- answers -----------------------------------------------------------------

    def _send(self, status: int, body: bytes, kind: str = "text/plain; charset=utf-8") -> None:
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        self.wfile.write(body)

    def _refuse(self, status: int, why: str) -> None:
        self._send(status, (why + "\n").encode("utf-8"))

    def _json(self, value: object) -> None:
        self._send(HTTPStatus.OK, json.dumps(value).encode("utf-8"), "application/json")

    def _trusted(self, post: bool) -> bool:
        if self.headers.get("Host", "") not in self.server.allowed_hosts():
            self._refuse(HTTPStatus.FORBIDDEN, "the studio answers only on its own address")
            return False
        origin = self.headers.get("Origin")
        if post and origin is not None and origin.rstrip("/") + ":" not in {
                f"http://{h}:" for h in self.server.allowed_hosts()}:
            self._refuse(HTTPStatus.FORBIDDEN, "the studio answers only its own page")
            return False
        return True

    def _body(self, limit: int) -> bytes | None:
        try:
            length = int(self.headers.get("Content-Length", ""))
        except ValueError:
            self._refuse(HTTPStatus.LENGTH_REQUIRED, "a post needs its Content-Length")
            return None
        if not 0 <= length <= limit:
            self._refuse(HTTPStatus.REQUEST_ENTITY_TOO_LARGE,
                         f"a post may have at most {limit} bytes")
            return None
        return self.rfile.read(length)

    # -- routes ------------------------------------------------------------------

    def do_GET(self) -> None:  # noqa: N802 - the base's name
        if not self._trusted(post=False):
            return
        path = urlparse(self.path).path
        if path == "/":
            self._send(HTTPStatus.OK, _page(self.server.state), "text/html; charset=utf-8")
        elif path.startswith("/static/") and path[len("/static/"):] in STATIC:
            file = bundle_path().parent / path[len("/static/"):]
            if not file.is_file():
                self._refuse(HTTPStatus.NOT_FOUND, BUILD_HINT)
                return
            kind = ("text/javascript; charset=utf-8" if file.suffix == ".js"
                    else "text/plain; charset=utf-8")
            self._send(HTTPStatus.OK, file.read_bytes(), kind)
        elif path == "/lsp/events":
            self._events()
        else:
            self._refuse(HTTPStatus.NOT_FOUND, "no such page")

    def do_POST(self) -> None:  # noqa: N802 - the base's name
        if not self._trusted(post=True):
            return
        url = urlparse(self.path)
        if url.path == "/lsp":
            self._to_server(parse_qs(url.query).get("session", [""])[0])
        elif url.path == "/decide":
            self._decide()
        else:
            self._refuse(HTTPStatus.NOT_FOUND, "no such endpoint")

    def _events(self) -> None:
        session = self.server.sessions.start()
        if session is None:
            self._refuse(HTTPStatus.SERVICE_UNAVAILABLE,
                         f"the studio already serves {self.server.sessions.limit} pages; "
                         "close one")
            return
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.close_connection = True
        try:
            self._event("session", session.id.encode("ascii"))
            while not self.server.stopping.is_set():
                try:
                    body = session.messages.get(timeout=KEEPALIVE)
                except queue.Empty:
                    self.wfile.write(b": still here\n\n")
                    self.wfile.flush()
                    continue
                if body is None:
                    self._event("ended", b"the language server has ended")
                    break
                self._event("message", body)
        except OSError:
            pass  # the page has gone
        finally:
            self.server.sessions.end(session)

    def _event(self, name: str, data: bytes) -> None:
        lines = b"".join(b"data: " + line + b"\n" for line in data.split(b"\n"))
        self.wfile.write(b"event: " + name.encode("ascii") + b"\n" + lines + b"\n")
        self.wfile.flush()

    def _to_server(self, session_id: str) -> None:
        session: Session | None = self.server.sessions.get(session_id)
        if session is None:
            self._refuse(HTTPStatus.NOT_FOUND, "no such session (reload the page)")
            return
        body = self._body(MAX_MESSAGE)
        if body is None:
            return
        if not session.send(body):
            self._refuse(HTTPStatus.GONE, "the language server has ended (reload the page)")
            return
        self._send(HTTPStatus.NO_CONTENT, b"")

    def _decide(self) -> None:
        if not self.headers.get("Content-Type", "").startswith("application/json"):
            self._refuse(HTTPStatus.UNSUPPORTED_MEDIA_TYPE, "a decide request is JSON")
            return
        body = self._body(2 * MAX_FILE_BYTES + 65536)
        if body is None:
            return
        try:
            ask = json.loads(body)
            if not isinstance(ask, dict) or not isinstance(ask.get("text"), str):
                raise ValueError("a decide request is an object with the rule text")
            answer = decide_text(ask["text"], ask.get("robot"), ask.get("ball"),  # type: ignore[arg-type]
                                 ask.get("occupied", []), ask.get("contested") is True,
                                 path=self.server.state["name"])
        except ValueError as err:
            self._refuse(HTTPStatus.BAD_REQUEST, str(err).splitlines()[0])
            return
        self._json(answer)

"""What reaches pygls: whole, well-formed messages only; the rest answered here.

pygls's message loop (``pygls.io_.run_async``) is a plain function with its header
pattern and ``json.loads`` built in: it cannot be configured to resynchronise after a
bad header, to bound a message, or to answer a malformed one. What it does take is any
reader with ``readline`` and ``read``. :class:`MessageFilter` is that reader: it reads
the client's byte stream itself, answers every malformed message with the protocol's
error, and hands pygls each good message as one canonical frame
(``Content-Length: N\\r\\n\\r\\n`` and the body), so pygls's own loop, protocol and
document sync do the rest.

What is refused, and how (JSON-RPC 2.0 and LSP 3.17):

* a header block without one valid ``Content-Length`` (missing, not a number, two of
  them, a line that is no header, a line over :data:`MAX_HEADER_LINE`): ``-32700``, then
  the stream is scanned for the next ``Content-Length:`` and read on from there (LF-only
  line ends are accepted);
* a body over :data:`MAX_MESSAGE_BYTES`: ``-32600``, skipped unread the same way, so a
  huge ``Content-Length`` costs no memory; a body cut short by the end of input:
  ``-32700``, then the end;
* a body that is not UTF-8 or not JSON, or is nested too deeply: ``-32700``; a JSON
  value that is not one request object (an array, a batch, a number, null, a wrong
  ``jsonrpc``, ``id`` or ``method``): ``-32600``; params that are not the method's:
  ``-32602``;
* a request before ``initialize``: ``-32002`` (server not initialized); after
  ``shutdown``: ``-32600``; notifications then are dropped, ``exit`` aside;
* a document opened or changed to more than :data:`~etkb.lang.parser.MAX_FILE_BYTES`
  (the CLI's cap): passed on empty, and :attr:`MessageFilter.oversized` names it, so
  that the server reports it instead of linting it.

A notification cannot be answered: a malformed one is dropped with a
``window/logMessage`` saying why.
"""

from __future__ import annotations

import json
import re
import threading
from collections.abc import Callable
from typing import Any, BinaryIO

from ..lang.parser import MAX_FILE_BYTES

__all__ = ["MessageFilter", "LockedWriter", "MAX_HEADER_LINE", "MAX_MESSAGE_BYTES",
           "PARSE_ERROR", "INVALID_REQUEST", "INVALID_PARAMS", "SERVER_NOT_INITIALIZED"]

PARSE_ERROR = -32700
INVALID_REQUEST = -32600
INVALID_PARAMS = -32602
SERVER_NOT_INITIALIZED = -32002

MAX_HEADER_LINE = 1024
"""Longest header line read; a longer one is a malformed header."""
MAX_MESSAGE_BYTES = 2 * MAX_FILE_BYTES + 1024 * 1024
"""Largest body read: a document at the cap, its JSON escapes, and room for the rest."""

_CHUNK = 64 * 1024
_SYNC = re.compile(rb"content-length:", re.IGNORECASE)
_NUMBER = re.compile(rb"[0-9]{1,20}")
_TOKEN = re.compile(rb"[-!#$%&'*+.^_`|~0-9A-Za-z]{1,100}")
"""A header's name (RFC 9110's token)."""


class LockedWriter:
    """The client's output stream, one whole message per ``write`` (pygls and the
    filter both answer, from different threads)."""

    def __init__(self, stream: BinaryIO) -> None:
        self._stream = stream
        self._lock = threading.Lock()

    def write(self, data: bytes) -> int:
        with self._lock:
            n = self._stream.write(data)
            self._stream.flush()
        return n or len(data)

    def flush(self) -> None:
        with self._lock:
            self._stream.flush()

    def close(self) -> None:
        self._stream.close()


class _Refused(Exception):
    def __init__(self, code: int, message: str, msg_id: object = None) -> None:
        super().__init__(message)
        self.code, self.message, self.msg_id = code, message, msg_id


class MessageFilter:
    """A reader for pygls's loop that passes on only good messages (see the module).

    ``check_params(message)`` structures a request or notification as pygls will
    (raising on params that are not the method's); ``write`` takes one framed message.
    """

    def __init__(self, stream: BinaryIO, write: Callable[[bytes], object],
                 check_params: Callable[[dict[str, Any]], object]) -> None:
        self._in = stream
        self._write = write
        self._check_params = check_params
        self._lines: list[bytes] = []
        self._body = b""
        self._pushback = b""
        self.initialized = False
        self.shut_down = False
        self.oversized: set[str] = set()
        """URIs of documents opened or changed past the cap (until opened again)."""
        self.refused: list[tuple[int, str]] = []
        """(code, message) of everything refused, in order: for tests and logs."""

    # -- what pygls reads ------------------------------------------------------------

    def readline(self) -> bytes:
        if not self._lines:
            body = self._next_message()
            if body is None:
                return b""
            self._lines = [b"Content-Length: %d\r\n" % len(body), b"\r\n"]
            self._body = body
        return self._lines.pop(0)

    def read(self, n: int) -> bytes:
        body, self._body = self._body, b""
        return body

    # -- the byte stream -------------------------------------------------------------

    def _line(self) -> bytes:
        """One line of at most MAX_HEADER_LINE + 1 bytes (longer: its start)."""
        if self._pushback:
            cut = self._pushback.find(b"\n")
            if cut >= 0 and cut <= MAX_HEADER_LINE:
                line, self._pushback = self._pushback[:cut + 1], self._pushback[cut + 1:]
                return line
            line = self._pushback[:MAX_HEADER_LINE + 1]
            self._pushback = self._pushback[MAX_HEADER_LINE + 1:]
            if len(line) <= MAX_HEADER_LINE:  # an unended start: complete it
                line += self._in.readline(MAX_HEADER_LINE + 1 - len(line))
            return line
        return self._in.readline(MAX_HEADER_LINE + 1)

    def _resync(self) -> bool:
        """Skip to the next ``Content-Length:``, in bounded chunks; False at the end."""
        tail = b""
        while True:
            chunk = self._pushback or self._in.readline(_CHUNK)
            self._pushback = b""
            if not chunk:
                return False
            data = tail + chunk
            found = _SYNC.search(data)
            if found:
                self._pushback = data[found.start():]
                return True
            tail = data[-16:]  # a header cut between two chunks

    def _headers(self) -> int | None:
        """The body's length from one header block; None at the end of input.

        Raises :class:`_Refused` (and has skipped to where reading goes on).
        """
        length: int | None = None
        problem = None
        seen = False
        while problem is None:
            line = self._line()
            if not line:
                if seen:
                    raise _Refused(PARSE_ERROR, "the input ended inside a message's header")
                return None
            if len(line) > MAX_HEADER_LINE and not line.endswith(b"\n"):
                problem = f"a header line longer than {MAX_HEADER_LINE} bytes"
                break
            text = line.rstrip(b"\n").rstrip(b"\r")
            if not text:
                if not seen:
                    continue  # blank lines between messages
                break
            seen = True
            name, colon, value = text.partition(b":")
            value = value.strip()
            if not colon or not _TOKEN.fullmatch(name):
                problem = "a header line that is not 'Name: value'"
            elif name.strip().lower() != b"content-length":
                continue  # Content-Type, or anything else: not ours to judge
            elif length is not None:
                problem = "two Content-Length headers"
            elif not _NUMBER.fullmatch(value):
                shown = value[:20].decode("latin-1")
                problem = f"Content-Length {shown!r} is not a whole number of bytes"
            else:
                length = int(value)
        if problem is None and length is None:
            problem = "a header without Content-Length"
        if problem is None and length is not None and length > MAX_MESSAGE_BYTES:
            self._resync()
            raise _Refused(INVALID_REQUEST, f"a message of {length:,} bytes is larger than "
                           f"the {MAX_MESSAGE_BYTES:,} a message may have; skipped")
        if problem is not None:
            self._resync()
            raise _Refused(PARSE_ERROR, f"malformed header: {problem}; skipped to the next "
                           "Content-Length")
        assert length is not None
        return length

    def _body_of(self, length: int) -> bytes:
        parts, got = [self._pushback[:length]], min(len(self._pushback), length)
        self._pushback = self._pushback[length:]
        while got < length:
            chunk = self._in.read(min(length - got, 1 << 20))
            if not chunk:
                raise _Refused(PARSE_ERROR, f"the input ended {length - got:,} bytes short "
                               f"of the {length:,} its Content-Length promised")
            parts.append(chunk)
            got += len(chunk)
        return b"".join(parts)

    def _next_message(self) -> bytes | None:
        """The next good message's body (re-encoded if changed); None at the end."""
        while True:
            ended = False
            try:
                length = self._headers()
                if length is None:
                    return None
                try:
                    body = self._body_of(length)
                except _Refused:
                    ended = True
                    raise
                passed = self._judge(body)
                if passed is not None:
                    return passed
            except _Refused as refused:
                self._refuse(refused)
                if ended:
                    return None

    # -- one message -----------------------------------------------------------------

    def _judge(self, body: bytes) -> bytes | None:
        """``body`` to pass on, changed or not; None when it was dealt with here."""
        try:
            text = body.decode("utf-8")
        except UnicodeDecodeError as err:
            raise _Refused(PARSE_ERROR, f"the message is not UTF-8 ({err.reason} at byte "
                           f"{err.start})") from None
        try:
            message = json.loads(text)
        except json.JSONDecodeError as err:
            raise _Refused(PARSE_ERROR, f"the message is not JSON ({err.msg} at line "
                           f"{err.lineno}, column {err.colno})") from None
        except RecursionError:
            raise _Refused(PARSE_ERROR, "the message is nested too deeply to read") from None
        except ValueError as err:  # a number of more digits than Python converts
            raise _Refused(PARSE_ERROR, f"the message is not JSON etkb can read ({err})"[:300]
                           ) from None
        if isinstance(message, list):
            raise _Refused(INVALID_REQUEST, "a batch (a JSON array): the Language Server "
                           "Protocol sends one message at a time")
        if not isinstance(message, dict):
            raise _Refused(INVALID_REQUEST, f"the message is a JSON {_kind(message)}, not an "
                           "object")
        msg_id = message.get("id")
        if "id" in message and (isinstance(msg_id, bool) or
                                not isinstance(msg_id, int | str)):
            raise _Refused(INVALID_REQUEST, "the message's id must be a number or a string")
        request = "id" in message
        reply_id = msg_id if request else None
        if message.get("jsonrpc") != "2.0":
            raise _Refused(INVALID_REQUEST, 'the message must say "jsonrpc": "2.0"',
                           reply_id)
        method = message.get("method")
        if "method" not in message:
            if request:
                return body  # a response to one of the server's requests
            self._drop("a message with neither id nor method")
            return None
        if not isinstance(method, str):
            raise _Refused(INVALID_REQUEST, "the message's method must be a string", reply_id)
        if not self._lifecycle(method, request, reply_id):
            return None
        try:
            self._check_params(message)
        except Exception as err:  # noqa: BLE001 - any failure of structuring is bad params
            reason = f"invalid params for {method[:80]}"
            cause = err.__cause__ or err  # pygls wraps cattrs' account of what is wrong
            detail = (str(cause).splitlines() or [type(cause).__name__])[0][:200]
            if request:
                raise _Refused(INVALID_PARAMS, f"{reason}: {detail}", reply_id) from None
            self._drop(f"{reason}: {detail}")
            return None
        if method in ("textDocument/didOpen", "textDocument/didChange"):
            return self._bounded(message, method, body)
        return body

    def _lifecycle(self, method: str, request: bool, reply_id: object) -> bool:
        """Pass this message on at this stage of the session? (answers it if not)"""
        if method == "exit":
            return True
        if self.shut_down:
            if request:
                raise _Refused(INVALID_REQUEST, f"{method[:80]} after shutdown: the server "
                               "takes only exit now", reply_id)
            return False
        if method == "initialize":
            if self.initialized:
                raise _Refused(INVALID_REQUEST, "initialize was already received", reply_id)
            if request:
                self.initialized = True
            return request
        if not self.initialized:
            if request:
                raise _Refused(SERVER_NOT_INITIALIZED, f"{method[:80]} before initialize",
                               reply_id)
            return False
        if method == "shutdown" and request:
            self.shut_down = True
        return True

    def _bounded(self, message: dict[str, Any], method: str, body: bytes) -> bytes:
        """A didOpen or didChange whose text is over the cap, passed on empty."""
        params = message["params"]
        document = params["textDocument"]
        uri = document["uri"]
        if method == "textDocument/didOpen":
            self.oversized.discard(uri)
            if not _over(document["text"]):
                return body
            document["text"] = ""
        else:
            changes = params["contentChanges"]
            if uri not in self.oversized and not any(_over(c["text"]) for c in changes):
                return body
            params["contentChanges"] = [{"text": ""}]
        self.oversized.add(uri)
        return json.dumps(message).encode("utf-8")

    # -- answers ---------------------------------------------------------------------

    def _refuse(self, refused: _Refused) -> None:
        self.refused.append((refused.code, refused.message))
        self._send({"jsonrpc": "2.0", "id": refused.msg_id,
                    "error": {"code": refused.code, "message": refused.message}})

    def _drop(self, why: str) -> None:
        self.refused.append((0, why))
        if self.initialized and not self.shut_down:
            self._send({"jsonrpc": "2.0", "method": "window/logMessage",
                        "params": {"type": 2, "message": f"etkb: ignored {why}"}})

    def _send(self, message: dict[str, Any]) -> None:
        body = json.dumps(message).encode("utf-8")
        self._write(b"Content-Length: %d\r\n\r\n%s" % (len(body), body))


def _over(text: object) -> bool:
    if not isinstance(text, str) or len(text) <= MAX_FILE_BYTES // 4:
        return False
    return len(text) > MAX_FILE_BYTES or len(text.encode("utf-8", "surrogatepass")) \
        > MAX_FILE_BYTES


def _kind(value: object) -> str:
    return {bool: "boolean", int: "number", float: "number", str: "string",
            type(None): "null"}.get(type(value), type(value).__name__)

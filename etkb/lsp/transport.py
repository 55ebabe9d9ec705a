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
  (the CLI's cap), or opened while the open documents hold :data:`MAX_OPEN_BYTES`
  already: passed on empty, and :attr:`MessageFilter.oversized` names it, so that the
  server reports it instead of linting it;
* a ``didChange`` whose ranged edits would cost more than :data:`MAX_CHANGE_WORK`
  (pygls applies each one by rebuilding the whole text, so ten thousand one-character
  edits of a large document take an hour): passed on as an empty text, and the
  document is :attr:`MessageFilter.oversized` until it is opened again or sent whole.

``didChange`` messages of one document already waiting in the input are merged into
one before pygls sees them (their edits in order, the last version), so that a burst
of edits is linted once, not once per edit.

A notification cannot be answered: a malformed one is dropped with a
``window/logMessage`` saying why.
"""

from __future__ import annotations

import io
import json
import re
import select
import threading
from collections.abc import Callable
from typing import Any, BinaryIO

from ..lang.parser import MAX_FILE_BYTES

__all__ = ["MessageFilter", "LockedWriter", "MAX_HEADER_LINE", "MAX_MESSAGE_BYTES",
           "MAX_OPEN_BYTES", "MAX_CHANGE_WORK", "TOO_LARGE",
           "PARSE_ERROR", "INVALID_REQUEST", "INVALID_PARAMS", "SERVER_NOT_INITIALIZED"]

PARSE_ERROR = -32700
INVALID_REQUEST = -32600
INVALID_PARAMS = -32602
SERVER_NOT_INITIALIZED = -32002

MAX_HEADER_LINE = 1024
"""Longest header line read; a longer one is a malformed header."""
MAX_MESSAGE_BYTES = 2 * MAX_FILE_BYTES + 1024 * 1024
"""Largest body read: a document at the cap, its JSON escapes, and room for the rest."""
TOO_LARGE = (f"the document is larger than the {MAX_FILE_BYTES // (1024 * 1024)} MB a rule "
             "file may have (the cap of `etkb lint`); it is not checked")
MAX_OPEN_BYTES = 4 * MAX_FILE_BYTES
"""Most text the open documents may hold together (characters); a document opened past
it is reported, not kept, so that a client opening hundreds cannot exhaust memory."""
MAX_CHANGE_WORK = 16 * MAX_FILE_BYTES
"""Most work one ``didChange`` may ask of pygls: its ranged edits times the document's
length (each edit rebuilds the text), a few seconds at most."""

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
        self._closed = False

    def write(self, data: bytes) -> int:
        with self._lock:
            if self._closed:  # at exit: the answers of requests cut short go nowhere
                return len(data)
            n = self._stream.write(data)
            self._stream.flush()
        return n or len(data)

    def flush(self) -> None:
        with self._lock:
            if not self._closed:
                self._stream.flush()

    def close(self) -> None:
        self._closed = True
        # Not waiting long for a write stuck on a client that no longer reads: exit
        # ends the process whatever the output's state.
        if self._lock.acquire(timeout=1.0):
            try:
                self._stream.close()
            finally:
                self._lock.release()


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
        self.oversized: dict[str, str] = {}
        """URIs of documents opened or changed past a bound (until opened again), each
        with why it is not followed."""
        self.sizes: dict[str, int] = {}
        """An upper bound of each open document's length (characters)."""
        self._waiting: tuple[bytes, dict[str, Any] | None] | None = None
        """A message read ahead (looking for a change to merge), to pass on next."""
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
        if self._waiting is not None:
            body, message = self._waiting
            self._waiting = None
        else:
            got = self._next_judged()
            if got is None:
                return None
            body, message = got
        while self._is_change(message) and self._ready():
            got = self._next_judged()
            if got is None:
                break
            merged = self._merged(message, got[1])
            if merged is None:
                self._waiting = got
                break
            message = merged
            body = b""  # re-encoded below
        if message is not None and self._is_change(message):
            return self._bounded(message, "textDocument/didChange", body)
        return body

    def _next_judged(self) -> tuple[bytes, dict[str, Any] | None] | None:
        """The next good message, its body and (a didChange) the message itself."""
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

    def _judge(self, body: bytes) -> tuple[bytes, dict[str, Any] | None] | None:
        """``body`` to pass on, changed or not, and the message if it is a didChange
        (to be merged and bounded); None when it was dealt with here."""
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
                return body, None  # a response to one of the server's requests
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
        if method == "textDocument/didOpen":
            return self._bounded(message, method, body), None
        if method == "textDocument/didChange":
            return body, message  # bounded once merged with the changes waiting
        if method == "textDocument/didClose":
            self.sizes.pop(str(message["params"]["textDocument"]["uri"]), None)
        return body, None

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
            if not request:
                self._drop("initialize sent as a notification (it is a request)")
                return False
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
        """A didOpen or didChange within the bounds as it is (``body``, or re-encoded
        when empty); one past them, passed on empty."""
        params = message["params"]
        document = params["textDocument"]
        uri = document["uri"]
        why = None
        if method == "textDocument/didOpen":
            self.oversized.pop(uri, None)
            self.sizes.pop(uri, None)
            text = document["text"]
            if _over(text):
                why = TOO_LARGE
            elif len(text) + sum(self.sizes.values()) > MAX_OPEN_BYTES:
                why = (f"the open documents hold more than the {MAX_OPEN_BYTES // 2**20} MB "
                       "of text the server keeps; close some and open this one again")
            if why is None:
                self.sizes[uri] = len(text)
                return body or json.dumps(message).encode("utf-8")
            document["text"] = ""
        else:
            changes = params["contentChanges"]
            whole = [i for i, c in enumerate(changes) if "range" not in c]
            if whole:  # a whole text replaces what came before, and mends a document
                changes = params["contentChanges"] = changes[whole[-1]:]
                self.oversized.pop(uri, None)
                size = len(changes[0]["text"])
            else:
                size = self.sizes.get(uri, 0) + sum(len(c["text"]) for c in changes)
            ranged = len(changes) - (1 if whole else 0)
            if uri in self.oversized:
                why = self.oversized[uri]
            elif any(_over(c["text"]) for c in changes) or size > 2 * MAX_FILE_BYTES:
                why = TOO_LARGE
            elif ranged * max(size, 1) > MAX_CHANGE_WORK:
                why = (f"one change of {len(changes):,} edits is more than the server follows "
                       "in a document this long; close and open it again")
            if why is None:
                self.sizes[uri] = size
                return body or json.dumps(message).encode("utf-8")
            params["contentChanges"] = [{"text": ""}]
        self.oversized[uri] = why
        self.sizes.pop(uri, None)
        return json.dumps(message).encode("utf-8")

    # -- merging the changes already waiting ---------------------------------------

    @staticmethod
    def _is_change(message: dict[str, Any] | None) -> bool:
        return message is not None and message.get("method") == "textDocument/didChange"

    def _merged(self, first: dict[str, Any] | None, then: dict[str, Any] | None
                ) -> dict[str, Any] | None:
        """One didChange doing ``first`` and then ``then`` (both of one document), or
        None when they cannot be one."""
        if first is None or then is None or not self._is_change(then):
            return None
        a, b = first["params"], then["params"]
        if a["textDocument"]["uri"] != b["textDocument"]["uri"]:
            return None
        changes = [*a["contentChanges"], *b["contentChanges"]]
        whole = [i for i, c in enumerate(changes) if "range" not in c]
        if whole:
            changes = changes[whole[-1]:]  # a whole text replaces every edit before it
        elif len(changes) * max(self.sizes.get(a["textDocument"]["uri"], 0), 1) \
                > MAX_CHANGE_WORK:
            return None  # each within the bound, but not both: one at a time
        return {**then, "params": {**b, "contentChanges": changes}}

    def _ready(self) -> bool:
        """Is more input there to read without waiting for the client?"""
        if self._pushback:
            return True
        stream = self._in
        if isinstance(stream, io.BytesIO):
            return stream.tell() < len(stream.getbuffer())
        try:
            return bool(select.select([stream.fileno()], [], [], 0)[0])
        except (AttributeError, OSError, ValueError, io.UnsupportedOperation):
            return False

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

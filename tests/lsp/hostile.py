"""A hostile corpus for the language server's transport: raw bytes, as no editor sends them.

Every case is bytes written to a real `etkb lsp` process, then a probe (a request on an
open document that must be answered) so that a case that leaves the server deaf shows.
Each case says exactly what it must be answered with: the JSON-RPC error codes, in
order (``-32700``, ``-32600``, ``-32602``, ``-32002``), ``"diag:CODE"`` for published
diagnostics, or nothing. The runner sends every case through one process (cases
between ``initialize`` and ``shutdown``), capped in memory and time; with
``separate=True`` each case gets a process of its own (how the corpus was first run
against the server before its transport was filtered, where one case left it deaf
for every later one).

``python -m tests.lsp.hostile`` prints the count of each class (``answered`` as
required, ``deaf``, ``wrong``, ``traceback``, ``hang``, ``memory``, ``read``: a file's
content in the output).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

MEMORY_BYTES = 1536 * 1024 ** 2
"""Address-space cap of the server process (pygls, lsprotocol, the linter and a
document at the 8 MB cap fit several times over)."""
SECONDS = 240
"""Wall-clock cap of one run: a hang, not a slow case."""
SECRET = "etkb-hostile-secret-7f3c"
PROBE_URI = "file:///probe/probe.etr"
CAP = 8 * 1024 * 1024


def frame(message: object = None, raw: bytes | None = None) -> bytes:
    body = raw if raw is not None else json.dumps(message, ensure_ascii=False).encode()
    return b"Content-Length: %d\r\n\r\n" % len(body) + body


def request(msg_id: object, method: str, params: object = None) -> bytes:
    message: dict[str, object] = {"jsonrpc": "2.0", "id": msg_id, "method": method}
    if params is not None:
        message["params"] = params
    return frame(message)


def notify(method: str, params: object = None) -> bytes:
    message: dict[str, object] = {"jsonrpc": "2.0", "method": method}
    if params is not None:
        message["params"] = params
    return frame(message)


def on(uri: str) -> dict[str, object]:
    return {"textDocument": {"uri": uri}, "position": {"line": 0, "character": 0}}


def did_open(uri: str, text: str) -> bytes:
    return notify("textDocument/didOpen", {"textDocument": {
        "uri": uri, "languageId": "etr", "version": 1, "text": text}})


def asked(uri: str) -> bytes:
    """A request on ``uri`` (its answer is not counted)."""
    return request(f"asked {uri}", "textDocument/documentSymbol", {"textDocument": {"uri": uri}})


INIT = request("init", "initialize", {"capabilities": {}, "processId": None, "rootUri": None})
INITIALIZED = notify("initialized", {})
GOOD_RULE = "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n"


@dataclass
class Case:
    name: str
    data: bytes
    expect: list[object] = field(default_factory=list)
    stage: str = "session"
    """``before`` initialize, in the ``session``, ``after`` shutdown, or at the ``end``
    (the input ends inside it)."""


def hostile_files(root: Path) -> dict[str, str]:
    """Files behind URIs no client opened: a FIFO, devices, a huge sparse file, a secret."""
    files = {}
    fifo = root / "fifo.etr"
    os.mkfifo(fifo)
    files["fifo"] = fifo.as_uri()
    files["dev-zero"] = "file:///dev/zero"
    files["dev-urandom"] = "file:///dev/urandom"
    big = root / "huge.etr"
    with open(big, "wb") as f:
        f.truncate(3 * 1024 ** 3)  # sparse: 3 GB to read, nothing on disk
    files["huge"] = big.as_uri()
    binary = root / "binary.etr"
    binary.write_bytes(bytes(range(256)) * 64)
    files["binary"] = binary.as_uri()
    secret = root / "secret.etr"
    secret.write_text(f"# {SECRET}\n{GOOD_RULE}")
    files["secret"] = secret.as_uri()
    files["missing"] = (root / "missing.etr").as_uri()
    files["folder"] = root.as_uri()
    files["not-a-file-uri"] = "untitled:Untitled-1"
    return files


def build_cases(root: Path) -> list[Case]:
    cases: list[Case] = []

    def add(name: str, data: bytes, *expect: object, stage: str = "session") -> None:
        cases.append(Case(name, data, list(expect), stage))

    # -- before initialize: requests get -32002, notifications nothing
    for i, method in enumerate(["textDocument/hover", "textDocument/formatting",
                                "textDocument/documentSymbol", "shutdown", "workspace/symbol"]):
        add(f"before-init-{method}", request(f"pre{i}", method, on(PROBE_URI)), -32002,
            stage="before")
    add("before-init-didOpen", did_open("file:///pre.etr", GOOD_RULE), stage="before")
    add("before-init-garbage-json", frame(raw=b"{nope"), -32700, stage="before")

    # -- malformed headers: each answered, and the next message still heard
    body = b'{"jsonrpc": "2.0", "method": "x/y"}'
    for name, head in {
        "no-content-length": b"Content-Type: application/json\r\n\r\n",
        "non-number": b"Content-Length: twelve\r\n\r\n",
        "negative": b"Content-Length: -5\r\n\r\n",
        "float": b"Content-Length: 3.5\r\n\r\n",
        "hex": b"Content-Length: 0x20\r\n\r\n",
        "two-lengths": b"Content-Length: %d\r\nContent-Length: %d\r\n\r\n" % (len(body),
                                                                             len(body)),
        "no-colon": b"Content-Length %d\r\n\r\n" % len(body),
        "garbage-line": b"hello there\r\n\r\n",
        "long-line": b"X-Junk: " + b"a" * 5000 + b"\r\n\r\n",
        "nul-in-header": b"Content-Length: 3\x00\r\n\r\n",
        "huge-digits": b"Content-Length: " + b"9" * 400 + b"\r\n\r\n",
    }.items():
        add(f"header-{name}", head + body, -32700)
    add("header-lf-only", b"Content-Length: %d\n\n" % len(body) + body)  # accepted
    add("header-mixed-case", b"content-length: %d\r\n\r\n" % len(body) + body)
    add("header-extra-blank-lines", b"\r\n\r\n" + frame(raw=body))
    add("header-content-type-too", b"Content-Length: %d\r\nContent-Type: application/"
        b"vscode-jsonrpc; charset=utf-8\r\n\r\n" % len(body) + body)
    add("header-no-header-at-all", body + b"\r\n", -32700)
    add("header-huge-length", b"Content-Length: 99999999999999\r\n\r\n" + body, -32600)
    add("header-over-the-cap", b"Content-Length: %d\r\n\r\n" % (3 * CAP) + body, -32600)
    add("header-zero-length", b"Content-Length: 0\r\n\r\n", -32700)

    # -- bodies that are not one JSON-RPC object
    for name, raw, code in [
        ("invalid-json", b"{", -32700), ("truncated-json", b'{"jsonrpc": "2.0", "id": 1', -32700),
        ("trailing-junk", b'{"jsonrpc": "2.0", "method": "x/y"} junk', -32700),
        ("latin-1", '{"jsonrpc": "2.0", "method": "é"}'.encode("latin-1"), -32700),
        ("invalid-utf8", b"\xff\xfe\xfd", -32700), ("lone-surrogate", b'"\xed\xa0\x80"', -32700),
        ("nan", b'{"jsonrpc": "2.0", "id": NaN, "method": "x/y"}', -32600),
        ("array", b"[1, 2, 3]", -32600), ("empty-array", b"[]", -32600),
        ("batch", b'[{"jsonrpc": "2.0", "id": 1, "method": "shutdown"}]', -32600),
        ("number", b"42", -32600), ("string", b'"hi"', -32600), ("null", b"null", -32600),
        ("true", b"true", -32600), ("empty-object", b"{}", -32600),
        ("deep-arrays", b"[" * 100000 + b"]" * 100000, -32700),
        ("deep-objects", b'{"a":' * 50000 + b"1" + b"}" * 50000, -32700),
        ("deep-params", b'{"jsonrpc": "2.0", "id": "d", "method": "textDocument/hover", '
                        b'"params": ' + b"[" * 5000 + b"]" * 5000 + b"}", -32700),
        ("deep-but-readable-params", b'{"jsonrpc": "2.0", "id": "d2", "method": '
                                     b'"textDocument/hover", "params": ' + b"[" * 500
                                     + b"]" * 500 + b"}", -32602),
        ("deep-too-deep-params", b'{"jsonrpc": "2.0", "id": "dd", "method": "x/y", "params": '
                                 + b"[" * 200000 + b"]" * 200000 + b"}", -32700),
        ("wrong-version", b'{"jsonrpc": "1.0", "id": 7, "method": "shutdown"}', -32600),
        ("no-version", b'{"id": 8, "method": "shutdown"}', -32600),
        ("id-object", b'{"jsonrpc": "2.0", "id": {}, "method": "shutdown"}', -32600),
        ("id-bool", b'{"jsonrpc": "2.0", "id": true, "method": "shutdown"}', -32600),
        ("id-float", b'{"jsonrpc": "2.0", "id": 1.5, "method": "shutdown"}', -32600),
        ("method-number", b'{"jsonrpc": "2.0", "id": 9, "method": 3}', -32600),
        ("huge-number", b'{"jsonrpc": "2.0", "id": ' + b"9" * 5000 + b', "method": "x"}',
         -32700),
    ]:
        add(f"body-{name}", frame(raw=raw), code)
    add("body-bom", frame(raw=b"\xef\xbb\xbf" + body), -32700)
    add("body-unknown-request", request("u1", "etkb/nothing", {}), -32601)
    add("body-unknown-notification", notify("etkb/nothing", {}))
    add("body-response-to-nothing", frame({"jsonrpc": "2.0", "id": "r1", "result": 3}))
    add("body-cancel-nothing", notify("$/cancelRequest", {"id": "nothing"}))
    add("body-second-initialize", request("init2", "initialize", {"capabilities": {}}), -32600)

    # -- params that are not the method's
    for name, params in {
        "params-number": 3, "params-string": "x", "params-list": [1],
        "params-no-document": {"position": {"line": 0, "character": 0}},
        "params-uri-number": {"textDocument": {"uri": 3}, "position": {"line": 0,
                                                                        "character": 0}},
        "params-position-string": {"textDocument": {"uri": PROBE_URI}, "position": "here"},
        "params-negative-line": {"textDocument": {"uri": PROBE_URI},
                                 "position": {"line": -1, "character": 0}},
        "params-huge-line": {"textDocument": {"uri": PROBE_URI},
                             "position": {"line": 2 ** 40, "character": 2 ** 40}},
    }.items():
        add(name, request(name, "textDocument/hover", params),
            -32602)
    add("params-bad-didOpen", notify("textDocument/didOpen", {"textDocument": 3}))
    add("params-bad-didChange", notify("textDocument/didChange", {"contentChanges": 3}))
    add("params-didChange-unopened", notify("textDocument/didChange", {
        "textDocument": {"uri": "file:///never.etr", "version": 2},
        "contentChanges": [{"text": GOOD_RULE}]}))
    add("params-didClose-unopened", notify("textDocument/didClose", {
        "textDocument": {"uri": "file:///never2.etr"}}), "diag:")
    add("params-didSave-unopened", notify("textDocument/didSave", {
        "textDocument": {"uri": "file:///never3.etr"}}))

    # -- documents never opened: their files are never read
    for name, uri in hostile_files(root).items():
        for method in ("textDocument/hover", "textDocument/formatting",
                       "textDocument/documentSymbol"):
            params = on(uri) if method.endswith("hover") else (
                {"textDocument": {"uri": uri}, "options": {"tabSize": 4, "insertSpaces": True}}
                if method.endswith("formatting") else {"textDocument": {"uri": uri}})
            add(f"unopened-{name}-{method.split('/')[1]}", request(f"{name}-{method}", method,
                                                                     params), -32602)
        add(f"unopened-{name}-codeAction", request(f"{name}-ca", "textDocument/codeAction", {
            "textDocument": {"uri": uri}, "context": {"diagnostics": []},
            "range": {"start": {"line": 0, "character": 0}, "end": {"line": 0,
                                                                    "character": 1}}}),
            -32602)
        add(f"unopened-{name}-didSave", notify("textDocument/didSave",
                                               {"textDocument": {"uri": uri}}))

    # -- sizes: the CLI's 8 MB cap
    # A long document is linted off the server's loop: a request on it answers once its
    # lint is done (and published), so shutdown, which drops the lints no request waits
    # for, comes after it.
    add("open-at-the-cap", did_open("file:///cap.etr", "# a comment\n" * (CAP // 12))
        + asked("file:///cap.etr"), "diag:")
    add("open-over-the-cap", did_open("file:///over.etr", "#" * (CAP + 10)), "diag:E002")
    add("open-over-the-cap-multibyte", did_open("file:///over2.etr", "é" * (CAP // 2 + 10)),
        "diag:E002")
    add("open-50MB", did_open("file:///50mb.etr", "#" * (50 * 1024 ** 2)), -32600)
    add("hover-on-oversized", request("ov", "textDocument/hover", on("file:///over.etr")),
        -32602)
    add("change-past-the-cap", did_open("file:///grow.etr", GOOD_RULE) + notify(
        "textDocument/didChange", {"textDocument": {"uri": "file:///grow.etr", "version": 2},
                                   "contentChanges": [{"text": "#" * (CAP + 1)}]}),
        "diag:", "diag:E002")
    add("many-lines", did_open("file:///lines.etr", "\n" * 1_000_000)
        + asked("file:///lines.etr"), "diag:")
    add("one-long-line", did_open("file:///long.etr", "row 1: robot 1 ball 12 -> 6" + "-6" *
                                  100_000 + "\n"), "diag:E001")

    # -- after shutdown: requests -32600, notifications nothing; then exit
    add("after-shutdown-hover", request("post1", "textDocument/hover", on(PROBE_URI)), -32600,
        stage="after")
    add("after-shutdown-shutdown", request("post2", "shutdown"), -32600, stage="after")
    add("after-shutdown-didOpen", did_open("file:///post.etr", GOOD_RULE), stage="after")

    # -- the input ends inside a message
    add("end-short-body", b"Content-Length: 500\r\n\r\n" + body, -32700, stage="end")
    add("end-inside-header", b"Content-Length: 5", -32700, stage="end")
    return cases


def probe(i: int) -> bytes:
    return request(f"probe-{i}", "textDocument/documentSymbol",
                   {"textDocument": {"uri": PROBE_URI}})


def stream(cases: list[Case], *, shutdown: bool = True) -> bytes:
    """The whole input of one run: the stages in order, a probe after each session case."""
    return b"".join(halves(cases, shutdown=shutdown))


def halves(cases: list[Case], *, shutdown: bool = True) -> tuple[bytes, bytes]:
    """:func:`stream` in two: up to ``shutdown``, and what follows it (which a client
    sends once ``shutdown`` is answered)."""
    parts = [c.data for c in cases if c.stage == "before"]
    parts += [INIT, INITIALIZED, did_open(PROBE_URI, GOOD_RULE)]
    for i, c in enumerate(cases):
        if c.stage == "session":
            parts += [c.data, probe(i)]
    after = [c.data for c in cases if c.stage == "after"]
    if shutdown or after:
        parts.append(request("bye", "shutdown"))
    rest = after
    ends = [c.data for c in cases if c.stage == "end"]
    if not ends:
        rest.append(notify("exit"))
    rest += ends[:1]
    return b"".join(parts), b"".join(rest)


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))


BYE = b'"id": "bye"'
"""How the answer to the runner's shutdown begins (as pygls writes JSON)."""


def _answered(out: IO[bytes], deadline: float) -> None:
    """Wait until the server's output holds the answer to shutdown (or the deadline)."""
    seen = 0
    while time.monotonic() < deadline:
        size = os.fstat(out.fileno()).st_size
        if size > seen:
            tail = os.pread(out.fileno(), size - seen + len(BYE), max(seen - len(BYE), 0))
            if BYE in tail:
                return
            seen = size
        time.sleep(0.05)


def run_server(data: bytes | tuple[bytes, bytes], cwd: Path
               ) -> tuple[list[dict[str, object]], str, int | None]:
    """Everything the server wrote (messages), its stderr, its exit status (None: hung).

    ``data`` in two halves (:func:`halves`): the second is sent once shutdown is
    answered, as a client does (exit drops every lint still wanted)."""
    first, then = data if isinstance(data, tuple) else (data, b"")
    deadline = time.monotonic() + SECONDS
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        proc = subprocess.Popen([sys.executable, "-m", "etkb", "lsp"], stdin=subprocess.PIPE,
                                stdout=out, stderr=err, cwd=cwd, preexec_fn=_limits)
        try:
            if then:
                feed = threading.Thread(target=_feed, args=(proc, first), daemon=True)
                feed.start()
                _answered(out, deadline)
                feed.join(max(deadline - time.monotonic(), 0))
                first = then
            proc.communicate(first, timeout=max(deadline - time.monotonic(), 1))
            status: int | None = proc.returncode
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            status = None
        except BrokenPipeError:
            status = proc.wait()
        out.seek(0)
        err.seek(0)
        return parse_messages(out.read()), err.read().decode("utf-8", "replace"), status


def _feed(proc: subprocess.Popen[bytes], data: bytes) -> None:
    try:
        assert proc.stdin is not None
        proc.stdin.write(data)
        proc.stdin.flush()
    except (BrokenPipeError, ValueError):
        pass


def parse_messages(data: bytes) -> list[dict[str, object]]:
    messages = []
    while data:
        head, sep, rest = data.partition(b"\r\n\r\n")
        if not sep:
            break
        length = next(int(line.split(b":")[1]) for line in head.split(b"\r\n")
                      if line.lower().startswith(b"content-length"))
        messages.append(json.loads(rest[:length]))
        data = rest[length:]
    return messages


def answers(message: dict[str, object]) -> object | None:
    """What a message counts as in a case's expectation (None: not counted)."""
    error = message.get("error")
    if isinstance(error, dict) and message.get("id") != "init":
        return error.get("code")
    if message.get("method") == "textDocument/publishDiagnostics":
        params = message["params"]
        assert isinstance(params, dict)
        if params["uri"] == PROBE_URI:
            return None
        codes = sorted({str(d.get("code")) for d in params["diagnostics"]})
        return "diag:" + ",".join(c for c in codes if c in ("E001", "E002"))
    return None


def classify(cases: list[Case], messages: list[dict[str, object]], stderr: str,
             status: int | None) -> dict[str, str]:
    """Each case's class: ``answered`` when it got exactly its answers and the server
    went on; else what went wrong.

    An answer goes to the case between whose probes it came, but diagnostics go to the
    case that opened their document, and an answer with an id to the case that sent
    it: a long document is linted off the server's loop, so its diagnostics and the
    answers that wait for them may come after later cases' answers.
    """
    text = json.dumps(messages) + stderr
    classes: dict[str, str] = {}
    by_case: dict[int, list[object]] = {}
    current: int | str = "before"
    probed: set[int] = set()
    session = [i for i, c in enumerate(cases) if c.stage == "session"]
    order = iter(session)
    current = next(order, -1)
    before: list[object] = []
    after: list[object] = []
    state = "before"
    owners: dict[bytes, int | None] = {}

    def owner(named: bytes) -> int | None:
        if named not in owners:
            owners[named] = next((i for i in session if named in cases[i].data), None)
        return owners[named]

    for m in messages:
        if m.get("id") == "init":
            state = "session"
            continue
        if m.get("id") == "bye":
            state = "after"
            continue
        mid = m.get("id")
        if isinstance(mid, str) and mid.startswith("probe-"):
            probed.add(int(mid.split("-")[1]))
            current = next(order, -1)
            continue
        got = answers(m)
        if got is None:
            continue
        if m.get("method") == "textDocument/publishDiagnostics":
            uri = m["params"]["uri"]  # type: ignore[index]
            case = owner(b'"uri": ' + json.dumps(uri, ensure_ascii=False).encode())
        else:  # a string id is its case's own; a number may be another's too
            case = owner(b'"id": ' + json.dumps(mid, ensure_ascii=False).encode()) \
                if isinstance(mid, str) else None
        if case is not None and state != "before":
            by_case.setdefault(case, []).append(got)
            continue
        if state == "before":
            before.append(got)
        elif state == "session":
            by_case.setdefault(current, []).append(got)
        else:
            after.append(got)
    pending = {"before": before, "after": after}
    for i, c in enumerate(cases):
        if status is None:
            classes[c.name] = "hang"
            continue
        if "Traceback" in text or "MemoryError" in stderr:
            classes[c.name] = "memory" if "MemoryError" in stderr else "traceback"
            continue
        if SECRET in text:
            classes[c.name] = "read"
            continue
        if c.stage == "session":
            if i not in probed:
                classes[c.name] = "deaf"
                continue
            got = by_case.get(i, [])
        elif c.stage in pending:
            got = pending[c.stage][:len(c.expect)]
            del pending[c.stage][:len(c.expect)]
        else:  # the end: what came after the last probe
            got = [a for a in after if a in c.expect][:len(c.expect)] or \
                [x for x in by_case.get(-1, []) if x in c.expect]
        classes[c.name] = "answered" if got == c.expect else f"wrong {got}"
    return classes


def run_corpus(root: Path, *, separate: bool = False) -> dict[str, str]:
    cases = build_cases(root)
    session = [c for c in cases if c.stage != "end"]
    ends = [c for c in cases if c.stage == "end"]
    classes: dict[str, str] = {}
    groups = [[c] for c in session] if separate else [session]
    groups += [[c] for c in ends]
    for group in groups:
        messages, stderr, status = run_server(halves(group), root)
        classes.update(classify(group, messages, stderr, status))
    return classes


def counts(classes: dict[str, str]) -> Counter[str]:
    return Counter(v.split(" ")[0] for v in classes.values())


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as folder:
        found = run_corpus(Path(folder), separate="--separate" in sys.argv)
    for name, verdict in found.items():
        if verdict != "answered":
            print(f"{name}: {verdict}")
    print(dict(counts(found)), f"{len(found)} cases")

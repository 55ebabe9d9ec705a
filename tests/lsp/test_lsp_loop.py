"""The language server's loop is never held by a long lint: a live `etkb lsp` over stdio.

A document of tens of thousands of distinct rows takes the linter seconds (one at the
8 MB cap, tens of seconds). These tests talk to the real process and judge the order
of its answers: what the loop answers while a long lint runs, what a request on the
long document answers from, what ``shutdown`` and ``exit`` do to a lint under way.
"""

from __future__ import annotations

import json
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip("pygls")

from tests.lsp.hostile import INIT, INITIALIZED, _limits, did_open, notify, request  # noqa: E402

WAIT = 120
"""Seconds any one answer may take before the test fails (a hang, not a slow case)."""
EXIT_SECONDS = 15
"""How long ``exit`` may take to end the process, far less than the lint it cuts."""
SMALL = "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n"


def rows(n: int) -> str:
    """``n`` distinct rows, each new to the parser (about 0.2 ms of lint each)."""
    return "".join(f"row {i}: robot {1 + i % 4} ball {1 + i % 12} -> <u>6-2</u>-5 "
                   f"count 2×1=2\n" for i in range(n))


class Live:
    """A running `etkb lsp`: bytes in, each message it writes kept in arrival order."""

    def __init__(self, cwd: Path) -> None:
        self.proc = subprocess.Popen([sys.executable, "-m", "etkb", "lsp"], cwd=cwd,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, preexec_fn=_limits)
        self.messages: list[dict[str, object]] = []
        self._arrived: queue.Queue[dict[str, object]] = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        out = self.proc.stdout
        assert out is not None
        while True:
            length = None
            while True:
                line = out.readline()
                if not line:
                    return
                if line.lower().startswith(b"content-length:"):
                    length = int(line.split(b":")[1])
                elif line == b"\r\n" and length is not None:
                    break
            self._arrived.put(json.loads(out.read(length)))

    def send(self, data: bytes) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(data)
        self.proc.stdin.flush()

    def until(self, wanted: object) -> dict[str, object]:
        """Read on until the answer of request ``wanted`` has come."""
        deadline = time.monotonic() + WAIT
        while True:
            message = self._arrived.get(timeout=max(deadline - time.monotonic(), 0.01))
            self.messages.append(message)
            if message.get("id") == wanted and "method" not in message:
                return message

    def index(self, wanted: object) -> int:
        return next(i for i, m in enumerate(self.messages)
                    if m.get("id") == wanted and "method" not in m)

    def diagnostics(self, uri: str) -> list[tuple[int, object]]:
        """(index, version) of each publication for ``uri``."""
        return [(i, m["params"]["version"]) for i, m in enumerate(self.messages)  # type: ignore[index]
                if m.get("method") == "textDocument/publishDiagnostics"
                and m["params"]["uri"] == uri]  # type: ignore[index]

    def end(self) -> tuple[int | None, str]:
        """Close the input, drain the output; the exit status and standard error."""
        try:
            assert self.proc.stdin is not None
            self.proc.stdin.close()
        except BrokenPipeError:
            pass
        try:
            self.proc.wait(WAIT)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        while not self._arrived.empty():
            self.messages.append(self._arrived.get())
        assert self.proc.stderr is not None
        return self.proc.returncode, self.proc.stderr.read().decode("utf-8", "replace")


def symbols(msg_id: str, uri: str) -> bytes:
    return request(msg_id, "textDocument/documentSymbol", {"textDocument": {"uri": uri}})


def change(uri: str, version: int, text: str) -> bytes:
    return notify("textDocument/didChange", {"textDocument": {"uri": uri, "version": version},
                                             "contentChanges": [{"text": text}]})


def test_a_small_document_is_answered_while_a_long_one_lints_and_stale_lints_are_dropped(
        tmp_path):
    # Before: the long document was linted in the loop, once per version, and nothing
    # else was answered meanwhile.
    big, small = (tmp_path / "big.etr").as_uri(), (tmp_path / "small.etr").as_uri()
    text = rows(20_000)
    live = Live(tmp_path)
    live.send(INIT + INITIALIZED + did_open(big, text) + change(big, 2, text + "row 0: robot\n")
              + symbols("big", big) + did_open(small, SMALL) + symbols("small", small))
    answer = live.until("big")
    live.send(request("bye", "shutdown"))
    live.until("bye")
    live.send(notify("exit"))
    status, stderr = live.end()
    assert status == 0, stderr
    assert "Traceback" not in stderr
    # The small document, asked after the long one, is answered before the long one's
    # lint is done (its diagnostics, and the answer that waits for them).
    published = live.diagnostics(big)
    assert live.index("small") < published[0][0] < live.index("big")
    # Only the latest version is published; the request answers from it.
    assert [version for _, version in published] == [2]
    assert len(answer["result"]) == 20_000  # type: ignore[arg-type]
    assert [version for _, version in live.diagnostics(small)] == [1]


def test_shutdown_drops_a_lint_under_way_and_nothing_is_published_after_it(tmp_path):
    # Before: shutdown was answered only once the lint before it was done (and
    # published); a lint off the loop that shutdown waited for hung exit.
    big = (tmp_path / "big.etr").as_uri()
    text = rows(10_000)
    live = Live(tmp_path)
    started = time.monotonic()
    live.send(INIT + INITIALIZED + did_open(big, text) + symbols("first", big))
    live.until("first")  # the length of one lint of this document, roughly
    lint = time.monotonic() - started
    live.send(change(big, 2, text + "row 0: robot\n") + request("bye", "shutdown"))
    live.until("bye")
    time.sleep(1.5 * lint + 1)  # the time version 2's lint would take, and more
    live.send(notify("exit"))
    status, stderr = live.end()
    assert status == 0, stderr
    assert [version for _, version in live.diagnostics(big)] == [1]
    assert live.diagnostics(big)[-1][0] < live.index("bye") == len(live.messages) - 1


def test_exit_mid_lint_ends_the_process_at_once(tmp_path):
    # Before: exit came after a lint of tens of seconds, or waited for it.
    big, small = (tmp_path / "big.etr").as_uri(), (tmp_path / "small.etr").as_uri()
    live = Live(tmp_path)
    live.send(INIT + INITIALIZED + did_open(big, rows(120_000)) + did_open(small, SMALL)
              + symbols("small", small))
    live.until("small")  # the loop is past the long document's open: its lint is under way
    live.send(request("bye", "shutdown"))
    live.until("bye")
    live.send(notify("exit"))  # the input stays open: exit alone must end the process
    try:
        status = live.proc.wait(EXIT_SECONDS)
    except subprocess.TimeoutExpired:
        status = None
    code, stderr = live.end()
    assert status == 0, f"exit left the process running ({code}): {stderr[-500:]}"
    assert live.diagnostics(big) == []  # it ended mid-lint
    assert "Traceback" not in stderr and "Fatal" not in stderr, stderr

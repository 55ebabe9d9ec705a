"""The language server's transport against the hostile corpus (tests/lsp/hostile.py)."""

from __future__ import annotations

import io
import json

import pytest

pytest.importorskip("pygls")

from etkb.lsp.transport import MAX_HEADER_LINE, MessageFilter  # noqa: E402
from tests.lsp import hostile  # noqa: E402


def test_every_hostile_message_gets_its_answer_and_the_server_goes_on(tmp_path):
    classes = hostile.run_corpus(tmp_path)
    wrong = {name: verdict for name, verdict in classes.items() if verdict != "answered"}
    assert not wrong, f"{len(wrong)} of {len(classes)} cases: {wrong}"
    assert len(classes) >= 120


def _filter(data: bytes) -> tuple[MessageFilter, list[dict], list[bytes]]:
    sent: list[bytes] = []
    f = MessageFilter(io.BytesIO(data), sent.append, lambda message: None)
    passed = []
    while True:
        header = f.readline()
        if not header:
            break
        assert f.readline() == b"\r\n"
        passed.append(f.read(int(header.split(b":")[1])))
    return f, [json.loads(m.split(b"\r\n\r\n", 1)[1]) for m in sent], passed


GOOD = hostile.INIT + hostile.request(2, "shutdown")


@pytest.mark.parametrize("junk", [
    b"Content-Length: x\r\n\r\n{}", b"Content-Length: 2\r\nContent-Length: 2\r\n\r\n{}",
    b"no header at all\r\n", b"X: " + b"y" * (3 * MAX_HEADER_LINE) + b"\r\n\r\n",
    b"Content-Length: 1" + b"0" * 30 + b"\r\n\r\n", b'{"jsonrpc": "2.0"}Content-Type: x\r\n\r\n',
])
def test_after_a_malformed_header_the_next_message_is_read(junk):
    f, answers, passed = _filter(junk + GOOD)
    assert [a["error"]["code"] for a in answers] in ([-32700], [-32600])
    assert [json.loads(p)["method"] for p in passed] == ["initialize", "shutdown"]


def test_a_huge_content_length_is_skipped_unread():
    f, answers, passed = _filter(b"Content-Length: 99999999999999\r\n\r\n" + GOOD)
    assert answers[0]["error"]["code"] == -32600 and len(passed) == 2


def test_requests_before_initialize_and_after_shutdown_get_the_protocols_answer():
    data = (hostile.request(1, "textDocument/hover", hostile.on("file:///x")) + GOOD
            + hostile.request(3, "textDocument/hover", hostile.on("file:///x"))
            + hostile.notify("exit"))
    f, answers, passed = _filter(data)
    assert [(a["id"], a["error"]["code"]) for a in answers] == [(1, -32002), (3, -32600)]
    assert [json.loads(p)["method"] for p in passed] == ["initialize", "shutdown", "exit"]


def test_a_document_over_the_cap_is_passed_on_empty_and_named():
    text = "#" * (hostile.CAP + 1)
    data = hostile.INIT + hostile.did_open("file:///big.etr", text)
    f, answers, passed = _filter(data)
    assert json.loads(passed[1])["params"]["textDocument"]["text"] == ""
    assert set(f.oversized) == {"file:///big.etr"}


@pytest.mark.parametrize("settings", ["tool = 3\n", "[tool.etkb.lint]\nselect = [1]\n",
                                      "a = " + "[" * 100_000, b"\xff\xfe"])
def test_bad_settings_still_give_diagnostics_and_a_message_saying_what_is_wrong(tmp_path,
                                                                               settings):
    (tmp_path / "pyproject.toml").write_bytes(
        settings.encode() if isinstance(settings, str) else settings)
    uri = (tmp_path / "r.etr").as_uri()
    data = (hostile.INIT + hostile.INITIALIZED
            + hostile.did_open(uri, "row 7: robot 1 ball 5 -> 2-6-1<>5\n")
            + hostile.request("bye", "shutdown") + hostile.notify("exit"))
    messages, stderr, status = hostile.run_server(data, tmp_path)
    assert status == 0, stderr
    published = [m["params"] for m in messages
                 if m.get("method") == "textDocument/publishDiagnostics"]
    assert [d["code"] for d in published[0]["diagnostics"]] == ["W202"]
    shown = [m["params"]["message"] for m in messages if m.get("method") == "window/showMessage"]
    assert len(shown) == 1 and "pyproject.toml" in shown[0] and "defaults" in shown[0]

"""The language server, round 3: the costs a client can ask for that no single message
shows: many edits in one change, a burst of changes, hundreds of documents at the cap,
a URI a hundred thousand characters long; and the lifecycle's last holes.

Cases are raw bytes to a real `etkb lsp`, judged as tests/lsp/hostile.py judges its
corpus (each case's answers, then a probe that must be answered), with the server's
memory and time capped. The input is a file, not a pipe, so that what is waiting to
be read (and so what is merged) does not depend on how fast this process writes.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

pytest.importorskip("pygls")

from etkb.lsp.transport import MAX_OPEN_BYTES  # noqa: E402
from tests.lsp import hostile  # noqa: E402
from tests.lsp.hostile import (  # noqa: E402
    CAP,
    GOOD_RULE,
    Case,
    asked,
    classify,
    did_open,
    notify,
    parse_messages,
    request,
)

SECONDS = 180
"""Wall-clock cap of one server run: a hang, not a slow case."""


def change(uri: str, version: int, *edits: dict[str, object]) -> bytes:
    return notify("textDocument/didChange", {"textDocument": {"uri": uri, "version": version},
                                             "contentChanges": list(edits)})


def insert(text: str, line: int = 0) -> dict[str, object]:
    at = {"line": line, "character": 0}
    return {"range": {"start": at, "end": at}, "text": text}


def run(case: Case, cwd: Path) -> tuple[str, list[dict[str, object]]]:
    """The case's class, and every message the server wrote."""
    with tempfile.TemporaryFile() as stdin, tempfile.TemporaryFile() as out, \
            tempfile.TemporaryFile() as err:
        stdin.write(hostile.stream([case]))
        stdin.seek(0)
        proc = subprocess.Popen([sys.executable, "-m", "etkb", "lsp"], stdin=stdin, stdout=out,
                                stderr=err, cwd=cwd, preexec_fn=hostile._limits)
        try:
            proc.wait(timeout=SECONDS)
            status: int | None = proc.returncode
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            status = None
        out.seek(0)
        err.seek(0)
        messages = parse_messages(out.read())
        stderr = err.read().decode("utf-8", "replace")
    return classify([case], messages, stderr, status)[case.name], messages


def diagnostics_of(messages: list[dict[str, object]], uri: str) -> list[dict[str, object]]:
    return [m["params"] for m in messages  # type: ignore[misc]
            if m.get("method") == "textDocument/publishDiagnostics"
            and m["params"]["uri"] == uri]  # type: ignore[index]


LONG = "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n" * 4000  # 200 KB, 4000 lines


def test_ten_thousand_edits_in_one_change_do_not_stall_the_server(tmp_path):
    # Before: pygls rebuilt the text once per edit, an hour's work for this message.
    uri = "file:///edits.etr"
    edits = [insert("#" * 1000)] * 16000
    verdict, messages = run(Case("many-edits", did_open(uri, "") + change(uri, 2, *edits),
                                 ["diag:", "diag:E002"]), tmp_path)
    assert verdict == "answered"
    last = diagnostics_of(messages, uri)[-1]["diagnostics"]
    assert "more than the server follows" in last[0]["message"]  # type: ignore[index]


def test_a_document_out_of_step_is_refused_until_it_is_sent_whole_again(tmp_path):
    uri = "file:///edits2.etr"
    data = (did_open(uri, LONG) + change(uri, 2, *[insert("#")] * 3000)
            + request("h", "textDocument/hover", hostile.on(uri))
            + change(uri, 3, {"text": GOOD_RULE}))
    verdict, messages = run(Case("out-of-step", data, ["diag:", "diag:E002", -32602,
                                                       "diag:"]), tmp_path)
    assert verdict == "answered"
    assert diagnostics_of(messages, uri)[-1]["version"] == 3


def test_edits_within_the_bound_are_applied_as_sent(tmp_path):
    uri = "file:///fine.etr"
    data = did_open(uri, LONG) + change(uri, 2, *[insert("# a note\n", line=i)
                                                  for i in range(0, 200, 2)])
    verdict, messages = run(Case("fine", data, ["diag:", "diag:"]), tmp_path)
    assert verdict == "answered"
    assert diagnostics_of(messages, uri)[-1]["version"] == 2


def test_a_burst_of_changes_waiting_in_the_input_is_linted_once(tmp_path):
    # Before: one lint per change, the loop busy for each.
    uri = "file:///burst.etr"
    data = did_open(uri, LONG) + b"".join(change(uri, v, {"text": LONG + "#" * v})
                                          for v in range(2, 42))
    verdict, messages = run(Case("burst", data, ["diag:", "diag:"]), tmp_path)
    assert verdict == "answered"
    published = diagnostics_of(messages, uri)
    assert [p["version"] for p in published] == [1, 41]


def test_incremental_edits_waiting_in_the_input_are_merged_in_order(tmp_path):
    uri = "file:///merge.etr"
    data = did_open(uri, "") + b"".join(change(uri, v, insert("row 3: robot 1 ball 12 -> "
                                                                 "<u>6-2</u>-5 count 2×1=2\n"))
                                        for v in range(2, 12))
    data += request("sym", "textDocument/documentSymbol", {"textDocument": {"uri": uri}})
    verdict, messages = run(Case("merge", data, ["diag:", "diag:W401"]), tmp_path)
    # W401 is not one the corpus counts: only E001/E002 are, so the merged change's
    # diagnostics count as "diag:"
    assert verdict in ("answered", "wrong ['diag:', 'diag:']"), verdict
    symbols = next(m for m in messages if m.get("id") == "sym")["result"]
    assert len(symbols) == 10  # type: ignore[arg-type]
    assert [p["version"] for p in diagnostics_of(messages, uri)] == [1, 11]


def test_hundreds_of_documents_at_the_cap_do_not_exhaust_memory_and_a_close_makes_room(
        tmp_path):
    doc = "#" * (CAP - 10)  # one line over the longest a line may be: one finding
    kept = (MAX_OPEN_BYTES - len(GOOD_RULE)) // len(doc)  # beside the probe's document
    # Each kept document is asked about, so that its lint (off the loop, at this length)
    # is done before shutdown drops the lints nobody waits for.
    data = b"".join(did_open(f"file:///m{i}.etr", doc) + (asked(f"file:///m{i}.etr")
                                                          if 0 < i < kept else b"")
                    for i in range(kept + 2))
    data += notify("textDocument/didClose", {"textDocument": {"uri": "file:///m0.etr"}})
    data += did_open("file:///late.etr", doc) + asked("file:///late.etr")
    case = Case("many", data)
    messages, stderr, status = hostile.run_server(hostile.halves([case]), tmp_path)
    verdict = classify([case], messages, stderr, status)["many"]
    assert verdict.split()[0] in ("answered", "wrong"), verdict  # heard, in its memory cap:
    # "wrong" only as the diagnostics of the lints off the loop come after the others
    codes = {uri: [[d["code"] for d in p["diagnostics"]] for p in diagnostics_of(messages, uri)]
             for uri in [f"file:///m{i}.etr" for i in range(kept + 2)] + ["file:///late.etr"]}
    assert codes.pop("file:///m0.etr")[-1] == []  # closed: its diagnostics cleared
    refused = diagnostics_of(messages, f"file:///m{kept + 1}.etr")[0]["diagnostics"]
    assert "the open documents hold more than" in refused[0]["message"]  # type: ignore[index]
    assert codes == {**{f"file:///m{i}.etr": [["E001"]] for i in range(1, kept)},
                     f"file:///m{kept}.etr": [["E002"]], f"file:///m{kept + 1}.etr": [["E002"]],
                     "file:///late.etr": [["E001"]]}


@pytest.mark.parametrize("uri", ["file:///" + "a/" * 50_000 + "x.etr",
                                 "file:///" + "%2F" * 30_000 + "x.etr",
                                 "file:///" + "b" * 100_000 + ".etr"],
                         ids=["deep", "quoted-slashes", "long-name"])
def test_a_uri_of_a_hundred_thousand_characters_is_linted(tmp_path, uri):
    # Before: the settings were looked for in each of its 50,000 parents at once
    # (memory squared in its length): a MemoryError in place of diagnostics.
    verdict, _ = run(Case("long-uri", did_open(uri, GOOD_RULE), ["diag:"]), tmp_path)
    assert verdict == "answered"


def test_initialize_sent_as_a_notification_is_dropped_not_answered(tmp_path):
    verdict, messages = run(Case("init-notification", notify("initialize", {}), []), tmp_path)
    assert verdict == "answered"
    assert any("initialize sent as a notification" in str(m.get("params"))
               for m in messages)

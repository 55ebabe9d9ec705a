"""Diagnostics latency of `etkb lsp` on the 211 rows of Tables 2-17.

Run: ``python benchmarks/bench_lsp.py``. A pygls client starts the server over
stdio, opens the paper's tables and then edits one line at a time (a space
typed at the end of a different row each time, the way a person edits); each
edit's latency runs from sending ``didChange`` to receiving the diagnostics for
that version. The baseline, measured in the same run: linting the whole text
from scratch in this process (``lint_text``), what a server without the line
cache would do on every change. The goal is a median under 50 ms.
"""

from __future__ import annotations

import asyncio
import statistics
import sys
import time

from lsprotocol import types
from pygls.lsp.client import LanguageClient

from etkb.lang.lint import lint_text
from etkb.lang.paper import paper_rules_path

EDITS = 200
URI = "file:///bench/tables.etr"


async def server_latencies(text: str) -> list[float]:
    client = LanguageClient("etkb-bench", "1")
    arrived: dict[int | None, float] = {}
    events: dict[int, asyncio.Event] = {}

    @client.feature(types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    def on_diagnostics(params: types.PublishDiagnosticsParams) -> None:
        arrived[params.version] = time.perf_counter()
        if params.version in events:
            events[params.version].set()

    await client.start_io(sys.executable, "-m", "etkb", "lsp")
    await client.initialize_async(types.InitializeParams(capabilities=types.ClientCapabilities()))
    client.initialized(types.InitializedParams())
    events[1] = asyncio.Event()
    client.text_document_did_open(types.DidOpenTextDocumentParams(
        types.TextDocumentItem(URI, "etr", 1, text)))
    await asyncio.wait_for(events[1].wait(), 60)
    rows = [i for i, line in enumerate(text.split("\n")) if line.startswith("row ")]
    lengths = {i: len(line) for i, line in enumerate(text.split("\n"))}
    latencies = []
    for n in range(EDITS):
        version = n + 2
        line = rows[n % len(rows)]
        at = types.Position(line, lengths[line])
        lengths[line] += 1
        events[version] = asyncio.Event()
        sent = time.perf_counter()
        client.text_document_did_change(types.DidChangeTextDocumentParams(
            types.VersionedTextDocumentIdentifier(version=version, uri=URI),
            [types.TextDocumentContentChangePartial(range=types.Range(at, at), text=" ")]))
        await asyncio.wait_for(events[version].wait(), 60)
        latencies.append(arrived[version] - sent)
    await client.shutdown_async(None)
    client.exit(None)
    await client.stop()
    return latencies


def main() -> None:
    text = paper_rules_path().read_text(encoding="utf-8")
    rows = text.count("\nrow ")
    latencies = asyncio.run(server_latencies(text))
    lint_text(text)
    scratch = []
    for _ in range(15):
        start = time.perf_counter()
        lint_text(text)
        scratch.append(time.perf_counter() - start)
    median, baseline = statistics.median(latencies), statistics.median(scratch)
    p90 = sorted(latencies)[int(0.9 * len(latencies))]
    print(f"{rows} rows, {EDITS} one-line edits through `etkb lsp` over stdio")
    print(f"  change -> diagnostics, median:       {median * 1000:8.2f} ms "
          f"(p90 {p90 * 1000:.2f} ms;"
          f" goal 50 ms)")
    print(f"  lint_text from scratch, median:      {baseline * 1000:8.2f} ms (baseline)")
    print(f"  server / from scratch:               {median / baseline:8.2f} x")


if __name__ == "__main__":
    main()

"""Diagnostics of `etkb lsp` on a change: the paper's 211 rows and a 10,000-row file.

Run: ``python benchmarks/bench_lsp.py`` (``--quick``: fewer edits, no 10,000-row file
over the wire). Each edit types a space at the end of a different row, the way a person
edits. Three figures for each file:

* **in the server's process, CPU time** (``process_time``): what a change costs the
  server's handler (the document built and parsed through the line cache, every check
  run, the findings turned into the protocol's diagnostics), against the same handler
  with a fresh cache on every change (a from-scratch lint);
* **through `etkb lsp` over stdio, wall time**: a pygls client starts the server and
  times each edit from sending ``didChange`` to receiving that version's diagnostics;
* **the server process's CPU per change**: after three edits not counted (the first
  change builds pygls's converters), its user + system time from ``/proc/PID/stat``
  over all the edits, divided by their number (the round trip's JSON included; clock
  ticks, so only the mean over many edits means anything).

The goal (issue 26): p90 of the diagnostics on the tables at most 10 ms, and the line
cache kept only if it pays. On a loaded machine the wall time is mostly waiting for a
core; the CPU figures are what the server itself spends.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import harness
from lsprotocol import types
from pygls.lsp.client import LanguageClient

from etkb.lang.incremental import LineParser
from etkb.lang.lint import lint_text
from etkb.lang.paper import paper_rules_path
from etkb.lang.selection import filter_findings
from etkb.lsp import features

GOAL_P90 = 0.010
"""Issue 26's goal: seconds, p90 of a change's diagnostics on the tables."""
URI = "file:///bench/rules.etr"
WARM = 3
"""Edits sent first and not counted: the protocol's first change builds its converters."""


def _server_cpu(pid: int) -> float:
    """Seconds of CPU (user + system) the process ``pid`` has used so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _rows(text: str) -> list[int]:
    return [i for i, line in enumerate(text.split("\n")) if line.startswith(("row ", "rule:"))]


def edited(text: str, edits: int) -> list[str]:
    """The document after each of ``edits`` one-space edits, each to the original text on
    a different row (so a from-scratch lint sees one changed line, as in an editor)."""
    lines = text.split("\n")
    rows = _rows(text)
    out = []
    for n in range(edits):
        changed = list(lines)
        changed[rows[n % len(rows)]] += " " * (1 + n // len(rows))
        out.append("\n".join(changed))
    return out


def in_process(texts: list[str], cached: bool) -> list[float]:
    """CPU seconds of the change handler's work on each text: through the line cache
    (``cached``), or a from-scratch lint of the whole text (``lint_text``) whose findings
    are turned into the protocol's diagnostics the same way."""
    shared = LineParser()
    features.diagnostics(features.Document(texts[0], "rules.etr", shared))  # the open
    out = []
    for text in texts:
        if cached:
            start = time.process_time()
            features.diagnostics(features.Document(text, "rules.etr", shared))
        else:
            doc = features.Document(text, "rules.etr", shared)  # only for its positions
            start = time.process_time()
            features.diagnostics(doc, filter_findings(lint_text(text, "rules.etr"), text,
                                                      doc.selection))
        out.append(time.process_time() - start)
    return out


async def server_latencies(text: str, edits: int) -> tuple[list[float], float]:
    """Each edit's wall seconds from ``didChange`` to its diagnostics, and the server's
    CPU seconds per edit."""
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
    await asyncio.wait_for(events[1].wait(), 600)
    rows = _rows(text)
    lengths = {i: len(line) for i, line in enumerate(text.split("\n"))}
    latencies = []
    pid = client._server.pid  # type: ignore[union-attr]
    cpu = 0.0
    for n in range(WARM + edits):
        if n == WARM:
            cpu = _server_cpu(pid)
        version = n + 2
        line = rows[n % len(rows)]
        at = types.Position(line, lengths[line])
        lengths[line] += 1
        events[version] = asyncio.Event()
        sent = time.perf_counter()
        client.text_document_did_change(types.DidChangeTextDocumentParams(
            types.VersionedTextDocumentIdentifier(version=version, uri=URI),
            [types.TextDocumentContentChangePartial(range=types.Range(at, at), text=" ")]))
        await asyncio.wait_for(events[version].wait(), 600)
        if n >= WARM:
            latencies.append(arrived[version] - sent)
    cpu = (_server_cpu(pid) - cpu) / edits
    await client.shutdown_async(None)
    client.exit(None)
    await client.stop()
    return latencies, cpu


def _ms(values: list[float]) -> str:
    ordered = sorted(values)
    return (f"median {statistics.median(values) * 1000:7.2f} ms, "
            f"p90 {ordered[int(0.9 * len(ordered))] * 1000:7.2f} ms")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="fewer edits; the 10,000-row file in-process only")
    args = parser.parse_args(argv)
    from bench_kb import write_rules  # this folder is on the path of a script run

    print(harness.machine())
    with tempfile.TemporaryDirectory() as tmp:
        big = Path(tmp) / "rules-10000.etr"
        write_rules(10_000, 0, big)
        files = [("Tables 2-17", paper_rules_path().read_text(encoding="utf-8"),
                  40 if args.quick else 200, 20 if args.quick else 200),
                 ("10,000 rows", big.read_text(encoding="utf-8"), 5 if args.quick else 20,
                  0 if args.quick else 10)]
    met = True
    for name, text, local, wire in files:
        texts = edited(text, local)
        cached, scratch = in_process(texts, True), in_process(texts, False)
        print(f"{name} ({len(_rows(text)):,} rules), {local} one-line edits in-process (CPU):")
        print(f"  handler, line cache kept:    {_ms(cached)}")
        print(f"  handler, from scratch:       {_ms(scratch)}")
        ratio = statistics.median(cached) / statistics.median(scratch)
        print(f"  line cache / from scratch:   {ratio:7.2f} x")
        if wire:
            latencies, cpu = asyncio.run(server_latencies(text, wire))
            print(f"  through `etkb lsp` ({wire} edits, wall): {_ms(latencies)}")
            print(f"  server process CPU per change:  {cpu * 1000:7.2f} ms")
        if name.startswith("Tables"):
            p90 = sorted(cached)[int(0.9 * len(cached))]
            met = p90 <= GOAL_P90
            print(f"  goal: p90 <= {GOAL_P90 * 1000:.0f} ms in the server's CPU: "
                  f"{'met' if met else 'NOT met'} ({p90 * 1000:.2f} ms)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

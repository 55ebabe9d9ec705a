"""The language server, driven over stdio by pygls's own client: `etkb lsp` as an editor sees it."""

from __future__ import annotations

import asyncio
import sys
from collections.abc import AsyncIterator
from pathlib import Path

import pytest

pytest.importorskip("pygls")

from lsprotocol import types  # noqa: E402
from pygls.lsp.client import LanguageClient  # noqa: E402

from etkb.lang.paper import paper_rules_path  # noqa: E402

BAD = "field 4x4 goal 2 3\nrow 1: robot 1 ball 5 -> 2-6-1<>5  count 1\nrow 2: robot 1 ball -> 2\n"


class Session:
    """A client talking to a fresh `etkb lsp` process."""

    def __init__(self) -> None:
        self.client = LanguageClient("etkb-tests", "1")
        self.published: asyncio.Queue[types.PublishDiagnosticsParams] = asyncio.Queue()

        @self.client.feature(types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
        def on_diagnostics(params: types.PublishDiagnosticsParams) -> None:
            self.published.put_nowait(params)

    async def start(self) -> None:
        await self.client.start_io(sys.executable, "-m", "etkb", "lsp")
        await self.client.initialize_async(types.InitializeParams(
            capabilities=types.ClientCapabilities(), process_id=None, root_uri=None))
        self.client.initialized(types.InitializedParams())

    def open(self, uri: str, text: str) -> None:
        self.client.text_document_did_open(types.DidOpenTextDocumentParams(
            types.TextDocumentItem(uri=uri, language_id="etr", version=1, text=text)))

    async def diagnostics(self) -> types.PublishDiagnosticsParams:
        return await asyncio.wait_for(self.published.get(), 30)

    async def stop(self) -> None:
        await self.client.shutdown_async(None)
        self.client.exit(None)
        await self.client.stop()


async def _session() -> AsyncIterator[Session]:
    session = Session()
    await session.start()
    try:
        yield session
    finally:
        await session.stop()


def run(test: object) -> None:
    async def main() -> None:
        gen = _session()
        session = await gen.__anext__()
        try:
            await test(session)  # type: ignore[operator]
        finally:
            await gen.aclose()
    asyncio.run(main())


URI = "file:///tmp/etkb-test/bad.etr"


def test_diagnostics_on_open_and_change_carry_codes_and_ranges() -> None:
    async def check(s: Session) -> None:
        s.open(URI, BAD)
        got = await s.diagnostics()
        by_code = {d.code: d for d in got.diagnostics}
        assert set(by_code) == {"W202", "E001"}
        e001 = by_code["E001"]
        assert e001.severity == types.DiagnosticSeverity.Error
        assert (e001.range.start.line, e001.range.start.character) == (2, 20)
        assert (e001.range.end.line, e001.range.end.character) == (2, 22)
        w202 = by_code["W202"]
        assert w202.severity == types.DiagnosticSeverity.Warning
        assert (w202.range.start.line, w202.range.start.character) == (1, 25)
        assert (w202.range.end.line, w202.range.end.character) == (1, 33)
        # Fix the syntax error with an incremental change: only W202 is left.
        s.client.text_document_did_change(types.DidChangeTextDocumentParams(
            types.VersionedTextDocumentIdentifier(uri=URI, version=2),
            [types.TextDocumentContentChangePartial(
                range=types.Range(types.Position(2, 20), types.Position(2, 20)),
                text="9 ")]))
        again = await s.diagnostics()
        assert again.version == 2
        assert {d.code for d in again.diagnostics} == {"W202"}
    run(check)


def test_formatting_returns_the_canonical_text() -> None:
    async def check(s: Session) -> None:
        text = "row 1:  robot 1   ball 2 ->   Goal\n\n\n# note\n"
        s.open(URI, text)
        await s.diagnostics()
        edits = await s.client.text_document_formatting_async(types.DocumentFormattingParams(
            types.TextDocumentIdentifier(URI), types.FormattingOptions(4, True)))
        assert edits is not None and len(edits) == 1
        assert edits[0].new_text == "row 1: robot 1 ball 2 -> Goal\n\n# note\n"
        assert edits[0].range.start == types.Position(0, 0)
        # A file with a syntax error is left alone.
        s.open("file:///tmp/etkb-test/other.etr", BAD)
        await s.diagnostics()
        none = await s.client.text_document_formatting_async(types.DocumentFormattingParams(
            types.TextDocumentIdentifier("file:///tmp/etkb-test/other.etr"),
            types.FormattingOptions(4, True)))
        assert not none
    run(check)


def test_hover_symbols_and_quick_fixes_on_the_paper_tables() -> None:
    text = paper_rules_path().read_text(encoding="utf-8")
    uri = Path(paper_rules_path()).resolve().as_uri()
    line = next(i for i, x in enumerate(text.split("\n")) if x.startswith("row 3:"))

    async def check(s: Session) -> None:
        s.open(uri, text)
        published = await s.diagnostics()
        assert not [d for d in published.diagnostics
                    if d.severity == types.DiagnosticSeverity.Error]
        hover = await s.client.text_document_hover_async(types.HoverParams(
            types.TextDocumentIdentifier(uri), types.Position(line, 3)))
        assert hover is not None
        value = hover.contents.value  # type: ignore[union-attr]
        assert "Ranked tiers (best first): {6, 2} > {5}" in value
        assert "tier 1: the robot walks to 2" in value  # the tie scanned right to left
        assert "Count under the paper's rule: 2x1=2; the row says 2x1=2 (they agree)" in value
        symbols = await s.client.text_document_document_symbol_async(
            types.DocumentSymbolParams(types.TextDocumentIdentifier(uri)))
        assert symbols is not None
        rows = [x for x in symbols if x.name.startswith("row ")]
        assert len(rows) == 211
        assert rows[2].detail == "robot 1 ball 12 -> [6-2]-5"
        # Row 11 of Table 3 has a W302 whose fix is a trace: offered as a quick fix.
        w302 = next(d for d in published.diagnostics if d.code == "W302" and d.data)
        assert w302.range.start.line == line + 10  # a blank line and the heading between
        actions = await s.client.text_document_code_action_async(types.CodeActionParams(
            types.TextDocumentIdentifier(uri), w302.range,
            types.CodeActionContext(diagnostics=[w302])))
        assert actions
        action = actions[0]
        assert isinstance(action, types.CodeAction) and action.edit and action.edit.changes
        (edit,) = action.edit.changes[uri]
        assert edit.new_text == w302.data["fix"] == "<u>7-6</u>-<u>3-5</u>-1"
    run(check)

"""The language server: pygls's protocol and document sync, etkb's answers.

Diagnostics are published on open, change and save, filtered as ``etkb lint``
filters them (``[tool.etkb.lint]`` of the nearest pyproject.toml, ``# noqa``);
formatting, hover, quick fixes and document symbols answer on request.
Every open document shares one :class:`~etkb.lang.incremental.LineParser`, so an
edit re-parses only the lines it touched (docs/benchmarks.md measures a change to
the paper's 211-row file).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any
from urllib.parse import unquote, urlparse

from lsprotocol import types
from pygls.lsp.server import LanguageServer

from .. import __version__
from ..lang.incremental import LineParser
from ..lang.selection import Selection, find_settings
from . import features

__all__ = ["build_server", "serve"]


def _path(uri: str) -> str:
    parsed = urlparse(uri)
    return unquote(parsed.path) if parsed.scheme == "file" else uri


def build_server(style: str = "paper") -> LanguageServer:
    """A language server for rule files; ``style`` is how formatting prints ties."""
    server = LanguageServer("etkb", __version__,
                            text_document_sync_kind=types.TextDocumentSyncKind.Incremental)
    parser = LineParser()

    @functools.lru_cache(maxsize=256)
    def selection(folder: str) -> Selection:
        # The folder's [tool.etkb.lint], as `etkb lint` run there reads it; a broken
        # pyproject.toml leaves the defaults (`etkb lint` there says what is wrong).
        try:
            return find_settings(folder).selection()
        except (ValueError, OSError):
            return Selection()

    def document(uri: str) -> features.Document:
        text = server.workspace.get_text_document(uri).source
        path = _path(uri)
        folder = str(Path(path).parent) if uri.startswith("file:") else str(Path.cwd())
        return features.Document(text, path, parser, selection(folder))

    def publish(uri: str, version: int | None = None) -> None:
        doc = document(uri)
        server.text_document_publish_diagnostics(types.PublishDiagnosticsParams(
            uri=uri, version=version, diagnostics=features.diagnostics(doc)))

    @server.feature(types.TEXT_DOCUMENT_DID_OPEN)
    def did_open(ls: LanguageServer, params: types.DidOpenTextDocumentParams) -> None:
        publish(params.text_document.uri, params.text_document.version)

    @server.feature(types.TEXT_DOCUMENT_DID_CHANGE)
    def did_change(ls: LanguageServer, params: types.DidChangeTextDocumentParams) -> None:
        publish(params.text_document.uri, params.text_document.version)

    @server.feature(types.TEXT_DOCUMENT_DID_SAVE)
    def did_save(ls: LanguageServer, params: types.DidSaveTextDocumentParams) -> None:
        publish(params.text_document.uri)

    @server.feature(types.TEXT_DOCUMENT_DID_CLOSE)
    def did_close(ls: LanguageServer, params: types.DidCloseTextDocumentParams) -> None:
        server.text_document_publish_diagnostics(types.PublishDiagnosticsParams(
            uri=params.text_document.uri, diagnostics=[]))

    @server.feature(types.TEXT_DOCUMENT_FORMATTING)
    def formatting(ls: LanguageServer, params: types.DocumentFormattingParams
                   ) -> list[types.TextEdit] | None:
        return features.formatting(document(params.text_document.uri), style)

    @server.feature(types.TEXT_DOCUMENT_HOVER)
    def hover(ls: LanguageServer, params: types.HoverParams) -> types.Hover | None:
        return features.hover(document(params.text_document.uri), params.position)

    @server.feature(types.TEXT_DOCUMENT_CODE_ACTION,
                    types.CodeActionOptions(code_action_kinds=[types.CodeActionKind.QuickFix]))
    def code_action(ls: LanguageServer, params: types.CodeActionParams
                    ) -> list[types.CodeAction]:
        uri = params.text_document.uri
        return features.code_actions(document(uri), uri, params.range)

    @server.feature(types.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    def document_symbol(ls: LanguageServer, params: types.DocumentSymbolParams
                        ) -> list[types.DocumentSymbol]:
        return features.symbols(document(params.text_document.uri))

    return server


def serve(style: str = "paper", **io: Any) -> None:
    """Run the server over standard input and output until the client says exit."""
    build_server(style).start_io(**io)

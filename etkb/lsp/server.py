"""The language server: pygls's protocol and document sync, etkb's answers.

Diagnostics are published on open, change and save, filtered as ``etkb lint``
filters them (``[tool.etkb.lint]`` of the nearest pyproject.toml, ``# noqa``);
formatting, hover, quick fixes and document symbols answer on request.
Every open document shares one :class:`~etkb.lang.incremental.LineParser`, so an
edit re-parses only the lines it touched (docs/benchmarks.md measures a change to
the paper's 211-row file).

The server reads nothing but what the client sends: a request on a document that
was never opened is refused (``-32602``), never read from the disk behind its URI.
What reaches pygls has passed :class:`~etkb.lsp.transport.MessageFilter` (malformed
messages answered, sizes bounded); a document over the CLI's cap is reported, not
linted; settings that cannot be used are named in a message and the defaults used.
"""

from __future__ import annotations

import functools
import logging
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, BinaryIO, TypeVar
from urllib.parse import unquote, urlparse

from lsprotocol import types
from pygls.exceptions import (
    FeatureRequestError,
    JsonRpcException,
    JsonRpcInternalError,
    JsonRpcInvalidParams,
)
from pygls.lsp.server import LanguageServer

from .. import __version__
from ..lang.incremental import LineParser
from ..lang.parser import MAX_FILE_BYTES
from ..lang.selection import Selection, find_settings
from . import features
from .transport import TOO_LARGE, LockedWriter, MessageFilter

__all__ = ["build_server", "serve"]


def _path(uri: str) -> str:
    parsed = urlparse(uri)
    return unquote(parsed.path) if parsed.scheme == "file" else uri


H = TypeVar("H", bound=Callable[..., Any])


class EtkbServer(LanguageServer):
    """pygls's server, with etkb's document rules (see the module)."""

    filter: MessageFilter | None = None
    """The reader in front of pygls, once :func:`serve` has started it."""

    def report_server_error(self, error: Exception, source: Any) -> None:
        # One line to the client's log, never a traceback in a message box; a request's
        # error is in its answer already.
        if source is FeatureRequestError:
            return
        text = str(error).splitlines()[0][:300] if str(error) else type(error).__name__
        try:
            self.window_log_message(types.LogMessageParams(
                types.MessageType.Warning, f"etkb: {type(error).__name__}: {text}"))
        except Exception:  # noqa: BLE001 - reporting must not fail in its turn
            pass


def _guarded(handler: H) -> H:
    """A handler whose unexpected failure is one line of JSON-RPC error, no traceback."""
    @functools.wraps(handler)
    def run(*args: Any) -> Any:
        try:
            return handler(*args)
        except JsonRpcException:
            raise
        except Exception as err:  # noqa: BLE001 - the client gets a message, not a trace
            raise JsonRpcInternalError(f"etkb: {type(err).__name__}: "
                                       f"{str(err).splitlines()[0][:300] if str(err) else ''}"
                                       ) from None
    return run  # type: ignore[return-value]


def build_server(style: str = "paper") -> EtkbServer:
    """A language server for rule files; ``style`` is how formatting prints ties."""
    server = EtkbServer("etkb", __version__,
                        text_document_sync_kind=types.TextDocumentSyncKind.Incremental)
    parser = LineParser()
    told: set[str] = set()

    @functools.lru_cache(maxsize=256)
    def settings(folder: str) -> tuple[Selection, str | None]:
        # The folder's [tool.etkb.lint], as `etkb lint` run there reads it; settings that
        # cannot be used leave the defaults, and say why.
        try:
            return find_settings(folder).selection(), None
        except (ValueError, OSError) as err:
            return Selection(), str(err)

    def selection(folder: str) -> Selection:
        chosen, problem = settings(folder)
        if problem is not None and problem not in told:
            told.add(problem)
            server.window_show_message(types.ShowMessageParams(
                types.MessageType.Warning,
                f"etkb: the lint settings are not used ({problem}); linting with the "
                "defaults until it is mended"))
        return chosen

    def opened(uri: str) -> str | None:
        """The text of an open document; None if the client never opened it."""
        doc = server.workspace.text_documents.get(unquote(uri))
        return None if doc is None else doc.source

    def document(uri: str) -> features.Document:
        text = opened(uri)
        if text is None:
            raise JsonRpcInvalidParams(f"the document {uri[:200]} is not open; etkb reads "
                                       "only what the client sends")
        if server.filter is not None and uri in server.filter.oversized:
            raise JsonRpcInvalidParams(f"{uri[:200]}: {server.filter.oversized[uri]}")
        path = _path(uri)
        folder = str(Path(path).parent) if uri.startswith("file:") else str(Path.cwd())
        return features.Document(text, path, parser, selection(folder))

    def publish(uri: str, version: int | None = None) -> None:
        text = opened(uri)
        if text is None:
            return
        if len(text) > MAX_FILE_BYTES and server.filter is not None:
            server.filter.oversized[uri] = TOO_LARGE  # grown past the cap by small changes
            server.workspace.remove_text_document(uri)
            server.workspace.put_text_document(types.TextDocumentItem(uri, "etr", version or 0,
                                                                      ""))
        if server.filter is not None and uri in server.filter.oversized:
            found = [types.Diagnostic(types.Range(types.Position(0, 0), types.Position(0, 0)),
                                      server.filter.oversized[uri],
                                      types.DiagnosticSeverity.Error, "E002",
                                      source=features.SOURCE)]
        else:
            if server.filter is not None:
                server.filter.sizes[uri] = len(text)  # the bound of its edits' cost, made exact
            found = features.diagnostics(document(uri))
        server.text_document_publish_diagnostics(types.PublishDiagnosticsParams(
            uri=uri, version=version, diagnostics=found))

    @server.feature(types.TEXT_DOCUMENT_DID_OPEN)
    @_guarded
    def did_open(ls: LanguageServer, params: types.DidOpenTextDocumentParams) -> None:
        publish(params.text_document.uri, params.text_document.version)

    @server.feature(types.TEXT_DOCUMENT_DID_CHANGE)
    @_guarded
    def did_change(ls: LanguageServer, params: types.DidChangeTextDocumentParams) -> None:
        publish(params.text_document.uri, params.text_document.version)

    @server.feature(types.TEXT_DOCUMENT_DID_SAVE)
    @_guarded
    def did_save(ls: LanguageServer, params: types.DidSaveTextDocumentParams) -> None:
        publish(params.text_document.uri)

    @server.feature(types.TEXT_DOCUMENT_DID_CLOSE)
    @_guarded
    def did_close(ls: LanguageServer, params: types.DidCloseTextDocumentParams) -> None:
        if server.filter is not None:
            server.filter.oversized.pop(params.text_document.uri, None)
        server.text_document_publish_diagnostics(types.PublishDiagnosticsParams(
            uri=params.text_document.uri, diagnostics=[]))

    @server.feature(types.TEXT_DOCUMENT_FORMATTING)
    @_guarded
    def formatting(ls: LanguageServer, params: types.DocumentFormattingParams
                   ) -> list[types.TextEdit] | None:
        return features.formatting(document(params.text_document.uri), style)

    @server.feature(types.TEXT_DOCUMENT_HOVER)
    @_guarded
    def hover(ls: LanguageServer, params: types.HoverParams) -> types.Hover | None:
        return features.hover(document(params.text_document.uri), params.position)

    @server.feature(types.TEXT_DOCUMENT_CODE_ACTION,
                    types.CodeActionOptions(code_action_kinds=[types.CodeActionKind.QuickFix]))
    @_guarded
    def code_action(ls: LanguageServer, params: types.CodeActionParams
                    ) -> list[types.CodeAction]:
        uri = params.text_document.uri
        return features.code_actions(document(uri), uri, params.range)

    @server.feature(types.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    @_guarded
    def document_symbol(ls: LanguageServer, params: types.DocumentSymbolParams
                        ) -> list[types.DocumentSymbol]:
        return features.symbols(document(params.text_document.uri))

    return server


def serve(style: str = "paper", stdin: BinaryIO | None = None,
          stdout: BinaryIO | None = None) -> None:
    """Run the server over standard input and output until the client says exit."""
    # pygls logs tracebacks of what it could not handle; the client is told instead.
    logging.getLogger("pygls").setLevel(logging.CRITICAL)
    server = build_server(style)
    writer = LockedWriter(stdout or sys.stdout.buffer)
    server.filter = MessageFilter(stdin or sys.stdin.buffer, writer.write,
                                  server.protocol.structure_message)
    server.start_io(server.filter, writer)  # type: ignore[arg-type]

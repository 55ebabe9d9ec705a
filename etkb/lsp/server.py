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
A long document is linted off the loop (:mod:`etkb.lsp.linting`), its latest version
only, and a request on it waits for that lint without holding other documents'
messages; ``exit`` ends the server at once, mid-lint or not.
"""

from __future__ import annotations

import asyncio
import functools
import inspect
import logging
import sys
from collections.abc import Callable, Generator
from pathlib import Path
from typing import Any, BinaryIO, TypeVar
from urllib.parse import unquote, urlparse

from lsprotocol import types
from pygls.exceptions import (
    FeatureRequestError,
    JsonRpcException,
    JsonRpcInternalError,
    JsonRpcInvalidParams,
    JsonRpcRequestCancelled,
)
from pygls.lsp.server import LanguageServer

from .. import __version__
from ..lang.incremental import LineParser
from ..lang.lint import Diagnostic
from ..lang.parser import MAX_FILE_BYTES
from ..lang.selection import Selection, find_settings
from . import features
from .linting import Lints
from .transport import TOO_LARGE, LockedWriter, MessageFilter

__all__ = ["build_server", "serve", "INLINE_LINES", "INLINE_CHARS"]


def _path(uri: str) -> str:
    parsed = urlparse(uri)
    return unquote(parsed.path) if parsed.scheme == "file" else uri


H = TypeVar("H", bound=Callable[..., Any])
R = TypeVar("R")


class EtkbServer(LanguageServer):
    """pygls's server, with etkb's document rules (see the module)."""

    filter: MessageFilter | None = None
    """The reader in front of pygls, once :func:`serve` has started it."""
    lints: Lints
    """Each open document's latest lint, on the loop or off it."""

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


def _one_line(err: Exception) -> JsonRpcInternalError:
    return JsonRpcInternalError(f"etkb: {type(err).__name__}: "
                                f"{str(err).splitlines()[0][:300] if str(err) else ''}")


def _guarded(handler: H) -> H:
    """A handler whose unexpected failure is one line of JSON-RPC error, no traceback
    (a plain function, a coroutine function or a generator, as pygls runs them)."""
    if inspect.iscoroutinefunction(handler):
        @functools.wraps(handler)
        async def wait(*args: Any) -> Any:
            try:
                return await handler(*args)
            except JsonRpcException:
                raise
            except Exception as err:  # noqa: BLE001 - the client gets a message, not a trace
                raise _one_line(err) from None
        return wait  # type: ignore[return-value]
    if inspect.isgeneratorfunction(handler):
        @functools.wraps(handler)
        def step(*args: Any) -> Any:
            try:
                return (yield from handler(*args))
            except JsonRpcException:
                raise
            except Exception as err:  # noqa: BLE001 - the client gets a message, not a trace
                raise _one_line(err) from None
        return step  # type: ignore[return-value]

    @functools.wraps(handler)
    def run(*args: Any) -> Any:
        try:
            return handler(*args)
        except JsonRpcException:
            raise
        except Exception as err:  # noqa: BLE001 - the client gets a message, not a trace
            raise _one_line(err) from None
    return run  # type: ignore[return-value]


INLINE_LINES = 5_000
INLINE_CHARS = 512 * 1024
"""A document of fewer lines and characters is linted at once, in the loop (about a
second at most, its lines all new to the parser; its diagnostics come in the order of
the messages); a longer one is linted on the worker of :mod:`etkb.lsp.linting`, so
that the loop answers meanwhile."""

Linted = tuple[features.Document, list[Diagnostic]]
"""A lint's outcome: the document parsed, and the findings ``etkb lint`` reports."""


def _inline(text: str) -> bool:
    return len(text) < INLINE_CHARS and text.count("\n") < INLINE_LINES


def build_server(style: str = "paper") -> EtkbServer:
    """A language server for rule files; ``style`` is how formatting prints ties."""
    server = EtkbServer("etkb", __version__,
                        text_document_sync_kind=types.TextDocumentSyncKind.Incremental)
    parser = LineParser()
    far = LineParser()  # the worker's own: neither thread touches the other's caches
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

    def lint_of(uri: str, text: str) -> Callable[[], Linted]:
        """The document's lint, to run later (in the loop, or on the worker with its own
        parser); its settings are read now, in the loop, which alone tells the client."""
        path = _path(uri)
        folder = str(Path(path).parent) if uri.startswith("file:") else str(Path.cwd())
        chosen = selection(folder)
        on = parser if _inline(text) else far

        def lint() -> Linted:
            doc = features.Document(text, path, on, chosen)
            return doc, doc.lint()
        return lint

    def send(uri: str, version: int | None, linted: Linted) -> None:
        doc, found = linted
        server.text_document_publish_diagnostics(types.PublishDiagnosticsParams(
            uri=uri, version=version, diagnostics=features.diagnostics(doc, found)))

    lints = server.lints = Lints(send, lambda error: server.report_server_error(error, None))

    def refuse(uri: str) -> types.Diagnostic:
        assert server.filter is not None
        return types.Diagnostic(types.Range(types.Position(0, 0), types.Position(0, 0)),
                                server.filter.oversized[uri], types.DiagnosticSeverity.Error,
                                "E002", source=features.SOURCE)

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
            lints.forget(uri)
            server.text_document_publish_diagnostics(types.PublishDiagnosticsParams(
                uri=uri, version=version, diagnostics=[refuse(uri)]))
            return
        if server.filter is not None:
            server.filter.sizes[uri] = len(text)  # the bound of its edits' cost, made exact
        lint = lint_of(uri, text)
        if _inline(text):
            lints.now(uri, version, text, lint())
        else:
            lints.later(uri, version, text, lint)

    def answer(uri: str, compute: Callable[[features.Document, list[Diagnostic]], R]
               ) -> Generator[Any, Any, R]:
        """``compute`` on the document's latest lint: at once if it was linted in the
        loop, else once its lint is done, off the loop (a pygls generator handler: it
        yields the coroutine that pygls is to wait for)."""
        text = opened(uri)
        if text is None:
            raise JsonRpcInvalidParams(f"the document {uri[:200]} is not open; etkb reads "
                                       "only what the client sends")
        if server.filter is not None and uri in server.filter.oversized:
            raise JsonRpcInvalidParams(f"{uri[:200]}: {server.filter.oversized[uri]}")
        done, linted = lints.ready(uri, text)
        if done:
            return compute(*linted)

        @_guarded
        async def later() -> R:
            try:
                return await lints.answer(uri, text, lint_of(uri, text),
                                          lambda linted: compute(*linted))
            except asyncio.CancelledError:
                # exit dropped its lint, or the loop is ending: an answer, not a
                # cancelled task (which pygls's generator handlers cannot take)
                raise JsonRpcRequestCancelled("the server is ending; the request was not "
                                              "answered") from None
        return (yield later, (), None)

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
        lints.forget(params.text_document.uri)
        server.text_document_publish_diagnostics(types.PublishDiagnosticsParams(
            uri=params.text_document.uri, diagnostics=[]))

    @server.feature(types.SHUTDOWN)
    def on_shutdown(ls: LanguageServer, params: None) -> Generator[Any, Any, None]:
        # Answered at once unless requests wait for lints (answered first, then this).
        if lints.drop_unwaited():
            yield lints.shutdown, (), None

    @server.feature(types.EXIT)
    def on_exit(ls: LanguageServer, params: None) -> None:
        lints.exit()  # a lint still running is left to the ending process

    @server.feature(types.TEXT_DOCUMENT_FORMATTING)
    @_guarded
    def formatting(ls: LanguageServer, params: types.DocumentFormattingParams
                   ) -> Generator[Any, Any, list[types.TextEdit] | None]:
        return (yield from answer(params.text_document.uri,
                                  lambda doc, found: features.formatting(doc, style)))

    @server.feature(types.TEXT_DOCUMENT_HOVER)
    @_guarded
    def hover(ls: LanguageServer, params: types.HoverParams
              ) -> Generator[Any, Any, types.Hover | None]:
        return (yield from answer(params.text_document.uri,
                                  lambda doc, found: features.hover(doc, params.position)))

    @server.feature(types.TEXT_DOCUMENT_CODE_ACTION,
                    types.CodeActionOptions(code_action_kinds=[types.CodeActionKind.QuickFix]))
    @_guarded
    def code_action(ls: LanguageServer, params: types.CodeActionParams
                    ) -> Generator[Any, Any, list[types.CodeAction]]:
        uri = params.text_document.uri
        return (yield from answer(uri, lambda doc, found: features.code_actions(
            doc, uri, params.range, found)))

    @server.feature(types.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    @_guarded
    def document_symbol(ls: LanguageServer, params: types.DocumentSymbolParams
                        ) -> Generator[Any, Any, list[types.DocumentSymbol]]:
        return (yield from answer(params.text_document.uri,
                                  lambda doc, found: features.symbols(doc)))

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
    try:
        server.start_io(server.filter, writer)  # type: ignore[arg-type]
    finally:
        server.lints.exit()  # the input ended without exit: the same

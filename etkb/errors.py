"""One error root for etkb; each error also subclasses the builtin it resembles."""

from __future__ import annotations

__all__ = ["EtkbError", "RuleSyntaxError", "KnowledgeBaseError", "SchemaVersionError",
           "KnowledgeBaseWriteError", "UnreadableFileError", "OutputConflictError"]


class EtkbError(Exception):
    """The root of every error etkb raises on purpose."""


class RuleSyntaxError(EtkbError, ValueError):
    """A rule file or trace that does not parse.

    ``str()`` gives ``path:line:col: CODE message`` followed by the source line and
    a caret under the offending column; ``code`` is the linter's for the problem
    (``E001`` syntax, ``E002`` not UTF-8 text), so every command names it alike.
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | None = None,
        line: int = 1,
        column: int = 1,
        source_line: str = "",
        expected: tuple[str, ...] = (),
        code: str = "E001",
    ) -> None:
        self.message = message
        self.code = code
        self.path = path
        self.line = line
        self.column = column
        self.source_line = source_line
        self.expected = expected
        super().__init__(self.__str__())

    def location(self) -> str:
        return f"{self.path or '<string>'}:{self.line}:{self.column}"

    def context(self, width: int = 80) -> str:
        """The offending line (a window of it, if long) with a caret under the column."""
        text = "".join(ch if ch.isprintable() else "?" for ch in self.source_line.rstrip("\r\n"))
        col = max(self.column - 1, 0)
        start = max(0, col - width // 2) if len(text) > width else 0
        window = text[start:start + width]
        prefix = "..." if start else ""
        suffix = "..." if start + width < len(text) else ""
        return f"    {prefix}{window}{suffix}\n    {' ' * (len(prefix) + col - start)}^"

    def __str__(self) -> str:
        head = f"{self.location()}: {self.code} {self.message}"
        return f"{head}\n{self.context()}" if self.source_line else head


class KnowledgeBaseError(EtkbError, RuntimeError):
    """A knowledge base that cannot be opened, read or written as asked."""


class KnowledgeBaseWriteError(KnowledgeBaseError):
    """A write to a knowledge base that failed (a full disk, an I/O error); what the
    write was doing was rolled back. ``reason`` is SQLite's own word for it."""

    def __init__(self, message: str, reason: str = "") -> None:
        super().__init__(message)
        self.reason = reason


class SchemaVersionError(KnowledgeBaseError):
    """A knowledge base written by a newer etkb than this one."""


class UnreadableFileError(EtkbError, OSError):
    """An input etkb refuses to read: not a regular file (a FIFO, a device, a folder)
    or larger than the limit for its kind. ``str()`` names the file."""


class OutputConflictError(EtkbError, FileExistsError):
    """A write or a deletion refused because the file is not etkb's to change: it exists
    in an output folder and etkb did not write it, or it is not a regular file."""

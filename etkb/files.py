"""Files as users see them: the paths etkb shows and stores."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

from .rules import RULES_DIR

__all__ = ["display_path", "openable_path", "rule_files", "write_text_atomic", "RULE_SUFFIX"]

RULE_SUFFIX = ".etr"


def display_path(path: str | Path) -> str:
    """How a rule file's path is shown in explanations and stored as a rule's source.

    The shipped rule files, wherever the package is installed, read ``rules/...``;
    a file under the working folder reads relative to it; anything else as given.
    Machine-specific install paths thus never reach a knowledge base or a replay.
    """
    p = Path(path)
    try:
        resolved = p.resolve()
    except OSError:
        return str(path)
    for root, prefix in ((RULES_DIR, "rules/"), (Path.cwd().resolve(), "")):
        if resolved.is_relative_to(root):
            return prefix + resolved.relative_to(root).as_posix()
    return str(path)


def openable_path(shown: str | Path) -> str:
    """A rule file's shown or stored path (:func:`display_path`) as one that opens here.

    A path that exists from the working folder is kept; a shipped file (``rules/...``)
    that does not is given as its installed file, relative to the working folder
    when it lies under it; anything else as given.
    """
    text = str(shown)
    if Path(text).exists() or not text.startswith("rules/"):
        return text
    installed = RULES_DIR / text[len("rules/"):]
    if not installed.exists():
        return text
    resolved = installed.resolve()
    try:
        return resolved.relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return str(resolved)


def rule_files(paths: Iterable[str | Path]) -> list[str]:
    """``paths`` with each folder replaced by the ``*.etr`` files under it, sorted.

    Folders are searched recursively, skipping hidden ones (``.git``, ``.venv``);
    files and ``-`` (standard input) are kept as given, in the order given.
    """
    out: list[str] = []
    for path in paths:
        p = Path(path)
        if str(path) != "-" and p.is_dir():
            found = []
            for root, dirs, files in os.walk(p):
                dirs[:] = sorted(d for d in dirs if not d.startswith("."))
                found += [os.path.join(root, f) for f in files if f.endswith(RULE_SUFFIX)]
            out += sorted(found)
        else:
            out.append(str(path))
    return out


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) so that ``path`` holds the old text or the new, never half.

    The text goes to a temporary file beside ``path``, which then replaces it; an
    existing file's permissions are kept.
    """
    target = Path(path)
    mode = target.stat().st_mode & 0o7777 if target.exists() else None
    fd, temporary = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp",
                                     dir=target.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        if mode is not None:
            os.chmod(temporary, mode)
        os.replace(temporary, target)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise

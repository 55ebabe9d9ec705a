"""Files as users see them: the paths etkb shows and stores."""

from __future__ import annotations

from pathlib import Path

from .rules import RULES_DIR

__all__ = ["display_path"]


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

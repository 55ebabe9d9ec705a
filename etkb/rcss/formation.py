"""Where an outside team stands at each kick-off: a small formation file.

One player a line, ``unum x y``, in the team's own frame as formation files write
it (its own goal at ``x = -52.5``, metres); ``#`` starts a comment. A goalie
without a line goes to its goal; a player without one stays where it stands.

>>> read_places_text("1 -51 0  # the keeper\\n2 -42 14\\n", "f.txt")
((1, 51.0, 0.0), (2, 42.0, -14.0))
"""

from __future__ import annotations

import math
from pathlib import Path

__all__ = ["read_places", "read_places_text", "MAX_BYTES"]

MAX_BYTES = 64 * 1024
"""A formation file is a few lines; a larger file is refused unread"""


def read_places(path: str | Path) -> tuple[tuple[int, float, float], ...]:
    """The places of ``path`` in the frame where the team defends ``x = 52.5``.

    ``ValueError`` naming the file and line for anything that is not a place; a
    file that cannot be read raises its ``OSError``.
    """
    p = Path(path)
    with p.open("rb") as f:
        data = f.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise ValueError(f"{p}: a formation file is at most {MAX_BYTES} bytes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{p}: not UTF-8 text (byte {exc.start})") from None
    return read_places_text(text, str(p))


def read_places_text(text: str, name: str = "<places>") -> tuple[tuple[int, float, float], ...]:
    """:func:`read_places` of the text of a file called ``name``."""
    places: dict[int, tuple[int, float, float]] = {}
    for n, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0]
        words = body.split()
        if not words:
            continue
        col = len(body) - len(body.lstrip()) + 1
        if len(words) != 3:
            raise ValueError(f"{name}:{n}:{col}: a place is 'unum x y', got {len(words)} "
                             f"words")
        try:
            unum, x, y = int(words[0]), float(words[1]), float(words[2])
        except ValueError:
            raise ValueError(f"{name}:{n}:{col}: a place is 'unum x y' with a whole "
                             f"number and two numbers, got {body.strip()!r}") from None
        if not 1 <= unum <= 11:
            raise ValueError(f"{name}:{n}:{col}: unum must be 1..11, actual value: {unum}")
        if not (math.isfinite(x) and math.isfinite(y) and abs(x) <= 52.5 and abs(y) <= 34.0):
            raise ValueError(f"{name}:{n}:{col}: the place must be on the pitch "
                             f"(|x| <= 52.5, |y| <= 34), actual value: {x:g} {y:g}")
        if unum in places:
            raise ValueError(f"{name}:{n}:{col}: player {unum} has a place already")
        places[unum] = (unum, 0.0 - x, 0.0 - y)  # turned: it defends x = 52.5
    return tuple(places[u] for u in sorted(places))

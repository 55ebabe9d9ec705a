"""Pictures for notebooks: a half field of place homes as SVG, with what stands where.

Jupyter shows an object by calling its ``_repr_svg_`` or ``_repr_html_``; etkb's
field, decision, rule, knowledge base and match call :func:`field_svg` to draw. It
takes plain numbers, not etkb's objects, so that every layer can draw (this module
imports nothing of etkb's). Home 1 is top left, the goal line on top, as the paper
numbers the homes.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from html import escape

__all__ = ["field_svg", "Picture"]

CELL = 44
"""The side of a home in the picture, pixels."""


def field_svg(width: int, height: int, goals: Iterable[int] = (), *,
              robot: int | None = None, ball: int | None = None,
              occupied: Iterable[int] = (), robot_to: int | None = None,
              ball_to: int | None = None, labels: Mapping[int, str] | None = None,
              robot_path: Sequence[int] = (), ball_path: Sequence[int] = (),
              title: str = "") -> str:
    """An SVG of a ``width`` x ``height`` half field: home numbers, the goal homes
    (gold along the goal line), occupied homes (red), the robot (blue) and the ball
    (white), an arrow where each goes, and a small ``labels[h]`` in a home's corner.
    Each home's square carries ``data-home``, so that a page finds the home clicked.
    ``robot_path`` and ``ball_path`` are the homes each went through, in order (an
    episode): a line through their middles, the robot's solid, the ball's dashed."""
    for name, value in (("width", width), ("height", height)):
        if not isinstance(value, int) or isinstance(value, bool) or not 1 <= value <= 100:
            raise ValueError(f"{name} must be a whole number 1..100, actual value: {value!r}")
    goals, occupied = set(goals), set(occupied)
    top = 10
    w, h = width * CELL, height * CELL + top

    def corner(home: int) -> tuple[int, int]:
        r, c = divmod(home - 1, width)
        return c * CELL, top + r * CELL

    def middle(home: int) -> tuple[float, float]:
        x, y = corner(home)
        return x + CELL / 2, y + CELL / 2

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" '
           f'viewBox="0 0 {w} {h}" font-family="sans-serif" role="img">']
    if title:
        out.append(f"<title>{escape(title)}</title>")
    out.append('<defs><marker id="head" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="6" '
               'markerHeight="6" orient="auto"><path d="M0,0 L10,5 L0,10 z" fill="#ffe14d"/>'
               "</marker></defs>")
    for home in range(1, width * height + 1):
        x, y = corner(home)
        fill = "#b8322c" if home in occupied else ("#338641" if (x // CELL + y // CELL) % 2
                                                   else "#2c7638")
        out.append(f'<rect data-home="{home}" x="{x}" y="{y}" width="{CELL}" height="{CELL}" '
                   f'fill="{fill}" '
                   f'stroke="#fff" stroke-opacity=".5" stroke-dasharray="3 2"/>')
        out.append(f'<text x="{x + 4}" y="{y + 13}" font-size="11" fill="#fff">{home}</text>')
        if home in goals:
            out.append(f'<rect x="{x}" y="{top - 6}" width="{CELL}" height="6" fill="#f2c037"/>')
        if labels and home in labels:
            out.append(f'<text x="{x + CELL - 4}" y="{y + CELL - 5}" font-size="10" '
                       f'text-anchor="end" fill="#fff">{escape(str(labels[home]))}</text>')
    for path, colour, dashes in ((robot_path, "#8fb8ff", ""),
                                 (ball_path, "#ffffff", ' stroke-dasharray="5 3"')):
        moved = [h for i, h in enumerate(path) if i == 0 or h != path[i - 1]]  # stays: one
        if len(moved) > 1:
            points = " ".join(f"{x:g},{y:g}" for x, y in map(middle, moved))
            out.append(f'<polyline points="{points}" fill="none" stroke="{colour}" '
                       f'stroke-width="3" stroke-linejoin="round" stroke-opacity=".85"{dashes}/>')
    for start, end in ((robot, robot_to), (ball, ball_to)):
        if start is not None and end is not None and start != end:
            (x0, y0), (x1, y1) = middle(start), middle(end)
            out.append(f'<line x1="{x0}" y1="{y0}" x2="{x1}" y2="{y1}" stroke="#ffe14d" '
                       'stroke-width="2.5" marker-end="url(#head)"/>')
    if robot is not None:
        cx, cy = middle(robot)
        out.append(f'<circle cx="{cx - (6 if robot == ball else 0)}" cy="{cy}" r="9" '
                   'fill="#1f5fd1" stroke="#fff" stroke-width="2"><title>the robot</title>'
                   "</circle>")
    if ball is not None:
        cx, cy = middle(ball)
        out.append(f'<circle cx="{cx + (8 if robot == ball else 0)}" cy="{cy}" r="5" fill="#fff" '
                   'stroke="#000" stroke-width="1.5"><title>the ball</title></circle>')
    out.append("</svg>")
    return "".join(out)


class Picture:
    """An SVG that a notebook shows as a picture (``_repr_svg_``) and ``str`` prints."""

    def __init__(self, svg: str) -> None:
        self.svg = svg

    def _repr_svg_(self) -> str:
        return self.svg

    def __str__(self) -> str:
        return self.svg

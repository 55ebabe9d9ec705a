"""The half field as a graph of place homes (paper: Figure 2, Section 3).

Homes are numbered row-major from the goal line, starting at 1. On the paper's
4 x 4 field::

      goal line  (goal mouth = homes 2 and 3)
       1   2   3   4
       5   6   7   8
       9  10  11  12
      13  14  15  16
      halfway line

Moves are king moves, so every question of the form "who is next to whom" is a
question to the :mod:`networkx` graph held by :class:`Field`.

>>> f = Field()
>>> sorted(f.neighbours(1))
[2, 5, 6]
>>> f.goals
(2, 3)
>>> f.mirror(5)
8
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cache, cached_property
from typing import TYPE_CHECKING

from .validate import whole

if TYPE_CHECKING:
    import networkx as nx

    from .pictures import Picture

__all__ = ["Field", "DEFAULT_FIELD", "MAX_FIELD_HOMES"]

MAX_FIELD_HOMES = 256
"""The most place homes a field may have (16 x 16; the paper's field has 16).

Every command meets a field through :class:`Field`, so this one check bounds them
all: a rule file's header (lint E103), ``kb init --field``, a knowledge base's
recorded field, ``mirror`` and ``symmetry``. Work grows with the square of the
homes (every robot/ball condition), so the bound keeps ``kb stats`` and
``lint --coverage`` to a fraction of a second and a few MB."""


@dataclass(frozen=True)
class Field:
    """A W x H half field of place homes.

    ``width`` counts homes along the goal line, ``height`` rows from the goal line
    to the halfway line. ``goal_homes`` defaults to the middle cell(s) of the goal
    row: the middle two when ``width`` is even, the middle one when it is odd.
    """

    width: int = 4
    height: int = 4
    goal_homes: tuple[int, ...] | None = field(default=None)

    def picture(self, *, robot: int | None = None, ball: int | None = None,
                occupied: Iterable[int] = (), robot_to: int | None = None,
                ball_to: int | None = None) -> Picture:
        """The field as a picture a notebook shows: the robot, the ball, the occupied
        homes and an arrow where each goes (each optional)."""
        for name, home in (("robot", robot), ("ball", ball), ("robot_to", robot_to),
                           ("ball_to", ball_to)):
            if home is not None:
                self.check(home, name)
        occupied = tuple(occupied)
        for home in occupied:
            self.check(home, "occupied")
        from .pictures import Picture, field_svg  # only where a picture is drawn

        return Picture(field_svg(self.width, self.height, self.goals, robot=robot, ball=ball,
                                 occupied=occupied, robot_to=robot_to, ball_to=ball_to,
                                 title=f"the {self.width}x{self.height} half field"))

    def _repr_svg_(self) -> str:
        return self.picture().svg

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            whole(value, name, low=2)
        if self.width * self.height > MAX_FIELD_HOMES:
            raise ValueError(f"a {self.width}x{self.height} field has more than {MAX_FIELD_HOMES}"
                             f" place homes, the most etkb handles")
        if self.goal_homes is not None:
            goals = tuple(self.goal_homes)
            if not goals:
                raise ValueError("goal_homes must name at least one home of the goal row")
            for g in goals:
                if not (isinstance(g, int) and 1 <= g <= self.width):
                    raise ValueError(
                        f"goal_homes must be homes of the goal row 1..{self.width}, "
                        f"actual value: {g!r}"
                    )
            object.__setattr__(self, "goal_homes", tuple(sorted(set(goals))))
        else:
            # Resolve the default now, so that Field(4, 4) == Field(4, 4, (2, 3)).
            w = self.width
            middle = (w // 2, w // 2 + 1) if w % 2 == 0 else (w // 2 + 1,)
            object.__setattr__(self, "goal_homes", middle)

    # -- numbering -----------------------------------------------------------

    @property
    def size(self) -> int:
        """The number of place homes."""
        return self.width * self.height

    @property
    def homes(self) -> range:
        """All home numbers, ``1..size``."""
        return range(1, self.size + 1)

    @cached_property
    def goals(self) -> tuple[int, ...]:
        """The goal homes: the ball scores when it enters one of these."""
        assert self.goal_homes is not None  # resolved in __post_init__
        return self.goal_homes

    def option_words(self) -> str:
        """`` --field WxH`` (and `` --goals``) naming this field on a command line, or
        nothing for the paper's field: what a command's "Regenerate" line adds.

        >>> Field(8, 6).option_words(), Field(8, 6, (4,)).option_words(), Field().option_words()
        (' --field 8x6', ' --field 8x6 --goals 4', '')
        """
        if self == DEFAULT_FIELD:
            return ""
        words = f" --field {self.width}x{self.height}"
        if self.goals != Field(self.width, self.height).goals:
            words += f" --goals {','.join(map(str, self.goals))}"
        return words

    def contains(self, home: object) -> bool:
        """True when ``home`` is a home number of this field."""
        return isinstance(home, int) and not isinstance(home, bool) and 1 <= home <= self.size

    def check(self, home: object, name: str = "home") -> int:
        """Return ``home`` if it is on the field, else raise ``ValueError`` naming ``name``.

        Any whole number type is taken (a numpy integer too) and returned as ``int``.
        """
        if isinstance(home, numbers.Integral) and not isinstance(home, bool):
            home = int(home)
        if not self.contains(home):
            raise ValueError(
                f"{name} must be a home 1..{self.size} of the field, actual value: {home!r}"
            )
        return home  # type: ignore[return-value]

    def cell(self, home: int) -> tuple[int, int]:
        """``(row, column)`` of a home, both from 0; row 0 is the goal row."""
        self.check(home)
        return divmod(home - 1, self.width)

    def home(self, row: int, column: int) -> int:
        """The home at ``(row, column)``."""
        if not (0 <= row < self.height and 0 <= column < self.width):
            raise ValueError(f"(row, column) must lie on the {self.width}x{self.height} field, "
                             f"actual value: {(row, column)!r}")
        return row * self.width + column + 1

    def centre(self, home: int) -> tuple[float, float]:
        """The centre of a home in cell units: ``(column + 0.5, row + 0.5)``."""
        r, c = self.cell(home)
        return (c + 0.5, r + 0.5)

    # -- the graph -----------------------------------------------------------

    @cached_property
    def graph(self) -> nx.Graph:
        """The king-move adjacency graph; node attributes ``row``, ``column``, ``goal``."""
        import networkx as nx  # only where the graph is wanted: lint and the CLI start faster

        g = nx.Graph(width=self.width, height=self.height)
        for h in self.homes:
            r, c = divmod(h - 1, self.width)
            g.add_node(h, row=r, column=c, goal=h in self.goals)
        g.add_edges_from((h, n) for h, around in self._neighbours.items() for n in around)
        return g

    @cached_property
    def _neighbours(self) -> dict[int, frozenset[int]]:
        out = {}
        for h in self.homes:
            r, c = divmod(h - 1, self.width)
            out[h] = frozenset(rr * self.width + cc + 1
                               for rr in (r - 1, r, r + 1) for cc in (c - 1, c, c + 1)
                               if (rr, cc) != (r, c) and 0 <= rr < self.height
                               and 0 <= cc < self.width)
        return out

    def neighbours(self, home: int) -> frozenset[int]:
        """The homes one king move from ``home``."""
        if type(home) is int and home in self._neighbours:  # not bool, not 2.0
            return self._neighbours[home]
        self.check(home)
        raise AssertionError("unreachable")

    @cached_property
    def _sorted_neighbours(self) -> dict[int, tuple[int, ...]]:
        return {h: tuple(sorted(around)) for h, around in self._neighbours.items()}

    def neighbour_list(self, home: int) -> tuple[int, ...]:
        """:meth:`neighbours` of ``home`` in increasing order (kept: a world asks every tick)."""
        if type(home) is int and home in self._sorted_neighbours:
            return self._sorted_neighbours[home]
        self.check(home)
        raise AssertionError("unreachable")

    def adjacent(self, a: int, b: int) -> bool:
        """True when ``a`` and ``b`` are one king move apart."""
        return b in self.neighbours(a)

    def distance(self, a: int, b: int, metric: str = "euclidean") -> float:
        """Distance between home centres: ``euclidean``, ``chebyshev`` or ``manhattan``."""
        (ax, ay), (bx, by) = self.centre(a), self.centre(b)
        dx, dy = abs(ax - bx), abs(ay - by)
        if metric == "euclidean":
            return math.hypot(dx, dy)
        if metric == "chebyshev":
            return max(dx, dy)
        if metric == "manhattan":
            return dx + dy
        raise ValueError(
            f"metric must be 'euclidean', 'chebyshev' or 'manhattan', actual value: {metric!r}"
        )

    def lane(self, a: int, b: int) -> tuple[int, ...]:
        """The homes a pass from ``a`` to ``b`` crosses, ``a`` and ``b`` left out: those
        whose inside the straight line between the two centres runs through (touching
        a corner is not crossing). Empty for neighbours. A pass is open when no
        obstacle stands on its lane (``docs/language.md``, "Passing to a teammate").

        >>> Field().lane(1, 16), Field().lane(7, 9), Field().lane(6, 7)
        ((6, 11), (6, 10), ())
        """
        self.check(a, "a")
        self.check(b, "b")
        return _lane(self.width, a, b)

    # -- symmetry ------------------------------------------------------------

    def mirror(self, home: int) -> int:
        """The left-right mirror image of ``home`` (1 <-> 4, 2 <-> 3, 5 <-> 8 on 4 x 4)."""
        r, c = self.cell(home)
        return self.home(r, self.width - 1 - c)

    def mirror_all(self, homes: Iterable[int]) -> tuple[int, ...]:
        """Mirror every home of ``homes``, keeping their order."""
        return tuple(self.mirror(h) for h in homes)

    def reflect(self, home: int) -> int:
        """Reflect a half-field home across the halfway line into the whole field.

        The whole field has ``2 * height`` rows numbered on from the goal line, so
        home ``h`` in row ``r`` maps to the home in row ``2 * height - 1 - r`` of
        the whole field (16 -> 17 and 1 -> 29 on 4 x 4).
        """
        r, c = self.cell(home)
        return (2 * self.height - 1 - r) * self.width + c + 1

    def to_half(self, whole_home: int) -> tuple[int, bool]:
        """Map a whole-field home to ``(half-field home, reflected)``.

        The inverse of :meth:`reflect` for homes of the far half; homes of the near
        half map to themselves with ``reflected`` false.
        """
        total = 2 * self.size
        if not (isinstance(whole_home, int) and 1 <= whole_home <= total):
            raise ValueError(f"whole_home must be a home 1..{total} of the whole field, "
                             f"actual value: {whole_home!r}")
        r, c = divmod(whole_home - 1, self.width)
        if r < self.height:
            return whole_home, False
        return self.home(2 * self.height - 1 - r, c), True


DEFAULT_FIELD = Field()
"""The paper's 4 x 4 half field with goal homes 2 and 3."""


@cache
def _lane(width: int, a: int, b: int) -> tuple[int, ...]:
    """:meth:`Field.lane` on a field ``width`` homes wide: the line sampled finely
    enough that no cell it crosses is missed (a cell is at least 1/(64 n) of the line
    long where the line crosses it by more than a touch)."""
    (ar, ac), (br, bc) = divmod(a - 1, width), divmod(b - 1, width)
    steps = 64 * (abs(br - ar) + abs(bc - ac) + 1)
    out: dict[int, None] = {}
    for k in range(steps):
        t = (k + 0.5) / steps
        x, y = ac + 0.5 + t * (bc - ac), ar + 0.5 + t * (br - ar)
        if abs(x - round(x)) < 1e-9 and abs(y - round(y)) < 1e-9:
            continue  # a corner: the line touches the four cells there, crosses none
        h = math.floor(y) * width + math.floor(x) + 1
        if h != a and h != b:
            out[h] = None
    return tuple(out)

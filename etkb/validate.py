"""One check for each kind of argument the public API takes: whole numbers, numbers,
probabilities and choices.

Each check raises :class:`ValueError` naming the argument and giving its actual value, in
the one shape every etkb message has (``seed must be a whole number >= 0, actual value:
-1``), and returns the value so a caller may use it on the same line. A ``bool`` is never a
number here (``True`` is an ``int`` to Python, never a count or a width to a user).

>>> whole(3, "seed", low=0)
3
>>> whole(True, "seed", low=0)
Traceback (most recent call last):
ValueError: seed must be a whole number >= 0, actual value: True
>>> whole(5, "teammates", low=0, high=4)
Traceback (most recent call last):
ValueError: teammates must be a whole number 0..4, actual value: 5
>>> number(float("nan"), "tol", low=0)
Traceback (most recent call last):
ValueError: tol must be a number >= 0, actual value: nan
>>> number(0, "gamma", low=0, high=1, low_open=True)
Traceback (most recent call last):
ValueError: gamma must be a number in (0, 1], actual value: 0
>>> probability(1.5, "shot_chance")
Traceback (most recent call last):
ValueError: shot_chance must be a probability 0..1, actual value: 1.5
>>> choice("zone", "rivals", ("mixed", "press", "zones"))
Traceback (most recent call last):
ValueError: rivals must be one of mixed, press, zones, actual value: 'zone'
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any, TypeVar

__all__ = ["choice", "is_number", "is_whole", "number", "probability", "whole"]

T = TypeVar("T")


def is_whole(value: object) -> bool:
    """Whether ``value`` is a Python ``int`` and not a ``bool``."""
    return isinstance(value, int) and not isinstance(value, bool)


def is_number(value: object) -> bool:
    """Whether ``value`` is an ``int`` or ``float`` (not a ``bool``) and not NaN."""
    return (isinstance(value, int | float) and not isinstance(value, bool)
            and not (isinstance(value, float) and math.isnan(value)))


def _fail(name: str, what: str, value: object) -> ValueError:
    return ValueError(f"{name} must be {what}, actual value: {value!r}")


def whole(value: Any, name: str, *, low: int | None = None, high: int | None = None,
          unit: str = "") -> int:
    """``value`` if it is a whole number within ``low..high`` (either bound may be left
    open), else a :class:`ValueError` naming ``name``. ``unit`` reads after "whole number"
    (``"of ticks"``)."""
    what = f"a whole number {unit}".rstrip()
    if low is not None and high is not None:
        what += f" {low}..{high}"
    elif low is not None:
        what += f" >= {low}"
    elif high is not None:
        what += f" <= {high}"
    if not is_whole(value) or (low is not None and value < low) or (
            high is not None and value > high):
        raise _fail(name, what, value)
    return int(value)


def _fmt(bound: float) -> str:
    return f"{bound:g}" if isinstance(bound, float) else str(bound)


def number(value: Any, name: str, *, low: float | None = None, high: float | None = None,
           low_open: bool = False, high_open: bool = False, finite: bool = False) -> float:
    """``value`` if it is a number (never NaN) within the bounds, else a
    :class:`ValueError` naming ``name``. Both bounds read as an interval (``in (0, 1]``);
    one bound as a comparison (``>= 0``, ``> 1``); ``finite`` also refuses infinities."""
    what = "a finite number" if finite else "a number"
    if low is not None and high is not None:
        what += (f" in {'(' if low_open else '['}{_fmt(low)}, {_fmt(high)}"
                 f"{')' if high_open else ']'}")
    elif low is not None:
        what += f" {'>' if low_open else '>='} {_fmt(low)}"
    elif high is not None:
        what += f" {'<' if high_open else '<='} {_fmt(high)}"
    ok = is_number(value) and not (finite and math.isinf(value))
    if ok and low is not None:
        ok = value > low if low_open else value >= low
    if ok and high is not None:
        ok = value < high if high_open else value <= high
    if not ok:
        raise _fail(name, what, value)
    return value  # type: ignore[no-any-return]


def probability(value: Any, name: str) -> float:
    """``value`` if it is a number in 0..1, else a :class:`ValueError` naming ``name``."""
    if not is_number(value) or not 0 <= value <= 1:
        raise _fail(name, "a probability 0..1", value)
    return value  # type: ignore[no-any-return]


def choice(value: T, name: str, options: Iterable[T]) -> T:
    """``value`` if it is one of ``options``, else a :class:`ValueError` naming ``name``
    and listing the options in their order."""
    options = tuple(options)
    try:
        known = value in options
    except TypeError:  # an unhashable value against a dict's keys, say
        known = False
    if not known:
        raise _fail(name, f"one of {', '.join(map(str, options))}", value)
    return value

"""The limits of the trace language that the grammar and the fast reader share."""

from __future__ import annotations

__all__ = ["MAX_NUMBER_DIGITS", "MAX_NESTING"]

MAX_NUMBER_DIGITS = 9
"""Home numbers and counts longer than this are syntax errors, not huge ints."""

MAX_NESTING = 32
"""Deepest parenthesis nesting a count expression may have."""

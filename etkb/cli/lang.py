"""``etkb lint``, ``etkb fmt`` and ``etkb show``: the rule-file commands."""

from __future__ import annotations

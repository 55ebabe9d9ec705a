"""etkb: eligibility-trace navigation knowledge bases for soccer robots.

The paper's four stages, as a library: learn navigation values on a half field
of place homes (:mod:`etkb.learner`), turn them into ranked traces written in the
paper's notation (:mod:`etkb.lang`), keep them as rules in a knowledge base
(:mod:`etkb.kb`), decide moves under obstacles (:mod:`etkb.engine`,
:mod:`etkb.decide`), map positions to place homes (:mod:`etkb.mapping`) and play
(:mod:`etkb.match`). ``docs/architecture.md`` draws the layers.

The names below load on first use, so ``import etkb`` (and every ``etkb``
command) pays only for what it touches.
"""

from __future__ import annotations

import importlib

TYPE_CHECKING = False  # typing.TYPE_CHECKING, without importing typing at start-up

__version__ = "0.2.0"

if TYPE_CHECKING:
    from typing import Any

    from .decide.learning import LearningDecider
    from .decide.why import explain
    from .engine.core import Decision, Engine
    from .errors import EtkbError, KnowledgeBaseError, RuleSyntaxError, SchemaVersionError
    from .field import DEFAULT_FIELD, Field
    from .kb.store import KnowledgeBase
    from .lang.lint import lint_file, lint_text
    from .lang.paper import load_paper_rules, paper_rules_path
    from .lang.parser import load_rule_file, parse_rule, parse_rule_file, parse_trace
    from .lang.printer import format_rule, format_rule_file, format_trace

_WHERE = {
    "DEFAULT_FIELD": "field", "Field": "field",
    "EtkbError": "errors", "KnowledgeBaseError": "errors", "RuleSyntaxError": "errors",
    "SchemaVersionError": "errors",
    "format_rule": "lang.printer", "format_rule_file": "lang.printer",
    "format_trace": "lang.printer",
    "load_rule_file": "lang.parser", "parse_rule": "lang.parser",
    "parse_rule_file": "lang.parser", "parse_trace": "lang.parser",
    "lint_file": "lang.lint", "lint_text": "lang.lint",
    "load_paper_rules": "lang.paper", "paper_rules_path": "lang.paper",
    "Decision": "engine.core", "Engine": "engine.core",
    "KnowledgeBase": "kb.store", "LearningDecider": "decide.learning", "explain": "decide.why",
}

__all__ = [
    "DEFAULT_FIELD", "Decision", "Engine", "EtkbError", "Field", "KnowledgeBase",
    "KnowledgeBaseError", "LearningDecider", "RuleSyntaxError", "SchemaVersionError", "explain",
    "format_rule", "format_rule_file", "format_trace", "lint_file", "lint_text",
    "load_paper_rules", "load_rule_file", "paper_rules_path", "parse_rule", "parse_rule_file",
    "parse_trace",
]


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
        globals()[name] = value  # later look-ups skip this function
        return value
    raise AttributeError(f"module 'etkb' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_WHERE])

"""etkb: eligibility-trace navigation knowledge bases for soccer robots.

The paper's four stages, as a library: learn navigation values on a half field
of place homes (:mod:`learner`), turn them into ranked traces written in the
paper's notation (:mod:`etkb.syntax`, :mod:`etkb.parser`, :mod:`etkb.printer`),
keep them as rules in a knowledge base, and decide moves under obstacles.
"""

from .engine import Decision, Engine
from .errors import EtkbError, KnowledgeBaseError, RuleSyntaxError, SchemaVersionError
from .field import DEFAULT_FIELD, Field
from .kb import KnowledgeBase
from .learning import LearningDecider
from .lint import lint_file, lint_text
from .paper import load_paper_rules, paper_rules_path
from .parser import load_rule_file, parse_rule, parse_rule_file, parse_trace
from .printer import format_rule, format_rule_file, format_trace

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_FIELD", "EtkbError", "Field", "KnowledgeBaseError", "RuleSyntaxError",
    "SchemaVersionError", "format_rule", "format_rule_file", "format_trace", "load_rule_file",
    "parse_rule", "parse_rule_file", "parse_trace",
    "lint_file", "lint_text", "load_paper_rules", "paper_rules_path",
    "Decision", "Engine", "KnowledgeBase", "LearningDecider",
]

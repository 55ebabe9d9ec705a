"""The trace language: AST, parser, printer, counting, tiers, linter, and the paper's tables."""

from ..exports import lazy_exports
from .printer import format_condition, format_trace
from .syntax import Rule
from .tiers import rule_tiers

_later, __getattr__ = lazy_exports(__name__, {
    "parser": ("parse_rule_file", "load_rule_file"),
    "lint": ("lint_text", "lint_file"),
})
__all__ = ["Rule", "format_condition", "format_trace", "rule_tiers", *_later]


def _rule_html(rule: Rule) -> str:
    """In a notebook: the rule as the paper prints it (ties underlined), then its ranked
    tiers of destination homes."""
    from html import escape

    # The plain style's [a-b] tie groups, underlined as in Tables 2-17 (the paper style's
    # own <u> would be escaped away).
    head = "rule:" if rule.id is None else f"row {rule.id}:"
    trace = escape(format_trace(rule.trace, "plain")).replace("[", "<u>").replace("]", "</u>")
    text = f"{escape(head)} {escape(format_condition(rule.condition))} -&gt; {trace}"
    ranked = " &gt; ".join("{" + ", ".join(map(str, t)) + "}" for t in rule_tiers(rule))
    return f"<div><code>{text}</code><div>tiers, the best first: {ranked or 'Goal'}</div></div>"


# Set here, not in the syntax module: the AST sits below the printer that writes it.
Rule._repr_html_ = _rule_html  # type: ignore[attr-defined]

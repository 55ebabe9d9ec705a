"""The pages etkb writes (the report, the match replay): Jinja2 templates, every value escaped.

The templates, their CSS and their JavaScript are files of the package
(``etkb/templates/``). HTML templates autoescape every value; a value placed
inside a ``<script>`` goes through :func:`script_json`, which also escapes what
would end or confuse the script element.
"""

from __future__ import annotations

import json
from functools import cache
from typing import Any

import jinja2
from markupsafe import Markup

__all__ = ["render", "script_json"]

_SCRIPT_UNSAFE = {"<": "\\u003c", ">": "\\u003e", "&": "\\u0026",
                  "\u2028": "\\u2028", "\u2029": "\\u2029"}


def script_json(value: Any) -> Markup:
    """``value`` as JSON that is safe as the text of a ``<script>`` element.

    ``<``, ``>`` and ``&`` become ``\\u`` escapes (so neither ``</script>`` nor
    ``<!--`` can change how the page parses), and so do U+2028 and U+2029.

    >>> str(script_json({"path": "</script><!--"}))
    '{"path":"\\\\u003c/script\\\\u003e\\\\u003c!--"}'
    """
    text = json.dumps(value, separators=(",", ":"), ensure_ascii=False)
    return Markup("".join(_SCRIPT_UNSAFE.get(ch, ch) for ch in text))


@cache
def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("etkb", "templates"),
        autoescape=lambda name: name is None or name.endswith((".html.j2", ".html")),
        undefined=jinja2.StrictUndefined,  # a missing value is a bug, not an empty string
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["script_json"] = script_json
    return env


def render(name: str, **context: Any) -> str:
    """The template ``etkb/templates/<name>`` filled with ``context``.

    ``*.html.j2`` templates escape every value for HTML; ``*.md.j2`` ones do not.
    """
    return _environment().get_template(name).render(**context)

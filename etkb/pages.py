"""The pages etkb writes (the report, the match replay): Jinja2 templates, every value escaped.

The templates, their CSS and their JavaScript are files of the package
(``etkb/templates/``). HTML templates autoescape every value; a value placed
inside a ``<script>`` goes through :func:`script_json`, which also escapes what
would end or confuse the script element.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

import jinja2
from markupsafe import Markup

from .files import atomic_write

__all__ = ["render", "script_json", "replay_html", "write_replay", "LEGEND", "legend"]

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


LEGEND = (("#1f5fd1", "ours"), ("#f29d12", "their goalkeeper"),
          ("#d0312d", "their field players"), ("#ffffff", "the ball"))
"""The colours of the page's legend, as the script draws them."""


def legend(roster: list[dict[str, Any]]) -> tuple[tuple[str, str], ...]:
    """:data:`LEGEND`'s entries for what the match has: no goalkeeper in the legend of a
    match without one, no field players for a keeper alone."""
    roles = {a.get("role") for a in roster if a.get("team") != "us"}
    keep = {"ours", "the ball"}
    if "keeper" in roles:
        keep.add("their goalkeeper")
    if roles - {"keeper"}:
        keep.add("their field players")
    return tuple(e for e in LEGEND if e[1] in keep)


def _count(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def _summary_line(summary: dict[str, Any]) -> str:
    bits = [f"{_count(summary.get('goals', 0), 'goal')} in "
            f"{_count(summary.get('attacks', 0), 'attack')}"]
    if "kb_rules_before" in summary:
        before, after = summary["kb_rules_before"], summary["kb_rules_after"]
        bits.append(f"knowledge base: {_count(summary.get('hits', 0), 'decision')} answered, "
                    f"{summary.get('misses', 0)} missed; {before} rules at the start, "
                    + (f"{after} at the end" if after != before else "none learned"))
    bits.append(f"{_count(summary.get('collisions', 0), 'collision')} with occupied homes")
    return " · ".join(bits)


def replay_html(log: dict[str, Any], *, title: str = "etkb match") -> str:
    """The replay page for a match log (``{"header", "summary", "ticks"}``) as HTML text."""
    for key in ("header", "ticks"):
        if key not in log:
            raise ValueError(f"log must have a {key!r} entry, actual keys: {sorted(log)}")
    if not log["ticks"]:
        raise ValueError("log must hold at least one tick, actual value: 0 ticks")
    header, summary = log["header"], log.get("summary", {})
    return render("replay.html.j2", title=title, seed=header.get("seed"),
                  deciders=", ".join(dict.fromkeys(header.get("deciders", []))) or "?",
                  summary_line=_summary_line(summary), legend=legend(header.get("roster", [])),
                  log=log)


def write_replay(path: str | Path, log: dict[str, Any], *, title: str = "etkb match") -> Path:
    """Write the replay page of ``log`` to ``path``; returns the path."""
    path = Path(path)
    atomic_write(path, replay_html(log, title=title))
    return path

"""A Pygments lexer for rule files: ``pygmentize -l etr rules/paper/tables.etr``.

Registered through the ``pygments.lexers`` entry point (the ``highlight`` extra
installs Pygments), so Pygments, and every tool built on it (Sphinx, MkDocs,
``rich``), highlights ``.etr`` files and ``etr`` code blocks. The tokens follow
the grammar (``grammar/trace.lark``): keywords, home numbers, the tie markup
``<u>…</u>`` and ``[…]``, joint moves ``a<>b``, ``Goal``, the count column and
comments. Anything the grammar has no token for is an ``Error`` token.

>>> from pygments.token import Error
>>> [t for t, v in EtrLexer().get_tokens("row 3: robot 1 ball 12 -> <u>6-2</u>-5") if t is Error]
[]
"""

from __future__ import annotations

from pygments.lexer import RegexLexer, bygroups
from pygments.token import (
    Comment,
    Keyword,
    Name,
    Number,
    Operator,
    Punctuation,
    Whitespace,
)

__all__ = ["EtrLexer"]


class EtrLexer(RegexLexer):
    """Rule files in the trace notation of the paper's Tables 2-17."""

    name = "etkb rules"
    aliases = ["etr", "etkb"]
    filenames = ["*.etr"]
    mimetypes = ["text/x-etr"]

    tokens = {
        "root": [
            (r"[ \t\f\r\n]+", Whitespace),
            (r"#.*", Comment.Single),
            (r"(field)([ \t]+)(\d+)([×x*])(\d+)",
             bygroups(Keyword.Declaration, Whitespace, Number.Integer, Operator, Number.Integer)),
            (r"(row)([ \t]+)(\d+)([ \t]*)(:)",
             bygroups(Keyword.Declaration, Whitespace, Name.Label, Whitespace, Punctuation)),
            (r"(rule)([ \t]*)(:)", bygroups(Keyword.Declaration, Whitespace, Punctuation)),
            (r"\b(goal|robot|ball|contested|teammates|occupied|free|count)\b", Keyword),
            (r"\bGoal\b", Keyword.Constant),
            (r"->", Operator),
            (r"</?u>|[\[\]]", Name.Tag),  # a tie group: the paper's underline
            (r"<>", Operator),  # a joint move: ball and robot swap homes
            (r">", Operator),  # a pass: the ball alone to a teammate's home
            (r"\d+", Number.Integer),
            (r"[×x*+=]", Operator),
            (r"[-():]", Punctuation),
        ],
    }

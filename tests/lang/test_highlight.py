"""Highlighting: the Pygments lexer (through its entry point) and the TextMate grammar.

Both must cover every character of the paper's tables with a token of their own,
and both must flag what the language has no token for.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from etkb.lang.paper import paper_rules_path

pygments = pytest.importorskip("pygments")

from pygments.lexers import get_lexer_by_name, get_lexer_for_filename  # noqa: E402
from pygments.token import Error  # noqa: E402

from etkb.lang.highlight import EtrLexer  # noqa: E402
from tests.support import ROOT  # noqa: E402

GRAMMAR = ROOT / "editors" / "vscode" / "syntaxes" / "etr.tmLanguage.json"


def test_pygmentize_finds_the_lexer_by_name_and_the_tables_have_no_error_token() -> None:
    done = subprocess.run([sys.executable, "-m", "pygments", "-l", "etr", "-f", "raw",
                           str(paper_rules_path())], capture_output=True, text=True,
                          timeout=120, check=True)
    assert "Token.Error" not in done.stdout
    assert "Token.Keyword.Constant\t'Goal'" in done.stdout
    assert "Token.Name.Tag\t'<u>'" in done.stdout


def test_the_lexer_is_registered_for_the_extension_and_flags_stray_text() -> None:
    assert isinstance(get_lexer_by_name("etr"), EtrLexer)
    assert isinstance(get_lexer_for_filename("tables.etr"), EtrLexer)
    tokens = list(EtrLexer().get_tokens("row 1: robot 1 ball 2 -> 6 @ 5\n"))
    assert [v for t, v in tokens if t is Error] == ["@"]


def _tm_scopes(grammar: dict[str, object], line: str) -> list[tuple[int, int, str]]:
    """What a TextMate engine does with top-level ``match`` patterns: at each point,
    the pattern matching earliest wins, the first listed among equals."""
    patterns = [(re.compile(p["match"]), p) for p in grammar["patterns"]]  # type: ignore[attr-defined,index]
    covered, at = [], 0
    while at < len(line):
        best = None
        for regex, pattern in patterns:
            m = regex.search(line, at)
            if m and m.end() > m.start() and (best is None or m.start() < best[0].start()):
                best = (m, pattern)
        if best is None:
            break
        m, pattern = best
        covered.append((m.start(), m.end(), pattern.get("name", "captures")))
        at = m.end()
    return covered


def test_the_textmate_grammar_scopes_every_character_of_the_tables() -> None:
    grammar = json.loads(GRAMMAR.read_text(encoding="utf-8"))
    package = json.loads((GRAMMAR.parent.parent / "package.json").read_text(encoding="utf-8"))
    (contributed,) = package["contributes"]["grammars"]
    assert contributed["scopeName"] == grammar["scopeName"] == "source.etr"
    assert package["contributes"]["languages"][0]["extensions"] == [".etr"]
    for number, line in enumerate(paper_rules_path().read_text(encoding="utf-8").split("\n"), 1):
        inside = [False] * len(line)
        for start, end, _ in _tm_scopes(grammar, line):
            inside[start:end] = [True] * (end - start)
        loose = [ch for ch, ok in zip(line, inside, strict=True) if not ok and not ch.isspace()]
        assert not loose, f"line {number}: {loose}"
    stray = _tm_scopes(grammar, "row 1: robot 1 ball 2 -> 6 @ 5")
    assert not any(start <= 27 < end for start, end, _ in stray)

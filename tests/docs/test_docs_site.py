"""The docs as a site: MkDocs builds docs/ with warnings as errors (a broken link or
anchor, a page outside the navigation, an API object mkdocstrings cannot find fails), every
page is reachable from the README, and the grammar and each lint code have an anchor."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from etkb.lang.lint import CODES
from tests.support import ROOT

pytest.importorskip("mkdocs")
pytest.importorskip("mkdocstrings")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return out


def test_every_page_is_reachable_from_the_readme():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    linked = set(re.findall(r"\]\((docs/[\w./-]+\.md)(?:#[\w-]+)?\)", readme))
    pages = {f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md") if p.name != "index.md"}
    assert pages <= linked, sorted(pages - linked)


def test_the_grammar_and_every_lint_code_have_an_anchor_of_their_own(site):
    page = (site / "language" / "index.html").read_text(encoding="utf-8")
    ids = set(re.findall(r'id="([^"]+)"', page))
    assert "the-grammar" in ids
    for code in CODES:
        assert any(i.startswith(code.lower() + "-") for i in ids), code


def test_the_api_reference_is_made_from_the_docstrings(site):
    import etkb.engine.core

    page = (site / "api" / "index.html").read_text(encoding="utf-8")
    first = etkb.engine.core.Engine.__doc__.splitlines()[0]
    assert "Engine" in page and "decide_batch" in page
    assert first.split(":")[0] in page

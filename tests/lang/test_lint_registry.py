"""The lint checks as registered units: each code's own examples, its docs, its message."""

import pytest

from etkb.lang.lint import CODES, lint_bytes
from etkb.lang.registry import CHECKS, check, codes_markdown
from tests.support import ROOT


def _codes(example: str | bytes, code: str) -> list[str]:
    data = example.encode() if isinstance(example, str) else example
    return [d.code for d in lint_bytes(data, coverage=CHECKS[code].opt_in)]


@pytest.mark.parametrize("code", list(CHECKS))
def test_each_checks_good_example_lints_clean(code):
    assert _codes(CHECKS[code].good, code) == []


@pytest.mark.parametrize("code", list(CHECKS))
def test_each_checks_bad_example_gives_that_code_and_no_other(code):
    found = _codes(CHECKS[code].bad, code)
    assert found and set(found) == {code}, found


def test_codes_are_built_from_the_registry_in_its_order():
    assert list(CODES) == list(CHECKS)
    for code, c in CHECKS.items():
        assert (CODES[code].severity, CODES[code].summary) == (c.severity, c.summary)


@pytest.mark.parametrize("code", list(CHECKS))
def test_each_check_has_a_function_a_template_and_a_doc(code):
    c = CHECKS[code]
    assert (c.run is None) == (c.scope == "read")
    assert c.messages and all(c.messages.values())
    assert "*What:*" in c.doc and "*Why" in c.doc and "\n    " not in c.doc


def test_the_language_guide_holds_each_codes_section_as_the_registry_prints_it():
    guide = (ROOT / "docs/language.md").read_text(encoding="utf-8")
    assert codes_markdown() in guide, "run `python -m etkb.lang.checks` and paste it in"
    for code in CHECKS:
        assert f'<a id="{code}"></a>' in guide


def test_a_code_cannot_be_registered_twice_nor_misnamed():
    def run(view):
        return iter(())
    with pytest.raises(ValueError, match="twice"):
        check("E101", "again", "x", scope="rule", good="", bad="")(run)
    with pytest.raises(ValueError, match="three digits"):
        check("X1", "bad", "x", scope="rule", good="", bad="")(run)
    assert "X1" not in CHECKS


def test_a_message_is_its_template_filled_in():
    d = lint_bytes(CHECKS["E502"].bad.encode())[0]
    assert d.message == CHECKS["E502"].messages[""].format(home=6)

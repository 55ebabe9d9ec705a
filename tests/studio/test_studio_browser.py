"""The rule studio as a person uses it, in headless chromium: the page's editor talks to
a real `etkb lsp` (a mistake typed is a diagnostic shown), and a click on the field
sets the situation whose decision, from the text as edited, appears beside it."""

import os
import re
import threading

import pytest

from etkb.engine.core import Engine
from etkb.lang.parser import parse_rule_file
from etkb.studio.decide import headline
from etkb.studio.server import StudioServer, bundle_path
from tests.studio.browser import CHROMIUM, Browser

REQUIRED = os.environ.get("ETKB_STUDIO_REQUIRED") == "1"
"""CI builds the bundle (`make studio`) and installs chromium: there, skipping fails."""

missing = ("chromium is not installed (Debian: apt-get install -y chromium)" if CHROMIUM is None
           else None) or (None if bundle_path().is_file() else
                          "the studio's bundle is not built (make studio)")
if missing and REQUIRED:
    raise RuntimeError(f"ETKB_STUDIO_REQUIRED is set but {missing}")
pytestmark = pytest.mark.skipif(missing is not None, reason=missing or "")

RULES = """field 4x4 goal 2 3
rule: robot 1 ball 12 -> 6-2-5
rule: robot 5 ball 15 -> 10-9-6-2-1
"""


@pytest.fixture
def studio(tmp_path):
    path = tmp_path / "mine.etr"
    path.write_text(RULES, encoding="utf-8")
    server = StudioServer(RULES, path.as_uri(), path.name, port=0)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    with Browser(tmp_path / "profile") as browser:
        browser.open(server.url)
        browser.wait_for("document.body?.dataset.ready === 'yes'")
        browser.wait_for("document.getElementById('status')?.textContent"
                         "?.includes('etkb lsp')")
        yield browser, server
    server.shutdown()
    server.close()
    thread.join(10)


def _shown(text):
    """A text in the paper's notation as the page shows it: ties underlined, not tagged."""
    return re.sub(r"</?u>", "", text)


def test_the_paper_s_ties_are_underlined_not_tagged(studio):
    browser, _ = studio
    _cursor_at_end_of_line(browser, 2)
    browser.js("(() => { const e = studio.editor, l = e.state.doc.line(2); e.dispatch({changes:"
               " {from: l.from, to: l.to, insert: 'row 3: robot 1 ball 12 -> <u>6-2</u>-5'}});"
               " return true })()")
    browser.wait_for("document.querySelector('#decision .rule u')?.textContent === '6-2'")
    assert "<u>" not in browser.js("document.getElementById('decision').textContent")
    assert browser.js("document.querySelector('#decision pre u').textContent") == "6-2"


def _home_centre(browser, home):
    return browser.centre(f'#field [data-home="{home}"]')


def _decision(browser):
    return browser.js("document.querySelector('#decision h2')?.textContent || "
                      "document.querySelector('#decision')?.textContent")


def _cursor_at_end_of_line(browser, line):
    browser.js(f"(() => {{ const e = studio.editor; e.focus(); e.dispatch({{selection: "
               f"{{anchor: e.state.doc.line({line}).to}}}}); return true }})()")


def test_the_first_decision_is_the_engines_for_the_text(studio):
    browser, _ = studio
    expected = Engine.from_rule_file(parse_rule_file(RULES, path="mine.etr")).decide(1, 12, [6])
    browser.wait_for(f"document.querySelector('#decision h2')?.textContent === "
                     f"{headline(expected)!r}")
    assert "line 2" in browser.js("document.querySelector('#decision .rule').textContent")
    assert browser.js("document.querySelector('#decision pre').textContent") == \
        _shown(expected.explanation)
    assert browser.js("document.getElementById('problems').children.length") == 0
    assert browser.js("document.getElementById('problems').textContent") == ""


def test_a_mistake_typed_is_a_diagnostic_from_the_language_server(studio):
    browser, _ = studio
    _cursor_at_end_of_line(browser, 3)
    browser.type("\nrule: robot 2 bal 12 -> 6")
    problem = browser.wait_for(
        "[...document.querySelectorAll('#problems li')].map(li => li.textContent).join('|')")
    assert problem.startswith("line 4: ") and "E001" in problem, problem
    assert browser.js("document.querySelectorAll('.cm-lintRange-error').length") >= 1
    # the decision waits for rules that parse, and says why
    browser.wait_for("document.body.dataset.decided === 'error'")
    assert "do not parse" in browser.js("document.getElementById('decision').textContent")
    # mended, the problem goes and the decision comes back
    for _ in "bal 12 -> 6":
        browser.call("Input.dispatchKeyEvent", session=True, type="keyDown", key="Backspace",
                     code="Backspace", windowsVirtualKeyCode=8)
        browser.call("Input.dispatchKeyEvent", session=True, type="keyUp", key="Backspace",
                     code="Backspace", windowsVirtualKeyCode=8)
    browser.type("ball 12 -> 7-3-6")
    browser.wait_for("document.getElementById('problems').children.length === 0")
    browser.wait_for("document.body.dataset.decided !== 'error'")


def test_a_click_on_the_field_sets_the_situation_and_its_move_appears(studio):
    browser, _ = studio
    engine = Engine.from_rule_file(parse_rule_file(RULES, path="mine.etr"))
    browser.wait_for("document.querySelector('#field [data-home=\"5\"]') !== null")
    steps = [(None, 5, "robot 5 · ball 12 · occupied 6"),       # the robot, the default
             ("ball", 15, "robot 5 · ball 15 · occupied 6"),
             ("occupied", 6, "robot 5 · ball 15 · occupied none"),  # the first 6: freed
             (None, 9, "robot 5 · ball 15 · occupied 9"),           # 9 occupied, then freed
             (None, 9, "robot 5 · ball 15 · occupied none"),
             (None, 10, "robot 5 · ball 15 · occupied 10")]
    for choice, home, seen in steps:
        if choice is not None:
            browser.click_element(f"input[name=sets][value={choice}]")
        browser.click(*_home_centre(browser, home))
        browser.wait_for(f"document.getElementById('situation').textContent === {seen!r}")
    expected = engine.decide(5, 15, [10])
    assert expected.legal and expected.robot_to == 9
    browser.wait_for(f"document.querySelector('#decision h2')?.textContent === "
                     f"{headline(expected)!r}")
    assert "robot 5 ball 15 -> 10-9-6-2-1" in browser.js(
        "document.querySelector('#decision .rule').textContent")
    explanation = browser.js("document.querySelector('#decision pre').textContent")
    assert explanation == _shown(expected.explanation)
    # the field drawn is the situation clicked: 10 red, 6 and 9 (freed) green
    fill = "document.querySelector('#field [data-home=\"{}\"]').getAttribute('fill')"
    assert browser.js(fill.format(10)) == "#b8322c"
    assert browser.js(fill.format(6)) != "#b8322c" and browser.js(fill.format(9)) != "#b8322c"


def test_the_decision_follows_the_edited_rules(studio):
    browser, _ = studio
    before = Engine.from_rule_file(parse_rule_file(RULES, path="mine.etr")).decide(1, 12, [6])
    edited = RULES.replace("6-2-5", "5-2-6")
    after = Engine.from_rule_file(parse_rule_file(edited, path="mine.etr")).decide(1, 12, [6])
    assert headline(before) != headline(after)
    browser.wait_for(f"document.querySelector('#decision h2')?.textContent === "
                     f"{headline(before)!r}")
    # home 5 first: the robot now goes the other way
    browser.js("(() => { const e = studio.editor, l = e.state.doc.line(2);"
               " const at = l.from + l.text.indexOf('6-2-5'); e.focus();"
               " e.dispatch({selection: {anchor: at, head: at + 5}}); return true })()")
    browser.type("5-2-6")
    assert browser.js("studio.editor.state.doc.toString()") == edited
    browser.wait_for(f"document.querySelector('#decision h2')?.textContent === "
                     f"{headline(after)!r}")
    assert "robot 1 ball 12 -> 5-2-6" in browser.js(
        "document.querySelector('#decision .rule').textContent")


def test_a_hover_over_a_rule_shows_its_ranked_tiers(studio):
    browser, _ = studio
    x, y = browser.js("(() => { const v = studio.editor;"
                      " const c = v.coordsAtPos(v.state.doc.line(2).from + 8);"
                      " return [c.left + 2, (c.top + c.bottom) / 2] })()")
    for dx in (0, 1):  # the editor waits for the mouse to rest on the text
        browser.call("Input.dispatchMouseEvent", session=True, type="mouseMoved", x=x + dx,
                     y=y)
    tip = browser.wait_for("document.querySelector('.cm-tooltip-hover')?.textContent")
    assert "Ranked tiers (best first): {6} > {2} > {5}" in tip

"""Whatever the input, the parser raises RuleSyntaxError or nothing, and lint never raises."""

from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.errors import RuleSyntaxError
from etkb.lang import strategies as s
from etkb.lang.lint import CODES, lint_text
from etkb.lang.parser import parse_rule, parse_rule_file, parse_trace
from etkb.lang.printer import format_rule_file

FUZZ = settings(max_examples=300, deadline=None)

# Text built from the language's own pieces finds far more than uniform noise.
PIECES = st.sampled_from([
    "row", "rule", ":", "robot", "ball", "->", "count", "occupied", "free", "field", "goal",
    "Goal", "<u>", "</u>", "[", "]", "(", ")", "<>", "-", "+", "×", "x", "*", "=", "#", " ",
    "\n", "\t", "\r", "1", "12", "4x4", "0", "9999999999", "é", "\x00",
])
LANGUAGE_NOISE = st.lists(PIECES, max_size=40).map("".join)


def only_syntax_errors(parse, text):
    try:
        parse(text)
    except RuleSyntaxError as err:
        assert err.line >= 1 and err.column >= 1 and str(err)


@FUZZ
@given(text=st.one_of(st.text(max_size=200), LANGUAGE_NOISE))
def test_parsing_any_text_raises_nothing_but_rule_syntax_error(text):
    for parse in (parse_trace, parse_rule, parse_rule_file):
        only_syntax_errors(parse, text)


@FUZZ
@given(data=st.binary(max_size=200))
def test_parsing_any_bytes_decoded_leniently_raises_nothing_but_rule_syntax_error(data):
    only_syntax_errors(parse_rule_file, data.decode("utf-8", errors="replace"))


@FUZZ
@given(text=st.one_of(st.text(max_size=200), LANGUAGE_NOISE))
def test_linting_any_text_gives_diagnostics_never_an_exception(text):
    for d in lint_text(text, "fuzz.etr"):
        assert d.line >= 1 and d.column >= 1 and d.format().startswith("fuzz.etr:")


@settings(max_examples=100, deadline=None)
@given(rule_file=s.rule_files(), cut=st.integers(0, 400))
def test_truncating_a_valid_file_anywhere_gives_well_placed_diagnostics(rule_file, cut):
    whole = format_rule_file(rule_file)
    text = whole[:cut]
    lines = text.split("\n")
    for d in lint_text(text):
        assert d.code in CODES and 1 <= d.line <= len(lines) and d.column >= 1
    if cut >= len(whole):  # nothing cut: the printer's text always parses
        assert not [d for d in lint_text(text) if d.code.startswith("E0")]


def test_parses_in_several_threads_at_once_never_mix_their_state():
    """The parser keeps no state between parses: threads each get their own answer."""
    from concurrent.futures import ThreadPoolExecutor

    def nested(depth):
        text = f"rule: robot 1 ball 2 -> 1 count {'(' * depth}1{')' * depth} = 1"
        try:
            parse_rule(text)
            return "ok"
        except RuleSyntaxError:
            return "too deep"

    depths = [5, 40] * 50  # MAX_NESTING lies between them
    with ThreadPoolExecutor(8) as pool:
        answers = list(pool.map(nested, depths))
    assert answers == ["ok", "too deep"] * 50


def test_a_thousand_open_parentheses_are_a_syntax_error_not_a_crash():
    for text in ("(" * 1000, "rule: robot 1 ball 2 -> 1 count " + "(" * 1000 + "1" + ")" * 1000
                 + "=1"):
        only_syntax_errors(parse_rule_file, text)
        assert [d.code for d in lint_text(text)] == ["E001"]


def test_a_ten_megabyte_line_is_one_syntax_error():
    (d,) = lint_text("1" * 10_000_000)
    assert d.code == "E001" and "line too long" in d.message

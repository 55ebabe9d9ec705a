"""Mirroring rules left to right, the symmetry report, the whole-field view, and their CLI."""

import json
from collections import Counter

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.cli import cli
from etkb.engine.core import Decision, Engine
from etkb.field import DEFAULT_FIELD, Field
from etkb.lang.lint import lint_rule_file, lint_text
from etkb.lang.paper import load_paper_rules, paper_rules_path
from etkb.lang.parser import parse_rule, parse_rule_file
from etkb.lang.printer import format_rule, format_rule_file
from etkb.lang.strategies import field_rules
from etkb.lang.syntax import Block, Condition, Joint, Rule, RuleFile, Tie, Trace
from etkb.lang.transform import (
    mirror_rule,
    mirror_rule_file,
    mirror_trace,
    reflect_rule_file,
    symmetry,
    whole_field,
)
from tests.support import write

PAPER = load_paper_rules()
CORRECTED = load_paper_rules(corrected=True)
MIRRORED = mirror_rule_file(PAPER)
F = DEFAULT_FIELD
ENGINE = Engine.from_rule_file(PAPER)
MIRROR_ENGINE = Engine.from_rule_file(MIRRORED)
PAPER_RULES = PAPER.rules


def mirrored_decision(d: Decision, field: Field, m=None) -> tuple:
    """What the mirror image of decision ``d`` looks like, as comparable fields."""
    m = m or field.mirror
    return (d.legal, None if d.robot_to is None else m(d.robot_to),
            None if d.ball_to is None else m(d.ball_to), d.goal, d.move, d.tier,
            d.rule_id, tuple(m(h) for h in d.skipped))


def as_tuple(d: Decision) -> tuple:
    return (d.legal, d.robot_to, d.ball_to, d.goal, d.move, d.tier, d.rule_id, d.skipped)


# -- mirroring a rule ---------------------------------------------------------------


def test_mirror_maps_every_home_of_condition_and_trace():
    rule = parse_rule("row 6: robot 1 ball 6 occupied 5 free 7 -> 2-3-(7-5-1<>6-10-11-9) count 1")
    assert format_rule(mirror_rule(rule)) == (
        "row 6: robot 4 ball 7 occupied 8 free 6 -> 3-2-(6-8-4<>7-11-10-12) count 1")


def test_mirror_keeps_tie_order_so_the_right_to_left_scan_prefers_the_mirrored_home():
    rule = parse_rule("row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2")
    mirrored = mirror_rule(rule)
    assert mirrored.trace.items[0] == Tie(tuple(mirror_trace(rule.trace, F).steps()[:2]))
    assert format_rule(mirrored) == "row 3: robot 4 ball 9 -> <u>7-3</u>-8 count 2×1=2"
    # The original prefers 2 over 6; the mirror must prefer m(2) = 3 over m(6) = 7.
    original = Engine.from_rule_file(RuleFile((rule,))).decide(1, 12)
    mirror = Engine.from_rule_file(RuleFile((mirrored,))).decide(4, 9)
    assert (original.robot_to, mirror.robot_to) == (2, 3)


def test_reversing_the_tie_members_would_break_the_engines_symmetry():
    rule = parse_rule("row 3: robot 1 ball 12 -> <u>6-2</u>-5")
    reversed_tie = parse_rule("row 3: robot 4 ball 9 -> <u>3-7</u>-8")
    engine = Engine.from_rule_file(RuleFile((reversed_tie,)))
    assert engine.decide(4, 9).robot_to == 7 != F.mirror(2)
    assert Engine.from_rule_file(RuleFile((mirror_rule(rule),))).decide(4, 9).robot_to == 3


def test_mirror_keeps_the_count_comment_and_id_or_drops_the_id():
    rule = parse_rule("row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2  # note")
    kept = mirror_rule(rule)
    assert (kept.id, kept.count, kept.comment) == (3, rule.count, rule.comment)
    assert mirror_rule(rule, keep_ids=False).id is None


def test_mirror_joint_is_mapped_homewise_in_its_written_order():
    rule = parse_rule("row 19: robot 2 ball 6 -> 2<>6-(3-7-11-10-5-9)")
    assert mirror_rule(rule).trace.items[0] == Joint(3, 7)
    assert mirror_rule(parse_rule("rule: robot 2 ball 6 -> 6<>2")).trace.items[0] == Joint(7, 3)


def test_mirror_uses_the_given_field():
    field = Field(5, 3)
    rule = parse_rule("rule: robot 1 ball 3 free 8 -> 2-7-6")
    assert format_rule(mirror_rule(rule, field)) == "rule: robot 5 ball 3 free 8 -> 4-9-10"


@pytest.mark.parametrize("text, message", [
    ("row 4: robot 17 ball 2 -> 1",
     "row 4 must name homes 1..16 of the 4x4 field, actual value: 17"),
    ("rule: robot 1 ball 2 -> 0", "rule must name homes 1..16 of the 4x4 field, actual value: 0"),
])
def test_mirror_rule_refuses_homes_off_the_field(text, message):
    with pytest.raises(ValueError, match=message):
        mirror_rule(parse_rule(text))


def test_mirror_rule_refuses_what_is_not_a_rule():
    with pytest.raises(ValueError, match="rule must be a Rule"):
        mirror_rule("row 1: robot 1 ball 2 -> Goal")  # type: ignore[arg-type]


# -- mirroring a file -----------------------------------------------------------------


def test_mirror_is_an_involution_on_the_paper_tables():
    assert MIRRORED != PAPER
    assert mirror_rule_file(MIRRORED) == PAPER
    assert mirror_rule_file(mirror_rule_file(CORRECTED)) == CORRECTED


@settings(max_examples=60, deadline=None)
@given(st.lists(field_rules(), min_size=1, max_size=6))
def test_mirror_is_an_involution_on_any_rule_file(rules):
    rule_file = RuleFile(tuple(rules))
    assert mirror_rule_file(mirror_rule_file(rule_file)) == rule_file


def test_mirror_keeps_comments_blank_lines_and_a_centred_goal_header():
    text = "# top\nfield 4x4 goal 2 3\n\nrow 3: robot 1 ball 12 -> <u>6-2</u>-5\n"
    out = format_rule_file(mirror_rule_file(parse_rule_file(text)))
    assert out == "# top\nfield 4x4 goal 2 3\n\nrow 3: robot 4 ball 9 -> <u>7-3</u>-8\n"


def test_mirror_mirrors_an_off_centre_goal_and_keeps_it_ascending():
    rule_file = parse_rule_file("field 5x3 goal 1 2\nrule: robot 6 ball 1 -> Goal\n")
    mirrored = mirror_rule_file(rule_file)
    assert format_rule_file(mirrored) == "field 5x3 goal 4 5\nrule: robot 10 ball 5 -> Goal\n"
    assert lint_rule_file(mirrored) == [] and mirror_rule_file(mirrored) == rule_file


def test_mirrored_paper_tables_lint_with_no_errors_and_the_same_warnings():
    for rule_file in (PAPER, CORRECTED):
        original = Counter(d.code for d in lint_rule_file(rule_file))
        mirrored = Counter(d.code for d in lint_rule_file(mirror_rule_file(rule_file)))
        assert mirrored == original
        assert not [c for c in mirrored if c.startswith("E")]
    text = format_rule_file(MIRRORED)
    assert sum(d.severity == "error" for d in lint_text(text)) == 0


def test_mirror_file_refuses_a_header_that_describes_no_field():
    with pytest.raises(ValueError, match="goal_homes"):
        mirror_rule_file(parse_rule_file("field 4x4 goal 9\nrule: robot 1 ball 2 -> Goal\n"))


# -- the engine property ------------------------------------------------------------


def layouts(robot: int, ball: int, field: Field = F) -> st.SearchStrategy[frozenset[int]]:
    return st.frozensets(st.sampled_from([h for h in field.homes if h not in (robot, ball)]),
                         max_size=field.size - 2)


@st.composite
def paper_situations(draw):
    rule = draw(st.sampled_from(PAPER_RULES))
    robot = rule.condition.robot
    ball = draw(st.sampled_from([b for b in rule.condition.balls if b != robot]))
    # Occupancy near the robot and the ball is what the traces read; draw mostly there.
    near = sorted((F.neighbours(robot) | F.neighbours(ball)) - {robot, ball})
    occupied = draw(st.one_of(st.frozensets(st.sampled_from(near)), layouts(robot, ball)))
    return robot, ball, occupied


@settings(max_examples=400, deadline=None)
@given(paper_situations())
def test_engine_decision_on_the_mirrored_paper_tables_is_the_mirror_of_the_original(situation):
    robot, ball, occupied = situation
    original = ENGINE.decide(robot, ball, occupied)
    mirrored = MIRROR_ENGINE.decide(F.mirror(robot), F.mirror(ball), F.mirror_all(occupied))
    assert as_tuple(mirrored) == mirrored_decision(original, F)


def test_engine_symmetry_holds_for_every_paper_condition_with_ties_both_free_and_blocked():
    # Deterministic complement to the property: every condition, empty field, and each
    # tie's preferred home blocked in turn.
    for rule in PAPER_RULES:
        robot = rule.condition.robot
        for ball in rule.condition.balls:
            if ball == robot:
                continue
            blocks = [frozenset()] + [frozenset({h}) for h in F.neighbours(robot)
                                      | F.neighbours(ball) if h not in (robot, ball)]
            for occupied in blocks:
                original = ENGINE.decide(robot, ball, occupied)
                mirrored = MIRROR_ENGINE.decide(F.mirror(robot), F.mirror(ball),
                                                F.mirror_all(occupied))
                assert as_tuple(mirrored) == mirrored_decision(original, F)


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_engine_symmetry_holds_for_random_rules_with_ties_on_other_fields(data):
    field = data.draw(st.sampled_from([Field(), Field(5, 3), Field(4, 6)]))
    rule = data.draw(field_rules(field))
    robot, ball = rule.condition.robot, rule.condition.balls[0]
    occupied = data.draw(layouts(robot, ball, field))
    original = Engine.from_rule_file(RuleFile((rule,)), field)
    mirror = Engine.from_rule_file(RuleFile((mirror_rule(rule, field),)), field)
    got = mirror.decide(field.mirror(robot), field.mirror(ball), field.mirror_all(occupied))
    assert as_tuple(got) == mirrored_decision(original.decide(robot, ball, occupied), field)


# -- the symmetry report --------------------------------------------------------------


def test_symmetry_of_the_paper_tables_as_printed():
    assert symmetry(PAPER).summary() == {
        "pairs": 112, "exact": 40, "ranking": 27, "differ": 45, "same_tiers": 50,
        "unpaired": 6}


def test_symmetry_of_the_paper_tables_with_the_errata():
    assert symmetry(CORRECTED).summary() == {
        "pairs": 112, "exact": 43, "ranking": 24, "differ": 45, "same_tiers": 54,
        "unpaired": 6}


def test_symmetry_of_the_paper_tables_where_the_robot_is_apart_from_the_ball():
    apart = [p for p in symmetry(CORRECTED).pairs
             if not F.adjacent(p.condition[0], p.condition[1])]
    assert len(apart) == 71
    assert Counter(p.agreement for p in apart) == {"exact": 25, "ranking": 21, "differ": 25}
    assert sum(p.same_tiers for p in apart) == 33


def reverse_ties(trace: Trace) -> Trace:
    def item(i):
        if isinstance(i, Tie):
            return Tie(i.members[::-1])
        if isinstance(i, Block):
            return Block(tuple(item(x) for x in i.items))
        return i
    return Trace(tuple(item(i) for i in trace.items))


def test_the_paper_tables_agree_more_often_with_tie_order_kept_than_reversed():
    # The other reading of a mirrored tie (members reversed) would make fewer of the
    # paper's mirror pairs exact: 24 instead of 40 as printed.
    pairs = symmetry(PAPER).pairs
    reversed_exact = sum(reverse_ties(mirror_trace(p.rule.trace, F)) == p.other.trace
                         for p in pairs)
    assert (sum(p.agreement == "exact" for p in pairs), reversed_exact) == (40, 24)


def test_symmetry_classifies_exact_ranking_and_differ():
    text = ("row 3: robot 1 ball 12 -> <u>6-2</u>-5\n"
            "row 50: robot 4 ball 9 -> <u>7-3</u>-8\n"   # exact mirror of row 3
            "row 2: robot 1 ball 11 -> 6-2-5\n"
            "row 51: robot 4 ball 10 -> <u>7-3</u>-8\n"  # same order, grouped: ranking
            "row 7: robot 1 ball 5 -> 2-6-1<>5\n"
            "row 52: robot 4 ball 8 -> 7-3-4<>8\n")       # 3 and 7 swapped: differ
    report = symmetry(parse_rule_file(text))
    got = {(p.rule.id, p.other.id): (p.agreement, p.same_tiers) for p in report.pairs}
    assert got == {(3, 50): ("exact", True), (2, 51): ("ranking", False),
                   (7, 52): ("differ", False)}
    assert report.unpaired == ()


def test_symmetry_reads_the_order_inside_a_tie_as_part_of_the_ranking_not_of_the_tiers():
    report = symmetry(parse_rule_file("row 3: robot 1 ball 12 -> <u>6-2</u>-5\n"
                                      "row 9: robot 4 ball 9 -> <u>3-7</u>-8\n"))
    (pair,) = report.pairs
    assert (pair.agreement, pair.same_tiers) == ("differ", True)


def test_symmetry_lists_conditions_whose_mirror_has_no_rule_and_uses_the_first_duplicate():
    report = symmetry(parse_rule_file("row 3: robot 1 ball 12 -> <u>6-2</u>-5\n"
                                      "row 4: robot 4 ball 9 -> <u>7-3</u>-8\n"
                                      "row 5: robot 4 ball 9 -> 8-7-3\n"
                                      "row 6: robot 1 ball 11 -> 6-2-5\n"))
    assert [p.other.id for p in report.pairs] == [4]
    assert report.unpaired == ((1, 11, (), ()),)


def test_symmetry_pairs_occupancy_conditions_with_their_mirrored_occupancy():
    report = symmetry(parse_rule_file("rule: robot 6 ball 7 occupied 2 3 free 4 -> [11-10]-8\n"
                                      "rule: robot 7 ball 6 occupied 3 2 free 1 -> [10-11]-5\n"))
    assert [p.agreement for p in report.pairs] == ["exact"]


def test_symmetry_pairs_a_self_mirror_condition_with_itself():
    # On a field of odd width, robot 2 and ball 11 lie on the middle column.
    def pair(trace):
        (p,) = symmetry(parse_rule_file(f"field 3x4 goal 2\nrule: robot 2 ball 11 -> {trace}\n")
                        ).pairs
        assert p.condition == p.mirror == (2, 11, (), ())
        return p.agreement, p.same_tiers

    assert pair("5") == ("exact", True)
    assert pair("5-[4-6]-[1-3]") == ("differ", True)  # [4-6] mirrors to [6-4]
    assert pair("5-4-6-1-3") == ("differ", False)


def test_symmetry_is_the_same_for_a_file_and_its_mirror():
    assert symmetry(MIRRORED).summary() == symmetry(PAPER).summary()


def test_symmetry_refuses_homes_off_the_field():
    with pytest.raises(ValueError, match="rule_file must name homes 1..16"):
        symmetry(parse_rule_file("row 1: robot 17 ball 2 -> 1\n"))


# -- the whole field ----------------------------------------------------------------


def test_reflect_writes_the_rules_on_the_whole_field_with_a_header_that_says_so():
    rule_file = parse_rule_file("field 4x4 goal 2 3\nrow 3: robot 1 ball 12 -> <u>6-2</u>-5\n")
    reflected = reflect_rule_file(rule_file)
    text = format_rule_file(reflected)
    assert "field 4x8 goal 2 3\n" in text
    assert text.endswith("row 3: robot 29 ball 24 -> <u>26-30</u>-25\n")
    assert "reflected" in text.splitlines()[0] and "homes 30-31" in text
    assert whole_field(F) == Field(4, 8)


def test_reflected_rules_decide_the_reflected_move_except_that_goal_cannot_score():
    reflected = reflect_rule_file(PAPER)
    whole = whole_field(F)
    engine = Engine.from_rule_file(reflected)
    assert engine.field == whole
    for rule in PAPER_RULES:
        robot = rule.condition.robot
        for ball in rule.condition.balls:
            if ball == robot:
                continue
            for occupied in (frozenset(), frozenset(F.neighbours(robot) - {ball})):
                original = ENGINE.decide(robot, ball, occupied)
                got = engine.decide(F.reflect(robot), F.reflect(ball),
                                    [F.reflect(h) for h in occupied])
                if rule.trace.is_goal:
                    assert not got.legal  # the header cannot name the far goal
                    continue
                assert as_tuple(got) == mirrored_decision(original, F, F.reflect)


def test_reflected_paper_tables_lint_errors_are_only_the_goal_rows():
    diagnostics = lint_rule_file(reflect_rule_file(PAPER))
    errors = Counter(d.code for d in diagnostics if d.severity == "error")
    goal_conditions = sum(len(r.condition.balls) for r in PAPER_RULES if r.trace.is_goal)
    assert errors == {"E205": goal_conditions} == {"E205": 10}
    # The half field's rules never rank a home across the halfway line.
    omitted = Counter(d.code for d in lint_rule_file(PAPER))["W202"]
    assert (omitted, Counter(d.code for d in diagnostics)["W202"]) == (10, 65)


# -- the CLI ------------------------------------------------------------------------




def test_cli_mirror_prints_the_canonical_mirrored_file_with_a_header_comment(runner, tmp_path):
    path = write(tmp_path, "field 4x4  goal 2 3\n\n\nrow 3: robot 1 ball 12 -> [6-2] -5\n")
    result = runner.invoke(cli, ["mirror", path])
    assert result.exit_code == 0
    assert result.output == (f"# Mirrored left-right from {path} by `etkb mirror`.\n"
                             "field 4x4 goal 2 3\n\nrow 3: robot 4 ball 9 -> <u>7-3</u>-8\n")


def test_cli_mirror_writes_out_in_plain_style_and_mirrors_back(runner, tmp_path):
    out = str(tmp_path / "m.etr")
    result = runner.invoke(cli, ["mirror", str(paper_rules_path()), "-o", out, "--style", "plain"])
    assert result.exit_code == 0 and "[7-3]-8" in open(out, encoding="utf-8").read()
    back = runner.invoke(cli, ["mirror", out])
    assert parse_rule_file(back.output).rules == PAPER.rules
    assert runner.invoke(cli, ["lint", out]).exit_code == 0


def test_cli_mirror_drop_ids(runner, tmp_path):
    path = write(tmp_path, "row 3: robot 1 ball 12 -> [6-2]-5\n")
    assert runner.invoke(cli, ["mirror", path, "--drop-ids"]).output.endswith(
        "rule: robot 4 ball 9 -> <u>7-3</u>-8\n")


def test_cli_symmetry_text_and_json_on_the_paper_tables(runner):
    text = runner.invoke(cli, ["symmetry", str(paper_rules_path())])
    assert text.exit_code == 0
    assert text.output.splitlines()[-1] == (
        "112 mirror pairs: 40 exact, 27 same ranking (grouping aside), 45 differ; "
        "50 with the same tiers; 6 conditions whose mirror has no rule")
    assert sum(line.startswith("differ") for line in text.output.splitlines()) == 45
    data = json.loads(runner.invoke(cli, ["symmetry", str(paper_rules_path()),
                                          "--format", "json"]).output)
    assert (data["pairs"], data["exact"], len(data["mirror_pairs"])) == (112, 40, 112)
    assert data["mirror_pairs"][0]["condition"] == {"robot": 1, "ball": 3, "occupied": [],
                                                    "free": []}
    assert data["unpaired_conditions"][0] == {"robot": 1, "ball": 12, "occupied": [], "free": []}


def test_cli_symmetry_all_lists_the_exact_pairs_too(runner, tmp_path):
    path = write(tmp_path, "row 3: robot 1 ball 12 -> [6-2]-5\nrow 4: robot 4 ball 9 -> [7-3]-8\n")
    assert runner.invoke(cli, ["symmetry", path]).output.count("\n") == 1
    assert runner.invoke(cli, ["symmetry", path, "--all"]).output.startswith("exact")


@pytest.mark.parametrize("command", ["mirror", "symmetry"])
@pytest.mark.parametrize("content, message", [
    ("row 1: robot 17 ball 2 -> 1\n", "must name homes 1..16"),
    ("field 4x4 goal 9\nrow 1: robot 1 ball 2 -> Goal\n", "goal_homes must be homes"),
    ("row 1: robot 1 ball <u>\n", "unexpected '<u>'"),
    (b"\xff\xfe", "not UTF-8 text"),
])
def test_cli_bad_input_is_a_message_and_exit_1_never_a_traceback(runner, tmp_path, command,
                                                                  content, message):
    result = runner.invoke(cli, [command, write(tmp_path, content)])
    assert result.exit_code == 1 and message in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert "Traceback" not in result.output


@pytest.mark.parametrize("command", ["mirror", "symmetry"])
def test_cli_missing_file_is_an_error(runner, tmp_path, command):
    result = runner.invoke(cli, [command, str(tmp_path / "missing.etr")])
    assert result.exit_code == 1 and "cannot read the file" in result.output


def test_cli_mirror_unwritable_output_is_an_error(runner, tmp_path):
    path = write(tmp_path, "row 3: robot 1 ball 12 -> [6-2]-5\n")
    result = runner.invoke(cli, ["mirror", path, "-o", str(tmp_path / "no" / "such" / "m.etr")])
    assert result.exit_code == 1 and "cannot write the file" in result.output



def test_symmetry_report_of_an_empty_rule_file_is_empty():
    report = symmetry(RuleFile((Rule(Condition(1, (2,)), Trace(())),)))
    assert report.summary()["pairs"] == 0 and report.unpaired == ((1, 2, (), ()),)

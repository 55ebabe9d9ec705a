"""Every lint check, one registered unit per code (:mod:`etkb.lang.registry`).

Each check is a function with its code, summary, message template, an example that
passes and one that gives exactly its code, and its documentation (the docstring,
printed into ``docs/language.md`` by ``python -m etkb.lang.checks``). A rule's checks
share one :class:`RuleView` (is the rule on the field; how its trace reads for each
ball home), a file's one :class:`FileView` (its field; which rules clash), so that
what several checks read is worked out once.

What is an error and what is a warning follows one line: an **error** is a rule the
engine cannot follow as written, a **warning** a rule that can be followed but says
something doubtful (``docs/language.md``, "Lint codes").
"""

from __future__ import annotations

import sys
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from functools import cached_property

from ..field import DEFAULT_FIELD, Field
from .counting import implied_split, paper_count, split_ties, tie_sizes
from .printer import format_count, format_trace
from .registry import CHECKS, Finding, check, reader_check
from .syntax import FieldHeader, Home, Joint, Pass, Rule, RuleFile, Span, Step, Trace

__all__ = ["FileView", "RuleView", "Reading", "field_of"]

CLEAN = "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n"
"""The paper's row 3 (Table 2): it passes every check."""


def field_of(rule_file: RuleFile) -> Field:
    """The field a rule file is written for: its header's, or the paper's 4 x 4."""
    header = rule_file.header
    if header is None:
        return DEFAULT_FIELD
    return Field(header.width, header.height, header.goals or None)


def _at(span: Span | None) -> tuple[int, int]:
    return (span.line, span.column) if span is not None else (1, 1)


def _name(rule: Rule) -> str:
    return f"row {rule.id}" if rule.id is not None else f"the rule on line {_at(rule.span)[0]}"


def _homes(homes: Iterable[int]) -> str:
    return "-".join(map(str, homes))


def _step_homes(step: Step) -> tuple[int, ...]:
    return (step.number,) if isinstance(step, Home) else (step.first, step.second)


# -- what the checks share ---------------------------------------------------------


class FileView:
    """A rule file as the file checks read it; each part computed once, when asked."""

    def __init__(self, rule_file: RuleFile, path: str) -> None:
        self.rule_file = rule_file
        self.path = path
        self.rules = rule_file.rules

    @cached_property
    def headers(self) -> list[FieldHeader]:
        return [e for e in self.rule_file.entries if isinstance(e, FieldHeader)]

    @cached_property
    def field_error(self) -> str | None:
        """Why the first header describes no field (``None``: it does, or there is none)."""
        if not self.headers:
            return None
        try:
            field_of(self.rule_file)
        except ValueError as err:
            return str(err)
        return None

    @cached_property
    def field(self) -> Field:
        """The header's field; the paper's 4 x 4 without one, or for one that is wrong."""
        return DEFAULT_FIELD if self.field_error is not None else field_of(self.rule_file)

    @cached_property
    def clashes(self) -> list[tuple[str, Finding]]:
        """E402's, W403's and W407's findings, by code, as :func:`_clashes` finds them."""
        return list(_clashes(self.rules))


@dataclass(frozen=True, slots=True)
class Reading:
    """How a trace reads for one ball home of its rule: which home it ranks the
    neighbours of, and what each step of it is."""

    ball: int
    on_ball: bool
    """the robot on the ball's home: it dribbles as from a neighbouring home"""
    adjacent: bool
    """the ball next to the robot (or under it): the trace lists where the ball goes"""
    for_ball: str
    """`` (ball 7)`` in a merged row's messages, else empty"""
    whose: str
    """the home whose neighbours the trace ranks, in words"""
    expected: frozenset[int]
    problems: tuple[tuple[str, Step, str], ...]
    """(code, step, variant) of each step that is not a destination"""
    destinations: Counter[int]


class RuleView:
    """One rule as the rule checks read it, on the file's field: worked out at once,
    since every rule's checks read all of it."""

    __slots__ = ("rule", "file", "field", "steps", "off_field", "readings")

    def __init__(self, rule: Rule, file: FileView) -> None:
        self.rule = rule
        self.file = file
        self.field = file.field
        self.steps = rule.trace.steps()
        self.off_field = self._off_field()
        """some home of the condition or trace is not on the field (E101's)"""
        self.readings = [] if self.off_field else self._readings()
        """the trace read for each ball home (none off the field, nor for E102's home)"""

    def _off_field(self) -> bool:
        c = self.rule.condition
        size = self.field.size
        homes = [c.robot, *c.balls, *c.occupied, *c.free, *c.teammates]
        for step in self.steps:
            homes.extend(_step_homes(step))
        # Plain ints in range are on the field: only a rule with another home looks closer.
        if all(type(h) is int and 1 <= h <= size for h in homes):
            return False
        return not all(self.field.contains(h) for h in homes)

    def _readings(self) -> list[Reading]:
        rule, field = self.rule, self.field
        c = rule.condition
        many = len(c.balls) > 1
        out = []
        for ball in c.balls:
            if ball == c.robot and many:
                continue  # E102's
            on_ball = ball == c.robot
            # The robot on the ball's home dribbles as the robot next to it does.
            adjacent = on_ball or field.adjacent(c.robot, ball)
            whose = (f"ball's home {ball} (robot on the ball's home: the trace lists where "
                     f"the ball goes)" if on_ball else
                     f"ball's home {ball} (robot next to the ball: the trace lists where the "
                     f"ball goes)" if adjacent else
                     f"robot's home {c.robot} (ball not next to the robot: the trace lists "
                     "where the robot goes)")
            expected = field.neighbours(ball if adjacent else c.robot)
            problems: list[tuple[str, Step, str]] = []
            destinations: Counter[int] = Counter()
            for step in () if rule.trace.is_goal else self.steps:
                if isinstance(step, Pass):
                    # A pass is not a move to a neighbour: it reaches a teammate's home
                    # anywhere, from the ball's home, the robot holding the ball.
                    if not adjacent:
                        problems.append(("E209", step, "apart"))
                    elif step.first != ball:
                        problems.append(("E209", step, "from"))
                    if step.second not in c.teammates:
                        problems.append(("E208", step, ""))
                elif isinstance(step, Joint):
                    if on_ball:
                        problems.append(("E204", step, "on-ball"))
                    elif step.homes != frozenset((c.robot, ball)):
                        problems.append(("E204", step, "pair"))
                    elif not adjacent:
                        problems.append(("E204", step, "apart"))
                    else:
                        destinations[c.robot] += 1
                elif step.number not in expected:
                    # Next to the robot only: a legal move of the robot alone (W207).
                    near_robot = adjacent and step.number in field.neighbours(c.robot)
                    problems.append(("W207" if near_robot else "E201", step, ""))
                elif adjacent and step.number == c.robot:
                    destinations[c.robot] += 1
                else:
                    destinations[step.number] += 1
            out.append(Reading(ball, on_ball, adjacent, f" (ball {ball})" if many else "",
                               whose, expected, tuple(problems), destinations))
        return out


def _once(findings: Iterable[Finding]) -> Iterator[Finding]:
    """Each finding once: a merged row checks each ball home, and says a finding once."""
    seen: set[tuple[object, ...]] = set()
    for f in findings:
        key = (_at(f.span), f.variant, tuple(f.args.items()))
        if key not in seen:
            seen.add(key)
            yield f


def _problems(view: RuleView, code: str) -> Iterator[tuple[Reading, Step, str]]:
    for reading in view.readings:
        for found, step, variant in reading.problems:
            if found == code:
                yield reading, step, variant


# -- the reader's codes ------------------------------------------------------------

reader_check(
    "E001", "syntax error", "{reason}", good=CLEAN,
    bad="row 3: robot 1 ball 12 -> <u>6-2\n", doc="""
    *What:* a line that does not parse. Every bad line is reported (each line is parsed on
    its own after a first failure), with the tokens that were expected there and a caret
    under the column; the other lines are still checked.
    *Why:* a rule that does not parse is lost silently by any tool that skips it.
    *Example:* `row 3: robot 1 ball 12 -> <u>6-2` →
    `E001 unexpected end of line; expected '-', '</u>'`.
    *Fix:* close the tie: `<u>6-2</u>`.
    """)

reader_check(
    "E002", "file cannot be read as UTF-8 text", "{reason}", good=CLEAN.encode(),
    bad=b"\xff\xfe\x00random", doc="""
    *What:* the file is missing, unreadable, larger than 8 MB (read no further, so that
    an endless file such as `/dev/zero` cannot hang the linter), or not UTF-8 (binary
    data).
    *Why:* rule files are text a person edits.
    *Example:* random bytes → `E002 not UTF-8 text (invalid start byte at byte 0)`.
    *Fix:* save the file as UTF-8.
    """)


# -- the field and its homes -------------------------------------------------------


@check("E101", "home outside the field",
       "{role} home {home} is not on the field (homes 1..{size})", scope="rule",
       good=CLEAN, bad="row 1: robot 17 ball 12 -> 6\n")
def home_outside_the_field(view: RuleView) -> Iterator[Finding]:
    """
    *What:* a robot, ball, occupancy or trace home that is not a home of the field.
    *Why:* the engine would send the robot off the pitch.
    *Example:* `row 1: robot 17 ball 12 -> 6` on 4 × 4 → `robot home 17 is not on the field
    (homes 1..16)`.
    *Fix:* use a home of the field, or declare the field in the header.
    """
    if not view.off_field:
        return
    c, field = view.rule.condition, view.field
    for role, named in (("robot", (c.robot,)), ("ball", c.balls),
                        ("teammate", c.teammates), ("occupied", c.occupied),
                        ("free", c.free)):
        for h in named:
            if not field.contains(h):
                yield Finding(c.span, {"role": role, "home": h, "size": field.size})
    for step in view.steps:
        for h in _step_homes(step):
            if not field.contains(h):
                yield Finding(step.span, {"role": "trace", "home": h, "size": field.size})


@check("E102", "the robot's home among the ball homes of a merged row",
       "the robot's home {robot} is among the ball homes {balls}: the robot on the ball's "
       "home is a condition of its own (robot {robot} ball {robot})", scope="rule",
       good="row 1: robot 6 ball 6 -> 2-3-7-11-10-9-5-1\n",
       bad="row 1: robot 6 ball 6-7 -> 6<>7-2-3-4-8-10-11-12\n")
def robot_among_merged_ball_homes(view: RuleView) -> Iterator[Finding]:
    """
    *What:* the robot's home is one of several ball homes (`robot 6 ball 6-7`).
    *Why:* the robot on the ball's home is a condition of its own, with its own reading
    of the trace (the robot dribbles the ball from its home); a merged row mixes it with
    the robot beside the ball, where the same trace means something else. `robot 6 ball
    6` alone is a rule for the robot on the ball's home, not an error.
    *Example:* `row 1: robot 6 ball 6-7 -> 2`.
    *Fix:* remove the robot's home from the ball homes (and write `robot 6 ball 6` as a
    rule of its own).
    """
    c = view.rule.condition
    if c.robot in c.balls and len(set(c.balls)) > 1:
        yield Finding(c.span, {"robot": c.robot, "balls": _homes(c.balls)},
                      fix=f"remove {c.robot} from the ball homes")


@check("E103", "field header that does not describe a field", {
    "second": "a second field header; a file is written for one field",
    "late": "the field header comes after the first rule",
    "invalid": "{error}; checked against the 4x4 field instead"},
    scope="file", good="field 4x4 goal 2 3\n" + CLEAN,
    bad="field 4x4 goal 9\n" + CLEAN)
def field_header(view: FileView) -> Iterator[Finding]:
    """
    *What:* a header with goal homes outside the goal row, a field smaller than 2 × 2 or
    larger than 4096 homes, a second header, or a header after the first rule.
    *Why:* every other check reads the field from the header.
    *Example:* `field 4x4 goal 9`. *Fix:* name goal homes of the first row (`goal 2 3`).
    """
    headers = view.headers
    first_rule = view.rules[0] if view.rules else None
    for extra in headers[1:]:
        yield Finding(extra.span, variant="second", fix="remove it")
    if headers and first_rule is not None and first_rule.span and headers[0].span and \
            headers[0].span.line > first_rule.span.line:
        yield Finding(headers[0].span, variant="late", fix="move it to the top of the file")
    if view.field_error is not None:
        yield Finding(headers[0].span, {"error": view.field_error}, variant="invalid")


# -- the trace ---------------------------------------------------------------------


@check("E201", "trace home that is not a neighbour of the right home",
       "home {home} is not a neighbour of the {whose}{for_ball}", scope="rule",
       good=CLEAN, bad="row 1: robot 1 ball 12 -> 6-2-5-11\n")
def trace_home_not_a_neighbour(view: RuleView) -> Iterator[Finding]:
    """
    *What:* with the ball apart, a home that is not a neighbour of the robot's home; with
    the ball next to the robot, a home that is a neighbour of neither the ball nor the
    robot (see W207 for the robot's own neighbours).
    *Why:* a king move cannot reach it.
    *Example:* `row 1: robot 1 ball 12 -> 6-2-5-11` → `home 11 is not a neighbour of the
    robot's home 1`.
    *Fix:* rank only the neighbours of the right home.
    """
    yield from _once(
        Finding(step.span, {"home": step.number, "whose": r.whose, "for_ball": r.for_ball})
        for r, step, _ in _problems(view, "E201") if isinstance(step, Home))


@check("W202", "neighbour omitted from the trace",
       "the trace leaves out {neighbours} of the {whose}{for_ball}", scope="rule",
       good=CLEAN, bad="row 7: robot 1 ball 5 -> 2-6-1<>5\n")
def neighbour_omitted(view: RuleView) -> Iterator[Finding]:
    """
    *What:* a neighbour of the right home that the trace does not rank.
    *Why:* when every listed home is occupied the engine has nothing left to try, though
    the omitted home might be free. The paper omits neighbours in ten rows (row 7 among
    them).
    *Example:* `row 7: robot 1 ball 5 -> 2-6-1<>5` → `the trace leaves out neighbours 9, 10
    of the ball's home 5`.
    *Fix:* rank every neighbour.
    """
    # An occupied home is left out on purpose: the condition says it is blocked; so is
    # a teammate's home (a pass reaches it, a dribble cannot).
    occupied = set(view.rule.condition.occupied) | set(view.rule.condition.teammates)

    def found() -> Iterator[Finding]:
        for r in view.readings:
            if view.rule.trace.is_goal:
                continue
            missing = sorted(r.expected - set(r.destinations) - occupied)
            if missing:
                which = (f"neighbour{'s' if len(missing) > 1 else ''} "
                         f"{', '.join(map(str, missing))}")
                yield Finding(view.rule.trace.span, {"neighbours": which, "whose": r.whose,
                                                     "for_ball": r.for_ball},
                              fix="rank every neighbour")
    yield from _once(found())


@check("E203", "neighbour repeated in the trace",
       "home {home} is listed {n} times{for_ball}", scope="rule",
       good=CLEAN, bad="row 1: robot 1 ball 12 -> 6-2-5-6\n")
def neighbour_repeated(view: RuleView) -> Iterator[Finding]:
    """
    *What:* a destination listed twice (a joint counts as the robot's home).
    *Why:* a ranking names each candidate once; a repeat means a typo.
    *Example:* `6-2-5-6`. *Fix:* keep its first place.
    """
    yield from _once(
        Finding(view.rule.trace.span, {"home": home, "n": n, "for_ball": r.for_ball},
                fix="keep its first place")
        for r in view.readings for home, n in sorted(r.destinations.items()) if n > 1)


@check("E204", "joint move whose pair is not {robot, ball}", {
    "on-ball": "joint move {move}, but robot and ball are both on home {ball}: there is "
               "nothing to swap",
    "pair": "joint move {move} does not swap robot {robot} and ball {ball}{for_ball}",
    "apart": "joint move {move}, but ball {ball} is not next to robot {robot}"},
    scope="rule", good="row 19: robot 2 ball 6 -> 2<>6-(3-7-11-10-5-9-1)\n",
    bad="row 1: robot 2 ball 6 -> 3<>6-(3-2-7-11-10-5-9-1)\n")
def joint_move_pair(view: RuleView) -> Iterator[Finding]:
    """
    *What:* `a<>b` where `{a, b}` is not `{robot, ball}`, or a joint when the ball is not
    next to the robot.
    *Why:* a swap moves exactly the robot and the ball.
    *Example:* `row 1: robot 2 ball 6 -> 3<>6-…` → `joint move 3<>6 does not swap robot 2
    and ball 6` (fix: `2<>6`).
    """
    robot = view.rule.condition.robot
    yield from _once(
        Finding(step.span, {"move": f"{step.first}<>{step.second}", "robot": robot,
                            "ball": r.ball, "for_ball": r.for_ball},
                variant=variant,
                fix=f"{robot}<>{r.ball}" if variant == "pair" and r.adjacent else None)
        for r, step, variant in _problems(view, "E204") if isinstance(step, Joint))


@check("W207", "robot move away from the ball in a dribbling trace",
       "home {home} is not a neighbour of the ball's home {ball} but of the robot's home "
       "{robot}: in a trace of where the ball goes, it reads as the robot leaving the "
       "ball{for_ball}", scope="rule",
       good="row 1: robot 10 ball 5 -> 2-6-1-(10<>5-9)\n",
       bad="row 1: robot 10 ball 5 -> 2-6-1-(10<>5-9-14)\n")
def robot_leaves_the_ball(view: RuleView) -> Iterator[Finding]:
    """
    *What:* with the ball next to the robot, a home that is not a neighbour of the ball
    but is one of the robot: the robot moving alone, leaving the ball.
    *Why:* legal, but not what a dribbling trace lists; the paper does it in rows 127,
    130 and 148 (e.g. row 130, robot 10, ball 5: `2-6-1-(10<>5-9-14-15-13)`, where 14, 15
    and 13 are neighbours of 10, not of 5).
    *Fix:* move the robot's own moves into a separate rule, or drop them.
    """
    robot = view.rule.condition.robot
    yield from _once(
        Finding(step.span, {"home": step.number, "ball": r.ball, "robot": robot,
                            "for_ball": r.for_ball})
        for r, step, _ in _problems(view, "W207") if isinstance(step, Home))


# -- passes ------------------------------------------------------------------------


@check("E208", "pass to a home with no teammate",
       "pass {move} goes to home {home}, where the condition names no teammate "
       "(teammates: {teammates})", scope="rule",
       good="rule: robot 7 ball 7 teammates 9 -> 7>9-2-3-4-6-8-10-11-12\n",
       bad="rule: robot 7 ball 7 teammates 9 -> 7>14-2-3-4-6-8-10-11-12\n")
def pass_without_teammate(view: RuleView) -> Iterator[Finding]:
    """
    *What:* a pass step `a>b` whose home `b` is not among the condition's `teammates`.
    *Why:* a pass goes to a teammate; the engine only passes to a home the condition
    says a teammate stands on, so the step is never taken.
    *Example:* `rule: robot 7 ball 7 teammates 9 -> 7>14-…` → `pass 7>14 goes to home
    14, where the condition names no teammate (teammates: 9)`.
    *Fix:* name the teammate (`teammates 9 14`), or pass to one the condition names.
    """
    teammates = view.rule.condition.teammates
    yield from _once(
        Finding(step.span, {"move": f"{step.first}>{step.second}", "home": step.second,
                            "teammates": _homes(teammates) or "none"},
                fix=f"teammates {' '.join(map(str, (*teammates, step.second)))}")
        for _, step, _ in _problems(view, "E208") if isinstance(step, Pass))


@check("E209", "pass from a home where the robot does not hold the ball", {
    "from": "pass {move} starts from home {home}, but the ball is in home {ball}{for_ball}",
    "apart": "pass {move}, but ball {ball} is not next to robot {robot} (nor under it): "
             "the robot does not hold the ball"},
    scope="rule", good="rule: robot 6 ball 7 teammates 9 -> 7>9-2-3-4-8-10-11-12-6<>7\n",
    bad="rule: robot 6 ball 7 teammates 9 -> 6>9-2-3-4-8-10-11-12-6<>7\n")
def pass_without_the_ball(view: RuleView) -> Iterator[Finding]:
    """
    *What:* a pass step `a>b` where `a` is not the ball's home, or where the ball is
    neither next to the robot nor under it.
    *Why:* the robot passes the ball it holds: the ball at its feet (`robot 7 ball 7`)
    or next to it (where a trace lists where the ball goes). From anywhere else there is
    nothing to kick.
    *Example:* `rule: robot 6 ball 7 teammates 9 -> 6>9-…` → `pass 6>9 starts from home
    6, but the ball is in home 7` (fix: `7>9`).
    """
    robot = view.rule.condition.robot
    yield from _once(
        Finding(step.span, {"move": f"{step.first}>{step.second}", "home": step.first,
                            "ball": r.ball, "robot": robot, "for_ball": r.for_ball},
                variant=variant,
                fix=f"{r.ball}>{step.second}" if variant == "from" else None)
        for r, step, variant in _problems(view, "E209") if isinstance(step, Pass))


# -- goals -------------------------------------------------------------------------


@check("E205", "Goal where the ball is not in a goal home next to the robot",
       "Goal, but ball {ball} is not in a goal home ({goals}) next to robot {robot}",
       scope="rule", good="row 1: robot 1 ball 2 -> Goal\n",
       bad="row 1: robot 1 ball 6 -> Goal\n")
def goal_out_of_reach(view: RuleView) -> Iterator[Finding]:
    """
    *What:* `Goal` for a condition whose ball is not in a goal home, or not next to the
    robot.
    *Why:* the engine would claim a score it cannot make.
    *Example:* `row 1: robot 1 ball 6 -> Goal`. *Fix:* rank the ball's neighbours instead.
    """
    if not view.rule.trace.is_goal:
        return
    goals = view.field.goals
    yield from _once(
        Finding(view.rule.trace.span, {"ball": r.ball, "goals": _homes(goals),
                                       "robot": view.rule.condition.robot})
        for r in view.readings if not (r.adjacent and r.ball in goals))


@check("W206", "ball in a goal home next to the robot, but the trace is not Goal",
       "ball {ball} lies in a goal home next to robot {robot}, but the trace is not Goal",
       scope="rule", good="row 1: robot 1 ball 2 -> Goal\n",
       bad="row 1: robot 1 ball 2 -> 1<>2-3-5-6-7\n")
def goal_given_away(view: RuleView) -> Iterator[Finding]:
    """
    *What:* a condition where the robot can score, with a trace that does something else.
    *Why:* the trace gives away a goal. *Example:* `row 1: robot 1 ball 2 -> 1<>2-3-5-6-7`.
    *Fix:* `Goal`.
    """
    if view.rule.trace.is_goal:
        return
    goals = view.field.goals
    yield from _once(
        Finding(view.rule.trace.span, {"ball": r.ball, "robot": view.rule.condition.robot},
                fix="Goal")
        for r in view.readings if r.adjacent and r.ball in goals)


# -- the count column --------------------------------------------------------------


@check("E301", "count expression does not evaluate to its total",
       "the count expression evaluates to {value}, not {total}", scope="rule",
       good=CLEAN, bad="row 1: robot 1 ball 12 -> <u>6-2</u>-5 count 2×2=2\n")
def count_arithmetic(view: RuleView) -> Iterator[Finding]:
    """
    *What:* `count 2×1=3`. *Why:* the count column is arithmetic; a wrong total hides a
    typo in the expression or in the total. *Fix:* `=2` (the fix names the value).
    """
    count = view.rule.count
    if count is not None and count.value != count.total:
        yield Finding(count.span, {"value": count.value, "total": count.total},
                      fix=f"={count.value}")


@check("W302", "count disagrees with the tie groups under the paper's count rule",
       "count {count} disagrees with the trace: {detail} give {expected} under the paper's "
       "count rule{implied}", scope="rule",
       good=CLEAN, bad="row 1: robot 1 ball 12 -> 6-2-5 count 2×1=2\n")
def count_against_ties(view: RuleView) -> Iterator[Finding]:
    """
    *What:* the total is not (ball homes) × Σ k! over the trace's tie groups. The message
    says what the trace gives, and what the expression implies: the tie-group sizes its
    shape spells out, or the number of ball homes it counts. When the implied groups are
    a cut of the printed ties (an underline merged in the PDF), the split trace is offered
    as the fix.
    *Why:* either the ties or the count are wrong, and the fix tells which reading the
    count supports.
    *Example:* `row 66: robot 6 ball 15 -> <u>11-10-7-9-5-3-2</u>-1 count
    (2×1)+(3×2×1)+(2×1)=10` → fix `<u>11-10</u>-<u>7-9-5</u>-<u>3-2</u>-1`.
    *Fix:* the offered split, or correct the count.
    """
    rule = view.rule
    count = rule.count
    if count is None:
        return
    balls = len(rule.condition.balls)
    expected = paper_count(rule.trace, balls)
    if expected == count.total:
        return
    sizes = tie_sizes(rule.trace)
    split = implied_split(count)
    homes = f"{balls} ball home{'s' if balls > 1 else ''}"
    detail = (f"{homes} and tie groups of sizes {', '.join(map(str, sizes))}" if sizes else
              f"{homes} and no tie group")
    implied, fix = "", None
    if split is not None and split.groups != sizes:
        fixed = split_ties(rule.trace, split.groups)
        groups = (f"tie groups of sizes {', '.join(map(str, split.groups))}" if split.groups
                  else "no tie group")
        implied = f"; the count expression implies {groups}"
        if fixed is not None:
            implied += ", which split the printed underline"
            fix = format_trace(fixed, "paper")
    elif split is not None and split.balls != balls:
        implied = (f"; the count expression counts {split.balls} ball "
                   f"home{'s' if split.balls > 1 else ''}, the row lists {balls}")
    yield Finding(count.span, {"count": format_count(count), "detail": detail,
                               "expected": expected, "implied": implied}, fix=fix)


# -- rules against each other ------------------------------------------------------


@check("W401", "duplicate rule",
       "{name} repeats {original} (same condition, same trace){more}", scope="file",
       good=CLEAN, bad=CLEAN + CLEAN.replace("row 3", "row 4"))
def duplicate_rule(view: FileView) -> Iterator[Finding]:
    """
    *What:* a rule with the same condition and trace as an earlier one. Reported once
    per repeated rule, at its first copy, with the number of copies and their lines
    (1,000 copies are one warning, not 499,500).
    *Why:* harmless to the engine, but one copy will be edited and the other forgotten.
    *Fix:* remove it.
    """
    first: dict[tuple[object, ...], Rule] = {}
    copies: dict[tuple[object, ...], list[Rule]] = {}
    for rule in view.rules:  # linear in the rules
        key = _identity(rule)
        if key in first:
            copies.setdefault(key, []).append(rule)
        else:
            first[key] = rule
    for key, repeats in copies.items():
        original, second = first[key], repeats[0]
        more = (f"; {len(repeats)} copies in all, on lines "
                f"{_lines(repeats)}" if len(repeats) > 1 else "")
        yield Finding(second.span, {"name": _name(second), "original": _name(original),
                                    "more": more},
                      fix="remove it" if len(repeats) == 1 else "remove them", extent=False)


@check("E402", "conflicting rules for one condition",
       "{name} and {other} both match robot {robot} ball {balls}{occupancy} with equal "
       "specificity and different traces", scope="file",
       good=CLEAN + "rule: robot 1 ball 12 occupied 6 -> 2-5\n",
       bad="rule: robot 1 ball 12 occupied 6 -> 2-5\nrule: robot 1 ball 12 occupied 5 -> 6-2\n")
def conflicting_rules(view: FileView) -> Iterator[Finding]:
    """
    *What:* two rules for the same robot, with a ball home in common, the same
    specificity (number of occupancy facts), occupancy conditions that some situation
    satisfies at once, and different traces. For general rules (no occupancy) the
    exception is W403.
    *Why:* the engine takes the first of equally specific rules, so the second never
    decides there, silently.
    *Example:* `rule: robot 1 ball 12 occupied 6 -> 2-5` and `rule: robot 1 ball 12
    occupied 5 -> 6-2` (both match when 5 and 6 are occupied).
    *Fix:* make one condition more specific (`occupied 5 6`), or remove one rule.
    Each rule is reported once, against an earlier rule it clashes with: of the traces
    that clash, the one that came first among that robot's, ball's and specificity's
    rules, and its first rule that clashes. Rules naming the same homes clash exactly when
    their occupancy is the same (a dictionary look-up); others are compared as bit masks,
    so a file of many occupancy-conditioned rules is checked in about linear time.
    """
    return (f for code, f in view.clashes if code == "E402")


@check("W403", "a merged row overlaps a row for one of its ball homes",
       "{name} (balls {balls}) and {other} (ball {other_balls}) both match robot {robot} "
       "ball {shared} with different traces; {other} comes first and decides, so {name} "
       "does not hold for ball {shared}", scope="file",
       good=CLEAN + "row 4: robot 1 ball 11 -> <u>6-2</u>-5 count 2×1=2\n",
       bad=CLEAN + "row 4: robot 1 ball 11-12 -> <u>6-5</u>-2 count (1+1)×(2×1)=4\n")
def merged_row_overlap(view: FileView) -> Iterator[Finding]:
    """
    *What:* two general rules for the same robot whose ball lists share a home, with
    different traces, where the rule naming **fewer** ball homes comes first.
    *Why it is a warning, not an error:* a merged row is a summary over ball homes; a row
    that names a ball home with fewer others is the more specific statement about it, and
    since it comes first the engine follows it, which is what it says. The merged row is
    wrong for that one home only. The paper has one such case: row 206 (robot 16, ball 5,
    `<u>11-15</u>-12`) and row 208 (robot 16, balls 5-8, `<u>12-11</u>-15`). The other
    order (the merged row first) is an E402: the specific row would never decide.
    *Fix:* remove the shared home from the merged row's ball list.
    """
    return (f for code, f in view.clashes if code == "W403")


@check("W404", "row number used twice", "row number {id} is already used on line {line}",
       scope="file", good=CLEAN, bad=CLEAN + "row 3: robot 1 ball 11 -> <u>6-2</u>-5 "
       "count 2×1=2\n")
def row_number_reused(view: FileView) -> Iterator[Finding]:
    """
    *What:* two rules with the same `row N:` id. *Why:* ids name rules in reports and in
    the knowledge base. *Fix:* renumber.
    """
    ids: dict[int, Rule] = {}
    for rule in view.rules:
        if rule.id is None:
            continue
        if rule.id in ids:
            yield Finding(rule.span, {"id": rule.id, "line": _at(ids[rule.id].span)[0]})
        else:
            ids[rule.id] = rule


# -- the contested ball ------------------------------------------------------------


@check("W405", "contested rule with no rule for the uncontested ball",
       "{name} is contested, but no rule without 'contested' names robot {robot} ball "
       "{balls}: when the ball is not contested the engine has no answer there",
       scope="file",
       good=CLEAN + "rule: robot 1 ball 12 contested -> 5-<u>6-2</u>\n",
       bad="rule: robot 1 ball 12 contested -> 5-<u>6-2</u>\n")
def contested_without_uncontested(view: FileView) -> Iterator[Finding]:
    """
    *What:* a `contested` rule whose robot and ball no rule without `contested` names (in
    any occupancy).
    *Why:* a contested rule holds only while the ball is contested; the moment it is not,
    the engine has no answer there (a miss, or no move).
    *Example:* a file with only `rule: robot 14 ball 7 contested -> 9-10-11-13-15`.
    *Fix:* add the uncontested rule. A file of contested rules meant to go beside a base
    (what `etkb learn situations` writes) says `# etkb: noqa: W405`.
    """
    plain = {(r.condition.robot, b) for r in view.rules if not r.condition.contested
             for b in r.condition.balls}
    for rule in view.rules:
        c = rule.condition
        if not c.contested:
            continue
        missing = [b for b in dict.fromkeys(c.balls) if (c.robot, b) not in plain]
        if missing:
            yield Finding(c.span, {"name": _name(rule), "robot": c.robot,
                                   "balls": _homes(missing)},
                          fix="add the uncontested rule for the condition")


@check("W406", "contested where the contest decides nothing (Goal)",
       "contested, but ball {ball} lies in a goal home {where} robot {robot}: it scores "
       "whether or not the ball is contested", scope="rule",
       good="rule: robot 1 ball 2 -> Goal\n",
       bad="rule: robot 1 ball 2 -> Goal\nrule: robot 1 ball 2 contested -> Goal\n")
def contest_decides_nothing(view: RuleView) -> Iterator[Finding]:
    """
    *What:* a `contested` rule for a ball in a goal home next to the robot (or under it).
    *Why:* there the robot scores (`Goal`) whether or not the ball is contested; the rule
    can only take that goal away.
    *Example:* `rule: robot 2 ball 3 contested -> Goal`.
    *Fix:* drop the rule; the uncontested rule's `Goal` decides.
    """
    c, field = view.rule.condition, view.field
    if not c.contested or view.off_field:
        return
    for ball in dict.fromkeys(c.balls):
        if ball in field.goals and (ball == c.robot or field.adjacent(c.robot, ball)):
            yield Finding(c.span, {"ball": ball, "robot": c.robot,
                                   "where": "under" if ball == c.robot else "next to"},
                          fix="drop the rule; the uncontested rule's Goal decides")
            return


@check("W407", "rules for different teammates both hold, and no rule names them all",
       "{name} (teammates {teammates}) and {other} (teammates {other_teammates}) both hold "
       "for robot {robot} ball {balls} where teammates stand on {union}, and no rule names "
       "them all; {other} comes first and decides there", scope="file",
       good="rule: robot 7 ball 7 teammates 9 -> 7>9-2-3-4-6-8-10-11-12\n"
            "rule: robot 7 ball 7 teammates 14 -> 7>14-2-3-4-6-8-10-11-12\n"
            "rule: robot 7 ball 7 teammates 9 14 -> 7>14-7>9-2-3-4-6-8-10-11-12\n",
       bad="rule: robot 7 ball 7 teammates 9 -> 7>9-2-3-4-6-8-10-11-12\n"
           "rule: robot 7 ball 7 teammates 14 -> 7>14-2-3-4-6-8-10-11-12\n")
def teammate_rules_overlap(view: FileView) -> Iterator[Finding]:
    """
    *What:* two rules for the same robot and ball naming different teammates, as many of
    them, with different traces, where no rule names every teammate of both.
    *Why it is a warning, not an error:* both hold where all those teammates stand, and
    the engine follows the first; a rule naming them all would decide there instead (it
    names more teammates, so it comes first), and then the two do not clash. A learned
    file orders such rules best pass first (`etkb learn passes`), so the first is the
    one to follow; a file written by hand may not mean it.
    *Example:* `teammates 9 -> 7>9-…` and `teammates 14 -> 7>14-…` for robot 7 ball 7,
    with no rule `teammates 9 14`.
    *Fix:* add the rule naming them all, or order the two as meant.
    """
    return (f for code, f in view.clashes if code == "W407")


# -- occupancy ---------------------------------------------------------------------


@check("E501", "occupancy home on the robot's or the ball's home",
       "{role} home {home} is the {whose} own home; {what} cannot stand there",
       scope="rule", good="rule: robot 1 ball 12 occupied 6 -> 2-5\n",
       bad="rule: robot 1 ball 12 occupied 1 -> 6-2-5\n")
def occupancy_on_robot_or_ball(view: RuleView) -> Iterator[Finding]:
    """
    *What:* `occupied`, `free` or `teammates` naming the robot's or a ball's home.
    *Why:* an obstacle (or a teammate) cannot stand where the robot or the ball is; the
    condition is never (or always) true. *Example:* `rule: robot 1 ball 12 occupied 1 ->
    …`. *Fix:* remove it.
    """
    c = view.rule.condition
    own = {c.robot} | set(c.balls)
    for h in sorted((set(c.occupied) | set(c.free)) & own):
        yield Finding(c.span, {"role": "occupancy", "home": h, "what": "an obstacle",
                               "whose": "robot's" if h == c.robot else "ball's"},
                      fix=f"remove {h} from the occupancy lists")
    for h in sorted(set(c.teammates) & own):
        yield Finding(c.span, {"role": "teammate", "home": h, "what": "a teammate",
                               "whose": "robot's" if h == c.robot else "ball's"},
                      fix=f"remove {h} from the teammates")


@check("E502", "home both occupied and free", {
    "": "home {home} is both occupied and free",
    "teammate": "home {home} is both a teammate's and free"},
       scope="rule", good="rule: robot 1 ball 12 occupied 6 free 5 -> 2-5\n",
       bad="rule: robot 1 ball 12 occupied 6 free 6 -> 2-5\n")
def occupied_and_free(view: RuleView) -> Iterator[Finding]:
    """
    *What:* a home in both lists (or both a teammate's and free). *Why:* the condition
    can never hold.
    *Fix:* keep it in one list.
    """
    c = view.rule.condition
    for h in sorted(set(c.occupied) & set(c.free)):
        yield Finding(c.span, {"home": h}, fix="keep it in one list")
    for h in sorted(set(c.teammates) & set(c.free)):
        yield Finding(c.span, {"home": h}, variant="teammate",
                      fix="keep it in one list")


# -- coverage ----------------------------------------------------------------------


@check("W601", "condition with no rule (--coverage)", "no rule for robot {robot} ball {ball}",
       scope="file", opt_in=True,
       good="field 2x2 goal 1 2\n" + "".join(
           f"rule: robot {r} ball {b} -> {t}\n" for r, b, t in (
               (1, 2, "Goal"), (2, 1, "Goal"), (3, 1, "Goal"), (3, 2, "Goal"), (4, 1, "Goal"),
               (4, 2, "Goal"), (1, 3, "2-4-1<>3"), (1, 4, "2-3-1<>4"), (2, 3, "1-4-2<>3"),
               (2, 4, "1-3-2<>4"), (3, 4, "1-2-3<>4"), (4, 3, "1-2-4<>3"))),
       bad="field 2x2 goal 1 2\nrule: robot 1 ball 2 -> Goal\n")
def condition_without_rule(view: FileView) -> Iterator[Finding]:
    """
    *What:* a (robot, ball) pair of the field, robot ≠ ball, that no general rule (no
    occupancy facts, not contested) covers. Reported only with `--coverage` (or when
    `--select` names W601).
    *Why:* the engine has no answer there without learning a new trace.
    *Example:* a file with only row 3 lists 239 uncovered conditions.
    *Fix:* add the rules, or accept that the engine will learn them on a miss.
    """
    covered = {(r.condition.robot, b) for r in view.rules
               if not r.condition.specificity and not r.condition.contested
               and not r.condition.teammates for b in r.condition.balls}
    for robot in view.field.homes:
        for ball in view.field.homes:
            if ball != robot and (robot, ball) not in covered:
                yield Finding(None, {"robot": robot, "ball": ball})


# -- how rules clash (E402, W403) --------------------------------------------------


def _identity(rule: Rule) -> tuple[object, ...]:
    c = rule.condition
    return (c.robot, frozenset(c.balls), frozenset(c.occupied), frozenset(c.free), c.contested,
            frozenset(c.teammates), rule.trace)


def _lines(rules: list[Rule], shown: int = 5) -> str:
    lines = [str(_at(r.span)[0]) for r in rules]
    return ", ".join(lines[:shown]) + (f" and {len(lines) - shown} more"
                                       if len(lines) > shown else "")


def _clashes(rules: tuple[Rule, ...]) -> Iterator[tuple[str, Finding]]:
    """E402's and W403's findings: each rule against the earlier rules it may clash with.

    Rules are bucketed by robot, ball home and precedence (only those can clash);
    exact copies are skipped (W401's), and a rule is reported once per bucket, against
    the earlier rule it clashes with whose trace came first into the bucket (the
    first such rule of that trace). :class:`_Bucket` finds it without comparing the
    rule with every earlier one, so a file of many occupancy-conditioned rules is
    checked in about linear time.
    """
    seen: set[tuple[object, ...]] = set()
    # Where all the teammates of two rules stand, a general rule naming them all decides.
    covered = {(r.condition.robot, b, r.condition.contested, frozenset(r.condition.teammates))
               for r in rules if r.condition.teammates and not r.condition.specificity
               for b in r.condition.balls}
    buckets: dict[tuple[int, int, tuple[int, int, int]], _Bucket] = {}
    traces: dict[Trace, int] = {}  # each trace hashed once per rule, then a number
    for rule in rules:
        trace = traces.setdefault(rule.trace, len(traces))
        c = rule.condition
        key = (c.robot, frozenset(c.balls), frozenset(c.occupied), frozenset(c.free),
               c.contested, frozenset(c.teammates), trace)
        if key in seen:
            continue  # an exact copy: W401's, and it clashes as its original does
        seen.add(key)
        said: set[tuple[object, ...]] = set()  # a merged row meets one row on each ball
        probe = _Probe(rule, trace)
        for ball in dict.fromkeys(c.balls):
            # Only rules of equal precedence can clash: a contested rule beats every
            # uncontested one where both hold.
            bucket = buckets.get((c.robot, ball, c.precedence))
            if bucket is None:
                bucket = buckets[(c.robot, ball, c.precedence)] = _Bucket()
            for earlier in bucket.clashing(probe):
                found = _pair(earlier, rule, covered)
                if found is not None:
                    code, finding = found
                    said_key = (code, tuple(finding.args.items()), finding.fix)
                    if said_key not in said:
                        said.add(said_key)
                        yield found
                    break
            bucket.add(probe)


def _bits(homes: Iterable[int]) -> int:
    out = 0
    for h in homes:
        out |= 1 << h
    return out


class _Probe:
    """A rule's occupancy as bit masks (any field size: Python ints)."""

    __slots__ = ("rule", "trace", "occupied", "free", "named", "consistent")

    def __init__(self, rule: Rule, trace: int) -> None:
        c = rule.condition
        self.rule = rule
        self.trace = trace
        """the trace's number: equal numbers, equal traces"""
        self.occupied = _bits(c.occupied)
        self.free = _bits(c.free)
        self.named = self.occupied | self.free
        self.consistent = not self.occupied & self.free


class _Bucket:
    """The earlier rules of one robot, ball home and precedence, indexed for clashes.

    Two conditions clash when no home is occupied in one and free in the other.
    Consistent rules that name the same homes clash exactly when they have the same
    occupancy, a dictionary look-up; rules naming other homes are compared by bit
    masks.
    """

    __slots__ = ("order", "count", "exact", "named", "odd")

    def __init__(self) -> None:
        self.order: dict[int, int] = {}
        """each trace's rank of arrival in the bucket"""
        self.count = 0
        self.exact: dict[tuple[int, int], dict[int, tuple[int, Rule]]] = {}
        """consistent rules by occupancy: the first rule of each trace"""
        self.named: dict[int, list[tuple[int, _Probe]]] = {}
        """consistent rules by the homes they name"""
        self.odd: list[tuple[int, _Probe]] = []
        """rules with a home both occupied and free (E502)"""

    def add(self, probe: _Probe) -> None:
        self.order.setdefault(probe.trace, len(self.order))
        self.count += 1
        entry = (self.count, probe)
        if not probe.consistent:
            self.odd.append(entry)
            return
        self.exact.setdefault((probe.occupied, probe.free), {}).setdefault(
            probe.trace, (self.count, probe.rule))
        self.named.setdefault(probe.named, []).append(entry)

    def clashing(self, probe: _Probe) -> list[Rule]:
        """The earlier rules with another trace whose condition some occupancy satisfies
        together with ``probe``'s: by their trace's arrival, then their own."""
        found: list[tuple[int, int, Rule]] = []
        order = self.order
        trace = probe.trace
        scan = list(self.named.items())
        if probe.consistent:
            for t, (i, rule) in self.exact.get((probe.occupied, probe.free), {}).items():
                if t != trace:
                    found.append((order[t], i, rule))
            scan = [(named, entries) for named, entries in scan if named != probe.named]
        occupied, free = probe.occupied, probe.free
        for _, entries in [*scan, (0, self.odd)]:
            for i, e in entries:
                if not (occupied & e.free or e.occupied & free) and e.trace != trace:
                    found.append((order[e.trace], i, e.rule))
        found.sort(key=lambda f: (f[0], f[1]))
        return [rule for _, _, rule in found]


def _pair(first: Rule, second: Rule,
          covered: set[tuple[int, int, bool, frozenset[int]]] | None = None
          ) -> tuple[str, Finding] | None:
    """How ``second`` clashes with the earlier ``first``: E402, W403, W407, or not at all.

    Exact copies never get here (W401's); equal traces on overlapping conditions agree.
    ``covered``: the (robot, ball, contested, teammates) of the general rules naming
    teammates, which decide where all their teammates stand.
    """
    a, b = first.condition, second.condition
    shared = sorted(set(a.balls) & set(b.balls))
    if not shared or a.precedence != b.precedence or first.trace == second.trace:
        return None
    if set(a.occupied) & set(b.free) or set(b.occupied) & set(a.free):
        return None  # no occupancy satisfies both
    balls = _homes(shared)
    if set(a.teammates) != set(b.teammates):
        union = frozenset(a.teammates) | frozenset(b.teammates)
        if covered and all((a.robot, ball, a.contested, union) in covered for ball in shared):
            return None  # where both hold, the rule naming all their teammates decides
        return "W407", Finding(second.span, {
            "name": _name(second), "teammates": _homes(b.teammates), "other": _name(first),
            "other_teammates": _homes(a.teammates), "robot": a.robot, "balls": balls,
            "union": _homes(sorted(union))},
            fix="add the rule naming them all, or order the two as meant")
    general = not a.specificity
    if general and len(a.balls) < len(b.balls):
        # A row for fewer ball homes, first in the file, decides (the engine takes the
        # first of equally specific rules): the merged row's trace is never used there.
        return "W403", Finding(second.span, {
            "name": _name(second), "balls": _homes(b.balls), "other": _name(first),
            "other_balls": _homes(a.balls), "robot": a.robot, "shared": balls},
            fix=f"remove {balls} from the ball homes of {_name(second)}")
    return "E402", Finding(second.span, {
        "name": _name(second), "other": _name(first), "robot": a.robot, "balls": balls,
        "occupancy": "" if general else " (some occupancy satisfies both)"},
        fix="make one condition more specific, or remove one rule")


if __name__ == "__main__":
    from .registry import codes_markdown

    sys.stdout.write(codes_markdown(CHECKS))

"""Check rule files against the field, the count rule and each other.

Every finding is a :class:`Diagnostic` printed ``path:line:col: CODE message``.
Codes are stable; :data:`CODES` lists each with its severity and a one-line
summary, and ``docs/language.md`` documents what each checks, why it matters, an
example and the fix. Errors make ``etkb lint`` exit 1; warnings do not.

What is an error and what is a warning follows one line: an **error** is a rule
the engine cannot follow as written (it does not parse, names a home off the
field, moves to a home the robot or ball cannot reach, or two rules answer the
same situation differently with nothing to choose between them); a **warning**
is a rule that can be followed but says something doubtful (a neighbour left out,
a count column that disagrees with its own tie groups). The paper's Tables 2-17
lint with no errors; their inconsistencies are warnings (``docs/paper-findings.md``).

>>> [d.code for d in lint_text("row 1: robot 1 ball 5 -> 2-6-1<>5 count 1\\n")]
['W202']
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Literal

from ..errors import RuleSyntaxError
from ..field import DEFAULT_FIELD, Field
from ..field import MAX_FIELD_HOMES as _MAX_FIELD_HOMES
from ..files import read_bounded
from .counting import implied_split, paper_count, split_ties, tie_sizes
from .parser import MAX_FILE_BYTES, decode_rule_bytes, parse_rule_file
from .printer import format_count, format_trace
from .syntax import Blank, FieldHeader, Home, Joint, Rule, RuleFile, Span, Trace

__all__ = ["Severity", "Code", "CODES", "Diagnostic", "lint_text", "lint_file", "lint_bytes",
           "lint_rule_file",
           "field_of", "parse_leniently", "line_syntax_diagnostic", "read_rule_bytes",
           "MAX_FIELD_HOMES", "MAX_FILE_BYTES"]

Severity = Literal["error", "warning"]

MAX_FIELD_HOMES = _MAX_FIELD_HOMES
"""Largest field a header may declare (:data:`etkb.field.MAX_FIELD_HOMES`)."""


def read_rule_bytes(path: str | Path) -> bytes:
    """The bytes of a rule file, refusing more than :data:`MAX_FILE_BYTES` (OSError)."""
    return read_bounded(path, MAX_FILE_BYTES, what="rule file")


@dataclass(frozen=True, slots=True)
class Code:
    code: str
    severity: Severity
    summary: str


CODES: dict[str, Code] = {c.code: c for c in (
    Code("E001", "error", "syntax error"),
    Code("E002", "error", "file cannot be read as UTF-8 text"),
    Code("E101", "error", "home outside the field"),
    Code("E102", "error", "the robot's home among the ball homes of a merged row"),
    Code("E103", "error", "field header that does not describe a field"),
    Code("E201", "error", "trace home that is not a neighbour of the right home"),
    Code("W202", "warning", "neighbour omitted from the trace"),
    Code("E203", "error", "neighbour repeated in the trace"),
    Code("E204", "error", "joint move whose pair is not {robot, ball}"),
    Code("W207", "warning", "robot move away from the ball in a dribbling trace"),
    Code("E205", "error", "Goal where the ball is not in a goal home next to the robot"),
    Code("W206", "warning", "ball in a goal home next to the robot, but the trace is not Goal"),
    Code("E301", "error", "count expression does not evaluate to its total"),
    Code("W302", "warning", "count disagrees with the tie groups under the paper's count rule"),
    Code("W401", "warning", "duplicate rule"),
    Code("E402", "error", "conflicting rules for one condition"),
    Code("W403", "warning", "a merged row overlaps a row for one of its ball homes"),
    Code("W404", "warning", "row number used twice"),
    Code("W405", "warning", "contested rule with no rule for the uncontested ball"),
    Code("W406", "warning", "contested where the contest decides nothing (Goal)"),
    Code("E501", "error", "occupancy home on the robot's or the ball's home"),
    Code("E502", "error", "home both occupied and free"),
    Code("W601", "warning", "condition with no rule (--coverage)"),
)}


@dataclass(frozen=True, slots=True)
class Diagnostic:
    """One finding: where, which check, what is wrong and, when known, the fix."""

    path: str
    line: int
    column: int
    code: str
    message: str
    fix: str | None = None
    context: str | None = None
    """For syntax errors: the offending line with a caret under the column."""
    end_line: int | None = None
    """Where the finding ends (exclusive, like :class:`Span`); ``None`` when it has no
    extent of its own (a file that cannot be read, a condition with no rule)."""
    end_column: int | None = None

    @property
    def severity(self) -> Severity:
        return CODES[self.code].severity

    def format(self) -> str:
        text = f"{self.path}:{self.line}:{self.column}: {self.code} {self.message}"
        if self.fix:
            text += f" (fix: {self.fix})"
        if self.context:
            text += "\n" + self.context
        return text

    def as_dict(self) -> dict[str, object]:
        data = asdict(self)
        data["severity"] = self.severity
        return data


# -- entry points ------------------------------------------------------------


def lint_file(path: str | Path, *, coverage: bool = False) -> list[Diagnostic]:
    """Lint a rule file on disk; unreadable or non-UTF-8 files give E002."""
    p = Path(path)
    try:
        data = read_rule_bytes(p)
    except OSError as err:
        reason = err.strerror or str(err).removeprefix(f"{p}: ")
        return [Diagnostic(str(p), 1, 1, "E002", f"cannot read the file: {reason}")]
    return lint_bytes(data, str(p), coverage=coverage)


def lint_bytes(data: bytes, path: str = "<string>", *, coverage: bool = False
               ) -> list[Diagnostic]:
    """Lint the bytes of a rule file (standard input, say); non-UTF-8 bytes give E002.

    Decoded as every reader decodes (:func:`etkb.lang.parser.decode_rule_bytes`: a
    byte-order mark dropped, line ends left as they are).
    """
    try:
        text = decode_rule_bytes(data, path)
    except RuleSyntaxError as err:
        return [Diagnostic(path, err.line, err.column, "E002", err.message)]
    return lint_text(text, path, coverage=coverage)


def lint_text(text: str, path: str = "<string>", *, coverage: bool = False) -> list[Diagnostic]:
    """Lint the text of a rule file: syntax errors on every bad line, then the checks."""
    rule_file, diagnostics = parse_leniently(text, path)
    diagnostics += lint_rule_file(rule_file, coverage=coverage)
    return sorted(diagnostics, key=lambda d: (d.line, d.column, d.code))


def parse_leniently(text: str, path: str = "<string>") -> tuple[RuleFile, list[Diagnostic]]:
    """Parse what parses; every line that does not becomes an E001 and is left out.

    The language is line-oriented, so a line's syntax never depends on another's:
    after a first failure each line is parsed alone, the bad ones are reported and
    blanked, and the rest is parsed once more so that positions stay true.
    """
    try:
        return parse_rule_file(text, path=path), []
    except RuleSyntaxError:
        pass
    lines = text.split("\n")
    diagnostics = []
    for number, line in enumerate(lines, start=1):
        try:
            parse_rule_file(line)
        except RuleSyntaxError as err:
            diagnostics.append(line_syntax_diagnostic(err, path, number, line))
            lines[number - 1] = ""
    try:
        return parse_rule_file("\n".join(lines), path=path), diagnostics
    except RuleSyntaxError as err:  # cannot happen for a line-oriented grammar; stay safe
        diagnostics.append(Diagnostic(path, err.line, err.column, "E001", err.message))
        return RuleFile((Blank(),), path), diagnostics


def line_syntax_diagnostic(err: RuleSyntaxError, path: str, number: int, line: str
                           ) -> Diagnostic:
    """The E001 of one line parsed alone (``err``), placed on line ``number`` of ``path``."""
    # Parsed alone, the line's end is the input's end; say what the reader sees.
    message = err.message.replace("end of input", "end of line")
    message = message.replace("end of line, end of line", "end of line")
    return Diagnostic(path, number, err.column, "E001", message,
                      context=err.context() if err.source_line else None,
                      end_line=number, end_column=_word_end(line, err.column))


def _word_end(line: str, column: int) -> int:
    """The column just past the word that starts at ``column`` (at least one past it)."""
    end = column
    while end <= len(line) and not line[end - 1].isspace():
        end += 1
    return max(end, column + 1)


def field_of(rule_file: RuleFile) -> Field:
    """The field a rule file is written for: its header's, or the paper's 4 x 4."""
    header = rule_file.header
    if header is None:
        return DEFAULT_FIELD
    return Field(header.width, header.height, header.goals or None)


def lint_rule_file(rule_file: RuleFile, *, coverage: bool = False) -> list[Diagnostic]:
    """Every check but syntax, on a parsed rule file."""
    path = rule_file.path or "<string>"
    out: list[Diagnostic] = []
    field = _header_field(rule_file, path, out)
    for rule in rule_file.rules:
        out.extend(_check_rule(rule, field, path))
    out.extend(_check_conditions(rule_file.rules, path))
    if coverage:
        out.extend(_coverage(rule_file.rules, field, path))
    return out


# -- helpers -----------------------------------------------------------------


def _at(span: Span | None) -> tuple[int, int]:
    return (span.line, span.column) if span is not None else (1, 1)


def _diag(path: str, span: Span | None, code: str, message: str, *,
          fix: str | None = None) -> Diagnostic:
    """A finding over ``span``: its start, and its end for editors and JSON."""
    line, column = _at(span)
    return Diagnostic(path, line, column, code, message, fix,
                      end_line=span.end_line if span is not None else None,
                      end_column=span.end_column if span is not None else None)


def _name(rule: Rule) -> str:
    return f"row {rule.id}" if rule.id is not None else f"the rule on line {_at(rule.span)[0]}"


def _homes(homes: Iterable[int]) -> str:
    return "-".join(map(str, homes))


def _header_field(rule_file: RuleFile, path: str, out: list[Diagnostic]) -> Field:
    headers = [e for e in rule_file.entries if isinstance(e, FieldHeader)]
    first_rule = next((r for r in rule_file.rules), None)
    for extra in headers[1:]:
        out.append(_diag(path, extra.span, "E103",
                              "a second field header; a file is written for one field",
                              fix="remove it"))
    if headers and first_rule is not None and first_rule.span and headers[0].span and \
            headers[0].span.line > first_rule.span.line:
        out.append(_diag(path, headers[0].span, "E103",
                              "the field header comes after the first rule",
                              fix="move it to the top of the file"))
    if not headers:
        return DEFAULT_FIELD
    h = headers[0]
    try:
        return field_of(rule_file)
    except ValueError as err:
        out.append(_diag(path, h.span, "E103",
                              f"{err}; checked against the 4x4 field instead"))
        return DEFAULT_FIELD


def _check_rule(rule: Rule, field: Field, path: str) -> Iterator[Diagnostic]:
    c = rule.condition
    where = c.span
    size = field.size
    on_field = True
    steps = rule.trace.steps()
    homes = [c.robot, *c.balls, *c.occupied, *c.free]
    for step in steps:
        homes.extend((step.number,) if isinstance(step, Home) else (step.first, step.second))
    # Plain ints in range are on the field: only a rule with another home looks closer.
    if any(type(h) is not int or not 1 <= h <= size for h in homes):
        for role, named in (("robot", (c.robot,)), ("ball", c.balls),
                            ("occupied", c.occupied), ("free", c.free)):
            for h in named:
                if not field.contains(h):
                    on_field = False
                    yield _diag(path, where, "E101",
                                f"{role} home {h} is not on the field (homes 1..{size})")
        for step in steps:
            for h in ((step.number,) if isinstance(step, Home) else (step.first, step.second)):
                if not field.contains(h):
                    on_field = False
                    yield _diag(path, step.span, "E101",
                                f"trace home {h} is not on the field (homes 1..{size})")
    for h in sorted(set(c.occupied) & set(c.free)):
        yield _diag(path, where, "E502", f"home {h} is both occupied and free",
                         fix="keep it in one list")
    for h in sorted((set(c.occupied) | set(c.free)) & ({c.robot} | set(c.balls))):
        whose = "robot's" if h == c.robot else "ball's"
        yield _diag(path, where, "E501",
                         f"occupancy home {h} is the {whose} own home; an obstacle cannot "
                         "stand there", fix=f"remove {h} from the occupancy lists")
    if c.robot in c.balls and len(set(c.balls)) > 1:
        yield _diag(path, where, "E102",
                         f"the robot's home {c.robot} is among the ball homes "
                         f"{_homes(c.balls)}: the robot on the ball's home is a condition "
                         f"of its own (robot {c.robot} ball {c.robot})",
                         fix=f"remove {c.robot} from the ball homes")
    if c.contested and on_field:
        for ball in dict.fromkeys(c.balls):
            if ball in field.goals and (ball == c.robot or field.adjacent(c.robot, ball)):
                yield _diag(path, where, "W406",
                            f"contested, but ball {ball} lies in a goal home "
                            f"{'under' if ball == c.robot else 'next to'} robot {c.robot}: "
                            "it scores whether or not the ball is contested",
                            fix="drop the rule; the uncontested rule's Goal decides")
                break
    if on_field:
        yield from _check_trace(rule, field, path)
    if rule.count is not None:
        yield from _check_count(rule, path)


def _check_trace(rule: Rule, field: Field, path: str) -> Iterator[Diagnostic]:
    c = rule.condition
    many = len(c.balls) > 1
    seen: set[tuple[str, int, int, str]] = set()

    def once(d: Diagnostic) -> Iterator[Diagnostic]:
        # A merged row checks each ball home; say each finding once.
        key = (d.code, d.line, d.column, d.message)
        if key not in seen:
            seen.add(key)
            yield d

    for ball in c.balls:
        if ball == c.robot and many:
            continue  # E102's
        on_ball = ball == c.robot
        for_ball = f" (ball {ball})" if many else ""
        # The robot on the ball's home dribbles as the robot next to it does.
        adjacent = on_ball or field.adjacent(c.robot, ball)
        if rule.trace.is_goal:
            if not (adjacent and ball in field.goals):
                yield from once(_diag(
                    path, rule.trace.span, "E205",
                    f"Goal, but ball {ball} is not in a goal home "
                    f"({_homes(field.goals)}) next to robot {c.robot}"))
            continue
        if adjacent and ball in field.goals:
            yield from once(_diag(
                path, rule.trace.span, "W206",
                f"ball {ball} lies in a goal home next to robot {c.robot}, but the trace "
                "is not Goal", fix="Goal"))
        anchor = ball if adjacent else c.robot
        whose = (f"ball's home {ball} (robot on the ball's home: the trace lists where the "
                 f"ball goes)" if on_ball else
                 f"ball's home {ball} (robot next to the ball: the trace lists where the "
                 f"ball goes)" if adjacent else
                 f"robot's home {c.robot} (ball not next to the robot: the trace lists "
                 "where the robot goes)")
        expected = field.neighbours(anchor)
        destinations: Counter[int] = Counter()
        for step in rule.trace.steps():
            if isinstance(step, Joint):
                if on_ball:
                    yield from once(_diag(
                        path, step.span, "E204",
                        f"joint move {step.first}<>{step.second}, but robot and ball are both "
                        f"on home {ball}: there is nothing to swap"))
                    continue
                if step.homes != frozenset((c.robot, ball)):
                    yield from once(_diag(
                        path, step.span, "E204",
                        f"joint move {step.first}<>{step.second} does not swap robot "
                        f"{c.robot} and ball {ball}{for_ball}",
                        fix=f"{c.robot}<>{ball}" if adjacent else None))
                    continue
                if not adjacent:
                    yield from once(_diag(
                        path, step.span, "E204",
                        f"joint move {step.first}<>{step.second}, but ball {ball} is not "
                        f"next to robot {c.robot}"))
                    continue
                destinations[c.robot] += 1
                continue
            if step.number not in expected and adjacent and \
                    step.number in field.neighbours(c.robot):
                # A legal move, but of the robot alone: it leaves the ball behind.
                yield from once(_diag(
                    path, step.span, "W207",
                    f"home {step.number} is not a neighbour of the ball's home {ball} but "
                    f"of the robot's home {c.robot}: in a trace of where the ball goes, "
                    f"it reads as the robot leaving the ball{for_ball}"))
                continue
            if step.number not in expected:
                yield from once(_diag(
                    path, step.span, "E201",
                    f"home {step.number} is not a neighbour of the {whose}{for_ball}"))
                continue
            if adjacent and step.number == c.robot:
                destinations[c.robot] += 1
                continue
            destinations[step.number] += 1
        for home, n in sorted(destinations.items()):
            if n > 1:
                yield from once(_diag(
                    path, rule.trace.span, "E203",
                    f"home {home} is listed {n} times{for_ball}", fix="keep its first place"))
        # An occupied home is left out on purpose: the condition says it is blocked.
        missing = sorted(expected - set(destinations) - set(c.occupied))
        if missing:
            yield from once(_diag(
                path, rule.trace.span, "W202",
                f"the trace leaves out neighbour{'s' if len(missing) > 1 else ''} "
                f"{', '.join(map(str, missing))} of the {whose}{for_ball}",
                fix="rank every neighbour"))


def _check_count(rule: Rule, path: str) -> Iterator[Diagnostic]:
    count = rule.count
    assert count is not None
    where = count.span
    if count.value != count.total:
        yield _diag(path, where, "E301",
                         f"the count expression evaluates to {count.value}, not {count.total}",
                         fix=f"={count.value}")
    balls = len(rule.condition.balls)
    expected = paper_count(rule.trace, balls)
    if expected == count.total:
        return
    sizes = tie_sizes(rule.trace)
    split = implied_split(count)
    detail = (f"{balls} ball home{'s' if balls > 1 else ''} and tie groups of sizes "
              f"{', '.join(map(str, sizes))}" if sizes else
              f"{balls} ball home{'s' if balls > 1 else ''} and no tie group")
    message = (f"count {format_count(count)} disagrees with the trace: {detail} give "
               f"{expected} under the paper's count rule")
    fix = None
    if split is not None and split.groups != sizes:
        fixed = split_ties(rule.trace, split.groups)
        implied = (f"tie groups of sizes {', '.join(map(str, split.groups))}" if split.groups
                   else "no tie group")
        if fixed is not None:
            message += f"; the count expression implies {implied}, which split the " \
                       "printed underline"
            fix = format_trace(fixed, "paper")
        else:
            message += f"; the count expression implies {implied}"
    elif split is not None and split.balls != balls:
        message += (f"; the count expression counts {split.balls} ball "
                    f"home{'s' if split.balls > 1 else ''}, the row lists {balls}")
    yield _diag(path, where, "W302", message, fix=fix)


def _compatible(a: Rule, b: Rule) -> bool:
    """True when some occupancy of the field satisfies both conditions."""
    ca, cb = a.condition, b.condition
    return not (set(ca.occupied) & set(cb.free)) and not (set(cb.occupied) & set(ca.free))


def _check_conditions(rules: tuple[Rule, ...], path: str) -> Iterator[Diagnostic]:
    ids: dict[int, Rule] = {}
    for rule in rules:
        if rule.id is not None:
            if rule.id in ids:
                yield _diag(path, rule.span, "W404",
                                 f"row number {rule.id} is already used on line "
                                 f"{_at(ids[rule.id].span)[0]}")
            else:
                ids[rule.id] = rule
    yield from _duplicates(rules, path)
    yield from _conflicts(rules, path)
    yield from _uncontested(rules, path)


def _uncontested(rules: tuple[Rule, ...], path: str) -> Iterator[Diagnostic]:
    """W405: a contested rule whose robot and ball no rule without ``contested`` names."""
    plain = {(r.condition.robot, b) for r in rules if not r.condition.contested
             for b in r.condition.balls}
    for rule in rules:
        c = rule.condition
        if not c.contested:
            continue
        missing = [b for b in dict.fromkeys(c.balls) if (c.robot, b) not in plain]
        if missing:
            yield _diag(path, c.span, "W405",
                        f"{_name(rule)} is contested, but no rule without 'contested' names "
                        f"robot {c.robot} ball {_homes(missing)}: when the ball is not "
                        "contested the engine has no answer there",
                        fix="add the uncontested rule for the condition")


def _duplicates(rules: tuple[Rule, ...], path: str) -> Iterator[Diagnostic]:
    """W401 once per repeated rule, with the number of copies: linear in the rules."""
    first: dict[tuple[object, ...], Rule] = {}
    copies: dict[tuple[object, ...], list[Rule]] = {}
    for rule in rules:
        key = _identity(rule)
        if key in first:
            copies.setdefault(key, []).append(rule)
        else:
            first[key] = rule
    for key, repeats in copies.items():
        original, second = first[key], repeats[0]
        more = (f"; {len(repeats)} copies in all, on lines "
                f"{_lines(repeats)}" if len(repeats) > 1 else "")
        yield Diagnostic(path, *_at(second.span), "W401",
                         f"{_name(second)} repeats {_name(original)} (same condition, same "
                         f"trace){more}", fix="remove it" if len(repeats) == 1 else "remove them")


def _identity(rule: Rule) -> tuple[object, ...]:
    c = rule.condition
    return (c.robot, frozenset(c.balls), frozenset(c.occupied), frozenset(c.free), c.contested,
            rule.trace)


def _lines(rules: list[Rule], shown: int = 5) -> str:
    lines = [str(_at(r.span)[0]) for r in rules]
    return ", ".join(lines[:shown]) + (f" and {len(lines) - shown} more"
                                       if len(lines) > shown else "")


def _conflicts(rules: tuple[Rule, ...], path: str) -> Iterator[Diagnostic]:
    """E402 and W403: each rule against the earlier rules it may clash with.

    Rules are bucketed by robot, ball home and specificity (only those can clash);
    exact copies are skipped (W401's), and a rule is reported once per bucket, against
    the earlier rule it clashes with whose trace came first into the bucket (the
    first such rule of that trace). :class:`_Bucket` finds it without comparing the
    rule with every earlier one, so a file of many occupancy-conditioned rules is
    checked in about linear time.
    """
    seen: set[tuple[object, ...]] = set()
    buckets: dict[tuple[int, int, tuple[int, int]], _Bucket] = {}
    traces: dict[Trace, int] = {}  # each trace hashed once per rule, then a number
    for rule in rules:
        trace = traces.setdefault(rule.trace, len(traces))
        c = rule.condition
        key = (c.robot, frozenset(c.balls), frozenset(c.occupied), frozenset(c.free),
               c.contested, trace)
        if key in seen:
            continue  # an exact copy: W401's, and it clashes as its original does
        seen.add(key)
        said: set[Diagnostic] = set()  # a merged row meets one earlier row on each ball
        probe = _Probe(rule, trace)
        for ball in dict.fromkeys(c.balls):
            # Only rules of equal precedence can clash: a contested rule beats every
            # uncontested one where both hold.
            bucket = buckets.get((c.robot, ball, c.precedence))
            if bucket is None:
                bucket = buckets[(c.robot, ball, c.precedence)] = _Bucket()
            for earlier in bucket.clashing(probe):
                d = _pair(earlier, rule, path)
                if d is not None:
                    if d not in said:
                        said.add(d)
                        yield d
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
    """The earlier rules of one robot, ball home and specificity, indexed for clashes.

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


def _pair(first: Rule, second: Rule, path: str) -> Diagnostic | None:
    a, b = first.condition, second.condition
    shared = sorted(set(a.balls) & set(b.balls))
    if not shared or a.precedence != b.precedence or not _compatible(first, second):
        return None
    same_occupancy = (set(a.occupied), set(a.free)) == (set(b.occupied), set(b.free))
    where = second.span
    balls = _homes(shared)
    if first.trace == second.trace:
        if set(a.balls) == set(b.balls) and same_occupancy:
            return _diag(path, where, "W401",
                              f"{_name(second)} repeats {_name(first)} (same condition, "
                              "same trace)", fix="remove it")
        return None  # overlapping conditions that agree are harmless
    general = not a.specificity
    if general and len(a.balls) < len(b.balls):
        # A row for fewer ball homes, first in the file, decides (the engine takes the
        # first of equally specific rules): the merged row's trace is never used there.
        return _diag(
            path, where, "W403",
            f"{_name(second)} (balls {_homes(b.balls)}) and {_name(first)} (ball "
            f"{_homes(a.balls)}) both match robot {a.robot} ball {balls} with different "
            f"traces; {_name(first)} comes first and decides, so {_name(second)} does "
            f"not hold for ball {balls}",
            fix=f"remove {balls} from the ball homes of {_name(second)}")
    return _diag(
        path, where, "E402",
        f"{_name(second)} and {_name(first)} both match robot {a.robot} ball {balls}"
        + ("" if general else " (some occupancy satisfies both)")
        + " with equal specificity and different traces",
        fix="make one condition more specific, or remove one rule")


def _coverage(rules: tuple[Rule, ...], field: Field, path: str) -> Iterator[Diagnostic]:
    covered = {(r.condition.robot, b) for r in rules
               if not r.condition.specificity and not r.condition.contested
               for b in r.condition.balls}
    for robot in field.homes:
        for ball in field.homes:
            if ball != robot and (robot, ball) not in covered:
                yield Diagnostic(path, 1, 1, "W601",
                                 f"no rule for robot {robot} ball {ball}")


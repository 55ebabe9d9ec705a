"""The linter's clash check (E402, W403) against the plain pairwise search it replaced.

``_clashes`` indexes each bucket of earlier rules instead of comparing a rule with
every earlier one; on any rule set it must report the same findings, in the same
order, against the same earlier rules as the quadratic reference below.
"""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.engine.synthetic import occupancy_rules
from etkb.field import Field
from etkb.lang import checks
from etkb.lang.paper import paper_rules_path
from etkb.lang.parser import load_rule_file
from etkb.lang.registry import CHECKS
from etkb.lang.syntax import Condition, Home, Rule, Span, Tie, Trace


def indexed(rules, path):
    """What the indexed check reports, as diagnostics."""
    return [CHECKS[code].diagnostic(path, f) for code, f in checks._clashes(rules)]


def reference_conflicts(rules, path):
    """The search before the index: every earlier rule of the bucket, trace by trace."""
    seen = set()
    buckets = {}
    for rule in rules:
        key = checks._identity(rule)
        if key in seen:
            continue
        seen.add(key)
        c = rule.condition
        said = set()
        for ball in dict.fromkeys(c.balls):
            bucket = buckets.setdefault((c.robot, ball, c.specificity), {})
            found = None
            for trace, earlier_rules in bucket.items():
                if trace == rule.trace:
                    continue
                for earlier in earlier_rules:
                    pair = checks._pair(earlier, rule)
                    if pair is not None:
                        found = CHECKS[pair[0]].diagnostic(path, pair[1])
                        break
                if found is not None:
                    break
            if found is not None and found not in said:
                said.add(found)
                yield found
            bucket.setdefault(rule.trace, []).append(rule)


TRACES = [Trace((Home(2), Home(3))), Trace((Home(3), Home(2))), Trace((Tie((Home(2), Home(3))),)),
          Trace((Home(5),))]


@st.composite
def clashing_rules(draw):
    """Rules on a few robot/ball pairs naming a few homes, occupied, free, or both."""
    n = draw(st.integers(1, 40))
    out = []
    for line in range(1, n + 1):
        robot = draw(st.sampled_from([1, 6]))
        balls = tuple(draw(st.lists(st.sampled_from([5, 7, 10]), min_size=1, max_size=2,
                                    unique=True)))
        homes = draw(st.lists(st.sampled_from([9, 11, 12, 13]), max_size=3, unique=True))
        occupied, free = [], []
        for h in homes:
            where = draw(st.sampled_from(["occupied", "free", "both"]))
            if where != "free":
                occupied.append(h)
            if where != "occupied":
                free.append(h)
        span = Span(line, 1, line, 40)
        out.append(Rule(Condition(robot, balls, tuple(occupied), tuple(free), span),
                        draw(st.sampled_from(TRACES)), draw(st.sampled_from([None, line])),
                        span=span))
    return tuple(out)


@settings(max_examples=400, deadline=None)
@given(clashing_rules())
def test_the_indexed_clash_check_finds_what_the_pairwise_search_finds(rules):
    assert indexed(rules, "x.etr") == list(reference_conflicts(rules, "x.etr"))


def test_the_paper_and_generated_rule_sets_give_the_same_findings():
    paper = load_rule_file(paper_rules_path()).rules
    assert indexed(paper, "p") == list(reference_conflicts(paper, "p"))
    generated = tuple(occupancy_rules(Field(), 3000, seed=1))
    mixed = generated + tuple(r for r in occupancy_rules(Field(), 600, seed=2))
    assert indexed(mixed, "g") == list(reference_conflicts(mixed, "g"))
    assert indexed(mixed, "g")  # the two seeds disagree somewhere


def test_a_clash_is_reported_against_the_trace_that_came_first():
    # Robot 1, ball 5, specificity 1: row 1 (trace A) names 9 occupied, row 2 (trace B)
    # 9 free, row 3 (trace A) 9 free again but after B; row 4 (trace C), 9 free, meets
    # rows 2 and 3 and is reported against row 3, whose trace A came into the bucket
    # before B.
    a, b, c = TRACES[0], TRACES[1], TRACES[3]
    rules = tuple(Rule(Condition(1, (5,), occ, free), trace, i)
                  for i, (occ, free, trace) in enumerate(
                      [((9,), (), a), ((), (9,), b), ((), (9,), a), ((), (9,), c)], 1))
    reported = indexed(rules, "x.etr")
    assert reported == list(reference_conflicts(rules, "x.etr"))
    assert [d.message.split(" and ")[1].split(" both")[0] for d in reported] == \
        ["row 2", "row 3"]

"""Hypothesis strategies for the AST of :mod:`etkb.lang.syntax`.

They live beside the AST so that every test (and every area that builds on the
language) draws trees from one place. Each strategy yields only trees the parser
can produce: count expressions in the grammar's canonical shapes (a sum never
directly inside a sum, a product's factors are numbers or groups), numbers of at
most :data:`etkb.lang.parser.MAX_NUMBER_DIGITS` digits, and groups nested no deeper than
:data:`etkb.lang.parser.MAX_NESTING`. That makes ``parse(print(ast)) == ast`` a property
of *every* drawn tree, in both styles.

Needs ``hypothesis`` (the ``test`` extra); nothing else in etkb imports this module.
"""

from __future__ import annotations

from hypothesis import strategies as st

from ..field import DEFAULT_FIELD, Field
from .counting import canonical_count
from .parser import MAX_NUMBER_DIGITS
from .syntax import (
    Blank,
    Block,
    Comment,
    Condition,
    Count,
    Expr,
    FieldHeader,
    Goal,
    Group,
    Home,
    Joint,
    Num,
    Pass,
    Product,
    Rule,
    RuleFile,
    Sum,
    Tie,
    Trace,
)

__all__ = [
    "numbers", "homes", "joints", "passes", "steps", "ties", "blocks", "items", "traces",
    "expressions", "counts", "conditions", "comments", "rules", "headers", "entries",
    "rule_files", "field_homes", "field_rules",
]

BIG = 10**MAX_NUMBER_DIGITS - 1


def numbers(max_value: int = BIG) -> st.SearchStrategy[int]:
    """Whole numbers the grammar accepts, small ones far more often."""
    return st.one_of(st.integers(0, 20), st.integers(0, max_value))


def homes(max_value: int = BIG) -> st.SearchStrategy[Home]:
    return st.builds(Home, numbers(max_value))


def joints(max_value: int = BIG) -> st.SearchStrategy[Joint]:
    return st.builds(Joint, numbers(max_value), numbers(max_value))


def passes(max_value: int = BIG) -> st.SearchStrategy[Pass]:
    return st.builds(Pass, numbers(max_value), numbers(max_value))


def steps(max_value: int = BIG) -> st.SearchStrategy[Home | Joint | Pass]:
    return st.one_of(homes(max_value), joints(max_value), passes(max_value))


def ties(max_value: int = BIG) -> st.SearchStrategy[Tie]:
    return st.builds(Tie, st.lists(steps(max_value), min_size=1, max_size=6).map(tuple))


def blocks(max_value: int = BIG) -> st.SearchStrategy[Block]:
    inner = st.one_of(steps(max_value), ties(max_value))
    return st.builds(Block, st.lists(inner, min_size=1, max_size=6).map(tuple))


def items(max_value: int = BIG) -> st.SearchStrategy[Home | Joint | Pass | Tie | Block]:
    return st.one_of(steps(max_value), ties(max_value), blocks(max_value))


def traces(max_value: int = BIG) -> st.SearchStrategy[Trace]:
    """Any trace: ``Goal`` alone, or one or more items."""
    ranked = st.lists(items(max_value), min_size=1, max_size=8).map(lambda xs: Trace(tuple(xs)))
    return st.one_of(st.just(Trace((Goal(),))), ranked)


def expressions() -> st.SearchStrategy[Expr]:
    """Count expressions in the shapes the grammar builds (depth-limited)."""
    def extend(children: st.SearchStrategy[Expr]) -> st.SearchStrategy[Expr]:
        factor = st.one_of(st.builds(Num, numbers()), st.builds(Group, children))
        product = st.builds(Product, st.lists(factor, min_size=2, max_size=4).map(tuple))
        term = st.one_of(factor, product)
        total = st.builds(Sum, st.lists(term, min_size=2, max_size=4).map(tuple))
        return st.one_of(product, total, st.builds(Group, children))

    return st.recursive(st.builds(Num, numbers()), extend, max_leaves=12)


def counts() -> st.SearchStrategy[Count]:
    return st.builds(Count, numbers(), st.one_of(st.none(), expressions()))


def _home_lists(max_value: int, min_size: int) -> st.SearchStrategy[tuple[int, ...]]:
    return st.lists(numbers(max_value), min_size=min_size, max_size=4).map(tuple)


def conditions(max_value: int = BIG) -> st.SearchStrategy[Condition]:
    return st.builds(
        Condition, numbers(max_value), _home_lists(max_value, 1),
        st.one_of(st.just(()), _home_lists(max_value, 1)),
        st.one_of(st.just(()), _home_lists(max_value, 1)),
        contested=st.booleans(),
        teammates=st.one_of(st.just(()), _home_lists(max_value, 1)),
    )


def comments() -> st.SearchStrategy[str]:
    """Comment text: anything but a line break; trailing whitespace is not kept."""
    return st.text(st.characters(exclude_characters="\n", exclude_categories=["Cs"]),
                   max_size=30).map(str.rstrip)


def rules(max_value: int = BIG) -> st.SearchStrategy[Rule]:
    return st.builds(
        Rule, conditions(max_value), traces(max_value),
        st.one_of(st.none(), numbers()), st.one_of(st.none(), counts()),
        st.one_of(st.none(), comments()),
    )


def headers() -> st.SearchStrategy[FieldHeader]:
    return st.builds(FieldHeader, numbers(), numbers(),
                     st.lists(numbers(), max_size=3).map(tuple))


def entries(max_value: int = BIG) -> st.SearchStrategy[FieldHeader | Rule | Comment | Blank]:
    return st.one_of(rules(max_value), headers(), st.builds(Comment, comments()),
                     st.just(Blank()))


def rule_files(max_value: int = BIG) -> st.SearchStrategy[RuleFile]:
    return st.builds(RuleFile, st.lists(entries(max_value), min_size=1, max_size=8).map(tuple))


def field_homes(size: int = 16) -> st.SearchStrategy[int]:
    """Homes of a field of ``size`` homes (for rules that should lint clean of range errors)."""
    return st.integers(1, size)


@st.composite
def field_rules(draw: st.DrawFn, field: Field = DEFAULT_FIELD) -> Rule:
    """A rule that lints clean on ``field``: every neighbour ranked once, ties drawn
    at random, a joint move for the robot's home when it is next to the ball, and
    the count column the paper's rule gives."""
    robot = draw(st.sampled_from(list(field.homes)))
    ball = draw(st.sampled_from([h for h in field.homes if h != robot]))
    adjacent = field.adjacent(robot, ball)
    if adjacent and ball in field.goals:
        trace = Trace((Goal(),))
    else:
        anchor = ball if adjacent else robot
        order = draw(st.permutations(sorted(field.neighbours(anchor))))
        steps_: list[Home | Joint] = [Joint(robot, ball) if h == robot else Home(h)
                                      for h in order]
        cuts = draw(st.lists(st.integers(1, 3), min_size=len(steps_), max_size=len(steps_)))
        ranked: list[Home | Joint | Tie] = []
        i = 0
        for k in cuts:
            if i >= len(steps_):
                break
            group = steps_[i:i + k]
            ranked.append(Tie(tuple(group)) if len(group) > 1 else group[0])
            i += k
        trace = Trace(tuple(ranked))
    return Rule(Condition(robot, (ball,)), trace, draw(st.one_of(st.none(), numbers(999))),
                canonical_count(trace, 1))

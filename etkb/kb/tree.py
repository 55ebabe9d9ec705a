"""A rule's syntax tree as JSON: what the knowledge base reads back instead of re-parsing.

The rule's text stays the source of truth. Beside it the KB stores the tree the text
parses to, and a digest of the text it was made from: a reader rebuilds the rule
from the tree (microseconds) when the digest still matches the text, and parses the
text otherwise (a hand-edited row, a tree from an older etkb). Source positions
(``span``) are not kept; they take no part in a rule's equality.

>>> from etkb.lang.parser import parse_rule
>>> rule = parse_rule("row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2")
>>> data = rule_json(rule)
>>> data
'{"c":[1,[12],[],[]],"t":[{"tie":[6,2]},5],"id":3,"n":[2,{"*":[2,1]}]}'
>>> rule_from_json(data) == rule
True
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from ..lang.syntax import (
    Block,
    Condition,
    Count,
    Expr,
    Goal,
    Group,
    Home,
    Item,
    Joint,
    Num,
    Pass,
    Product,
    Rule,
    Step,
    Sum,
    Tie,
    Trace,
)

__all__ = ["rule_json", "tree_json", "trace_json", "count_json", "rule_from_json",
           "text_digest", "condition_flags"]


def text_digest(text: str) -> str:
    """The digest of a rule's text that its stored tree was made from."""
    return hashlib.blake2b(text.encode("utf-8"), digest_size=16).hexdigest()


def _step(step: Step) -> str:
    if isinstance(step, Home):
        return str(step.number)
    if isinstance(step, Pass):
        return f'{{">":[{step.first},{step.second}]}}'
    return f"[{step.first},{step.second}]"


def condition_flags(contested: bool, teammates: tuple[int, ...]) -> str:
    """What follows the free homes in a tree's ``"c"``: nothing, ``,1`` for a contested
    ball, and ``,0,[9,14]`` or ``,1,[9,14]`` when the condition names teammates (a
    tree an older etkb wrote has no teammates and reads as before)."""
    if teammates:
        return f",{int(contested)},{_ints(teammates)}"
    return ",1" if contested else ""


def _item(item: Item) -> str:
    kind = type(item)
    if kind is Home or kind is Joint or kind is Pass:
        return _step(item)  # type: ignore[arg-type]
    if kind is Tie:
        return '{"tie":[' + ",".join(_step(s) for s in item.members) + "]}"  # type: ignore[union-attr]
    if kind is Block:
        return '{"block":[' + ",".join(_item(s) for s in item.items) + "]}"  # type: ignore[union-attr]
    if kind is Goal:
        return '"Goal"'
    raise TypeError(f"not a trace item: {item!r}")


def _expr(expr: Expr) -> str:
    kind = type(expr)
    if kind is Num:
        return str(expr.value)  # type: ignore[union-attr]
    if kind is Group:
        return '{"()":' + _expr(expr.inner) + "}"  # type: ignore[union-attr]
    if kind is Sum:
        return '{"+":[' + ",".join(_expr(t) for t in expr.terms) + "]}"  # type: ignore[union-attr]
    if kind is Product:
        return '{"*":[' + ",".join(_expr(f) for f in expr.factors) + "]}"  # type: ignore[union-attr]
    raise TypeError(f"not a count expression: {expr!r}")


def _ints(values: tuple[int, ...]) -> str:
    return "[" + ",".join(map(str, values)) + "]"


def trace_json(trace: Trace) -> str:
    """The ``"t"`` member of :func:`rule_json`: the trace's items, ``[{"tie":[6,2]},5]``."""
    return "[" + ",".join(_item(i) for i in trace.items) + "]"


def count_json(count: Count) -> str:
    """The ``"n"`` member of :func:`rule_json`: ``[2,{"*":[2,1]}]``."""
    expr = count.expr
    return f'[{count.total},{"null" if expr is None else _expr(expr)}]'


def rule_json(rule: Rule, *, trace: str | None = None, count: str | None = None) -> str:
    """The rule's tree as compact JSON (see the module doc).

    Written directly, not through :func:`json.dumps` (whose output it equals, a
    test checks): an import writes one per rule. ``trace`` and ``count``, when
    given, are :func:`trace_json` and :func:`count_json` of the rule's trace and
    count, worked out before (an import has many rules with the same trace).
    """
    c = rule.condition
    flag = condition_flags(c.contested, c.teammates)
    head = (f'{{"c":[{c.robot},{_ints(c.balls)},{_ints(c.occupied)},{_ints(c.free)}{flag}],"t":'
            + (trace_json(rule.trace) if trace is None else trace))
    return tree_json(head, rule, count)


def tree_json(head: str, rule: Rule, count: str | None = None) -> str:
    """:func:`rule_json` of ``rule`` from its first members ``head`` (the condition and
    the trace, ``{"c":[...],"t":[...]``, as :func:`rule_json` writes them) on."""
    out = [head]
    if rule.id is not None:
        out.append(f',"id":{rule.id}')
    if rule.count is not None:
        out.append(',"n":' + (count_json(rule.count) if count is None else count))
    if rule.comment is not None:
        out.append(',"#":' + json.dumps(rule.comment, ensure_ascii=False))
    out.append("}")
    return "".join(out)


def _from_step(data: Any) -> Step:
    if isinstance(data, int):
        return Home(data)
    if isinstance(data, dict):
        first, second = data[">"]
        return Pass(int(first), int(second))
    first, second = data
    return Joint(int(first), int(second))


def _from_item(data: Any) -> Item:
    if data == "Goal":
        return Goal()
    if isinstance(data, dict):
        if ">" in data:
            return _from_step(data)
        if "tie" in data:
            return Tie(tuple(_from_step(s) for s in data["tie"]))
        return Block(tuple(_from_item(s) for s in data["block"]))  # type: ignore[misc]
    return _from_step(data)


def _from_expr(data: Any) -> Expr:
    if isinstance(data, int):
        return Num(data)
    (kind, inner), = data.items()
    if kind == "()":
        return Group(_from_expr(inner))
    parts = tuple(_from_expr(e) for e in inner)
    return Sum(parts) if kind == "+" else Product(parts)


_TRACES: dict[str, Trace] = {}
"""Traces already built from their JSON, by the JSON's ``repr``: a knowledge base of
100,000 rules has about 28,000 distinct traces, and equal traces may share one
(immutable) tree."""
_MAX_TRACES = 200_000


def _trace(data: Any) -> Trace:
    key = repr(data)
    trace = _TRACES.get(key)
    if trace is None:
        if len(_TRACES) >= _MAX_TRACES:
            _TRACES.clear()
        trace = _TRACES[key] = Trace(tuple(_from_item(i) for i in data))
    return trace


def rule_from_json(text: str) -> Rule:
    """The rule :func:`rule_json` wrote. Raises ``ValueError`` on anything else."""
    try:
        data = json.loads(text)
        robot, balls, occupied, free, *flag = data["c"]
        mates: list[int] = []
        if len(flag) == 2 and flag[0] in (0, 1) and isinstance(flag[1], list) and flag[1]:
            flag, mates = flag[:1] if flag[0] else [], flag[1]
        if flag not in ([], [1]):
            raise ValueError(f"not a condition: {data['c']!r}")
        condition = Condition(int(robot), tuple(map(int, balls)), tuple(map(int, occupied)),
                              tuple(map(int, free)), contested=bool(flag),
                              teammates=tuple(map(int, mates)))
        trace = _trace(data["t"])
        count = None
        if "n" in data:
            total, expr = data["n"]
            count = Count(int(total), None if expr is None else _from_expr(expr))
        return Rule(condition, trace, data.get("id"), count, data.get("#"))
    except (ValueError, TypeError, KeyError, AttributeError, RecursionError) as err:
        raise ValueError(f"text must be a rule tree written by rule_json, actual value: "
                         f"{text[:80]!r} ({err})") from None

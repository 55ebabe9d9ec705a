"""Decisions from a rule file and from the knowledge base built from it agree."""

import tempfile
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.engine.core import Engine
from etkb.kb.store import KnowledgeBase
from etkb.lang.syntax import Block, Condition, Home, Joint, Rule, RuleFile, Tie, Trace

home = st.integers(1, 16)
step = st.one_of(st.builds(Home, home), st.builds(Joint, home, home))
tie = st.builds(Tie, st.lists(step, min_size=1, max_size=4).map(tuple))
item = st.one_of(step, tie, st.builds(Block, st.lists(st.one_of(step, tie), min_size=1,
                                                       max_size=4).map(tuple)))
trace = st.lists(item, min_size=1, max_size=5).map(lambda xs: Trace(tuple(xs)))
homes = st.lists(home, max_size=3).map(lambda xs: tuple(sorted(set(xs))))
condition = st.builds(Condition, home, st.lists(home, min_size=1, max_size=3).map(tuple),
                      homes, homes)
rule_files = st.lists(st.builds(Rule, condition, trace), min_size=1, max_size=12).map(
    lambda rules: RuleFile(tuple(rules)))
queries = st.lists(st.tuples(home, home, st.lists(home, max_size=6)), min_size=1, max_size=30)


@settings(max_examples=40, deadline=None)
@given(rule_files, queries)
def test_rule_file_and_kb_decide_alike(rule_file, queries):
    from_file = Engine.from_rule_file(rule_file)
    with tempfile.TemporaryDirectory() as tmp:
        with KnowledgeBase(Path(tmp) / "kb.sqlite") as kb:
            kb.import_file(rule_file, lint=False)
            from_kb = Engine.from_kb(kb)
    for robot, ball, occupied in queries:
        if robot == ball:
            continue
        occ = [h for h in occupied if h not in (robot, ball)]
        a, b = from_file.decide(robot, ball, occ), from_kb.decide(robot, ball, occ)
        assert (a.legal, a.robot_to, a.ball_to, a.goal, a.tier, a.skipped, a.rule) == \
            (b.legal, b.robot_to, b.ball_to, b.goal, b.tier, b.skipped, b.rule)

"""The rules a field plays with, and the knowledge base or engine they fill.

Every world decides from rules written for the field it plays on: the paper's
Tables 2-17 on the paper's 4 x 4 field, the rules learned for any other
(:func:`learned_rules`), or the rule files a user gives (:func:`rules_for` checks
they are of the field). :func:`open_match_kb` and :func:`match_engine` turn them into
what a decider asks: a knowledge base that learns on a miss, or a fixed engine,
with the situation rules of the ``contested-rules`` and ``on-ball`` levers when
asked (:func:`situation_rules_for`).
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any

from ..engine.core import Engine
from ..field import DEFAULT_FIELD, Field
from ..lang.syntax import Rule, RuleFile
from ..mapping.geometry import RCSS, HalfField

__all__ = ["RuleSource", "Situations", "SITUATION_KINDS", "default_rules", "match_pitch",
           "learned_rules", "rule_file_field", "rule_sources", "rules_for",
           "situation_rules_for", "open_match_kb", "match_engine"]

RuleSource = str | Path | RuleFile | tuple[str | Path | RuleFile, ...]
"""One rule file (a path or a parsed file), or several of one field, in order."""

def default_rules() -> Path:
    """The paper's Tables 2-17 as shipped with etkb."""
    from ..lang.paper import paper_rules_path

    return paper_rules_path()


def match_pitch(field: Field = DEFAULT_FIELD) -> HalfField:
    """The simulator's half field (:data:`~etkb.mapping.geometry.RCSS`) with ``field``'s homes.

    The paper's 4 x 4 field is :data:`RCSS` itself. On another grid the goal homes
    may cover less of the goal line than the simulator's 14.02 m mouth (two of ten
    columns of 6.8 m on 10 x 7); the goal mouth is then narrowed to the span of the
    goal homes, so that a ball that scores always enters a goal home, as the rules
    assume. Raises ``ValueError`` for goal homes that are not adjacent cells.
    """
    if not isinstance(field, Field):
        raise ValueError(f"field must be an etkb Field, actual value: {field!r}")
    if field == DEFAULT_FIELD:
        return RCSS
    cols = sorted(field.cell(g)[1] for g in field.goals)
    span = (cols[-1] - cols[0] + 1) * RCSS.width / field.width
    goal_width = min(RCSS.goal_width, span)
    try:
        return HalfField(grid=field, goal_width=goal_width)
    except ValueError as err:
        raise ValueError(f"field {field.width}x{field.height} cannot be played: {err}") from None


@functools.lru_cache(maxsize=4)
def learned_rules(field: Field) -> RuleFile:
    """The rules learned exactly for ``field`` (what ``etkb learn rules --field`` writes).

    Value iteration on the field's MDP, every condition's ranked trace, compressed
    into rows; remembered per field in this process (10 x 7: a few seconds). Raises
    ``ValueError`` for a field the learner cannot use (more than
    :data:`etkb.learner.algorithm.mdp.MAX_HOMES` homes).
    """
    from ..learner.algorithm.compress import compress, learned_traces, rule_file
    from ..learner.algorithm.mdp import HalfFieldMDP, check_learnable
    from ..learner.synthesis.solve import solve

    check_learnable(field)
    mdp = HalfFieldMDP(field)
    return rule_file(compress(learned_traces(mdp, solve(mdp))), field, (
        f"Rules learned on the {field.width}x{field.height} half field: exact values "
        "(value iteration, undiscounted).",))


def rule_file_field(rf: RuleFile) -> Field:
    """The field a rule file is written for: its ``field`` header, else the paper's 4 x 4."""
    header = rf.header
    if header is None:
        return DEFAULT_FIELD
    return Field(header.width, header.height, header.goals or None)


def rule_sources(rules: RuleSource) -> tuple[str | Path | RuleFile, ...]:
    """The rule files of a :data:`RuleSource`, one or several, in order."""
    return rules if isinstance(rules, tuple) else (rules,)


def rules_for(field: Field, rules: RuleSource | None = None) -> RuleSource:
    """The rules a match on ``field`` decides with: ``rules``, checked to be for ``field``.

    Without ``rules``: the paper's Tables 2-17 on the paper's field, the rules learned
    for the field (:func:`learned_rules`) on any other. Rules of one field never
    play on another: a rule file written for a different field is a ``ValueError``
    naming both. Several rule files (a tuple) must all be written for one field
    (a ``ValueError`` names the first two that are not), and are read in order.
    """
    from ..kb.store import field_text, same_field
    from ..lang.parser import load_rule_file

    if isinstance(rules, tuple):
        if not rules:
            raise ValueError("rules: an empty list of rule files; give at least one")
        files = [r if isinstance(r, RuleFile) else load_rule_file(r) for r in rules]
        first = rule_file_field(files[0])
        for rf, given in zip(files[1:], rules[1:], strict=True):
            theirs = rule_file_field(rf)
            if not same_field(theirs, first):
                raise ValueError(
                    f"rules: {rf.path or given} is written for the field {field_text(theirs)}"
                    f", {files[0].path or rules[0]} for {field_text(first)}: rule files of "
                    "different fields never mix")
        for rf in files:
            rules_for(field, rf)  # each checked against the match's field
        return rules
    if rules is None:
        if field == DEFAULT_FIELD:
            return default_rules()
        try:
            return learned_rules(field)
        except ValueError as err:
            raise ValueError(f"rules: none given, and the learner cannot learn them for this "
                             f"field ({err}); give a rule file written for "
                             f"{field.width}x{field.height}") from None
    rf = rules if isinstance(rules, RuleFile) else load_rule_file(rules)
    theirs = rule_file_field(rf)
    if not same_field(theirs, field):
        name = rf.path or (str(rules) if not isinstance(rules, RuleFile) else "the rule file")
        raise ValueError(f"rules: {name} is written for the field {field_text(theirs)}, the "
                         f"match is played on {field_text(field)} (give --field "
                         f"{theirs.width}x{theirs.height}, or rules for this field)")
    return rules


SITUATION_KINDS: tuple[str, ...] = ("contested", "on-ball")
"""The kinds of :func:`situation_rules_for`: the contested rules (the ``contested-rules``
lever) and the rules of the robot on the ball's home (the ``on-ball`` lever)."""

Situations = bool | frozenset[str]
"""Which situation rules a match's knowledge base starts with: ``True`` every kind of
:data:`SITUATION_KINDS`, ``False`` none, or a set of kinds."""


def _situation_kinds(situations: Situations) -> frozenset[str]:
    if situations is True:
        return frozenset(SITUATION_KINDS)
    if situations is False:
        return frozenset()
    kinds = frozenset(situations)
    unknown = sorted(kinds - set(SITUATION_KINDS))
    if unknown:
        raise ValueError(f"situations must be kinds among {', '.join(SITUATION_KINDS)}, "
                         f"actual value: {', '.join(unknown)}")
    return kinds


def situation_rules_for(field: Field, rules: RuleSource | None = None, *,
                        kinds: Situations = True) -> RuleFile:
    """The contested rules and the rules of the robot on the ball's home for a match on
    ``field`` deciding with ``rules`` (:func:`rules_for`): learned against them by
    :func:`etkb.learner.synthesis.situations.situation_rules`, remembered per field and rules.
    ``kinds`` keeps only some of them (:data:`SITUATION_KINDS`; all by default)."""
    from ..lang.parser import load_rule_file

    wanted = _situation_kinds(kinds)
    files = tuple(r if isinstance(r, RuleFile) else load_rule_file(r)
                  for r in rule_sources(rules_for(field, rules)))
    rf = _situations(field, files)
    if wanted == frozenset(SITUATION_KINDS):
        return rf
    return dataclasses.replace(rf, entries=tuple(
        e for e in rf.entries if not isinstance(e, Rule) or _situation_kind(e) in wanted))


def _situation_kind(rule: Rule) -> str:
    return "on-ball" if rule.condition.on_ball else "contested" if rule.condition.contested \
        else ""


@functools.lru_cache(maxsize=8)
def _situations(field: Field, files: tuple[RuleFile, ...]) -> RuleFile:
    from ..learner.synthesis.situations import situation_rules

    name = " and ".join(Path(rf.path).name if rf.path else "the rules given" for rf in files)
    return situation_rules(field, match_engine(field, files), base_name=name)


def open_match_kb(path: Path, rules: RuleSource | None = None,
                  field: Field = DEFAULT_FIELD, *, situations: Situations = False) -> Any:
    """The knowledge base at ``path`` for ``field``; a new file is filled from ``rules``.

    ``rules`` defaults to :func:`rules_for` the field (the paper's on the paper's
    field); with ``situations`` a new file also gets :func:`situation_rules_for` them, of
    those kinds (the ``contested-rules`` and ``on-ball`` levers). An existing knowledge
    base written for another field is refused (:class:`~etkb.errors.KnowledgeBaseError`
    naming both fields).
    """
    from ..errors import KnowledgeBaseWriteError
    from ..kb.store import KnowledgeBase

    fresh = not path.exists()
    kb = KnowledgeBase(path, field=field)
    if fresh:
        try:
            for source in rule_sources(rules_for(field, rules)):
                kb.import_file(source)
            if situations:
                kb.import_file(situation_rules_for(field, rules, kinds=situations))
        except KnowledgeBaseWriteError as err:  # a full disk: not left behind empty
            removed = kb._removed_if_new(err)
            kb.close()
            raise removed from None
        except BaseException:
            kb.close()
            raise
    return kb


def match_engine(field: Field, rules: RuleSource | None = None, *,
                 situations: Situations = False) -> Any:
    """The engine of the ``engine`` decider: :func:`rules_for` the field, and with
    ``situations`` the :func:`situation_rules_for` them (of those kinds) after."""
    from ..engine.core import EngineRule
    from ..lang.parser import load_rule_file

    first, *rest = rule_sources(rules_for(field, rules))
    engine = Engine.from_rule_file(first, field)
    for source in rest:
        rf = source if isinstance(source, RuleFile) else load_rule_file(source)
        engine = engine.extended(EngineRule(r, rf.path, r.span.line if r.span else None)
                                 for r in rf.rules)
    if situations:
        engine = engine.extended(EngineRule(r) for r in situation_rules_for(
            field, rules, kinds=situations).rules)
    return engine

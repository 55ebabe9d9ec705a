"""``etkb kb ...``, ``etkb decide`` and ``etkb explain``: the knowledge base and the engine.

The knowledge base is ``etkb.sqlite`` in the current folder unless ``--kb`` names
another (:data:`etkb.kb.store.DEFAULT_KB`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from . import cli
from .options import (
    HOME,
    F,
    errors,
    field_option,
    json_option,
    kb_option,
    output_option,
    parse_homes,
    print_json,
    rules_option,
    situation_options,
)

if TYPE_CHECKING:
    from ..engine.core import Decision
    from ..field import Field
    from ..kb.store import KnowledgeBase

__all__ = ["kb", "decide", "explain"]

DEFAULT_KB = "etkb.sqlite"
"""The knowledge base without ``--kb`` (:data:`etkb.kb.store.DEFAULT_KB`, named here so
that ``etkb --help`` need not import the store)."""


def _kb_option(f: F) -> F:
    return kb_option("The knowledge-base file.", DEFAULT_KB)(f)


def _open(path: str, *, create: bool = False, readonly: bool = False,
          rules_option: bool = False) -> KnowledgeBase:
    """The knowledge base at ``path``; ``readonly`` for commands that only read it (they
    never create or change anything, not even the journal mode). ``rules_option``: the
    command takes ``--rules FILE``, so the message may suggest it."""
    if not create and not Path(path).exists():
        kb = "" if path == DEFAULT_KB else f" --kb {path}"
        raise click.ClickException(
            f"{path}: no such knowledge base (create one with `etkb kb init --paper{kb}`"
            + (", or give rules with --rules FILE)" if rules_option else ")"))
    from ..kb.store import KnowledgeBase

    with errors():
        return KnowledgeBase(path, create=create, readonly=readonly)


def _homes(values: tuple[str, ...]) -> tuple[int, ...]:
    return parse_homes(values, "--occupied")

def _teammates_option(f: F) -> F:
    return click.option("--teammates", multiple=True, metavar="HOMES",
                        help="Homes the robot's teammates stand on: the rules naming them "
                             "hold (first), and their pass steps go to them. Repeat the "
                             "option, or give '9,14'.")(f)


@cli.group()
def kb() -> None:
    """The knowledge base: an SQLite file of rules with their provenance.

    Default file: etkb.sqlite in the current folder (--kb FILE for another).
    """


@kb.command("init")
@_kb_option
@field_option()
@click.option("--paper", is_flag=True, help="Import the paper's Tables 2-17 as well.")
def kb_init(kb_path: str, field: Field, paper: bool) -> None:
    """Create a knowledge base (an existing one is opened and left as it is).

    The field (--field WxH, --goals) is recorded in the new file; rules for
    another field are refused on import.
    """
    from ..kb.store import KnowledgeBase
    from ..lang.paper import paper_rules_path

    with errors():
        existed = Path(kb_path).exists()
        with KnowledgeBase(kb_path, field=field) as base:
            if paper:
                report = base.import_file(paper_rules_path())
                click.echo(f"imported {report.added} rules from the paper's tables "
                           f"({report.unchanged} already present)")
            click.echo(f"{'opened' if existed else 'created'} {kb_path}: {len(base)} rules")


@kb.command("import")
@click.argument("files", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False))
@_kb_option
@click.option("--no-lint", is_flag=True, help="Import without running the linter first.")
def kb_import(files: tuple[str, ...], kb_path: str, no_lint: bool) -> None:
    """Import rule files, each in one transaction: all its rules or none."""
    from ..errors import KnowledgeBaseWriteError
    from ..kb.store import KnowledgeBase

    with errors(), KnowledgeBase(kb_path) as base:
        try:
            for f in files:
                report = base.import_file(f, lint=not no_lint)
                click.echo(f"{f}: {report.added} rules added, {report.unchanged} already "
                           "present")
        except KnowledgeBaseWriteError as err:
            # a full disk: a knowledge base this command was creating is not left empty
            raise base._removed_if_new(err) from None


@kb.command("export")
@_kb_option
@output_option("Write to this file instead of printing it.")
@click.option("--style", type=click.Choice(["paper", "plain"]), default="paper",
              show_default=True, help="Ties as <u>a-b</u> (paper) or [a-b] (plain).")
def kb_export(kb_path: str, out: Path | None, style: str) -> None:
    """Write every rule as a rule file (to stdout, or --output)."""
    output = None if out is None else str(out)
    base = _open(kb_path, readonly=True)
    with errors(), base:
        text = base.export(output, style=style)
    if output is None:
        click.echo(text, nl=False)
    else:
        click.echo(f"wrote {output}")


@kb.command("list")
@_kb_option
@click.option("--robot", type=HOME, help="Only rules for this robot home.")
@click.option("--ball", type=HOME, help="With --robot: only rules for this ball home.")
@click.option("--occupied", multiple=True,
              help="With --robot and --ball: only rules whose condition holds.")
@click.option("--contested", is_flag=True,
              help="With --robot, --ball and --occupied: the ball is contested, so the "
                   "contested rules hold too (first).")
@_teammates_option
@json_option
def kb_list(kb_path: str, robot: int | None, ball: int | None, occupied: tuple[str, ...],
            contested: bool, teammates: tuple[str, ...], as_json: bool) -> None:
    """List stored rules (all, one robot's, or those matching a condition)."""
    from ..lang.printer import format_rule

    base = _open(kb_path, readonly=True)
    with errors(), base:
        if ball is not None:
            if robot is None:
                raise click.UsageError("--ball needs --robot")
            mates = parse_homes(teammates, "--teammates")
            occ = _homes(occupied) if occupied or contested or mates else None
            stored = base.query(robot, ball, occ, contested=contested, teammates=mates)
        else:
            stored = base.rules(robot=robot)
    if as_json:
        print_json([{"kb_id": s.id, "rule": format_rule(s.rule, "plain"),
                      "source": s.source.describe(), "line": s.line,
                      "q_values": None if s.q_values is None else list(s.q_values)}
                     for s in stored])
        return
    for s in stored:
        where = f"{s.source.file}:{s.line}" if s.source.kind == "file" else s.source.describe()
        click.echo(f"{s.id:>5}  {s.text}    [{where}]")


@kb.command("stats")
@_kb_option
@json_option
def kb_stats(kb_path: str, as_json: bool) -> None:
    """Rules per robot home, traces summarised, coverage, sources."""
    base = _open(kb_path, readonly=True)
    with errors(), base:
        stats = base.stats()
    if as_json:
        print_json(stats)
        return
    click.echo(f"{stats['path']}: schema {stats['schema_version']}, field {stats['field']}")
    click.echo(f"rules: {stats['rules']} ({stats['general_rules']} general, "
               f"{stats['specific_rules']} with occupancy conditions; "
               f"{stats['rules_from_files']} from rule files, {stats['learned_rules']} learned)")
    click.echo(f"traces summarised (count column): {stats['traces_summarised']}")
    click.echo("trace kinds: " + ", ".join(f"{k} {v}" for k, v in stats["trace_kinds"].items()))
    per = stats["rules_per_robot"]
    click.echo("rules per robot home: " + " ".join(f"{h}:{n}" for h, n in per.items()))
    click.echo(f"coverage: {stats['covered']} of {stats['conditions']} robot/ball conditions "
               f"have a general rule")
    if stats["uncovered"]:
        click.echo("uncovered: " + ", ".join(stats["uncovered"]))


@kb.command("diff")
@click.argument("other", type=click.Path(exists=True, dir_okay=False))
@_kb_option
def kb_diff(other: str, kb_path: str) -> None:
    """What OTHER (a knowledge base or a rule file) adds (+), removes (-) or changes (~).

    Exit status 0 when they answer every condition alike, 1 when they differ.
    """
    base = _open(kb_path, readonly=True)
    with errors(), base:
        diff = base.diff(other)
    for line in diff.lines():
        click.echo(line)
    if diff.empty:
        click.echo("no differences")
    else:
        raise SystemExit(1)


def _decide_options(f: F) -> F:
    f = json_option(f)
    f = rules_option("Decide from this rule file instead of a knowledge base.", "rules_path",
                     several=False)(f)
    f = _kb_option(f)
    f = click.option("--contested", is_flag=True,
                     help="The ball is contested (a rival in the ball's home or next to it): "
                          "the contested rules decide where they hold.")(f)
    f = _teammates_option(f)
    return situation_options(f)



def _show(d: Decision) -> str:
    # The first word is the decision's ``move``, as Python reads it (``d.move == "joint"``).
    if not d.legal:
        head = "no legal move"
    elif d.goal:
        head = f"goal: score from home {d.robot}"
    elif d.move == "walk":
        head = f"walk: the robot to {d.robot_to}"
    elif d.move == "pass":
        head = f"pass: the ball to the teammate on {d.ball_to}, the robot stays on {d.robot_to}"
    else:
        head = f"{d.move}: the ball to {d.ball_to}, the robot to {d.robot_to}"
    return f"{head}\n{d.explanation}"


PAPER_NOTE = ("note: no knowledge base {kb} here, so the paper's Tables 2-17 decide "
              "(`etkb kb init --paper` creates {kb} from them, to add your own rules to)")
"""What ``decide`` and ``explain`` say when they fall back on the paper's tables."""


def _paper_fallback(kb_path: str, rules_path: str | Path | None) -> str | Path | None:
    """The paper's tables when neither --rules nor --kb is given and the default knowledge
    base does not exist: a first query needs no set-up. An explicit --kb that does not
    exist stays an error (a typo must not answer from other rules)."""
    ctx = click.get_current_context()
    if (rules_path is None and not Path(kb_path).exists()
            and ctx.get_parameter_source("kb_path") is click.core.ParameterSource.DEFAULT):
        from ..lang.paper import paper_rules_path

        return str(paper_rules_path())
    return None


def _say_note(note: str, as_json: bool) -> None:
    click.echo(note, err=as_json)


NO_MOVE = 3
"""``etkb decide``'s exit status when there is no legal move (documented in its help)."""


def _hint(robot: int, ball: int, occ: tuple[int, ...], kb_path: str, from_rules: bool,
          paper: bool = False) -> str:
    situation = f"--robot {robot} --ball {ball}" + (
        f" --occupied {','.join(map(str, occ))}" if occ else "")
    if paper:
        return ("to learn a rule for this situation, create a knowledge base "
                f"(`etkb kb init --paper`) and run `etkb decide {situation} --learn`")
    if from_rules:
        return ("to learn a rule for this situation, import the file into a knowledge base "
                f"(`etkb kb import FILE`) and run `etkb decide {situation} --learn`")
    kb = "" if kb_path == DEFAULT_KB else f" --kb {kb_path}"
    return (f"`etkb decide {situation}{kb} --learn` learns a rule for this situation and "
            "stores it in the knowledge base")


@cli.command()
@_decide_options
@click.option("--learn", is_flag=True,
              help="On a miss, learn a rule, store it in the knowledge base and use it.")
def decide(robot: int, ball: int, occupied: tuple[str, ...], contested: bool,
           teammates: tuple[str, ...], kb_path: str, rules_path: str | Path | None,
           as_json: bool, learn: bool) -> None:
    """Where the robot goes now: the move, the rule that fired, and why.

    With --learn, a miss (no rule for the situation, or every listed home taken)
    is learned there and then: the new rule is stored in the knowledge base and
    announced with its id. In JSON, `tier` counts from 1 as the text does, `row` is
    the rule's row number in its file, `kb_rule` its knowledge-base id, `learned`
    the rule learned by this call (or null) and `hint` what to do about a miss.

    Exit status: 0 when there is a move, 3 when there is no legal move (the text
    and `hint` say how to learn one), 1 on an error, 2 on a usage error.
    """
    from ..engine.core import Engine

    occ = _homes(occupied)
    mates = parse_homes(teammates, "--teammates")
    if learn and mates:
        raise click.UsageError("--learn learns rules without teammates; drop --teammates")
    learned: dict[str, object] | None = None
    learned_text = ""
    not_learned: str | None = None
    paper = None if learn else _paper_fallback(kb_path, rules_path)
    if paper is not None:
        _say_note(PAPER_NOTE.format(kb=kb_path), as_json)
        rules_path = paper
    with errors():
        if rules_path is not None:
            if learn:
                raise click.UsageError("--learn stores rules in a knowledge base, not --rules")
            d = Engine.from_rule_file(rules_path).decide(robot, ball, occ, contested=contested,
                                                         teammates=mates)
        else:
            with _open(kb_path, readonly=not learn, rules_option=not learn) as base:
                if learn:
                    from ..decide.learning import LearningDecider
                    from ..lang.printer import format_rule

                    decider = LearningDecider(base)
                    d = decider.decide(robot, ball, occ, contested=contested)
                    event = decider.events[-1] if decider.events else None
                    if event is not None and event.rule_id is not None:
                        rule = base.get(event.rule_id).rule
                        learned_text = format_rule(rule, "paper")  # as the files write it
                        learned = {"kb_rule": event.rule_id, "kb": kb_path,
                                   "rule": format_rule(rule, "plain"),
                                   "reason": event.reason, "detail": event.detail}
                    elif event is not None:
                        not_learned = event.detail
                else:
                    d = Engine.from_kb(base).decide(robot, ball, occ, contested=contested,
                                                    teammates=mates)
    hint = None
    if not d.legal and not_learned is None:
        hint = _hint(robot, ball, occ, kb_path, rules_path is not None, paper is not None)
    if as_json:
        print_json({**d.as_dict(), "learned": learned, "not_learned": not_learned,
                    "hint": hint})
    else:
        if learned is not None:
            click.echo(f"learned knowledge-base rule {learned['kb_rule']} and stored it in "
                       f"{kb_path}: {learned_text} ({learned['detail']})")
        elif not_learned is not None:
            click.echo(f"nothing learned: {not_learned}")
        click.echo(_show(d))
        if hint is not None:
            click.echo(f"hint: {hint}")
    if not d.legal:
        raise SystemExit(NO_MOVE)


@cli.command()
@_decide_options
def explain(robot: int, ball: int, occupied: tuple[str, ...], contested: bool,
            teammates: tuple[str, ...], kb_path: str, rules_path: str | Path | None,
            as_json: bool) -> None:
    """Why: the decision, the rule behind it, where it came from and its values."""
    from ..engine.core import Engine

    occ = _homes(occupied)
    mates = parse_homes(teammates, "--teammates")
    paper = _paper_fallback(kb_path, rules_path)
    if paper is not None:
        _say_note(PAPER_NOTE.format(kb=kb_path), as_json)
        rules_path = paper
    with errors():
        if rules_path is not None:
            d = Engine.from_rule_file(rules_path).decide(robot, ball, occ, contested=contested,
                                                         teammates=mates)
            if as_json:
                print_json({"decision": d.as_dict()})
            else:
                click.echo(_show(d))
            return
        from ..decide.why import explain as explain_decision

        with _open(kb_path, readonly=True, rules_option=True) as base:
            why = explain_decision(base, robot, ball, occ, contested=contested,
                                   teammates=mates)
    if as_json:
        print_json(why.as_dict())
    else:
        click.echo(why.text())

"""``etkb lint``, ``fmt``, ``show``, ``mirror`` and ``symmetry``: the rule-file commands."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import click

from . import cli
from .options import F, output_option, print_json

if TYPE_CHECKING:
    from ..lang.syntax import RuleFile

__all__ = ["lint", "fmt", "show", "mirror", "symmetry_command"]

STYLES = ("paper", "plain")
"""The printer's styles (:data:`etkb.lang.printer.STYLES`), named here so that
``etkb --help`` need not import the printer."""


def _format_option(what: str) -> Callable[[F], F]:
    """``--json``, and ``--format text|json`` as its older spelling."""
    def decorate(f: F) -> F:
        f = click.option("--json", "as_json", is_flag=True,
                         help=f"Print {what} as JSON (the same as --format json).")(f)
        return click.option("--format", "output", type=click.Choice(["text", "json"]),
                            default="text", show_default=True,
                            help=f"{what[0].upper()}{what[1:]} as text, or JSON.")(f)
    return decorate


def _read(path: str) -> str:
    """The text of a rule file (the shared bounded reader); any failure is a CLI error."""
    from ..errors import RuleSyntaxError
    from ..lang.parser import read_rule_text

    try:
        return read_rule_text(path)
    except RuleSyntaxError as err:  # not UTF-8
        raise click.ClickException(str(err)) from None
    except OSError as err:
        raise click.ClickException(
            f"{path}: cannot read the file: {err.strerror}" if err.strerror else str(err)
        ) from None


def _parse(path: str) -> RuleFile:
    from ..errors import RuleSyntaxError
    from ..lang.parser import parse_rule_file

    try:
        return parse_rule_file(_read(path), path=path)
    except RuleSyntaxError as err:
        raise click.ClickException(f"{err}\n(run `etkb lint {path}` for every error)") from None


def _read_stdin() -> bytes:
    """Standard input, bounded as a rule file is; closed or unreadable, a CLI error."""
    from .linting import Problem, read_stdin

    try:
        return read_stdin()
    except Problem as problem:
        raise click.ClickException(str(problem)) from None


class SettingsProblem(click.ClickException):
    """A pyproject.toml whose settings cannot be used: one line, exit status 2."""

    exit_code = 2


def _codes_option(name: str, text: str) -> Callable[[F], F]:
    return click.option(name, "codes_" + name.strip("-").replace("-", "_"), multiple=True,
                        metavar="CODES", help=text)


@cli.command()
@click.argument("paths", nargs=-1, required=True, type=click.Path())
@click.option("--format", "output", type=click.Choice(["text", "json", "sarif"]),
              default="text", show_default=True,
              help="Findings as text lines, one JSON list, or a SARIF 2.1.0 log.")
@click.option("--json", "as_json", is_flag=True,
              help="Print the findings as JSON (the same as --format json).")
@_codes_option("--select", "Report only these codes or prefixes (W202, W2, E, ALL); "
                           "replaces the settings' select. Comma-separated or repeated.")
@_codes_option("--extend-select", "Report these codes or prefixes as well.")
@_codes_option("--ignore", "Do not report these codes or prefixes.")
@click.option("--coverage", is_flag=True,
              help="Also list every robot/ball condition that no general rule covers (W601).")
@click.option("--stdin-filename", metavar="PATH",
              help="The name to report for `-` (standard input).")
@click.option("--isolated", is_flag=True,
              help="Ignore [tool.etkb.lint] in pyproject.toml.")
@click.option("--fix", is_flag=True,
              help="Apply the fixes that are edits (W206, W302, E204, E301, W401, E103, E501, "
                   "E102) to the files, then report what is left; with `-`, print the "
                   "fixed text.")
def lint(paths: tuple[str, ...], output: str, as_json: bool, codes_select: tuple[str, ...],
         codes_extend_select: tuple[str, ...], codes_ignore: tuple[str, ...], coverage: bool,
         stdin_filename: str | None, isolated: bool, fix: bool) -> None:
    """Check rule files; print `path:line:col: CODE message` for each finding.

    PATHS are rule files, folders (every *.etr under them, recursively, hidden
    folders skipped) or `-` for standard input. Codes: E (errors) and W
    (warnings), documented in docs/language.md. `# noqa` at the end of a line
    hides that line's findings, `# noqa: W202` only that code; settings are read
    from [tool.etkb.lint] in the nearest pyproject.toml (docs/language.md).

    Exit status: 0 when no error is reported (warnings only, or clean), 1 when
    any reported finding is an error, 2 for a bad option or setting.
    """
    from .linting import Problem, run, selection

    try:
        chosen, coverage = selection(isolated=isolated, select=codes_select,
                                     extend_select=codes_extend_select, ignore=codes_ignore,
                                     coverage=coverage)
        status = run(paths, chosen, coverage, echo=click.echo,
                     output="json" if as_json else output, stdin_filename=stdin_filename,
                     fix=fix)
    except Problem as problem:
        if problem.usage:
            raise click.UsageError(str(problem)) from None
        if problem.exit_code == SettingsProblem.exit_code:
            raise SettingsProblem(str(problem)) from None
        raise click.ClickException(str(problem)) from None
    sys.exit(status)


@cli.command()
@click.argument("paths", nargs=-1, required=True, type=click.Path())
@click.option("--check", is_flag=True,
              help="Change nothing; exit 1 and name the files that would change.")
@click.option("--diff", is_flag=True,
              help="Change nothing; print a unified diff of what would change and exit 1 "
                   "if anything would.")
@click.option("--style", type=click.Choice(STYLES), default="paper", show_default=True,
              help="Ties as <u>6-2</u> and × (paper) or [6-2] and x (plain).")
@click.option("--stdin-filename", metavar="PATH",
              help="The name to report for `-` (standard input; the result goes to stdout).")
def fmt(paths: tuple[str, ...], check: bool, diff: bool, style: str,
        stdin_filename: str | None) -> None:
    """Rewrite rule files in canonical form (one space between parts, one blank line at most).

    PATHS are rule files, folders (every *.etr under them) or `-`, which reads
    standard input and prints the canonical text. A file is replaced atomically
    (written beside it, fsynced, then renamed: a kill at any moment leaves the old
    file or the new one), and only after its new text has been parsed back to the
    same rules. A file that cannot be read or formatted is named on standard error
    and left as it was; the others are still formatted.

    Exit status: 0 when done (or, with --check/--diff, when nothing would
    change), 1 when --check or --diff finds a file to change or a file cannot be
    read, parsed or formatted.
    """
    import difflib

    from ..files import rule_files, write_text_atomic

    changed, failed = [], 0
    links: list[str] = []
    found = rule_files(paths, links)
    _say_skipped(links)
    for path in found:
        shown = (stdin_filename or "-") if path == "-" else path
        try:
            if path == "-":
                try:
                    text = _read_stdin().decode("utf-8")
                except UnicodeDecodeError as err:
                    raise click.ClickException(
                        f"{shown}: not UTF-8 text ({err.reason} at byte {err.start})") from None
            else:
                text = _read(path)
            canonical = _canonical(shown, text, style)
            if path == "-" and not (check or diff):
                click.echo(canonical, nl=False)
                continue
            if canonical == text:
                continue
            changed.append(shown)
            if diff:
                click.echo("".join(difflib.unified_diff(
                    text.splitlines(keepends=True), canonical.splitlines(keepends=True),
                    fromfile=f"a/{shown}", tofile=f"b/{shown}")), nl=False)
            elif check:
                click.echo(f"would reformat {shown}")
            else:
                try:
                    write_text_atomic(path, canonical)
                except OSError as err:
                    raise click.ClickException(
                        f"{path}: not formatted, cannot write the file: {err.strerror}"
                        if err.strerror else f"not formatted: {err}") from None
                click.echo(f"reformatted {path}")
        except click.ClickException as err:
            click.echo(f"Error: {err.format_message()}", err=True)
            failed += 1
    if failed or ((check or diff) and changed):
        sys.exit(1)


def _say_skipped(links: list[str]) -> None:
    from .linting import say_skipped

    say_skipped(links, click.echo)


def _canonical(path: str, text: str, style: str) -> str:
    """The canonical text of a rule file, checked to parse back to the same rules."""
    from ..errors import RuleSyntaxError
    from ..lang.parser import parse_rule_file
    from ..lang.printer import canonical_text

    try:
        rule_file = parse_rule_file(text, path=path)
    except RuleSyntaxError as err:
        raise click.ClickException(f"{err}\n(not formatted; run `etkb lint {path}`)") from None
    canonical = canonical_text(rule_file, style)  # type: ignore[arg-type]
    try:
        again = parse_rule_file(canonical, path=path)
    except RuleSyntaxError as err:
        raise click.ClickException(
            f"{path}: not formatted: the canonical text would not parse ({err.message} at "
            f"line {err.line}), so the file is left as it is") from None
    if again.rules != rule_file.rules or again.header != rule_file.header:
        raise click.ClickException(f"{path}: not formatted: the canonical text would not give "
                                   "the same rules back, so the file is left as it is")
    return canonical


@cli.command()
@click.argument("file", type=click.Path(dir_okay=False))
@_format_option("the rules (one line each)")
def show(file: str, output: str, as_json: bool) -> None:
    """Print each rule's condition, trace, ranked tiers of destination homes and count.

    A joint move a<>b is shown in the tiers as the home the ball goes to (the
    robot's home); Goal has no tiers and `"goal": true`.
    """
    from ..lang.printer import format_count, format_trace
    from ..lang.tiers import rule_records

    rule_file = _parse(file)
    records = rule_records(rule_file)
    if as_json or output == "json":
        print_json(records)
        return
    for rule, record in zip(rule_file.rules, records, strict=True):
        head = "rule" if rule.id is None else f"row {rule.id}"
        tiers = " > ".join("{" + ",".join(map(str, t)) + "}" for t in record["tiers"])  # type: ignore[attr-defined]
        count = f"  count {format_count(rule.count, 'plain')}" if rule.count else ""
        occupancy = " contested" if record["contested"] else ""
        occupancy += "".join(f" {k} {' '.join(map(str, record[k]))}"  # type: ignore[call-overload]
                             for k in ("occupied", "free") if record[k])
        click.echo(f"{head} (line {record['line']}): robot {record['robot']} ball "
                   f"{'-'.join(map(str, record['balls']))}{occupancy}: "  # type: ignore[call-overload]
                   f"{format_trace(rule.trace, 'paper')}  tiers {tiers or 'Goal'}{count}")



@cli.command()
@click.argument("file", type=click.Path(dir_okay=False))
@output_option("Write the mirrored file here instead of printing it.")
@click.option("--style", type=click.Choice(STYLES), default="paper", show_default=True,
              help="Ties as <u>6-2</u> and × (paper) or [6-2] and x (plain).")
@click.option("--drop-ids", is_flag=True,
              help="Write the mirrored rules as `rule:` without the source's row numbers.")
def mirror(file: str, out: Path | None, style: str, drop_ids: bool) -> None:
    """Mirror a rule file left to right (1 <-> 4, 2 <-> 3, 5 <-> 8 on 4x4).

    Every home of every condition and trace is mirrored on the field of the file's
    header; rankings, tie groups (in their printed order), counts and comments are
    kept. The output is in canonical form and opens with a comment naming FILE.
    Mirroring the output again gives FILE's rules back (without their row
    numbers after --drop-ids).
    """
    from ..files import atomic_write
    from ..lang.printer import collapse_blank_lines, format_rule_file
    from ..lang.syntax import Comment, RuleFile
    from ..lang.transform import mirror_rule_file

    rule_file = _parse(file)
    try:
        mirrored = mirror_rule_file(rule_file, keep_ids=not drop_ids)
    except ValueError as err:
        raise click.ClickException(f"{file}: {err} (run `etkb lint {file}`)") from None
    note = Comment(f" Mirrored left-right from {file} by `etkb mirror`.")
    mirrored = RuleFile((note, *collapse_blank_lines(mirrored).entries))
    text = format_rule_file(mirrored, style)  # type: ignore[arg-type]
    if out is None:
        click.echo(text, nl=False)
        return
    try:
        atomic_write(out, text)
    except OSError as err:
        raise click.ClickException(
            f"{out}: cannot write the file: {err.strerror}" if err.strerror else str(err)
        ) from None
    click.echo(f"wrote {out}", err=True)


@cli.command("symmetry")
@click.argument("file", type=click.Path(dir_okay=False))
@_format_option("a summary and each disagreeing pair")
@click.option("--all", "show_all", is_flag=True,
              help="In text, list every mirror pair, the exact ones too.")
def symmetry_command(file: str, output: str, as_json: bool, show_all: bool) -> None:
    """How left-right symmetric a rule file is.

    Each condition (robot, ball, occupancy) whose mirror condition also has a rule
    makes a mirror pair; the first rule's trace, mirrored, equals the second's
    `exact`ly, in `ranking` only (same homes in the same order, tie groups or
    blocks aside), or `differ`s. `same tiers` counts the pairs whose ranked tiers
    agree as sets (the order inside a tie aside).
    """
    from ..lang.transform import symmetry

    rule_file = _parse(file)
    try:
        report = symmetry(rule_file)
    except ValueError as err:
        raise click.ClickException(f"{file}: {err} (run `etkb lint {file}`)") from None
    if as_json or output == "json":
        print_json(report.as_dict())
        return
    for p in report.pairs:
        if p.agreement == "exact" and not show_all:
            continue
        record = p.as_dict()
        rows = f"row {p.rule.id}" if p.rule.id is not None else "rule"
        other = f"row {p.other.id}" if p.other.id is not None else "rule"
        click.echo(f"{p.agreement:7} robot {p.condition[0]} ball {p.condition[1]} ({rows}: "
                   f"{record['trace']}) ~ robot {p.mirror[0]} ball {p.mirror[1]} ({other}: "
                   f"{record['mirror_trace']}){'' if p.same_tiers else '  tiers differ'}")
    s = report.summary()
    click.echo(f"{s['pairs']} mirror pairs: {s['exact']} exact, {s['ranking']} same ranking "
               f"(grouping aside), {s['differ']} differ; {s['same_tiers']} with the same tiers; "
               f"{s['unpaired']} condition{'s' * (s['unpaired'] != 1)} whose mirror has no rule")

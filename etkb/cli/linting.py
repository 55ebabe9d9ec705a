"""What ``etkb lint`` does, written once and free of click.

The click command (:func:`etkb.cli.lang.lint`) parses the options and calls :func:`run`.
The entry point (:func:`etkb.cli.main`) calls :func:`run_directly` first: a lint given
nothing but the names of files and folders (``etkb lint FILE ...``, what an editor, a
pre-commit hook or a shell loop runs) is run from here without importing click, which
is most of a short lint's start-up. Anything else goes through click as before: an
option, ``-``, ``--help``, a path click would refuse, a pyproject.toml whose settings
cannot be used, shell completion, a standard stream click would wrap. Both ways print
the same bytes and exit with the same status (a test compares them on many files).

Output goes through an ``echo(text, err=False)`` the caller gives: ``click.echo`` from
the command, :func:`echo` (the same, for the text a lint prints) from here.
"""

from __future__ import annotations

import os
import sys

TYPE_CHECKING = False  # typing.TYPE_CHECKING, without importing typing
if TYPE_CHECKING:
    from collections.abc import Callable, Sequence
    from typing import Any

    from ..lang.selection import Selection

    Echo = Callable[..., None]

__all__ = ["Problem", "selection", "run", "run_directly", "say_skipped", "echo"]


class Problem(Exception):
    """Why the command stops before its end: a message (click says ``Error: ...``) and
    the exit status; ``usage``: a misuse of the options (click adds the usage line)."""

    def __init__(self, message: str, exit_code: int = 1, *, usage: bool = False) -> None:
        super().__init__(message)
        self.exit_code = exit_code
        self.usage = usage


def selection(*, isolated: bool = False, select: Sequence[str] = (),
              extend_select: Sequence[str] = (), ignore: Sequence[str] = (),
              coverage: bool = False) -> tuple[Selection, bool]:
    """The codes to report and whether to run the coverage check: the settings of the
    nearest pyproject.toml (none with ``isolated``) with the options on top.

    A setting that cannot be used is a :class:`Problem` with exit status 2, a bad
    option a usage one; either is raised before anything is printed.
    """
    from ..lang.selection import Settings, SettingsError, find_settings, parse_codes

    try:
        settings = Settings() if isolated else find_settings()
    except SettingsError as err:
        raise Problem(str(err), 2) from None
    try:
        chosen = settings.selection(select=parse_codes(select, "--select"),
                                    extend_select=parse_codes(extend_select, "--extend-select"),
                                    ignore=parse_codes(ignore, "--ignore"))
    except ValueError as err:
        raise Problem(str(err), 2, usage=True) from None
    return chosen, coverage or settings.coverage


def run(paths: Sequence[str], chosen: Selection, coverage: bool, *, echo: Echo,
        output: str = "text", stdin_filename: str | None = None, fix: bool = False) -> int:
    """Lint ``paths`` (files, folders, ``-``), print the findings, return the exit status.

    ``output`` is ``text``, ``json`` or ``sarif``; ``fix`` applies the fixes first (a file
    is replaced, ``-``'s fixed text printed). See the command's help for the rest.
    """
    from ..files import rule_files
    from ..lang.lint import Diagnostic, read_rule_bytes
    from ..lang.selection import lint_selected

    to_stdout = fix and "-" in paths  # the fixed text goes there; the findings to stderr
    if to_stdout and output != "text":
        raise Problem("--fix with `-` prints the fixed text; use --format text", 2,
                      usage=True)
    links: list[str] = []
    files = rule_files(paths, links)
    say_skipped(links, echo)
    diagnostics: list[Diagnostic] = []
    fixed = 0
    for path in files:
        shown = (stdin_filename or "-") if path == "-" else path
        if path == "-":
            data = read_stdin()
        else:
            try:
                data = read_rule_bytes(path)
            except OSError as err:
                reason = ("is a folder" if os.path.isdir(path) else
                          err.strerror or str(err).removeprefix(f"{path}: "))
                diagnostics.append(Diagnostic(path, 1, 1, "E002",
                                              f"cannot read the file: {reason}"))
                continue
        if fix:
            data, count = _fix(data, shown, path, chosen, coverage, echo)
            fixed += count
        diagnostics += lint_selected(data, shown, chosen, coverage=coverage)
    errors = sum(d.severity == "error" for d in diagnostics)
    warnings = len(diagnostics) - errors
    if output == "json":
        _print_json([d.as_dict() for d in diagnostics], echo)
    elif output == "sarif":
        from .. import __version__
        from ..lang.sarif import sarif_log

        _print_json(sarif_log(diagnostics, __version__), echo)
    else:
        for d in diagnostics:
            echo(d.format(), err=to_stdout)
        echo(f"{len(files)} file{'s' * (len(files) != 1)}: {errors} error"
             f"{'s' * (errors != 1)}, {warnings} warning{'s' * (warnings != 1)}"
             + (f"; fixed {fixed}" if fix else ""), err=True)
    if not files:
        echo("no rule files (*.etr) found under the given folders", err=True)
    return 1 if errors else 0


def _print_json(data: object, echo: Echo) -> None:
    """As :func:`etkb.cli.options.print_json`, through ``echo``."""
    import json

    echo(json.dumps(data, indent=2, ensure_ascii=False, default=str))


def say_skipped(links: list[str], echo: Echo) -> None:
    """Name each link a folder search passed over (:func:`etkb.files.rule_files`)."""
    for link in links:
        echo(f"skipped {link}: a link inside a folder is not followed (name it to read it)",
             err=True)


def read_stdin() -> bytes:
    """Standard input, bounded as a rule file is; closed or unreadable, a :class:`Problem`."""
    from ..lang.lint import MAX_FILE_BYTES

    if sys.stdin is None:  # started with standard input closed (`<&-`)
        raise Problem("standard input is closed; give a file, or pipe the rules in")
    try:
        data = sys.stdin.buffer.read(MAX_FILE_BYTES + 1)
    except OSError as err:
        raise Problem(f"standard input: cannot read it: {err.strerror or err}") from None
    if len(data) > MAX_FILE_BYTES:
        raise Problem(f"standard input: larger than {MAX_FILE_BYTES // (1024 * 1024)} MB")
    return data


def _fix(data: bytes, shown: str, path: str, chosen: Selection, coverage: bool, echo: Echo
         ) -> tuple[bytes, int]:
    """Apply the fixes to one file's bytes; a file is replaced whole, `-` is printed."""
    from ..files import write_text_atomic
    from ..lang.fixes import fix_text
    from ..lang.selection import lint_selected

    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return data, 0  # E002: nothing to fix
    new, count = fix_text(text, lambda t: lint_selected(t.encode("utf-8"), shown, chosen,
                                                         coverage=coverage))
    if path == "-":
        echo(new, nl=False)
    elif count:
        try:
            write_text_atomic(path, new)
        except OSError as err:
            raise Problem(f"{path}: cannot write the file: {err.strerror or err}") from None
    return new.encode("utf-8"), count


# -- the direct way ------------------------------------------------------------------


def run_directly(args: Sequence[str]) -> bool:
    """Run ``etkb lint PATH ...`` here when ``args`` (the command line after ``etkb``) is
    one; False, having printed nothing, when it is for click to run.

    Taken only where click would do exactly this: every argument after ``lint`` a name
    (none starting with ``-``: no option, no standard input), each one click's
    ``click.Path()`` accepts (missing, or readable), the settings usable, no shell
    completion asked for, and standard output and error there and not ASCII (which
    click would wrap). A lint run here ends the process (``SystemExit``).
    """
    paths = args[1:]
    if (len(args) < 2 or args[0] != "lint" or any(p.startswith("-") for p in paths)
            or os.environ.get("_ETKB_COMPLETE") or not (_plain(sys.stdout)
                                                        and _plain(sys.stderr))):
        return False
    for path in paths:
        try:
            os.stat(path)
        except OSError:
            continue  # click.Path() passes a missing file on: lint says E002
        except ValueError:
            return False
        if not os.access(path, os.R_OK):
            return False  # click refuses it, as a usage error
    try:
        chosen, coverage = selection()
    except Problem:
        return False  # click says it, as the command does
    try:
        status = run(paths, chosen, coverage, echo=echo)
    except Problem as problem:  # not met without `-` or --fix; said as click says it
        echo(f"Error: {problem}", err=True)
        status = problem.exit_code
    except (EOFError, KeyboardInterrupt):
        echo("", err=True)  # as click does: a blank line closes the terminal's ^C
        echo("Aborted!", err=True)
        status = 1
    sys.exit(status)


def _plain(stream: Any) -> bool:
    """A text stream click's ``echo`` writes to as it is (it wraps an ASCII one)."""
    import codecs

    try:
        return stream is not None and codecs.lookup(stream.encoding).name != "ascii"
    except (AttributeError, LookupError, TypeError):
        return False


def echo(message: str, err: bool = False, nl: bool = True) -> None:
    """``click.echo(message, err=err, nl=nl)`` for text, on a stream :func:`_plain` passed:
    written and flushed as click does; text with an escape character goes to click
    itself, which strips colour codes from a stream that is not a terminal."""
    if "\x1b" in message:
        import click

        click.echo(message, err=err, nl=nl)
        return
    stream = sys.stderr if err else sys.stdout
    if stream is None:
        return
    out = message + "\n" if nl else message
    if out:
        stream.write(out)
    stream.flush()

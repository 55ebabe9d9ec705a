"""What every ``etkb`` command shares: its options, its error wrapper, its progress bars.

One dialect for the whole command line: ``--json`` wherever a program may read
the output, ``--seed`` for every random choice, ``--quiet`` and
``--progress/--no-progress`` for what goes to standard error, and one wrapper
that turns every library error into a message and a non-zero exit.

This module imports only click, so that ``etkb --help`` stays fast; the library
is imported inside each command.
"""

from __future__ import annotations

import errno
import functools
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

import click

__all__ = ["F", "HOME", "situation_options", "parse_homes", "json_option", "seed_option",
           "quiet_option", "progress_option", "out_option", "output_option",
           "MAPPERS", "decider_option", "mapper_option", "rules_option", "kb_option",
           "friendly", "errors", "print_json", "emit", "ClickReporter", "reporter"]

F = TypeVar("F", bound=Callable[..., Any])


def parse_homes(values: tuple[str, ...], option: str = "--occupied") -> tuple[int, ...]:
    """Home numbers from a repeated option, each value one home or several (``6,7``)."""
    out = []
    for value in values:
        for part in str(value).replace(",", " ").split():
            try:
                if not (part.isascii() and part.isdigit()) or len(part) > 9:
                    raise ValueError(part)  # int() also reads "1_0" and "١"
                out.append(int(part))
            except ValueError:
                raise click.BadParameter(f"must be home numbers, actual value: {part!r}",
                                         param_hint=option) from None
    return tuple(out)


def situation_options(f: F) -> F:
    """``--robot``, ``--ball`` and ``--occupied``: one situation, the same on every command."""
    f = click.option("--occupied", multiple=True, metavar="HOMES",
                     help="Occupied homes: repeat the option, or give '6,7'.")(f)
    f = click.option("--ball", type=HOME, required=True, help="The ball's home.")(f)
    return click.option("--robot", type=HOME, required=True, help="The robot's home.")(f)


def json_option(f: F) -> F:
    """``--json``: print one JSON document on stdout instead of text."""
    return click.option("--json", "as_json", is_flag=True,
                        help="Print the result as JSON on stdout (for programs).")(f)


def seed_option(f: F) -> F:
    """``--seed``: the seed of every random choice."""
    return click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
                        help="Seed of every random choice; the same seed, the same result.")(f)


def quiet_option(f: F) -> F:
    """``--quiet``: no progress bars or notes on standard error."""
    return click.option("--quiet", "-q", is_flag=True,
                        help="Print only the result: no progress bars or notes.")(f)


def progress_option(f: F) -> F:
    """``--progress/--no-progress``: progress bars on long runs (only on a terminal)."""
    return click.option("--progress/--no-progress", default=True, show_default=True,
                        help="Show progress bars on long runs (only on a terminal).")(f)


def out_option(default: str | None, what: str) -> Callable[[F], F]:
    """``--out DIR``: the folder a command writes into (``--out`` always names a folder;
    one file is ``-o/--output FILE``, :func:`output_option`)."""
    return click.option("--out", type=click.Path(file_okay=False, path_type=Path),
                        default=None if default is None else Path(default),
                        show_default=default is not None, help=what)


def output_option(what: str, default: str | None = None, *, old_out: bool = False
                  ) -> Callable[[F], F]:
    """``-o/--output FILE``: the one file a command writes (a rule file, a report); the
    command receives it as ``out`` (a :class:`~pathlib.Path`, or None without a default).

    ``old_out``: the command once spelled it ``--out``, still read as a hidden alias so
    that no script breaks (both at once is a usage error).
    """

    def decorate(f: F) -> F:
        @functools.wraps(f)
        def run(*args: Any, **kwargs: Any) -> Any:
            alias = kwargs.pop("out_alias", None)
            if alias is not None:
                if kwargs["out"] is not None:
                    raise click.UsageError("give -o/--output once (--out is its old name)")
                kwargs["out"] = alias
            if kwargs["out"] is None and default is not None:
                kwargs["out"] = Path(default)
            return f(*args, **kwargs)

        shown = f"{what}  [default: {default}]" if default is not None else what
        if old_out:
            run = click.option("--out", "out_alias", hidden=True, default=None,
                               type=click.Path(dir_okay=False, path_type=Path))(run)
        return click.option("-o", "--output", "out", default=None, metavar="FILE",
                            type=click.Path(dir_okay=False, path_type=Path),
                            help=shown)(run)  # type: ignore[return-value]

    return decorate


MAPPERS = ("grid", "mkfc", "fcm", "kmeans", "ward")
"""The mappers of :data:`etkb.match.play.MAPPERS`, spelled here so that ``etkb --help``
imports no library module (a test checks that they agree)."""


def decider_option(choices: tuple[str, ...], help: str, *, several: bool = False
                   ) -> Callable[[F], F]:
    """``--decider`` among ``choices``: one (``decider``, default ``kb``), or with
    ``several`` repeatable (``deciders``, default none: the command's own list)."""
    if several:
        return click.option("--decider", "deciders", type=click.Choice(choices),
                            multiple=True, help=help)
    return click.option("--decider", type=click.Choice(choices), default="kb",
                        show_default=True, help=help)


def mapper_option(help: str) -> Callable[[F], F]:
    """``--mapper``: how positions become place homes (:data:`MAPPERS`)."""
    return click.option("--mapper", type=click.Choice(MAPPERS), default="grid",
                        show_default=True, help=help)


def rules_option(help: str, name: str = "rules", *, several: bool = True
                 ) -> Callable[[F], F]:
    """``--rules FILE``: a rule file that exists (repeatable unless not ``several``),
    given to the command as ``name`` (paths)."""
    return click.option("--rules", name, type=click.Path(exists=True, dir_okay=False,
                                                         path_type=Path),
                        multiple=several, help=help)


def kb_option(help: str, default: str | None = None) -> Callable[[F], F]:
    """``--kb FILE`` as ``kb_path``: a knowledge-base file (a path; ``default``, when
    given, as text, the way the command shows it)."""
    if default is None:
        return click.option("--kb", "kb_path", type=click.Path(dir_okay=False, path_type=Path),
                            default=None, help=help)
    return click.option("--kb", "kb_path", type=click.Path(dir_okay=False), default=default,
                        show_default=True, help=help)


def _message(err: BaseException) -> str:
    if isinstance(err, OSError) and err.strerror:
        where = f"{err.filename}: " if err.filename else ""
        return f"{where}{err.strerror}"
    return str(err)


@contextmanager
def errors() -> Iterator[None]:
    """Library errors, bad values and file errors become a message and exit status 1."""
    from ..errors import EtkbError

    try:
        yield
    except OSError as err:
        if err.filename is None and err.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG):
            # Commands name the files they write; a full disk without a name is the
            # standard output (``> /dev/full``), as etkb.cli.main says it.
            raise click.ClickException(f"cannot write to standard output: "
                                       f"{err.strerror or err}") from None
        raise click.ClickException(_message(err)) from None
    except (EtkbError, ValueError, TypeError) as err:
        raise click.ClickException(_message(err)) from None
    except MemoryError:
        raise click.ClickException("out of memory; the input is too large for this "
                                   "machine") from None
    except RecursionError:
        raise click.ClickException("the input is nested too deeply") from None
    except Exception as err:
        # The library names the file; this is the safety net. A command that never
        # loaded SQLite (``etkb lint``) raised no SQLite error, and does not load it here.
        sqlite3 = sys.modules.get("sqlite3")
        if sqlite3 is None or not isinstance(err, sqlite3.Error):
            raise
        raise click.ClickException(f"SQLite: {err}") from None


class HomeNumber(click.ParamType):
    """A place-home number written in ASCII digits, as the rule language writes it.

    Python's ``int`` also reads ``1_0`` and other scripts' digits (``١``); the rule
    language does not, so neither does the command line.
    """

    name = "home"

    def convert(self, value: Any, param: click.Parameter | None,
                ctx: click.Context | None) -> int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        text = str(value).strip()
        if not (text.isascii() and text.isdigit()) or len(text) > 9:
            self.fail(f"must be a home number (digits 0-9), actual value: {value!r}", param, ctx)
        return int(text)


HOME = HomeNumber()
"""The click type of ``--robot``, ``--ball`` and other home numbers."""


def friendly(f: F) -> F:
    """Decorate a command so that :func:`errors` wraps its whole body."""

    @functools.wraps(f)
    def run(*args: Any, **kwargs: Any) -> Any:
        with errors():
            return f(*args, **kwargs)

    return run  # type: ignore[return-value]


def print_json(data: object) -> None:
    """One JSON document on stdout."""
    import json

    click.echo(json.dumps(data, indent=2, ensure_ascii=False, default=str))


def emit(summary: object, as_json: bool, text: str) -> None:
    """``summary`` as JSON with ``--json``, else the human-readable ``text``."""
    if as_json:
        print_json(summary)
    else:
        click.echo(text)


class ClickReporter:
    """A :class:`etkb.progress.Reporter` drawing click progress bars on standard error.

    Bars appear only on a terminal, so piped output stays clean; notes go to
    ``note`` (standard output unless a command prints JSON there).
    """

    def __init__(self, *, bars: bool = True, notes: bool = True,
                 note: Callable[[str], None] | None = None) -> None:
        self.bars = bars and sys.stderr.isatty()
        self.notes = notes
        self._note = note or (lambda text: click.echo(text))

    @contextmanager
    def bar(self, total: int, label: str) -> Iterator[Callable[[int], None]]:
        with click.progressbar(length=max(total, 1), label=label, file=sys.stderr,
                               hidden=not self.bars or total < 2) as bar:
            yield bar.update

    def say(self, text: str) -> None:
        if self.notes:
            self._note(f"      {text}")


def reporter(progress: bool = True, *, as_json: bool = False, quiet: bool = False
             ) -> ClickReporter:
    """The reporter for a command's ``--progress``, ``--json`` and ``--quiet``."""
    return ClickReporter(bars=progress and not as_json and not quiet,
                         notes=not as_json and not quiet)


class FieldType(click.ParamType):
    """``WxH``: a half field of W homes along the goal line and H rows (``8x6``)."""

    name = "WxH"

    def convert(self, value: Any, param: click.Parameter | None,
                ctx: click.Context | None) -> tuple[int, int]:
        if isinstance(value, tuple):
            return value
        text = str(value).strip().lower()
        parts = text.split("x")
        if len(parts) == 2 and all(p.isascii() and p.isdigit() and len(p) <= 9 for p in parts):
            w, h = int(parts[0]), int(parts[1])
            if w >= 2 and h >= 2:
                return w, h
        self.fail(f"{value!r} is not a field WxH with W and H whole numbers >= 2 (e.g. 8x6)",
                  param, ctx)


def _goals(value: str | None) -> tuple[int, ...] | None:
    if value is None:
        return None
    try:
        return tuple(int(g) for g in value.replace(" ", "").split(",") if g)
    except ValueError:
        raise click.BadParameter(f"{value!r} is not a comma-separated list of homes (e.g. 3,4)",
                                 param_hint="'--goals'") from None


def field_option(default: str = "4x4") -> Callable[[F], F]:
    """``--field WxH`` and ``--goals H1,H2``: the half field, passed on as ``field``.

    The command receives an :class:`etkb.field.Field`; a bad size or goal home is a
    usage error naming the option, never a traceback.
    """

    def decorate(f: F) -> F:
        @functools.wraps(f)
        def run(*args: Any, **kwargs: Any) -> Any:
            from ..field import Field

            size = kwargs.pop("field_size")
            goals = _goals(kwargs.pop("goal_homes"))
            try:
                Field(size[0], size[1])
            except ValueError as err:
                raise click.BadParameter(str(err), param_hint="'--field'") from None
            try:
                kwargs["field"] = Field(size[0], size[1], goals)
            except ValueError as err:
                raise click.BadParameter(str(err), param_hint="'--goals'") from None
            return f(*args, **kwargs)

        run = click.option("--goals", "goal_homes", default=None, metavar="H1,H2",
                           help="The goal homes (numbers of the goal row 1..W); default: the "
                                "middle two of the goal row (one when W is odd).")(run)
        run = click.option("--field", "field_size", type=FieldType(), default=default,
                           show_default=True,
                           help="The half field: W homes along the goal line, H rows.")(run)
        return run  # type: ignore[return-value]

    return decorate


MODES = ("paper", "navigation")
"""The named modes of :data:`etkb.policy.levers.MODES`, spelled here so that ``etkb --help``
imports no library module (a test checks that they agree)."""


class LeverChoice(click.Choice):  # type: ignore[type-arg]
    """The levers a world plays, read from the registry (:mod:`etkb.policy.levers`) the
    first time they are needed (a command's help, a parse), so that a lever registered
    anywhere is offered and ``etkb --help`` imports nothing."""

    def __init__(self, world: str) -> None:
        super().__init__(())
        self.world = world

    @property  # type: ignore[override]
    def choices(self) -> tuple[str, ...]:
        from ..policy.levers import lever_names

        return lever_names(self.world)  # type: ignore[arg-type]

    @choices.setter
    def choices(self, value: object) -> None:
        pass  # the registry is the one list


def mode_options(world: str, deciders: str) -> Callable[[F], F]:
    """``--mode`` and ``--lever`` (repeatable) for ``world`` (``match`` or ``rcss``);
    ``deciders`` says which deciders the levers play for."""
    def decorate(f: F) -> F:
        f = click.option("--lever", "levers", type=LeverChoice(world), multiple=True,
                         help="Play exactly these levers (repeatable; overrides --mode; "
                              f"they play for {deciders}; docs/levers.md says what each "
                              "does).")(f)
        return click.option("--mode", type=click.Choice(MODES), default="paper",
                            show_default=True,
                            help="paper: the paper-faithful reading and carrying out of "
                                 "decisions; navigation: with the levers kept in "
                                 f"docs/levers.md (they play for {deciders}).")(f)
    return decorate


RIVAL_WORDS: dict[str, dict[str, str]] = {
    "match": {"static": "zones", "chasers": "press"},
    "rcss": {"zones": "static", "press": "chasers"},
}
"""The words of one world's line-ups that the other world's ``--rivals`` also takes, for
the line-up of the same kind: standing rivals (the match's ``zones``, the simulator's
``static``) and rivals that run at the ball (``press``, ``chasers``)."""


def rivals_choice(world: str, words: tuple[str, ...]
                  ) -> tuple[click.Choice, Callable[..., Any]]:  # type: ignore[type-arg]
    """The ``--rivals`` type of ``world`` (its own ``words`` and the other world's for the
    same kind of line-up) and the callback that turns the other world's into its own."""
    aliases = RIVAL_WORDS[world]

    def own(ctx: click.Context, param: click.Parameter, value: Any) -> Any:
        if isinstance(value, tuple):
            return tuple(dict.fromkeys(aliases.get(v, v) for v in value))
        return aliases.get(value, value) if value is not None else None

    return click.Choice([*words, *aliases]), own

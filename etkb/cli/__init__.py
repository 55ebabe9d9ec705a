"""The ``etkb`` command line: a thin layer over the library.

Each command parses its arguments, calls one library function and prints.
Library errors become CLI errors (a message and a non-zero exit) only here.
Commands live in one module per area and register themselves on :data:`cli`
(:mod:`etkb.cli.app`), which imports a command's module only when it runs.

This module is the entry point and stays light: ``etkb --version`` answers before
click or any command is imported, ``etkb lint PATH ...`` runs the lint's one definition
(:mod:`etkb.cli.linting`) without click when click would run it alike, and :data:`cli`
is loaded on first use.
"""

from __future__ import annotations

import errno
import os
import sys

TYPE_CHECKING = False  # typing.TYPE_CHECKING, without importing typing (`--version`)
if TYPE_CHECKING:
    from typing import Any

    from .app import cli as cli


def __getattr__(name: str) -> Any:
    if name == "cli":  # the group, with click: loaded when a command module asks for it
        from .app import cli

        return cli
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main() -> None:
    """Console-script entry point: never a traceback, always a message and an exit status.

    Commands turn the errors they expect into messages (:func:`etkb.cli.options.errors`);
    this is the last resort for the ones nobody expected. ``ETKB_TRACEBACK=1`` shows
    the traceback for a bug report.
    """
    if sys.argv[1:] == ["--version"]:  # a question a shell script asks often: no click
        from .. import __version__

        _answer(f"etkb, version {__version__}\n")
        return
    try:
        try:
            if not _lint_directly(sys.argv[1:]):
                from .app import cli

                cli(prog_name="etkb")
        finally:
            _flush_stdout()  # a full disk shows here, not in the interpreter's last flush
    except BrokenPipeError:  # the reader of stdout went away (``etkb kb list | head``)
        _silence_stdout()
        sys.exit(1)
    except MemoryError:
        _say("Error: out of memory; the input is too large for this machine\n")
        sys.exit(1)
    except Exception as err:
        if isinstance(err, OSError) and err.filename is None and err.errno in _FULL:
            # Writing standard output failed (``> /dev/full``, a full disk): commands
            # name the files they write themselves, so this is standard output.
            _silence_stdout()
            _say(f"Error: cannot write to standard output: {err.strerror or err}\n")
            sys.exit(1)
        if os.environ.get("ETKB_TRACEBACK"):
            raise
        _say(f"Error: etkb failed unexpectedly ({type(err).__name__}: {err}). "
             "This is a bug: please report it with the command that caused it "
             "(ETKB_TRACEBACK=1 shows the traceback).\n")
        sys.exit(2)


def _lint_directly(args: list[str]) -> bool:
    """``etkb lint PATH ...`` without click, when click would run it alike (most lints:
    an editor's, a hook's); False for click to run (:func:`etkb.cli.linting.run_directly`)."""
    if args[:1] != ["lint"]:
        return False
    from .linting import run_directly

    return run_directly(args)


_FULL = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG}
"""What writing standard output can fail with, short of a bug: no room left."""


def _answer(text: str) -> None:
    """Print ``text`` as click would, a full or closed standard output said in one line."""
    try:
        if sys.stdout is not None:
            sys.stdout.write(text)
            sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
        sys.exit(1)
    except OSError as err:
        _silence_stdout()
        _say(f"Error: cannot write to standard output: {err.strerror or err}\n")
        sys.exit(1)


def _flush_stdout() -> None:
    if sys.stdout is not None and not sys.stdout.closed:  # `etkb lsp` closes it on exit
        sys.stdout.flush()


def _silence_stdout() -> None:
    """Point standard output at /dev/null, so that what is still buffered goes nowhere
    instead of failing again when the interpreter exits."""
    if sys.stdout is None:
        return
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def _say(text: str) -> None:
    """Write to standard error, which may itself be closed or full: then say nothing."""
    try:
        if sys.stderr is not None:
            sys.stderr.write(text)
            sys.stderr.flush()
    except (OSError, ValueError):
        pass

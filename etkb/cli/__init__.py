"""The ``etkb`` command line: a thin layer over the library.

Each command parses its arguments, calls one library function and prints.
Library errors become CLI errors (a message and a non-zero exit) only here.
Commands live in one module per area and register themselves on :data:`cli`.
"""

from __future__ import annotations

import errno
import os
import sys

import click

from .. import __version__


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="etkb")
def cli() -> None:
    """etkb: eligibility-trace navigation knowledge bases for soccer robots.

    Learn navigation traces on a half field of place homes, write them as rule
    files in the paper's trace notation, lint and format those files, keep them
    in an SQLite knowledge base, and decide moves under obstacles.
    """


def _register() -> None:
    # Importing a command module registers its commands on ``cli``.
    from . import football, kb, lang, learn, lsp, match, pipeline, rcss  # noqa: F401


_register()


def main() -> None:
    """Console-script entry point: never a traceback, always a message and an exit status.

    Commands turn the errors they expect into messages (:func:`etkb.cli.options.errors`);
    this is the last resort for the ones nobody expected. ``ETKB_TRACEBACK=1`` shows
    the traceback for a bug report.
    """
    try:
        try:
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


_FULL = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG}
"""What writing standard output can fail with, short of a bug: no room left."""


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

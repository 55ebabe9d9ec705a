"""The ``etkb`` command line: a thin layer over the library.

Each command parses its arguments, calls one library function and prints.
Library errors become CLI errors (a message and a non-zero exit) only here.
Commands live in one module per area and register themselves on :data:`cli`.
"""

from __future__ import annotations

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
        cli(prog_name="etkb")
    except BrokenPipeError:  # the reader of stdout went away (``etkb kb list | head``)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(1)
    except MemoryError:
        sys.stderr.write("Error: out of memory; the input is too large for this machine\n")
        sys.exit(1)
    except Exception as err:
        if os.environ.get("ETKB_TRACEBACK"):
            raise
        sys.stderr.write(f"Error: etkb failed unexpectedly ({type(err).__name__}: {err}). "
                         "This is a bug: please report it with the command that caused it "
                         "(ETKB_TRACEBACK=1 shows the traceback).\n")
        sys.exit(2)

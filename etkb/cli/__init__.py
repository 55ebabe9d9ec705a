"""The ``etkb`` command line: a thin layer over the library.

Each command parses its arguments, calls one library function and prints.
Library errors become CLI errors (a message and a non-zero exit) only here.
Commands live in one module per area and register themselves on :data:`cli`.
"""

from __future__ import annotations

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
    from . import kb, lang, learn, lsp, match, pipeline, rcss  # noqa: F401


_register()


def main() -> None:
    """Console-script entry point."""
    cli(prog_name="etkb")

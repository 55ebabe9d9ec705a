"""The ``etkb`` group: every command, its module imported only when the command runs.

``etkb lint`` imports the rule-file commands and nothing of learning, matches or the
simulators; ``etkb --help`` (and anything that lists the commands) imports them all.
:data:`COMMANDS` says which module registers each command (a test checks it).
"""

from __future__ import annotations

import importlib

import click

from .. import __version__

__all__ = ["cli", "COMMANDS"]

COMMANDS = {
    "decide": "kb", "explain": "kb", "kb": "kb",
    "fmt": "lang", "lint": "lang", "mirror": "lang", "show": "lang", "symmetry": "lang",
    "football": "football", "learn": "learn", "lsp": "lsp", "match": "match",
    "rcss": "rcss", "reproduce": "pipeline", "studio": "studio",
}
"""Each command's module in :mod:`etkb.cli`."""


class LazyGroup(click.Group):
    """A group that imports a command's module when the command is asked for (click's
    own recipe for lazy subcommands)."""

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        module = COMMANDS.get(cmd_name)
        if module is not None and cmd_name not in self.commands:
            importlib.import_module(f"{__package__}.{module}")  # registers itself here
        return super().get_command(ctx, cmd_name)

    def list_commands(self, ctx: click.Context) -> list[str]:
        load_all()
        return super().list_commands(ctx)


@click.group(cls=LazyGroup,
             context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="etkb")
def cli() -> None:
    """etkb: eligibility-trace navigation knowledge bases for soccer robots.

    Learn navigation traces on a half field of place homes, write them as rule
    files in the paper's trace notation, lint and format those files, keep them
    in an SQLite knowledge base, and decide moves under obstacles.
    """


def load_all() -> None:
    """Import every command module (each registers its commands on :data:`cli`)."""
    for module in sorted(set(COMMANDS.values())):
        importlib.import_module(f"{__package__}.{module}")

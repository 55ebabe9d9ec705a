"""``etkb lsp``: the language server for rule files, over standard input and output."""

from __future__ import annotations

import click

from . import cli


@cli.command()
@click.option("--stdio", is_flag=True,
              help="Talk over standard input and output (the default and only transport; "
                   "accepted because editors pass it).")
@click.option("--style", type=click.Choice(["paper", "plain"]), default="paper",
              show_default=True, help="How formatting prints ties: <u>6-2</u> and × (paper) "
                                      "or [6-2] and x (plain).")
def lsp(stdio: bool, style: str) -> None:
    """Run the language server for rule files (.etr) over stdio.

    An editor starts it and sends it the files it opens: it answers with the
    linter's diagnostics on open and change, formats to canonical form, shows a
    rule's ranked tiers, move and count on hover, offers the linter's fixes as
    quick fixes and lists the rules as document symbols. Needs the `lsp` extra
    (`pip install 'etkb[lsp]'`); docs/editors.md sets it up in VS Code and Neovim.
    """
    try:
        from ..lsp.server import serve
    except ImportError as err:
        raise click.ClickException(
            f"the language server needs pygls ({err}); install it with: pip install 'etkb[lsp]'"
        ) from None
    serve(style)

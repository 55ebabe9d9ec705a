"""``etkb studio``: the rule studio, a local page to edit rules and see them decide."""

from __future__ import annotations

import errno
import importlib.util
import signal
from pathlib import Path

import click

from . import cli
from .options import errors


def _stop(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


@cli.command()
@click.option("--rules", "rules_path", type=click.Path(exists=True, dir_okay=False,
                                                        path_type=Path),
              help="The rule file to open (default: the paper's Tables 2-17). The studio "
                   "never writes it: copy the edited text out of the editor to keep it.")
@click.option("--port", type=click.IntRange(0, 65535), default=8765, show_default=True,
              help="The port on 127.0.0.1 to serve on (0: any free port).")
@click.option("--no-browser", is_flag=True, help="Print the address; open no browser.")
def studio(rules_path: Path | None, port: int, no_browser: bool) -> None:
    """Edit a rule file beside the field, and see the engine decide from it.

    Serves a page on 127.0.0.1 only: the rules in an editor linted as you type by
    `etkb lsp`, the field drawn beside it. A click on a home sets the robot, the
    ball or an occupied home, and the decision for the text as edited appears with
    its rule, its trace and its explanation. Ctrl-C stops it. The editor is built
    from npm by `make studio`; the language server needs the `lsp` extra
    (`pip install 'etkb[lsp]'`). docs/studio.md shows it.
    """
    from ..lang.paper import paper_rules_path
    from ..lang.parser import read_rule_text
    from ..studio.server import BUILD_HINT, StudioServer, bundle_path

    if not bundle_path().is_file():
        raise click.ClickException(BUILD_HINT)
    if importlib.util.find_spec("pygls") is None:
        raise click.ClickException("the studio's language server needs pygls; install it "
                                   "with: pip install 'etkb[lsp]'")
    path = (rules_path or paper_rules_path()).resolve()
    with errors():
        text = read_rule_text(path)
    try:
        server = StudioServer(text, path.as_uri(), path.name, port)
    except OSError as err:
        if err.errno == errno.EADDRINUSE:
            raise click.ClickException(f"port {port} on 127.0.0.1 is in use; choose another "
                                       "with --port N (0: any free port)") from None
        raise click.ClickException(f"cannot serve on 127.0.0.1:{port}: {err.strerror}"
                                   ) from None
    click.echo(f"etkb studio: {server.url} (editing {path.name}; Ctrl-C stops it)")
    if not no_browser:
        import webbrowser

        webbrowser.open(server.url)
    signal.signal(signal.SIGTERM, _stop)  # a service manager's stop ends the servers too
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.close()

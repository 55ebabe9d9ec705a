"""Start-up: `etkb --version` imports nothing but etkb's version, `etkb lint` only the
rule-file commands (and no Lark for a canonical file), and the lazy command table is
true."""

from __future__ import annotations

import subprocess
import sys

from etkb import __version__
from etkb.lang.paper import paper_rules_path

PROBE = """
import sys
sys.argv = ["etkb", *{args!r}]
from etkb.cli import main
try:
    main()
except SystemExit:
    pass
sys.stdout.flush()
sys.stderr.write(" ".join(sorted(sys.modules)))
"""


def _modules(*args: str) -> tuple[str, set[str]]:
    run = subprocess.run([sys.executable, "-c", PROBE.format(args=list(args))],
                         capture_output=True, text=True, timeout=120)
    return run.stdout, set(run.stderr.split())


def test_version_answers_without_click_or_any_command():
    out, modules = _modules("--version")
    assert out == f"etkb, version {__version__}\n"
    assert not {"click", "typing", "etkb.cli.app", "etkb.lang"} & modules


def test_version_says_what_click_says():
    from click.testing import CliRunner

    from etkb.cli import cli

    assert CliRunner().invoke(cli, ["--version"]).output == f"etkb, version {__version__}\n"


def test_lint_of_a_canonical_file_imports_neither_click_nor_lark_nor_other_commands():
    out, modules = _modules("lint", str(paper_rules_path()))
    assert "W202" in out
    heavy = {"click", "lark", "numpy", "numba", "scipy", "networkx", "matplotlib", "pygls"}
    assert not heavy & {m.split(".")[0] for m in modules}
    assert not {"etkb.cli.learn", "etkb.cli.match", "etkb.cli.kb", "etkb.cli.rcss",
                "etkb.cli.football", "etkb.cli.pipeline", "etkb.cli.lsp"} & modules


def test_lint_loads_nothing_of_writing_sqlite_json_or_pictures():
    """What a lint that writes nothing does not use stays unloaded: the atomic writer's
    temporary files, SQLite (the error wrapper's safety net), JSON (``--json``) and the
    field's pictures."""
    _, modules = _modules("lint", str(paper_rules_path()))
    assert "etkb.lang.lint" in modules
    assert not {"tempfile", "shutil", "sqlite3", "json", "html", "etkb.pictures"} & modules


def test_the_error_wrapper_still_turns_a_sqlite_error_into_a_message():
    import sqlite3

    import click
    import pytest

    from etkb.cli.options import errors

    with pytest.raises(click.ClickException, match="^SQLite: disk I/O error$"):
        with errors():
            raise sqlite3.OperationalError("disk I/O error")
    with pytest.raises(KeyError):  # not a SQLite error: not the wrapper's
        with errors():
            raise KeyError("x")


def test_a_line_that_is_not_canonical_still_goes_to_the_grammar(tmp_path):
    path = tmp_path / "r.etr"
    path.write_text("row 3:  robot 1 ball 12 -> [6-2]-5 count 2x1=2\n")  # plain, spaced
    out, modules = _modules("lint", str(path))
    assert "lark" in {m.split(".")[0] for m in modules}


def test_every_command_is_in_the_lazy_table_under_its_module():
    from etkb.cli import cli
    from etkb.cli.app import COMMANDS, load_all

    load_all()
    assert set(cli.commands) == set(COMMANDS)
    for name, command in cli.commands.items():
        assert command.callback.__module__ == f"etkb.cli.{COMMANDS[name]}", name

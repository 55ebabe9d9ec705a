"""Every command explains itself, and the CLI's own copies of the library's names agree."""

import click
import pytest

from etkb.cli import cli
from etkb.cli.app import load_all


def _commands(group: click.Group, prefix: tuple[str, ...] = ()):
    for name, command in sorted(group.commands.items()):
        yield prefix + (name,), command
        if isinstance(command, click.Group):
            yield from _commands(command, prefix + (name,))


load_all()  # the group registers a command when it is first asked for: ask for them all
COMMANDS = list(_commands(cli))


@pytest.mark.parametrize("path, command", COMMANDS, ids=[" ".join(p) for p, _ in COMMANDS])
def test_every_command_and_option_has_help(runner, path, command):
    assert (command.help or "").strip(), f"etkb {' '.join(path)} has no help text"
    for param in command.params:
        if isinstance(param, click.Option) and not param.hidden:
            assert param.help, f"etkb {' '.join(path)} {param.opts[0]} has no help text"
    result = runner.invoke(cli, [*path, "--help"])
    assert result.exit_code == 0 and "Usage:" in result.output


def test_the_cli_names_the_library_s_choices():
    """The CLI spells some choices out so that `etkb --help` imports no library module."""
    from etkb.cli import kb, lang, learn, match
    from etkb.kb.store import DEFAULT_KB
    from etkb.lang.printer import STYLES
    from etkb.learner.studies.experiments import CONFIGS
    from etkb.match import play

    assert kb.DEFAULT_KB == DEFAULT_KB and lang.STYLES == STYLES
    assert set(learn._CONFIGS) == set(CONFIGS)
    from etkb.learner.algorithm import agents
    from etkb.learner.studies import backend, experiments, obstacles, sweep
    assert (learn.MAX_EPISODES, learn.MAX_STEPS) == (agents.MAX_EPISODES, agents.MAX_STEPS)
    assert (learn.MAX_SEEDS, learn.MAX_RUNS) == (experiments.MAX_SEEDS, sweep.MAX_RUNS)
    assert (learn.MAX_LAYOUTS, learn.MAX_WORKERS) == (obstacles.MAX_LAYOUTS, backend.MAX_WORKERS)
    assert match.KINDS == play.KINDS
    assert match.DECIDERS == play.DECIDERS
    from etkb.match import compare
    assert (match.MAX_MATCHES, match.MAX_WORKERS) == (compare.MAX_MATCHES, compare.MAX_WORKERS)
    assert set(match.SCENARIOS) == set(play.SCENARIOS)
    from etkb.match import learn as play_learning
    assert set(learn._PLAY_RIVALS) == set(play.SCENARIOS)
    assert learn.MAX_PLAY_EPISODES == play_learning.MAX_EPISODES
    assert learn._PLAY_MARK == play_learning.PLAY_MARK
    from etkb.match import metric
    assert learn._METRIC_MARK == metric.METRIC_MARK
    from etkb.cli import options
    from etkb.policy import levers

    assert options.MODES == tuple(levers.MODES)
    assert options.MAPPERS == play.MAPPERS
    from etkb.cli import football, rcss
    from etkb.football import deciders as football_deciders
    from etkb.rcss import deciders as rcss_deciders

    assert rcss.DECIDERS == rcss_deciders.DECIDERS
    assert football.DECIDERS == football_deciders.DECIDERS


def test_help_imports_no_library_module():
    """`etkb --help` pays only for click: the library loads inside each command."""
    import subprocess
    import sys

    code = ("import sys; from etkb.cli import cli; "
            "heavy = {'numpy', 'lark', 'sqlite_utils', 'networkx', 'matplotlib', 'numba'}; "
            "print(sorted(heavy & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"

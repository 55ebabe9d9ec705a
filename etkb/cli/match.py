"""``etkb match`` and ``etkb match compare``: play a match and watch it; measure it."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from . import cli, options
from .options import (
    decider_option,
    errors,
    field_option,
    json_option,
    kb_option,
    mapper_option,
    out_option,
    print_json,
    rules_option,
)

if TYPE_CHECKING:
    from ..field import Field
    from ..match.sim import MatchConfig

__all__ = ["match", "match_compare"]

# The choices of etkb.match.play, named here so that `etkb --help` need not import the
# match (a test checks that they agree).
KINDS = ("kb", "engine", "straight", "random")
DECIDERS = (*KINDS, "heuristic")
SCENARIOS = ("mixed", "press", "zones")
MAX_TICKS = 36_000
"""The longest match (:data:`etkb.match.sim.MAX_TICKS`)."""
MAX_MATCHES = 100_000
"""The most matches of a comparison (:data:`etkb.match.compare.MAX_MATCHES`)."""
MAX_WORKERS = 256
"""The most worker processes of a comparison (:data:`etkb.match.compare.MAX_WORKERS`)."""


def _config(ticks: int, scenario: str, teammates: int, field: Field, mode: str = "paper",
            levers: tuple[str, ...] = ()) -> MatchConfig:
    from ..match.navigation import navigation_mode
    from ..match.play import SCENARIOS as LINE_UPS
    from ..match.play import match_pitch
    from ..match.sim import MatchConfig

    try:
        nav = navigation_mode(mode, levers or None)
        return MatchConfig(ticks=ticks, rivals=LINE_UPS[scenario], teammates=teammates,
                           pitch=match_pitch(field), navigation=nav)
    except ValueError as err:
        raise click.ClickException(str(err)) from None


def _rules(rules: tuple[Path, ...]) -> Path | tuple[Path, ...] | None:
    """``--rules`` as :mod:`etkb.match.play` takes it: none, one file, or several."""
    return None if not rules else rules[0] if len(rules) == 1 else rules


_RIVALS = options.rivals_choice("match", SCENARIOS)
mode_options = options.mode_options("match", "the kb, engine and heuristic deciders")


def _field_words(config: MatchConfig) -> str:
    """``, field 10x7 (goal homes 5 6, goal mouth 13.6 m)``; nothing on the paper's field."""
    from ..field import DEFAULT_FIELD

    pitch = config.pitch
    if pitch.grid == DEFAULT_FIELD:
        return ""
    g = pitch.grid
    return (f", field {g.width}x{g.height} (goal homes {' '.join(map(str, g.goals))}, "
            f"goal mouth {pitch.goal_width:g} m)")



def _bar(length: int, label: str, show: bool) -> Any:
    # Only on a terminal: piped output stays clean.
    return click.progressbar(length=length, label=label, file=sys.stderr,
                             hidden=not show or length < 2 or not sys.stderr.isatty())


@cli.group(invoke_without_command=True)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of the match: the same seed plays the same match.")
@out_option("out/match", "Folder for match.json (every tick), replay.html (the page) and "
                         "figure5.png (one tick).")
@click.option("--ticks", type=click.IntRange(1, MAX_TICKS), default=600, show_default=True,
              help="Length of the match in ticks (100 ms each; at most 36,000, an hour).")
@decider_option(DECIDERS, "How our robots decide: kb (rules + learning on a miss), engine "
                          "(rules only), straight, random, heuristic (the straight runner "
                          "with the --mode's or --lever's levers).")
@click.option("--rivals", "scenario", type=_RIVALS[0], callback=_RIVALS[1], default="mixed",
              show_default=True,
              help="The rivals' line-up (see docs/match.md); static is zones and chasers is "
                   "press, as etkb rcss play names them.")
@click.option("--teammates", type=click.IntRange(0, 4), default=1, show_default=True,
              help="Robots of ours besides the striker.")
@rules_option("Rule file to decide with (repeatable: the files of one field, read in "
              "order; default: the paper's Tables 2-17).")
@kb_option("Knowledge base file to decide from and grow (created from --rules if "
           "missing; default: a fresh one in the output folder).")
@mapper_option("Positions to place homes: the fixed grid, or a clustering method fitted "
               "on 1,000 synthetic field positions (mkfc is the paper's).")
@field_option()
@mode_options
@json_option
@click.pass_context
def match(ctx: click.Context, seed: int, out: Path, ticks: int, decider: str, scenario: str,
          teammates: int, rules: tuple[Path, ...], kb_path: Path | None, mapper: str,
          field: Field,
          mode: str, levers: tuple[str, ...], as_json: bool) -> None:
    """Play a seeded match on the half field and write its replay page and log.

    Our robots map their positions to place homes every tick and decide with the
    knowledge base (learning a rule on a miss); the rivals follow the behaviours of
    the chosen line-up. Open OUT/replay.html in a browser to watch it. On a field
    other than the paper's 4x4 (--field) the rules default to those learned for it
    (etkb learn rules --field); a rule file or knowledge base of another field is
    refused.
    """
    if ctx.invoked_subcommand is not None:
        return
    from ..errors import OutputConflictError
    from ..files import OutputFolder, claim, discard
    from ..match.figure5 import draw_tick, telling_tick
    from ..match.play import make_mapper, play_match, write_match
    from ..match.sim import ENDINGS

    config = _config(ticks, scenario, teammates, field, mode, levers)
    with errors(), OutputFolder(out):
        if decider == "kb" and kb_path is None:
            kb_path = out / "kb.sqlite"
            try:
                # A fresh knowledge base each run, so the match is reproducible; only
                # one etkb made here is replaced, never one the user grew with --kb.
                discard(kb_path)
            except OutputConflictError:
                raise click.ClickException(
                    f"{kb_path}: a knowledge base etkb did not create in {out}; match never "
                    f"replaces it (grow it with --kb {kb_path}, or choose another --out)"
                ) from None
            claim(kb_path)
        mapping = make_mapper(mapper, config=config, seed=seed)
        with _bar(ticks, "playing", not as_json) as bar:
            run = play_match(seed, decider=decider, config=config, rules=_rules(rules),
                             kb_path=kb_path,
                             mapper=mapping, progress=bar.update)
        paths = write_match(out, run, title=f"etkb match ({scenario})")
        assert run.log is not None
        paths["picture"] = draw_tick(run.log, telling_tick(run.log), out / "figure5.png")
    summary = run.summary()
    if as_json:
        print_json({"summary": summary, "scenario": scenario,
                    "field": f"{field.width}x{field.height}", "goals": list(field.goals),
                    "files": {k: str(p) for k, p in paths.items()}})
        return
    r = run.result
    click.echo(f"seed {seed}, {ticks} ticks, decider {decider}, rivals {scenario} "
               f"({', '.join(config.rivals)}), teammates {teammates}, mapper {mapper}"
               f"{_field_words(config)}, mode {config.navigation.mode}"
               + (f" ({', '.join(sorted(config.navigation.levers))})"
                  if config.navigation.mode == "custom" else ""))
    click.echo(f"goals: {r.goals} in {r.attacks} attacks (goal rate {r.goal_rate:.3f})")
    click.echo("attacks ended by: " + ", ".join(f"{e} {r.endings[e]}" for e in ENDINGS
                                                if r.endings[e]))
    click.echo(f"collisions with occupied homes: {r.collisions}; decisions: {r.decisions}, "
               f"with no legal move: {r.holds}")
    if run.kb_rules_before is not None:
        click.echo(f"knowledge base: {r.hits} hits, {r.misses} misses ({r.loops} of them "
                   f"loops); grew from {run.kb_rules_before} to {run.kb_rules_after} rules")
        if r.offball_loops or r.offball_waits:
            click.echo(f"loops off the ball: {r.offball_loops} (no misses); decisions that "
                       f"waited to break one: {r.offball_waits}")
        for e in run.learned:
            what = (f"knowledge-base rule {e['rule_id']}: {e['rule']}" if e["rule"]
                    else e["detail"])
            why = e["reason"]
            if e.get("loop"):
                why += " of robot/ball " + " ".join(f"{r}/{b}" for r, b in e["loop"])
            occupied = " ".join(map(str, e["occupied"])) or "none"
            click.echo(f"  miss ({why}) robot {e['robot']} ball {e['ball']} occupied "
                       f"{occupied}: {e['outcome']}: {what}")
    click.echo(f"replay: {paths['replay']}")
    click.echo(f"log:    {paths['log']}")
    click.echo(f"still:  {paths['picture']} (tick {telling_tick(run.log)})")


@match.command("compare")
@click.option("--matches", type=click.IntRange(1, MAX_MATCHES), default=1000, show_default=True,
              help="Seeded matches per decider and line-up (at most 100,000).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Match k plays seed SEED + k.")
@click.option("--ticks", type=click.IntRange(1, MAX_TICKS), default=200, show_default=True,
              help="Length of each match in ticks (at most 36,000).")
@click.option("--rivals", "scenarios", type=_RIVALS[0], callback=_RIVALS[1], multiple=True,
              help="Line-up(s) to play against (repeatable; default: all; static is zones "
                   "and chasers is press).")
@decider_option(DECIDERS, "Decider kind(s) to compare (repeatable; default: the paper's "
                          "kb, engine, straight and random).", several=True)
@click.option("--teammates", type=click.IntRange(0, 4), default=0, show_default=True,
              help="Robots of ours besides the striker.")
@rules_option("Rule file for kb and engine (repeatable: the files of one field, read "
              "in order; default: the paper's Tables 2-17).")
@click.option("--workers", type=click.IntRange(1, MAX_WORKERS), default=None,
              help="Worker processes (default: one per decider, at most the CPUs; at most "
                   "256).")
@out_option(None, "Also write comparison.json and comparison.md into this folder.")
@click.option("--loops/--no-loops", default=True, show_default=True,
              help="Whether kb counts a loop of its traces within an attack as a miss and "
                   "learns on it (--no-loops: only where no rule applies).")
@field_option()
@mode_options
@json_option
def match_compare(matches: int, seed: int, ticks: int, scenarios: tuple[str, ...],
                  deciders: tuple[str, ...], teammates: int, rules: tuple[Path, ...],
                  workers: int | None, out: Path | None, loops: bool, field: Field,
                  mode: str, levers: tuple[str, ...], as_json: bool) -> None:
    """Compare the knowledge base with the baselines over many seeded matches.

    Every decider plays the same matches; the table gives goal rate, ticks to goal,
    collisions with occupied homes and knowledge-base hits and misses.
    """
    from ..match.compare import Comparison, compare_all, comparison_markdown, write_comparison

    names = scenarios or tuple(sorted(SCENARIOS))
    kinds = deciders or KINDS
    results: list[Comparison] = []
    with errors():
        with _bar(matches * len(kinds) * len(names), "matches", not as_json) as bar:
            # Every line-up's matches in one pool of workers.
            results = compare_all(matches, [(name, _config(ticks, name, teammates, field,
                                                           mode, levers)) for name in names],
                                  seed=seed, deciders=kinds, rules=_rules(rules),
                                  workers=workers, progress=bar.update, loops=loops)
    command = (f"etkb match compare --matches {matches} --seed {seed} --ticks {ticks}"
               + "".join(f" --rivals {n}" for n in scenarios)
               + "".join(f" --decider {k}" for k in deciders)
               + (f" --teammates {teammates}" if teammates else "")
               + "".join(f" --rules {r}" for r in rules)
               + ("" if loops else " --no-loops")
               + field.option_words()
               + (f" --mode {mode}" if mode != "paper" and not levers else "")
               + "".join(f" --lever {lv}" for lv in levers))
    md = comparison_markdown(results, command)
    if out is not None:
        with errors():
            write_comparison(out, results, command)
    if as_json:
        print_json({"command": command, "comparisons": [c.as_dict() for c in results]})
    else:
        click.echo(md)

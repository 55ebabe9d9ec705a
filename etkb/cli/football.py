"""``etkb football play`` and ``etkb football compare``: the knowledge base in Google Research
Football."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import click

from . import cli
from .options import (
    decider_option,
    errors,
    json_option,
    mode_options,
    out_option,
    print_json,
    quiet_option,
    reporter,
    rules_option,
    seed_option,
)

__all__ = ["football", "football_play", "football_compare"]

DECIDERS = ("kb", "engine", "heuristic", "scripted", "random", "builtin")


@cli.group()
def football() -> None:
    """Play Google Research Football's scenarios (the optional extra etkb[football]).

    `pip install 'etkb[football]'` compiles the game (docs/football.md lists the
    Debian packages its build needs). Our player is the one the game lets us
    control; the knowledge base reads the attacked half as its place homes.
    """


def _options(f: Any) -> Any:
    for option in reversed([
        click.option("--scenario", default="academy_empty_goal_close", show_default=True,
                     help="The game's scenario: academy_empty_goal_close, "
                          "academy_run_to_score_with_keeper, academy_pass_and_shoot_with_keeper, "
                          "academy_3_vs_1_with_keeper, academy_counterattack_easy, ... or "
                          "11_vs_11_easy_stochastic (goal difference per game)."),
        click.option("--episodes", type=click.IntRange(min=1), default=10, show_default=True,
                     help="Episodes to play, each seeded from --seed."),
        mode_options("football", "the kb, engine, heuristic and scripted deciders"),
        rules_option("Rule files of the kb and engine deciders (default: the paper's "
                     "Tables 2-17); their field header sets the place homes."),
        seed_option,
        out_option("out/football",
                   "Folder for results.json, results.md, the kb's knowledge base and the "
                   "replay pages. Only files etkb wrote there are ever replaced."),
        click.option("--replays", type=click.IntRange(min=0), default=3, show_default=True,
                     help="Write the replay page of the first N episodes of each decider."),
        click.option("--dump", "dumps", type=click.IntRange(min=0), default=0,
                     show_default=True,
                     help="Write the game's own dump of the first N episodes of each decider "
                          "(dumps/DECIDER-NNNN.dump: the game's trace, read by gfootball's "
                          "replay tools)."),
        json_option, quiet_option,
    ]):
        f = option(f)
    return f


@football.command("play")
@decider_option(DECIDERS, "kb: the knowledge base, learning on a miss; engine: the rules "
                          "only; heuristic: straight at the ball and the goal, with the same "
                          "levers; scripted: run at the ball, dribble at the goal, shoot "
                          "inside 0.3 of it; random: a random legal move of the homes; "
                          "builtin: the game's own AI.")
@_options
def football_play(decider: str, **kw: Any) -> None:
    """Play seeded episodes of a scenario with one decider and write the results.

    Prints goals per episode with a 95% interval, how the episodes ended (goal, keeper,
    lost, out, foul, conceded, time), the median steps to a goal, collisions with
    occupied homes, decisions per step and their time (JSON with --json).
    """
    with errors():
        _run((decider,), **kw)


@football.command("compare")
@decider_option(DECIDERS, "Deciders to play, side by side on the same seeds (repeatable; "
                          "default: kb, heuristic, scripted, builtin).", several=True)
@_options
def football_compare(deciders: tuple[str, ...], **kw: Any) -> None:
    """Play several deciders on the same seeded episodes, in one run, and compare them."""
    with errors():
        _run(deciders or ("kb", "heuristic", "scripted", "builtin"), **kw)


def _run(deciders: tuple[str, ...], *, scenario: str, episodes: int, mode: str,
         levers: tuple[str, ...], rules: tuple[Path, ...], seed: int, out: Path, replays: int,
         dumps: int, as_json: bool, quiet: bool) -> None:
    from ..files import OutputFolder
    from ..football.deciders import run_pitch
    from ..football.game import load
    from ..football.play import Run, play, run_dict
    from ..football.results import replay_log, replay_page, results_markdown

    load()  # the extra missing: one line, before anything is written
    runs = [Run(scenario=scenario, episodes=episodes, decider=d, mode=mode,
                levers=levers or None, seed=seed, rules=tuple(str(r) for r in rules))
            for d in deciders]
    rep = reporter(True, as_json=as_json, quiet=quiet)
    t0 = time.monotonic()
    with OutputFolder(out) as outdir:
        names = ["results.json", "results.md"] + [
            f"replays/{d}-{i + 1:04d}.html" for d in deciders for i in range(min(replays,
                                                                                 episodes))
        ] + [f"dumps/{d}-{i + 1:04d}.dump" for d in deciders for i in range(min(dumps, episodes))]
        outdir.check_all(out / n for n in names)
        kb_path = outdir.claim(out / "kb.sqlite") if "kb" in deciders else None
        summaries = []
        for run in runs:
            pitch = run_pitch(run)

            def on_episode(ep: Any, records: list[dict[str, Any]] | None,
                           run: Any = run, pitch: Any = pitch) -> None:
                if records:
                    log = replay_log(records, pitch=pitch, scenario=run.scenario,
                                     decider=run.decider, seed=ep.seed, episode=ep.episode,
                                     ending=ep.ending)
                    outdir.write(f"replays/{run.decider}-{ep.episode + 1:04d}.html",
                                 replay_page(log, title=f"etkb football · {run.decider}"))

            def on_dump(ep: Any, data: bytes, run: Any = run) -> None:
                outdir.write(f"dumps/{run.decider}-{ep.episode + 1:04d}.dump", data)

            result = play(run, kb_path=kb_path, reporter=rep,
                          record=lambda i: i < replays, on_episode=on_episode,
                          dumps=dumps, on_dump=on_dump)
            s = result.summary()
            s["run"] = run_dict(run)
            s["episodes_detail"] = [
                {"episode": e.episode + 1, "seed": e.seed, "ending": e.ending, "steps": e.steps,
                 "goals": e.goals, "conceded": e.conceded, "decisions": e.decisions,
                 "collisions": e.collisions} for e in result.episodes]
            summaries.append(s)
        doc = {"scenario": scenario, "seed": seed, "episodes": episodes,
               "wall_s": round(time.monotonic() - t0, 2), "runs": summaries}
        outdir.write("results.json", json.dumps(doc, indent=1) + "\n")
        table = results_markdown(summaries)
        outdir.write("results.md", table)
    if as_json:
        print_json(doc if len(summaries) > 1 else {**summaries[0], "wall_s": doc["wall_s"]})
    else:
        click.echo(table.rstrip())
        click.echo(f"\nwritten: {out}/results.json, results.md, replays/"
                   + (", dumps/" if dumps else ""))


"""``etkb learn ...``: the learner's experiments, rules and reports (paper stages 1-2).

The learner is imported inside each command, so that ``etkb --help`` and the
other areas' commands never pay for numpy-heavy imports or the JIT.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from . import cli
from .options import F, emit, friendly, json_option, progress_option, reporter, seed_option

_CONFIGS = ("paper", "glie-q-lambda", "glie-sarsa")


def _out_option(default: str) -> Any:
    return click.option("--out", type=click.Path(file_okay=False, path_type=Path),
                        default=Path(default), show_default=True,
                        help="Folder for the CSV and PNG files.")


def _run_options(f: F) -> F:
    """What every learning run takes: --seed, --progress, --json and the error wrapper."""
    for option in (friendly, json_option, progress_option, seed_option):
        f = option(f)
    return f


def _sweep_options(episodes_help: str, eval_every: int) -> Any:
    """The options of a sweep over seeds and numbers of steps (figure4, optimal)."""
    def decorate(f: F) -> F:
        f = _run_options(f)
        f = click.option("--eval-every", type=click.IntRange(min=1), default=eval_every,
                         show_default=True,
                         help="Score the greedy policy every this many episodes.")(f)
        f = click.option("--seeds", "n_seeds", type=click.IntRange(min=1), default=20,
                         show_default=True,
                         help="Runs per configuration and number of steps (seeds SEED .. "
                              "SEED+N-1).")(f)
        f = click.option("--episodes", type=click.IntRange(min=1), default=80_000,
                         show_default=True, help=episodes_help)(f)
        return _out_option("out/learn")(f)  # type: ignore[no-any-return]
    return decorate


def _config(name: str, n_steps: int | None = None) -> Any:
    from dataclasses import replace

    from ..learner.experiments import CONFIGS

    cfg = CONFIGS[name]
    return cfg if n_steps is None else replace(cfg, n_steps=n_steps)


@cli.group()
def learn() -> None:
    """Learn navigation values and traces on the half field (the paper's stages 1-2).

    Figures 3 and 4 of the paper, the episode at which the greedy policy becomes
    all-optimal, the learned rule file, the comparison with Tables 2-17 and the
    obstacle study. Every command takes --seed and writes plain files.
    """


@learn.command()
@_out_option("out/learn")
@click.option("--episodes", type=click.IntRange(min=1), default=80_000, show_default=True,
              help="Episodes to play (the paper: 80,000).")
@click.option("--config", "config_name", type=click.Choice(_CONFIGS), default="paper",
              show_default=True, help="Agent configuration (etkb.learner.experiments.CONFIGS).")
@click.option("--n-steps", type=click.IntRange(min=0), default=None,
              help="Number of steps (trace truncation); default: the configuration's (4).")
@_run_options
def figure3(out: Path, episodes: int, config_name: str, n_steps: int | None, seed: int,
            progress: bool, as_json: bool) -> None:
    """Figure 3: cumulative episodes against cumulative steps (CSV + PNG)."""
    from ..learner.experiments import figure3 as run

    s = run(out, seed=seed, episodes=episodes, config=_config(config_name, n_steps),
            progress=reporter(progress, as_json=as_json))
    emit(s, as_json, f"{s['episodes']} episodes, {s['steps']} steps; mean steps per episode "
                      f"{s['mean_steps_first_1pct']:.1f} (first 1%) -> "
                      f"{s['mean_steps_last_1pct']:.2f} (last 1%)\nwrote {out / s['png']}")


def _figure4_text(s: dict[str, Any], out: Path) -> str:
    lines = [f"{s['name']}: {s['episodes']} episodes x {len(s['seeds'])} seeds",
             "steps  all-optimal&stayed  median first  max first  final % (mean, min)"]
    for n, v in s["per_n_steps"].items():
        first = v["median_first_all_optimal"]
        med = "-" if first is None else f"{first:.0f}"
        mx = "-" if v["max_first_all_optimal"] is None else str(v["max_first_all_optimal"])
        lines.append(f"{n:>5}  {v['stayed_all_optimal']:>8}/{v['runs']:<9}  {med:>12}  {mx:>9}  "
                     f"{v['final_percent_mean']:.1f}, {v['final_percent_min']:.1f}")
    lines.append(f"wrote {out / s['png']}")
    return "\n".join(lines)


@learn.command()
@_sweep_options("Episodes per run.", eval_every=100)
@click.option("--config", "config_name", type=click.Choice(_CONFIGS), default="paper",
              show_default=True, help="Agent configuration (etkb.learner.experiments.CONFIGS).")
def figure4(out: Path, episodes: int, n_seeds: int, config_name: str, eval_every: int, seed: int,
            progress: bool, as_json: bool) -> None:
    """Figure 4: % optimal against episodes, one curve per number of steps 1..5."""
    from ..learner.experiments import figure4 as run

    s = run(out, seeds=tuple(range(seed, seed + n_seeds)), episodes=episodes,
            config=_config(config_name), eval_every=eval_every,
            name=f"figure4_{config_name}", progress=reporter(progress, as_json=as_json))
    emit(s, as_json, _figure4_text(s, out))


@learn.command()
@_sweep_options("Episodes for the paper's constant-epsilon runs.", eval_every=50)
@click.option("--glie-episodes", type=click.IntRange(min=1), default=20_000, show_default=True,
              help="Episodes for the GLIE runs.")
def optimal(out: Path, episodes: int, glie_episodes: int, n_seeds: int, eval_every: int,
            seed: int, progress: bool, as_json: bool) -> None:
    """When the greedy policy becomes all-optimal: constant epsilon vs GLIE, per steps 1..5."""
    from ..learner.experiments import optimal_study

    s = optimal_study(out, seeds=tuple(range(seed, seed + n_seeds)), episodes=episodes,
                      glie_episodes=glie_episodes, eval_every=eval_every,
                      progress=reporter(progress, as_json=as_json))
    emit(s, as_json, "\n\n".join(_figure4_text(v, out) for v in s.values()))


@learn.command()
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path),
              default=Path("rules/learned/4x4.etr"), show_default=True,
              help="The rule file to write.")
@click.option("--width", type=click.IntRange(min=2), default=4, show_default=True,
              help="Columns of place homes on the half field.")
@click.option("--height", type=click.IntRange(min=2), default=4, show_default=True,
              help="Rows of place homes on the half field.")
@click.option("--style", type=click.Choice(["paper", "plain"]), default="paper",
              show_default=True, help="Tie notation: <u>a-b</u> (paper) or [a-b] (plain).")
@click.option("--paper-notation", is_flag=True,
              help="Print dribbling rows as Tables 2-17 do, without tie groups (the "
                   "engine then reads their ties as left-to-right order).")
@json_option
@friendly
def rules(out: Path, width: int, height: int, style: str, paper_notation: bool,
          as_json: bool) -> None:
    """Extract every condition's trace from exact values and write the compressed rule file."""
    from ..field import Field
    from ..lang.lint import lint_text
    from ..lang.printer import format_rule_file
    from ..learner.compress import compress, learned_traces, rule_file, totals
    from ..learner.mdp import HalfFieldMDP
    from ..learner.solve import solve

    f = Field(width, height)
    mdp = HalfFieldMDP(f)
    traces = learned_traces(mdp, solve(mdp))
    if paper_notation:
        from ..learner.extract import paper_notation as notation

        traces = {k: notation(t) for k, t in traces.items()}
    rows = compress(traces)
    t = totals(rows, f)
    header: tuple[str, ...] = (
              f"Rules learned on the {width}x{height} half field (paper stages 1-2).",
              "Exact values: value iteration on the half-field MDP, undiscounted; goal 0,",
              "step -1, moving away from the ball -100 (Euclidean, strict increase).",
              "Ties are equal whole-number returns. Regenerate: etkb learn rules",
              f"{t['rows']} rows, {t['conditions']} conditions, {t['traces']} traces by the "
              "paper's count rule",
              f"({t['traces_paper_convention']} counting dribbling rows as the paper does, "
              "1 per ball home).")
    if paper_notation:
        header += ("Dribbling rows printed as in Tables 2-17: without tie groups.",)
    text = format_rule_file(rule_file(rows, f, header), style)  # type: ignore[arg-type]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    problems = [d for d in lint_text(text, str(out), coverage=True)]
    summary = {**t, "path": str(out), "lint": [str(d) for d in problems]}
    emit(summary, as_json, f"wrote {out}: {t['rows']} rows, {t['conditions']} conditions, "
                            f"{t['traces']} traces; lint: {len(problems)} diagnostics")
    if problems:
        raise SystemExit(1)


@learn.command()
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path),
              default=Path("docs/reproduction.md"), show_default=True,
              help="The Markdown report to write.")
@click.option("--scan/--no-scan", default=True, show_default=True,
              help="Add the table over discounts, away-metrics and dribbling rules.")
@json_option
@friendly
def reproduction(out: Path, scan: bool, as_json: bool) -> None:
    """Compare our traces with Tables 2-17 row by row and write the report."""
    from ..learner.reproduction import compare, model_scan, write_report

    c = compare()
    write_report(c, out, scan=model_scan() if scan else None,
                 command="etkb learn reproduction" + ("" if scan else " --no-scan"))
    h = c.headline()
    emit({**h, "path": str(out)}, as_json,
          f"apart: top-1 {h['apart_top1']}, ties {h['apart_ties_exact']} (ceiling "
          f"{h['apart_ceiling']}), pairwise {h['apart_pairwise']}; dribbling: top-1 "
          f"{h['dribble_top1']}, best tier {h['dribble_best_tier_exact']}\nwrote {out}")


@learn.command()
@click.option("--layouts", type=click.IntRange(min=1), default=2000, show_default=True,
              help="Random obstacle layouts to compare.")
@click.option("--max-obstacles", type=click.IntRange(min=1, max=8), default=3, show_default=True,
              help="Each layout has 1 .. this many obstacles.")
@seed_option
@json_option
@friendly
def obstacles(layouts: int, max_obstacles: int, seed: int, as_json: bool) -> None:
    """Obstacle-free traces resolved by occupancy vs the optimum with obstacles known."""
    from ..learner.obstacles import compare_layouts, summarise

    s = summarise(compare_layouts(layouts, obstacles=tuple(range(1, max_obstacles + 1)),
                                  seed=seed))
    emit(s, as_json, f"{s['layouts']} layouts: optimal {s['optimal']} "
                      f"({100 * s['optimal_share']:.1f}%), longer {s['longer']} (extra steps "
                      f"{s['extra_steps_histogram']}), looping {s['loop']}, stuck {s['stuck']}")


@learn.command()
@click.argument("robot", type=int)
@click.argument("ball", type=int)
@click.option("--occupied", "-o", type=int, multiple=True, help="An occupied home (repeatable).")
@click.option("--width", type=click.IntRange(min=2), default=4, show_default=True,
              help="Columns of place homes on the half field.")
@click.option("--height", type=click.IntRange(min=2), default=4, show_default=True,
              help="Rows of place homes on the half field.")
@json_option
@friendly
def solve(robot: int, ball: int, occupied: tuple[int, ...], width: int, height: int,
          as_json: bool) -> None:
    """The trace for one situation, learned exactly under the given obstacles."""
    from ..field import Field
    from ..lang.printer import format_trace
    from ..learner.solve import learn_rule

    try:
        rule = learn_rule(Field(width, height), robot, ball, frozenset(occupied))
    except ValueError as err:
        raise click.ClickException(str(err)) from None
    s = {"trace": format_trace(rule.trace), "tier_values": list(rule.tier_values),
         "reaches_goal": rule.reaches_goal, "rollout": [list(x) for x in rule.rollout],
         "params": rule.params}
    emit(s, as_json, f"{format_trace(rule.trace, 'plain')}   values {list(rule.tier_values)}; "
                      f"rollout {' '.join(f'{r}/{b}' for r, b in rule.rollout)}"
                      f"{'' if rule.reaches_goal else '  (does not reach the goal)'}")

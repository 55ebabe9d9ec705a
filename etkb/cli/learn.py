"""``etkb learn ...``: the learner's experiments, rules and reports (paper stages 1-2).

The learner is imported inside each command, so that ``etkb --help`` and the
other areas' commands never pay for numpy-heavy imports or the JIT.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import click

from . import cli
from .options import (
    F,
    FieldType,
    LeverChoice,
    emit,
    errors,
    field_option,
    friendly,
    json_option,
    out_option,
    output_option,
    parse_homes,
    progress_option,
    reporter,
    rules_option,
    seed_option,
    situation_options,
)

_CONFIGS = ("default", "paper", "glie-q-lambda", "glie-sarsa", "glie-sarsa-visits")
_SCHEDULES = ("own", "episode", "visits", "visits-alpha")
# The library's bounds on counts, spelled out so that `etkb --help` imports no library
# module (tests/cli/test_cli_help.py checks they agree): over one, a command stops at once.
MAX_EPISODES = 10_000_000  # learner.algorithm.agents.MAX_EPISODES: one run's records
MAX_STEPS = 1_000_000  # learner.algorithm.agents.MAX_STEPS: the trace buffers
MAX_SEEDS = 10_000  # learner.studies.experiments.MAX_SEEDS: runs of one Figure 4
MAX_RUNS = 100_000  # learner.studies.sweep.MAX_RUNS: runs of one grid
MAX_LAYOUTS = 1_000_000  # learner.studies.obstacles.MAX_LAYOUTS
MAX_WORKERS = 256  # learner.studies.backend.MAX_WORKERS: a local cluster's processes


def _out_option(default: str) -> Any:
    """``--out DIR``, an output folder (docs/files.md): etkb's files are replaced, the
    user's are never touched."""
    option = out_option(default, "Folder for the CSV, JSON and PNG files (other files in "
                                 "it are left as they are).")

    def decorate(f: F) -> F:
        @functools.wraps(f)
        def run(*args: Any, **kwargs: Any) -> Any:
            from ..files import OutputFolder

            with errors(), OutputFolder(kwargs["out"]):
                return f(*args, **kwargs)

        return option(run)  # type: ignore[return-value]

    return decorate


def _config(name: str, n_steps: int | None = None, schedule: str = "own") -> Any:
    from dataclasses import replace

    from ..learner.studies.experiments import CONFIGS
    from ..learner.studies.sweep import SCHEDULES

    cfg = replace(CONFIGS[name], **SCHEDULES[schedule])
    return cfg if n_steps is None else replace(cfg, n_steps=n_steps)


def _mdp(field: Any) -> Any:
    from ..learner.algorithm.mdp import HalfFieldMDP, check_learnable

    return HalfFieldMDP(check_learnable(field))


def _config_option(default: str) -> Any:
    return click.option("--config", "config_name", type=click.Choice(_CONFIGS), default=default,
                        show_default=True,
                        help="Agent configuration (etkb.learner.studies.experiments.CONFIGS): "
                             "default "
                             "is one-step Q-learning with a per-state epsilon N(s)^-0.5, "
                             "paper the paper's SARSA(lambda).")


def _schedule_option(f: Any) -> Any:
    return click.option("--schedule", type=click.Choice(_SCHEDULES), default="own",
                        show_default=True,
                        help="Replace the configuration's schedule: episode = epsilon "
                             "1/(1+k/1000) per episode; visits = epsilon N(s)^-0.5 per "
                             "state visit; visits-alpha = epsilon N(s)^-0.05 and alpha "
                             "1/N(s,a) per pair.")(f)


@cli.group()
def learn() -> None:
    """Learn navigation values and traces on the half field (the paper's stages 1-2).

    Figures 3 and 4 of the paper, the episode at which the greedy policy becomes
    all-optimal on any field, the learned rule file, the comparison with Tables
    2-17, the obstacle study, what is wrong at the end of a run (diagnose), the
    exact values of an epsilon-greedy policy (policy-value) and sweeps on a Dask
    cluster. Every learning command takes --field WxH and --seed.
    """


@learn.command()
@_out_option("out/learn")
@click.option("--episodes", type=click.IntRange(1, MAX_EPISODES), default=80_000,
              show_default=True, help="Episodes to play (the paper: 80,000; at most "
                                      "10,000,000).")
@_config_option("paper")
@_schedule_option
@click.option("--n-steps", type=click.IntRange(0, MAX_STEPS), default=None,
              help="Number of steps (trace truncation); default: the configuration's.")
@field_option()
@seed_option
@progress_option
@json_option
@friendly
def figure3(out: Path, episodes: int, config_name: str, schedule: str, n_steps: int | None,
            field: Any, seed: int, progress: bool, as_json: bool) -> None:
    """Figure 3: cumulative episodes against cumulative steps (CSV + PNG)."""
    from ..learner.studies.experiments import figure3 as run

    s = run(out, seed=seed, episodes=episodes, config=_config(config_name, n_steps, schedule),
            mdp=_mdp(field), progress=reporter(progress, as_json=as_json))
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
@_out_option("out/learn")
@click.option("--episodes", type=click.IntRange(1, MAX_EPISODES), default=80_000,
              show_default=True, help="Episodes per run (at most 10,000,000).")
@click.option("--seeds", "n_seeds", type=click.IntRange(1, MAX_SEEDS), default=20,
              show_default=True, help="Runs per number of steps (seeds SEED .. SEED+N-1; at "
                                      "most 10,000).")
@_config_option("paper")
@_schedule_option
@click.option("--eval-every", type=click.IntRange(min=1), default=100, show_default=True,
              help="Score the greedy policy every this many episodes.")
@field_option()
@seed_option
@progress_option
@json_option
@friendly
def figure4(out: Path, episodes: int, n_seeds: int, config_name: str, schedule: str,
            eval_every: int, field: Any, seed: int, progress: bool, as_json: bool) -> None:
    """Figure 4: % optimal against episodes, one curve per number of steps 1..5."""
    from ..learner.studies.experiments import figure4 as run

    s = run(out, seeds=tuple(range(seed, seed + n_seeds)), episodes=episodes,
            config=_config(config_name, None, schedule), eval_every=eval_every,
            mdp=_mdp(field), name=f"figure4_{config_name}",
            progress=reporter(progress, as_json=as_json))
    emit(s, as_json, _figure4_text(s, out))


def _sweep_text(s: dict[str, Any], out: Path) -> str:
    lines = ["field  config             schedule      steps  all-optimal  median episodes  "
             "max episodes  median s  max s"]
    for c in s["cells"]:
        med = "-" if c["median_episodes"] is None else f"{c['median_episodes']:,.0f}"
        mx = "-" if c["max_episodes"] is None else f"{c['max_episodes']:,}"
        ms = "-" if c["median_seconds"] is None else f"{c['median_seconds']:.2f}"
        xs = "-" if c["max_seconds"] is None else f"{c['max_seconds']:.2f}"
        lines.append(f"{c['field']:<6} {c['config']:<18} {c['schedule']:<13} {c['n_steps']:>5}  "
                     f"{c['all_optimal']:>5}/{c['runs']:<5}  {med:>15}  {mx:>12}  {ms:>8}  "
                     f"{xs:>5}")
    files = [s[k] for k in ("csv", "summary_csv", "json", "png") if k in s]
    lines.append("wrote " + ", ".join(str(out / f) for f in files))
    return "\n".join(lines)


def _grid_options(f: Any) -> Any:
    for opt in reversed([
        click.option("--config", "configs", type=click.Choice(_CONFIGS), multiple=True,
                     help="Agent configuration, repeatable (default: default)."),
        click.option("--schedule", "schedules", type=click.Choice(_SCHEDULES), multiple=True,
                     help="Schedule put on each configuration, repeatable (default: own): "
                          "episode = epsilon 1/(1+k/1000); visits = epsilon N(s)^-0.5; "
                          "visits-alpha = epsilon N(s)^-0.05, alpha 1/N(s,a)."),
        click.option("--n-steps", "n_steps", type=click.IntRange(0, MAX_STEPS), multiple=True,
                     help="Number of steps, repeatable (default: each configuration's)."),
        click.option("--seeds", "n_seeds", type=click.IntRange(1, MAX_RUNS), default=20,
                     show_default=True, help="Runs per cell (seeds SEED .. SEED+N-1; the "
                                             "grid holds at most 100,000 runs)."),
        click.option("--max-episodes", type=click.IntRange(min=1), default=2_000_000,
                     show_default=True, help="A run that is not all-optimal by then stops "
                                             "(played in blocks: memory stays constant)."),
        click.option("--eval-every", type=click.IntRange(min=0), default=0, show_default=True,
                     help="Score the greedy policy every this many episodes (0: a tenth of "
                          "the states, at least 100)."),
    ]):
        f = opt(f)
    return f


def _run_grid(out: Path, fields: list[Any], configs: tuple[str, ...], schedules: tuple[str, ...],
              n_steps: tuple[int, ...], n_seeds: int, seed: int, max_episodes: int,
              eval_every: int, workers: int, scheduler: str | None, progress: bool,
              as_json: bool, name: str, png: bool) -> None:
    from ..learner.studies.sweep import grid, run_sweep, write_sweep

    tasks = grid(fields=fields, configs=configs or ("default",), seeds=range(seed, seed + n_seeds),
                 n_steps=n_steps, schedules=schedules or ("own",), max_episodes=max_episodes,
                 eval_every=eval_every)
    rows = run_sweep(tasks, workers=workers, scheduler=scheduler,
                     progress=reporter(progress, as_json=as_json))
    s = write_sweep(out, rows, name=name, png=png)
    emit(s, as_json, _sweep_text(s, out))


@learn.command()
@_out_option("out/learn")
@field_option()
@_grid_options
@seed_option
@click.option("--workers", type=click.IntRange(0, MAX_WORKERS), default=0, show_default=True,
              help="Run on a local Dask cluster of this many processes (0: here, serially).")
@click.option("--png/--no-png", default=False, show_default=True,
              help="Also draw optimal.png (median episodes per configuration); drawing it "
                   "costs more than a small run.")
@progress_option
@json_option
@friendly
def optimal(out: Path, field: Any, configs: tuple[str, ...], schedules: tuple[str, ...],
            n_steps: tuple[int, ...], n_seeds: int, max_episodes: int, eval_every: int,
            seed: int, workers: int, png: bool, progress: bool, as_json: bool) -> None:
    """Episodes and seconds until the greedy policy is all-optimal, and whether it stays.

    Each run plays until its greedy policy is all-optimal under Q* (value
    iteration), then as long again to check it stays so. Writes optimal.csv (one
    row per run), optimal_summary.csv and optimal.json under --out, and with --png
    optimal.png.

    \b
    etkb learn optimal --field 8x6 --seeds 20
    etkb learn optimal --config paper --config glie-q-lambda --n-steps 1 --n-steps 4
    """
    _run_grid(out, [field], configs, schedules, n_steps, n_seeds, seed, max_episodes,
              eval_every, workers, None, progress, as_json, "optimal", png)


@learn.command()
@_out_option("out/sweep")
@click.option("--field", "fields", type=FieldType(), multiple=True, default=("4x4",),
              show_default=True, help="A field of the grid, repeatable (goals: the middle of the "
                                  "goal row).")
@_grid_options
@seed_option
@click.option("--workers", type=click.IntRange(0, MAX_WORKERS), default=None,
              help="Start a local Dask cluster of this many worker processes (default: the "
                   "machine's cores; 0 runs serially here).")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
              help="Use a running Dask scheduler instead of a local cluster.")
@click.option("--png/--no-png", default=True, show_default=True,
              help="Also draw sweep.png (median episodes to all-optimal per field).")
@progress_option
@json_option
@friendly
def sweep(out: Path, fields: tuple[str, ...], configs: tuple[str, ...],
          schedules: tuple[str, ...], n_steps: tuple[int, ...], n_seeds: int,
          max_episodes: int, eval_every: int, seed: int, workers: int | None,
          scheduler: str | None, png: bool, progress: bool, as_json: bool) -> None:
    """Run a grid (field x config x steps x schedule x seeds) as tasks on Dask.

    Every run is seeded by its own seed, so the numbers equal a serial run's
    (--workers 0) whatever the cluster; only the seconds differ. Writes sweep.csv,
    sweep_summary.csv, sweep.json and sweep.png under --out. Needs the
    distributed extra (pip install 'etkb[distributed]') unless --workers 0.

    \b
    etkb learn sweep --field 4x4 --field 6x5 --config default --config glie-q-lambda
    etkb learn sweep --scheduler tcp://scheduler-host:8786 --field 10x7 --seeds 20
    """
    from ..learner.studies.backend import default_workers

    sizes = list(fields)
    n_workers = default_workers() if workers is None else workers
    _run_grid(out, sizes, configs, schedules, n_steps, n_seeds, seed, max_episodes, eval_every,
              0 if scheduler else n_workers, scheduler, progress, as_json, "sweep", png)


@learn.command()
@field_option()
@_config_option("default")
@_schedule_option
@click.option("--n-steps", type=click.IntRange(0, MAX_STEPS), default=None,
              help="Number of steps; default: the configuration's.")
@click.option("--episodes", type=click.IntRange(1, MAX_EPISODES), default=20_000,
              show_default=True, help="Episodes to play before looking (at most 10,000,000).")
@click.option("--limit", type=click.IntRange(min=0), default=20, show_default=True,
              help="List at most this many wrong states (0: all).")
@seed_option
@json_option
@friendly
def diagnose(field: Any, config_name: str, schedule: str, n_steps: int | None, episodes: int,
             limit: int, seed: int, as_json: bool) -> None:
    """After a run: the states whose greedy action is not optimal, and why.

    For each such state every allowed action with its learned Q, the exact Q*,
    how often it was taken and the episode it was last tried in (0: never).
    An optimal action far below Q* and not tried for long is a value damaged by
    a noisy update and never repaired.

    \b
    etkb learn diagnose --config paper --episodes 80000
    """
    import numpy as np

    from ..learner.algorithm.agents import Agent
    from ..learner.algorithm.values import percent_optimal, value_iteration
    from ..learner.studies.diagnose import below_q_star, wrong_states

    mdp = _mdp(field)
    cfg = _config(config_name, n_steps, schedule)
    agent = Agent(mdp, cfg, np.random.default_rng(seed))
    agent.run(episodes)
    q_star = value_iteration(mdp, cfg.gamma)
    wrong = wrong_states(mdp, agent.q, q_star, agent.state_visits, agent.pair_visits,
                         agent.last_tried)
    pc = percent_optimal(agent.q, q_star, mdp.tables)
    below = below_q_star(agent.q, q_star, mdp.tables)
    shown = wrong if limit == 0 else wrong[:limit]
    summary = {"config": cfg.describe(), "episodes": episodes, "seed": seed,
               "percent_optimal": pc, "wrong_states": len(wrong), **below,
               "states": [{"robot": w.robot, "ball": w.ball, "visits": w.visits,
                           "actions": [vars(a) for a in w.actions]} for w in shown]}
    lines = [f"{cfg.describe()}; {episodes} episodes, seed {seed}: {pc:.2f} % optimal, "
             f"{len(wrong)} states with a non-optimal greedy action",
             f"actions valued below Q*: {below['below_q_star']} of {below['actions']}"
             + (f" (at most {below['max_below']:.2f} below)" if below["below_q_star"] else "")]
    for w in shown:
        lines.append(f"robot {w.robot} ball {w.ball} (visited {w.visits} times)")
        lines.append("   to      Q       Q*   taken  last tried")
        for a in w.actions:
            mark = ("*" if a.optimal else " ") + ("<" if a.greedy else " ")
            lines.append(f"  {a.target:>3}{mark} {a.q:8.2f} {a.q_star:7.0f} {a.taken:>7} "
                         f"{a.last_tried:>11}")
    if len(shown) < len(wrong):
        lines.append(f"... {len(wrong) - len(shown)} more (--limit 0 lists all)")
    if shown:
        lines.append("* optimal under Q*   < greedy under the learned Q")
    emit(summary, as_json, "\n".join(lines))


@learn.command("policy-value")
@field_option()
@click.option("--epsilon", "epsilons", type=click.FloatRange(0.0, 1.0), multiple=True,
              help="Exploration rate, repeatable (default: 0.1 0.3 0.5 0.9).")
@json_option
@friendly
def policy_value(field: Any, epsilons: tuple[float, ...], as_json: bool) -> None:
    """Exact values of the best epsilon-greedy policy, and its greedy margin.

    Constant-epsilon SARSA converges (with a decaying step size) to the values of
    the best epsilon-greedy policy. This computes them exactly (policy iteration,
    sparse linear solves) and counts the states whose greedy action under them is
    optimal under Q*, with the smallest margin between the best optimal and the
    best non-optimal action: a positive margin means on-policy bias alone cannot
    make SARSA's greedy policy wrong.
    """
    from ..learner.algorithm.values import value_iteration
    from ..learner.studies.diagnose import greedy_margin, soft_policy_values

    mdp = _mdp(field)
    q_star = value_iteration(mdp)
    rows = []
    for eps in epsilons or (0.1, 0.3, 0.5, 0.9):
        m = greedy_margin(soft_policy_values(mdp, eps), q_star, mdp.tables)
        rows.append({"epsilon": eps, "states": m.states, "optimal_states": m.optimal_states,
                     "min_margin": m.min_margin, "worst_state": m.worst_state})
    text = [f"field {field.width}x{field.height}: epsilon  greedy optimal  min margin  at "
            "(robot, ball)"]
    text += [f"  {r['epsilon']:>5}  {r['optimal_states']:>6}/{r['states']:<6}  "
             f"{r['min_margin']:>10.3f}  {r['worst_state']}" for r in rows]
    emit({"field": f"{field.width}x{field.height}", "rows": rows}, as_json, "\n".join(text))


@learn.command()
@output_option("The rule file to write  [default: rules/learned/WxH.etr].", old_out=True)
@field_option()
@click.option("--style", type=click.Choice(["paper", "plain"]), default="paper",
              show_default=True, help="Tie notation: <u>a-b</u> (paper) or [a-b] (plain).")
@click.option("--paper-notation", is_flag=True,
              help="Print dribbling rows as Tables 2-17 do, without tie groups (the "
                   "engine then reads their ties as left-to-right order).")
@json_option
@friendly
def rules(out: Path | None, field: Any, style: str, paper_notation: bool,
          as_json: bool) -> None:
    """Extract every condition's trace from exact values and write the compressed rule file."""
    from ..field import Field
    from ..lang.lint import lint_text
    from ..lang.printer import format_rule_file
    from ..learner.algorithm.compress import compress, learned_traces, rule_file, totals
    from ..learner.studies.experiments import write_atomic
    from ..learner.synthesis.solve import solve

    f = field
    width, height = f.width, f.height
    out = out or Path(f"rules/learned/{width}x{height}.etr")
    mdp = _mdp(f)
    traces = learned_traces(mdp, solve(mdp))
    if paper_notation:
        from ..learner.algorithm.extract import paper_notation as notation

        traces = {k: notation(t) for k, t in traces.items()}
    rows = compress(traces)
    t = totals(rows, f)
    header: tuple[str, ...] = (
              f"Rules learned on the {width}x{height} half field (paper stages 1-2)"
              + ("." if f.goals == Field(width, height).goals
                 else f", goal homes {', '.join(map(str, f.goals))}."),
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
    write_atomic(out, text)
    problems = [d for d in lint_text(text, str(out), coverage=True)]
    summary = {**t, "path": str(out), "lint": [str(d) for d in problems]}
    emit(summary, as_json, f"wrote {out}: {t['rows']} rows, {t['conditions']} conditions, "
                            f"{t['traces']} traces; lint: {len(problems)} diagnostics")
    if problems:
        raise SystemExit(1)


@learn.command()
@output_option("The Markdown report to write.", "docs/reproduction.md", old_out=True)
@click.option("--scan/--no-scan", default=True, show_default=True,
              help="Add the table over discounts, away-metrics and dribbling rules.")
@json_option
@friendly
def reproduction(out: Path, scan: bool, as_json: bool) -> None:
    """Compare our traces with Tables 2-17 row by row and write the report."""
    from ..learner.studies.reproduction import compare, model_scan, write_report

    c = compare()
    write_report(c, out, scan=model_scan() if scan else None,
                 command="etkb learn reproduction" + ("" if scan else " --no-scan"))
    h = c.headline()
    emit({**h, "path": str(out)}, as_json,
          f"apart: top-1 {h['apart_top1']}, ties {h['apart_ties_exact']} (ceiling "
          f"{h['apart_ceiling']}), pairwise {h['apart_pairwise']}; dribbling: top-1 "
          f"{h['dribble_top1']}, best tier {h['dribble_best_tier_exact']}\nwrote {out}")


@learn.command()
@click.option("--layouts", type=click.IntRange(1, MAX_LAYOUTS), default=2000,
              show_default=True, help="Random obstacle layouts to compare (at most 1,000,000).")
@click.option("--max-obstacles", type=click.IntRange(min=1, max=8), default=3, show_default=True,
              help="Each layout has --min-obstacles .. this many obstacles.")
@click.option("--min-obstacles", type=click.IntRange(min=1, max=8), default=1, show_default=True,
              help="The fewest obstacles of a layout.")
@field_option()
@click.option("--base", type=click.Path(exists=True, dir_okay=False), default=None,
              help="The rule file to follow  [default: the rules learned on the empty field].")
@rules_option("More rules to follow on top of the base, repeatable (for example the exact "
              "obstacle-aware rules of `etkb learn exact`).", "extra")
@seed_option
@json_option
@friendly
def obstacles(layouts: int, max_obstacles: int, min_obstacles: int, field: Any,
              base: str | None, extra: tuple[Path, ...], seed: int, as_json: bool) -> None:
    """Obstacle-free traces resolved by occupancy vs the optimum with obstacles known.

    \b
    etkb learn obstacles
    etkb learn obstacles --min-obstacles 3 --max-obstacles 3 \\
        --base rules/learned/4x4.etr --rules rules/learned/4x4-exact-k3.etr
    """
    from ..learner.studies.obstacles import compare_layouts, summarise

    if min_obstacles > max_obstacles:
        raise click.BadParameter(f"must be at most --max-obstacles {max_obstacles}, actual "
                                 f"value: {min_obstacles}", param_hint="--min-obstacles")
    engine = _engine(field, base, extra) if base or extra else None
    s = summarise(compare_layouts(layouts, obstacles=tuple(range(min_obstacles,
                                                                 max_obstacles + 1)),
                                  seed=seed, field=_learnable(field), engine=engine))
    emit(s, as_json, f"{s['layouts']} layouts: optimal {s['optimal']} "
                      f"({100 * s['optimal_share']:.1f}%), longer {s['longer']} (extra steps: "
                      f"{_histogram(s['extra_steps_histogram'])}), looping {s['loop']}, "
                      f"stuck {s['stuck']}")


def _learnable(field: Any) -> Any:
    from ..learner.algorithm.mdp import check_learnable

    return check_learnable(field)


def _engine(field: Any, base: str | None, extra: tuple[Path, ...]) -> Any:
    """The engine over ``base`` (default: learned on the empty field) and ``extra`` files."""
    from ..lang.parser import load_rule_file
    from ..learner.synthesis.exact import exact_engine, obstacle_free_rules

    rf = load_rule_file(base) if base else obstacle_free_rules(_learnable(field))
    _same_field(rf, field, "--base")
    engine = exact_engine(rf, (), field)
    for path in extra:
        more = load_rule_file(path)
        _same_field(more, field, "--rules")
        engine = engine.extended(_engine_rules(more))
    return engine


def _engine_rules(rf: Any) -> Any:
    from ..engine.core import EngineRule

    return [EngineRule(r, rf.path, r.span.line if r.span else None) for r in rf.rules]


def _same_field(rf: Any, field: Any, option: str) -> None:
    h = rf.header
    if h is not None and (h.width, h.height, tuple(h.goals or field.goals)) != (
            field.width, field.height, tuple(field.goals)):
        raise click.BadParameter(
            f"{rf.path}: written for the field {h.width}x{h.height}, not the --field "
            f"{field.width}x{field.height} (goals {','.join(map(str, field.goals))})",
            param_hint=option)


_EXACT_MARK = "# Exact obstacle-aware rules"
"""The first line of every file `etkb learn exact` writes: only such a file is replaced."""


@learn.command()
@field_option()
@click.option("--max-rivals", type=click.IntRange(min=1, max=8), default=3, show_default=True,
              help="Solve every layout of 0 .. this many blocked homes (rivals).")
@click.option("--base", type=click.Path(exists=True, dir_okay=False), default=None,
              help="The rules whose right-to-left reading is checked, for example "
                   "rules/learned/4x4.etr or rules/paper/tables.etr  [default: the rules "
                   "learned on the empty field].")
@output_option("The rule file to write  [default: rules/learned/WxH-exact-kK.etr].")
@click.option("--workers", type=click.IntRange(0, MAX_WORKERS), default=0, show_default=True,
              help="Run the tasks on a local Dask cluster of this many processes (0: here, "
                   "serially).")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
              help="Run the tasks on a running Dask scheduler instead.")
@click.option("--chunk", type=click.IntRange(min=1), default=64, show_default=True,
              help="Layouts solved per task.")
@progress_option
@json_option
@friendly
def exact(field: Any, max_rivals: int, base: str | None, out: Path | None, workers: int,
          scheduler: str | None, chunk: int, progress: bool, as_json: bool) -> None:
    """Exact obstacle-aware rules: where reading the obstacle-free traces is not optimal.

    Solves the MDP for every layout of up to --max-rivals blocked homes, compares
    each decision of the base rules (read right to left) with the optimum, and
    writes occupancy-conditioned rules for exactly the decisions that are not
    optimal; then checks, on every layout, that the base and the new rules together
    decide optimally. The same rules come out however the tasks run.

    \b
    etkb learn exact --field 4x4 --max-rivals 3 --base rules/learned/4x4.etr \\
        -o rules/learned/4x4-exact-k3.etr
    etkb learn exact --max-rivals 2 --base rules/paper/tables.etr -o paper-exact.etr --workers 2
    """
    from ..lang.parser import load_rule_file
    from ..learner.synthesis.exact import build_exact

    f = _learnable(field)
    if max_rivals > f.size - 2:
        raise click.BadParameter(f"must be at most {f.size - 2} on a {f.width}x{f.height} field, "
                                 f"actual value: {max_rivals}", param_hint="--max-rivals")
    out = _own_output(out or Path(f"rules/learned/{f.width}x{f.height}-exact-k{max_rivals}.etr"),
                      _EXACT_MARK, "exact")
    rf = None
    if base is not None:
        rf = load_rule_file(base)
        _same_field(rf, f, "--base")
    result = build_exact(f, max_rivals, rf, workers=0 if scheduler else workers,
                         scheduler=scheduler, chunk=chunk,
                         progress=reporter(progress, as_json=as_json), base_name=base)
    _write_output(out, result.text)
    problems = _lint_problems(result.text, out)
    summary = {**result.summary(), "path": str(out), "lint": problems}
    lines = [f"wrote {out}: {len(result.rules)} rules, {summary['bytes']:,} bytes, "
             f"{summary['layouts']:,} layouts of up to {max_rivals} rivals"]
    for st in result.stats:
        n = max(st["decisions"], 1)
        rivals = f"{st['rivals']} rival" + ("" if st["rivals"] == 1 else "s")
        lines.append(f"  {rivals}: {st['decisions']:,} decisions, the reading "
                     f"optimal in {100 * st['reading_optimal'] / n:.2f}%, with the rules "
                     f"{100 * st['exact_optimal'] / n:.2f}%")
    secs = result.seconds
    lines.append(f"solve {secs['solve']:.1f} s, cover {secs['cover']:.1f} s, check "
                 f"{secs['check']:.1f} s; lint: {len(problems)} diagnostics")
    emit(summary, as_json, "\n".join(lines))
    _refuse_unclean(problems)


def _written_by(path: Path, mark: str) -> bool:
    try:
        with path.open("rb") as fh:
            return fh.read(len(mark)).decode("utf-8", "replace") == mark
    except OSError:
        return False


def _own_output(out: Path, mark: str, command: str) -> Path:
    """``out``, unless it is a file ``etkb learn COMMAND`` did not write (its first line
    ``mark``): that is refused, never replaced."""
    if out.exists() and not (out.is_file() and _written_by(out, mark)):
        raise click.ClickException(f"{out}: exists and was not written by `etkb learn "
                                   f"{command}`; choose another --output or move it away")
    return out


def _lint_problems(text: str, out: Path, expected: str | None = None, *,
                   coverage: bool = False) -> list[str]:
    """The diagnostics of a rule file the command wrote (or is about to write), as
    printed; ``expected`` is a code such a file holds by design, ``coverage`` the lint's
    check that every condition has its rule."""
    from ..lang.lint import lint_text

    return [str(d) for d in lint_text(text, str(out), coverage=coverage)
            if d.code != expected]


def _refuse_unclean(problems: list[str]) -> None:
    """A learned file that does not lint clean fails the command, its problems listed."""
    if problems:
        raise click.ClickException("the rule file does not lint clean:\n" + "\n".join(problems))


def _write_output(out: Path, text: str) -> None:
    """Write ``text`` to ``out`` atomically, its folder made first."""
    from ..files import atomic_write

    if out.parent != Path(""):
        out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out, text)


@learn.command()
@field_option()
@click.option("--base", type=click.Path(exists=True, dir_okay=False), default=None,
              help="The uncontested rules the contested ones are learned against (a contested "
                   "rule is written only where their reading loses the race), for example "
                   "rules/paper/tables.etr  [default: the rules learned on the empty field].")
@click.option("--lost", type=float, default=-100.0, show_default=True,
              help="Reward of the race model when the rival carries the ball out of the "
                   "half field (the plain model's moving-away reward by default).")
@output_option("The rule file to write  [default: rules/learned/WxH-situations.etr].")
@json_option
@friendly
def situations(field: Any, base: str | None, lost: float, out: Path | None,
               as_json: bool) -> None:
    """Rules for the contested ball (the race model) and the robot on the ball's home.

    A contested rule (``robot R ball B contested -> ...``) ranks the robot's
    neighbours by the race model: a rival at the ball carries it a row toward the
    halfway line each step our robot is not beside it. The robot on the ball's home
    (``robot B ball B -> ...``) dribbles the ball to a neighbour and stays. See
    docs/navigation.md, "The contested ball".

    \b
    etkb learn situations --field 4x4 --base rules/paper/tables.etr -o paper-situations.etr
    """
    import math

    from ..engine.core import Engine
    from ..lang.parser import load_rule_file
    from ..lang.printer import format_rule_file
    from ..learner.synthesis.situations import SITUATIONS_MARK, situation_rules

    f = _learnable(field)
    if not math.isfinite(lost):
        raise click.BadParameter(f"must be a finite number, actual value: {lost}",
                                 param_hint="--lost")
    out = _own_output(out or Path(f"rules/learned/{f.width}x{f.height}-situations.etr"),
                      SITUATIONS_MARK, "situations")
    engine = None
    if base is not None:
        rf = load_rule_file(base)
        _same_field(rf, f, "--base")
        engine = Engine.from_rule_file(rf, f)
    result = situation_rules(f, engine, lost=lost, base_name=base)
    text = format_rule_file(result)
    _write_output(out, text)
    # The uncontested rules are the base's: W405 is expected in this file alone.
    problems = _lint_problems(text, out, expected="W405")
    n_contested = sum(r.condition.contested for r in result.rules)
    summary = {"path": str(out), "field": f"{f.width}x{f.height}", "base": base,
               "contested_rules": n_contested,
               "on_ball_rules": sum(r.condition.on_ball for r in result.rules),
               "lint": problems}
    emit(summary, as_json, f"wrote {out}: {n_contested} contested rules, "
                           f"{summary['on_ball_rules']} rules of the robot on the ball's home; "
                           f"lint: {len(problems)} diagnostics")
    _refuse_unclean(problems)


@learn.command()
@field_option()
@click.option("--teammates", type=click.IntRange(1, 3), default=2, show_default=True,
              help="The most teammates one rule names (a rule for each set of that many "
                   "teammates' homes, or fewer, where a pass pays).")
@click.option("--pass-reward", type=click.FloatRange(max=0.0), default=-0.5, show_default=True,
              help="The reward of a pass in the pass model (a dribble's step is -1: the "
                   "ball rolls faster than a robot dribbles it).")
@output_option("The rule file to write  [default: rules/learned/WxH-passes.etr].")
@json_option
@friendly
def passes(field: Any, teammates: int, pass_reward: float, out: Path | None,
           as_json: bool) -> None:
    """Rules with a pass step: the robot holding the ball passes to a teammate.

    A rule ``robot R ball B teammates T... -> B>T-...`` is written where the pass
    model (a pass is worth --pass-reward, then the teammate carries the ball on from
    its home) values a pass above the best dribble; the dribbles follow, for a lane an
    obstacle holds. See docs/navigation.md, "Passing".

    \b
    etkb learn passes --field 4x4 -o rules/learned/4x4-passes.etr
    """
    import math

    from ..lang.printer import format_rule_file
    from ..learner.synthesis.passes import PASSES_MARK, pass_rules

    f = _learnable(field)
    out = _own_output(out or Path(f"rules/learned/{f.width}x{f.height}-passes.etr"),
                      PASSES_MARK, "passes")
    if not math.isfinite(pass_reward):
        raise click.BadParameter(f"must be a finite number, actual value: {pass_reward}",
                                 param_hint="--pass-reward")
    result = pass_rules(f, teammates=teammates, pass_reward=pass_reward)
    text = format_rule_file(result)
    _write_output(out, text)
    # With more teammates on the field than a rule names, the order decides: W407.
    problems = _lint_problems(text, out, expected="W407")
    summary = {"path": str(out), "field": f"{f.width}x{f.height}", "teammates": teammates,
               "pass_reward": pass_reward, "rules": len(result.rules),
               "on_ball_rules": sum(r.condition.on_ball for r in result.rules),
               "lint": problems}
    emit(summary, as_json, f"wrote {out}: {summary['rules']} rules with a pass step "
                           f"({summary['on_ball_rules']} of the robot on the ball's home); "
                           f"lint: {len(problems)} diagnostics")
    _refuse_unclean(problems)


_PLAY_RIVALS = ("zones", "mixed", "press")  # etkb.match.play.SCENARIOS
MAX_PLAY_EPISODES = 100_000  # etkb.match.learn.MAX_EPISODES
_PLAY_MARK = "# Rules learned from play in the own match"  # etkb.match.learn.PLAY_MARK


@learn.command()
@click.option("--rivals", type=click.Choice(_PLAY_RIVALS), default="press", show_default=True,
              help="The line-up of the own match to learn against.")
@field_option()
@click.option("--episodes", type=click.IntRange(1, MAX_PLAY_EPISODES), default=300,
              show_default=True, help="Matches of 200 ticks to learn from.")
@click.option("--seed", type=click.IntRange(0, 2**32 - 1 - MAX_PLAY_EPISODES), default=100_000,
              show_default=True,
              help="The first match's seed (then seed+1, ...) and the exploration's: the same "
                   "seed, the same rules. The default keeps the matches apart from those "
                   "the docs compare on.")
@click.option("--alpha", type=click.FloatRange(0, 1, min_open=True), default=0.1,
              show_default=True, help="SARSA(lambda)'s step size.")
@click.option("--lambda", "lam", type=click.FloatRange(0, 1), default=0.8, show_default=True,
              help="The eligibility traces' decay per decision.")
@click.option("--epsilon", type=click.FloatRange(0, 1), default=0.1, show_default=True,
              help="The chance of a random allowed action.")
@click.option("--min-visits", type=click.IntRange(2, 1_000_000), default=30,
              show_default=True,
              help="A learned move is written only where it and the base rules' move were "
                   "each tried this often ...")
@click.option("--confidence", type=click.FloatRange(0, 100), default=2.0, show_default=True,
              help="... and its value is higher by more than this many standard errors; "
                   "every other condition keeps the base rules' trace.")
@click.option("--base", type=click.Path(exists=True, dir_okay=False), default=None,
              help="The rules play starts from, whose traces the conditions played too "
                   "seldom keep (written for --field)  [default: the rules the navigation "
                   "mode plays on the field: the paper's Tables 2-17 on 4x4, the rules "
                   "learned in the match's metric on another].")
@click.option("--lever", "levers", type=LeverChoice("match"), multiple=True,
              help="The striker plays exactly these levers (repeatable)  [default: the "
                   "navigation mode's; docs/levers.md]. The rule file's header names them.")
@output_option("The rule file to write  [default: rules/learned/play-RIVALS.etr; off 4x4 "
               "play-WxH-RIVALS.etr].",
               old_out=True)
@progress_option
@json_option
@friendly
def play(rivals: str, field: Any, episodes: int, seed: int, alpha: float, lam: float,
         epsilon: float, min_visits: int, confidence: float, base: str | None,
         levers: tuple[str, ...], out: Path | None, progress: bool, as_json: bool) -> None:
    """Learn the rules from play: SARSA(lambda) in the own match against moving rivals.

    The striker plays the navigation mode with the learner's choice as the rules'
    decision, over the rules' own states (robot home, ball home, the occupied
    candidate homes) and actions (walk, dribble, joint, Goal); the reward is a goal,
    a cost per tick and a penalty for an attack lost. The learned values are
    compressed into a rule file as `etkb learn rules` compresses the grid's, and the
    file is checked to lint clean. Play it with `etkb match compare --rules FILE`.
    See docs/learning.md, "Learning from play".

    \b
    etkb learn play --rivals press --episodes 2000 -o rules/learned/play-press.etr
    etkb match compare --matches 150 --seed 7000 --mode navigation --rivals press \\
        --decider kb --decider heuristic --rules rules/learned/play-press.etr
    etkb learn play --field 8x6 --rivals press --episodes 2000 -o play-8x6-press.etr
    """
    from ..match.learn import PlaySettings, learn_from_play

    f = _learnable(field)
    if base is not None:
        from ..lang.parser import load_rule_file

        _same_field(load_rule_file(base), f, "--base")
    name = "" if (f.width, f.height) == (4, 4) else f"{f.width}x{f.height}-"
    out = _own_output(out or Path(f"rules/learned/play-{name}{rivals}.etr"), _PLAY_MARK,
                      "play")
    settings = PlaySettings(alpha=alpha, lam=lam, epsilon=epsilon, min_visits=min_visits,
                            confidence=confidence)
    rep = reporter(progress, as_json=as_json)
    with rep.bar(episodes, f"learning from {episodes} matches against {rivals}") as tell:
        result = learn_from_play(rivals, episodes, seed, base=base, settings=settings,
                                 levers=levers or None, field_=f, progress=tell)
    text = result.text
    problems = _lint_problems(text, out)
    _refuse_unclean(problems)
    _write_output(out, text)
    summary = {**result.summary(), "path": str(out), "lint": problems}
    emit(summary, as_json,
         f"wrote {out}: {summary['rows']} rows ({summary['learned_conditions']} conditions "
         f"learned), {summary['occupancy_rules']} occupancy rules, from {summary['states']} "
         f"states met; {summary['goals_per_match']:.2f} goals a match while learning "
         f"(exploring); lint: 0 diagnostics")


_METRIC_MARK = "# Rules learned in the own match's metric"  # etkb.match.metric.METRIC_MARK


@learn.command()
@field_option()
@click.option("--steps", type=click.Choice(["length", "even"]), default="length",
              show_default=True,
              help="What a step costs: its length between home centres on the match's "
                   "pitch, in home depths (length), or -1 whatever its way (even, the paper's).")
@click.option("--shots/--no-shots", default=False, show_default=True,
              help="Value a goal by the chance of the own match's shot from the home the "
                   "ball comes from (times --goal-worth), not 0 from anywhere.")
@click.option("--goal-worth", type=click.FloatRange(0, 1000), default=6.0, show_default=True,
              help="With --shots: a goal's worth in home depths of carry.")
@click.option("--ties", type=click.Choice(["learned", "straight"]), default="learned",
              show_default=True,
              help="Order inside a tie group: the learner's, or the step closest to the "
                   "straight line (to the goal for a dribble, to the ball for a walk) tried "
                   "first.")
@output_option("The rule file to write  [default: rules/learned/WxH-metric.etr].")
@json_option
@friendly
def metric(field: Any, steps: str, shots: bool, goal_worth: float, ties: str,
           out: Path | None, as_json: bool) -> None:
    """Rules learned in the own match's metric: value iteration with a step's cost its
    continuous length and/or a goal's worth the shot's chance, compressed (stage 2).

    See docs/navigation.md, "Rules learned in the world's metric".

    \b
    etkb learn metric -o rules/learned/4x4-metric.etr
    etkb match compare --mode navigation --decider kb --rules rules/learned/4x4-metric.etr
    """
    from ..lang.printer import format_rule_file
    from ..match.metric import metric_rules
    from ..policy.rules import match_pitch

    f = _learnable(field)
    out = _own_output(out or Path(f"rules/learned/{f.width}x{f.height}-metric.etr"),
                      _METRIC_MARK, "metric")
    words = [f"etkb learn metric --field {f.width}x{f.height}", f"--steps {steps}"]
    if shots:
        words += ["--shots", f"--goal-worth {goal_worth:g}"]
    words += [f"--ties {ties}", f"-o {out.as_posix()}"]
    rf = metric_rules(match_pitch(f), lengths=steps == "length", shots=shots,
                      goal_worth=goal_worth, ties=ties, command=" ".join(words))  # type: ignore[arg-type]
    text = format_rule_file(rf)
    problems = _lint_problems(text, out, coverage=True)
    _refuse_unclean(problems)
    _write_output(out, text)
    summary = {"path": str(out), "field": f"{f.width}x{f.height}", "steps": steps,
               "shots": shots, "goal_worth": goal_worth if shots else None, "ties": ties,
               "rows": len(rf.rules), "lint": problems}
    emit(summary, as_json, f"wrote {out}: {len(rf.rules)} rows; lint: 0 diagnostics")


def _histogram(counts: dict[Any, int]) -> str:
    """``{1: 20, 2: 5}`` as ``1: 20 layouts, 2: 5 layouts``."""
    return ", ".join(f"{k}: {v} layout{'s' * (v != 1)}" for k, v in counts.items()) or "none"


@learn.command()
@situation_options
@field_option()
@json_option
@friendly
def solve(robot: int, ball: int, occupied: tuple[str, ...], field: Any, as_json: bool) -> None:
    """The trace for one situation, learned exactly under the given obstacles.

    For example `etkb learn solve --robot 1 --ball 12 --occupied 6,7`: the same
    options as `etkb decide`.
    """
    from ..lang.printer import format_trace
    from ..learner.algorithm.mdp import check_learnable
    from ..learner.synthesis.solve import learn_rule

    try:
        rule = learn_rule(check_learnable(field), robot, ball,
                          frozenset(parse_homes(occupied, "--occupied")))
    except ValueError as err:
        raise click.ClickException(str(err)) from None
    s = {"trace": format_trace(rule.trace), "tier_values": list(rule.tier_values),
         "reaches_goal": rule.reaches_goal, "rollout": [list(x) for x in rule.rollout],
         "params": rule.params}
    emit(s, as_json, _solve_text(rule, robot, ball, occupied))


def _solve_text(rule: Any, robot: int, ball: int, occupied: tuple[str, ...]) -> str:
    """``etkb learn solve``'s answer, each part under its name."""
    from ..lang.printer import format_trace

    occ = ", ".join(map(str, parse_homes(occupied))) or "none"
    tiers = rule.trace.ranked()
    lines = [f"robot {robot} ball {ball}, occupied {occ}",
             f"trace: {format_trace(rule.trace, 'paper')}",
             "tier  homes  value (cumulative reward, the best first)"]
    for i, (tier, value) in enumerate(zip(tiers, rule.tier_values, strict=False)):
        homes = "-".join(str(getattr(h, "number", h)) for h in tier)
        lines.append(f"{i + 1:>4}  {homes:<5}  {value:g}")
    walk = " ".join(f"{r}/{b}" for r, b in rule.rollout)
    lines.append(f"greedy rollout (robot/ball each step): {walk}"
                 + ("" if rule.reaches_goal else "  (does not reach the goal)"))
    return "\n".join(lines)

"""``etkb reproduce``: the paper's four stages end to end, and the report."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

from . import cli
from .options import ClickReporter, errors, field_option, out_option


@cli.command()
@out_option("out", "Folder for the report, figures, rule files and the KB.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of every random choice; the same seed gives the same report.")
@click.option("--quick", is_flag=True, help="Tiny budgets: the whole pipeline in seconds.")
@click.option("--progress/--no-progress", default=True, show_default=True,
              help="Show progress bars on long stages.")
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON on stdout.")
@click.option("--results-doc", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also write the report as this Markdown page, figures beside it "
                   "(how docs/results.md is made).")
@field_option()
def reproduce(out: Path, seed: int, quick: bool, progress: bool, as_json: bool,
              results_doc: Path | None, field: Any) -> None:
    """Run the whole paper: learn, compress, build the knowledge base, map, play.

    Stage 1-2 learns the half-field navigation values with eligibility traces
    (Figures 3 and 4), extracts and compresses the traces into rule files and
    compares them with Tables 2-17; stage 3 builds the SQLite knowledge base and
    decides under obstacles, learning on a miss; stage 4 compares the clustering
    methods (Figure 6) and plays a small match. Open OUT/index.html first.

    On another field (--field WxH) it runs what carries over from the paper's
    4x4: the default learner and the rules learned for the field, a knowledge
    base of them, and the match on that field (docs/reproduction.md).
    """
    from ..stages.pipeline import run_pipeline, write_results_doc

    echo = (lambda msg: click.echo(msg, err=True)) if as_json else click.echo
    report = ClickReporter(bars=progress and not as_json, note=echo)
    with errors():
        summary = run_pipeline(out, seed=seed, quick=quick, progress=report, echo=echo,
                               field=field)
        if results_doc is not None:
            write_results_doc(out, summary, results_doc)
    if results_doc is not None:
        echo(f"Results page: {results_doc}")
    if as_json:
        click.echo(json.dumps(summary, indent=2, default=str))
    else:
        click.echo(f"Report: {out / 'index.html'}")

"""The real pipeline, every stage, on the quick budget, through the CLI."""

import json
import re
from typing import Any

from click.testing import CliRunner

from etkb.cli import cli
from etkb.stages.pipeline import STAGES
from tests.support import DATA

GOLDEN = DATA / "reproduce_quick_seed0.json"
"""What ``etkb reproduce --quick --seed 0`` measured before the package was laid out
in layers, less its timings: a refactoring must give the same numbers."""

TIMING_KEYS = {"seconds", "comparison_seconds", "timing", "decide_median_us"}


def measured(value: Any) -> Any:
    """A pipeline summary without its timings (keys, and headline rows of speed)."""
    if isinstance(value, dict):
        return {k: measured(v) for k, v in value.items()
                if k not in TIMING_KEYS and not k.endswith(("_seconds", "_per_s"))}
    if isinstance(value, list):
        return [measured(v) for v in value
                if not (isinstance(v, dict) and "µs" in str(v.get("what", ""))
                        or isinstance(v, dict) and "per second" in str(v.get("what", "")))]
    return value


def test_quick_reproduce_writes_the_report_and_every_stage(tmp_path):
    out = tmp_path / "out"
    result = CliRunner().invoke(
        cli, ["reproduce", "--quick", "--out", str(out), "--seed", "0", "--no-progress"])
    assert result.exit_code == 0, result.output
    # one block per stage, in the stages' order, whichever process ran it; few lines
    heads = [line for line in result.output.splitlines() if line.startswith("[")]
    assert heads == [f"[{i}/{len(STAGES)}] {s.title}" for i, s in enumerate(STAGES, 1)]
    assert len(result.output.splitlines()) <= 25, result.output
    summary = json.loads((out / "results.json").read_text())
    assert set(summary["stages"]) == {s.key for s in STAGES}
    page = (out / "index.html").read_text()
    for stage in STAGES:
        assert stage.title.split(":")[0] in page
    # what a newcomer reads: one heading per stage, every term explained, no raw values
    headings = re.findall(r"<h2>(.*?)</h2>", page)
    assert len({h.split(":")[0] for h in headings}) == len(headings), headings
    for term in ("ARI", "MKFC", "E&amp;C", "GLIE", "apart conditions", "goals per attack"):
        assert f">{term}</dt>" in page, term
    assert "<td>True</td>" not in page and "<td>False</td>" not in page
    assert not re.search(r"<td>\d{5,}</td>", page)
    assert "what the two rates say" in page
    # the list of etkb's files names only files that exist
    listed = json.loads((out / "etkb-files.json").read_text())["files"]
    assert listed and all((out / name).exists() for name in listed), listed
    # the figures the report links to exist
    for name in ("learn/figure3.png", "mapping/figure6.png", "match/replay.html",
                 "kb/kb.sqlite"):
        assert (out / name).is_file(), name
    # numbers come from this run: the paper's rows, counted from the transcription
    language = summary["stages"]["language"]
    assert language["rows"] == 211 and language["count_column_total"] == 761
    # the same numbers as before the package was laid out in layers, timings aside
    golden = json.loads(GOLDEN.read_text(encoding="utf-8"))
    assert measured(json.loads(json.dumps(summary))) == golden


def test_reproduce_refuses_a_negative_seed():
    result = CliRunner().invoke(cli, ["reproduce", "--seed", "-1"])
    assert result.exit_code == 2 and "seed" in result.output.lower()


def test_run_pipeline_refuses_a_bad_worker_count(tmp_path):
    import pytest

    from etkb.stages.pipeline import run_pipeline

    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="workers"):
            run_pipeline(tmp_path / "out", quick=True, workers=bad)
    assert not (tmp_path / "out").exists()

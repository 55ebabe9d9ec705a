"""The real pipeline, every stage, on the quick budget, through the CLI."""

import json

from click.testing import CliRunner

from etkb.cli import cli
from etkb.stages.pipeline import STAGES


def test_quick_reproduce_writes_the_report_and_every_stage(tmp_path):
    out = tmp_path / "out"
    result = CliRunner().invoke(
        cli, ["reproduce", "--quick", "--out", str(out), "--seed", "0", "--no-progress"])
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "results.json").read_text())
    assert set(summary["stages"]) == {s.key for s in STAGES}
    page = (out / "index.html").read_text()
    for stage in STAGES:
        assert stage.title.split(":")[0] in page
    # the figures the report links to exist
    for name in ("learn/figure3.png", "mapping/figure6.png", "match/replay.html",
                 "kb/kb.sqlite"):
        assert (out / name).is_file(), name
    # numbers come from this run: the paper's rows, counted from the transcription
    language = summary["stages"]["language"]
    assert language["rows"] == 211 and language["count_column_total"] == 761


def test_reproduce_refuses_a_negative_seed():
    result = CliRunner().invoke(cli, ["reproduce", "--seed", "-1"])
    assert result.exit_code == 2 and "seed" in result.output.lower()

"""The pipeline runner and its report, driven by stand-in stages."""

import json

import pytest

from etkb.stages.pipeline import Stage, run_pipeline


@pytest.fixture
def fake_stage():
    def reproduce_stage(out, *, seed, quick, progress):
        (out / "curve.png").write_bytes(b"\x89PNG\r\n")
        (out / "rows.csv").write_text("a,b\n")
        return {"headline": [{"what": "rows", "ours": 200 + seed, "paper": 211}],
                "figures": ["curve.png"], "artefacts": ["rows.csv"]}

    return Stage("fake", "A stand-in stage", reproduce_stage, glance=("rows",))


def test_report_shows_the_numbers_the_stages_returned(tmp_path, fake_stage):
    summary = run_pipeline(tmp_path, seed=7, stages=[fake_stage], echo=lambda _: None)
    assert summary["stages"]["fake"]["headline"][0]["ours"] == 207
    page = (tmp_path / "index.html").read_text()
    assert "<td>207</td>" in page and "fake/curve.png" in page and "fake/rows.csv" in page
    report = (tmp_path / "report.md").read_text()
    assert report.count("| rows | 207 | 211 |") == 2  # at a glance, and in its section
    assert json.loads((tmp_path / "results.json").read_text())["seed"] == 7


def test_stage_without_headline_reports_its_scalars(tmp_path):
    def bare(out, **kw):
        return {"goal_rate": 0.5, "artefacts": ["replay.html"]}

    run_pipeline(tmp_path, stages=[Stage("bare", "Bare", bare)], echo=lambda _: None)
    page = (tmp_path / "index.html").read_text()
    assert "goal rate" in page and "bare/replay.html" in page


@pytest.mark.parametrize("seed", [-1, True, 1.5])
def test_bad_seed_is_a_value_error_naming_it(tmp_path, seed):
    with pytest.raises(ValueError, match="seed must be"):
        run_pipeline(tmp_path, seed=seed, stages=[])


def test_results_doc_copies_figures_beside_the_page(tmp_path, fake_stage):
    from etkb.stages.pipeline import write_results_doc

    out = tmp_path / "out"
    summary = run_pipeline(out, stages=[fake_stage], echo=lambda _: None)
    doc = write_results_doc(out, summary, tmp_path / "docs" / "results.md", [fake_stage])
    text = doc.read_text()
    assert "![curve.png](results/fake/curve.png)" in text and "| rows | 200 | 211 |" in text
    assert "etkb reproduce" in text and "rows.csv" not in text
    assert (tmp_path / "docs" / "results" / "fake" / "curve.png").is_file()

"""``etkb reproduce --field``: the stages that carry over to another field, on a small one."""

import json

import pytest
from click.testing import CliRunner

from etkb.cli import cli
from etkb.field import Field
from etkb.lang.lint import lint_text
from etkb.stages import match as match_stage
from etkb.stages.field import match_stage_on, rules_name
from etkb.stages.pipeline import field_stages, run_pipeline

FIELD = Field(5, 4)


def test_learn_and_kb_stages_on_a_5x4_field(tmp_path):
    out = tmp_path / "out"
    summary = run_pipeline(out, seed=0, quick=True, field=FIELD,
                           stages=field_stages(FIELD)[:2], echo=lambda _: None)
    assert summary["field"] == "5x4" and summary["goals"] == [3]
    learn, kb = summary["stages"]["learn"], summary["stages"]["kb"]
    # the default learner is all-optimal on the small field within the quick budget
    assert learn["figure4_default"]["1"]["stayed_all_optimal"] == 2
    rules = out / "learn" / rules_name(FIELD)
    assert learn["lint"] == [] and lint_text(rules.read_text(), str(rules), coverage=True) == []
    assert learn["conditions"] == 20 * 19
    # rows left out are missed, learned, and the learned trace is the row's
    assert kb["conditions_answered_after"] == kb["conditions"] == 380
    assert kb["conditions_answered_before"] < 380
    assert kb["learned_on_a_miss"] == kb["left_out_conditions"] == kb["learned_equal_the_row"]
    assert kb["export_reimport_identical"] is True and kb["export_lint_errors"] == 0
    page = (out / "report.md").read_text()
    assert page.startswith("# etkb: the paper's stages on the 5x4 field (seed 0, quick run)")
    assert json.loads((out / "results.json").read_text())["field"] == "5x4"


def test_the_match_stage_plays_on_the_field_with_its_rules(tmp_path, monkeypatch):
    monkeypatch.setattr(match_stage, "QUICK_MATCHES", 1)
    monkeypatch.setattr(match_stage, "QUICK_TICKS", 40)
    monkeypatch.setattr(match_stage, "QUICK_DEMO_TICKS", 60)
    result = match_stage_on(tmp_path / "match", seed=0, quick=True, field=FIELD)
    log = json.loads((tmp_path / "match" / "match.json").read_text())
    assert log["header"]["config"]["pitch"]["grid"] == [5, 4]
    assert result["demo"]["kb_rules_before"] > 200  # the rules learned for 5x4, not Tables 2-17
    cmp = json.loads((tmp_path / "match" / "comparison.json").read_text())
    assert cmp["command"].endswith("--field 5x4")


@pytest.mark.parametrize("size,code,words", [("16x16", 1, "at most 150 homes"),
                                              ("20x20", 2, "'--field'")])
def test_reproduce_refuses_a_field_the_learner_cannot_use(tmp_path, size, code, words):
    out = tmp_path / "out"
    r = CliRunner().invoke(cli, ["reproduce", "--quick", "--field", size, "--out", str(out),
                                 "--no-progress"])
    assert r.exit_code == code and words in r.output and "Traceback" not in r.output
    assert not (out / "results.json").exists()

"""The match stage of the pipeline, on its quick budget."""

import json

from etkb.match.play import KINDS, SCENARIOS
from etkb.stages.match import reproduce_stage


def test_the_quick_stage_writes_its_artefacts_and_returns_what_they_hold(tmp_path):
    result = reproduce_stage(tmp_path, seed=0, quick=True)
    for name in result["artefacts"] + [f["file"] for f in result["figures"]]:
        assert (tmp_path / name).exists(), name
    saved = json.loads((tmp_path / "comparison.json").read_text())
    by_scenario = {c["scenario"]: c for c in saved["comparisons"]}
    assert set(by_scenario) == set(SCENARIOS) == set(result["goal_rates"])
    for name, rates in result["goal_rates"].items():
        rows = {r["decider"]: r for r in by_scenario[name]["rows"]}
        assert set(rates) == set(KINDS)
        assert all(abs(rates[k] - rows[k]["goal_rate"]) < 1e-4 for k in KINDS)
    log = json.loads((tmp_path / "match.json").read_text())
    assert log["summary"]["goals"] == result["demo"]["goals"]
    assert all({"what", "ours", "paper"} <= set(row) for row in result["headline"])

"""The third stage end to end, on the quick budget."""

import json

from etkb.stages.knowledge import reproduce_stage


def test_reproduce_stage_builds_checks_and_grows_the_kb(tmp_path):
    result = reproduce_stage(tmp_path, seed=0, quick=True)
    assert result["rules_imported"] == 211 and result["traces_summarised"] == 761
    assert result["conditions_answered"] == result["conditions_in_tables"] == 231
    assert result["learned_on_missing_condition"] == result["uncovered_conditions"] == 10
    assert result["coverage_after_learning"] == 240
    assert result["expert_rule_blocked_learned"] == 1
    assert result["learned_rules_lint_errors"] == 0 and result["export_reimport_identical"]
    for name in result["artefacts"]:
        assert (tmp_path / name).is_file()
    examples = json.loads((tmp_path / "examples.json").read_text())
    row3 = {tuple(e["occupied"]): e["robot_to"] for e in examples if e["row"] == "row 3"}
    assert row3 == {(): 2, (2,): 6, (6,): 2, (2, 6): 5, (2, 5, 6): None}
    assert all(e["ball_to"] == 2 for e in examples if e["row"] == "row 19")

"""The paper's third stage, reproduced: ``reproduce_stage(out, seed=..., quick=...)``.

Builds the knowledge base from Tables 2-17 (and ``rules/learned/4x4.etr`` when the
learner has written it), checks that it answers every condition of the tables, runs
the paper's two worked examples (Section 4: rows 3 and 19) with and without their
homes occupied, and shows learning on a miss: on the conditions the tables lack, on
layouts that block every home a rule lists, and on a partial expert rule whose homes
are all taken. Every number returned is computed in the run.
"""

from __future__ import annotations

import json
import shutil
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..decide.learning import LearningDecider
from ..decide.why import explain
from ..engine.core import Engine
from ..kb.store import KnowledgeBase
from ..lang.lint import lint_text
from ..lang.paper import paper_rules_path
from ..lang.parser import load_rule_file, parse_rule_file
from ..lang.syntax import Home, Joint
from ..progress import SILENT, Reporter
from ..rules import RULES_DIR

__all__ = ["reproduce_stage", "learned_rules_path", "EXAMPLES"]

EXAMPLES: tuple[tuple[str, int, int, tuple[int, ...]], ...] = (
    ("row 3", 1, 12, ()), ("row 3", 1, 12, (2,)), ("row 3", 1, 12, (6,)),
    ("row 3", 1, 12, (2, 6)), ("row 3", 1, 12, (2, 5, 6)),
    ("row 19", 2, 6, ()), ("row 19", 2, 6, (3,)), ("row 19", 2, 6, (3, 7, 11, 10, 5, 9)),
)
"""The worked examples of Section 4: (row, robot, ball, occupied homes)."""

EXPERT_RULE = "rule: robot 6 ball 16 occupied 11 -> [7-10]  # a partial expert rule\n"
"""A hand-written rule that lists only some of the robot's moves (see the module doc)."""


def learned_rules_path() -> Path | None:
    """``rules/learned/4x4.etr``; None until the learner writes it."""
    path = RULES_DIR / "learned" / "4x4.etr"
    return path if path.is_file() else None


def _answers_every_condition(engine: Engine, tables: Path) -> tuple[int, int]:
    answered = total = 0
    for rule in load_rule_file(tables).rules:
        for ball in rule.condition.balls:
            total += 1
            d = engine.decide(rule.condition.robot, ball)
            answered += bool(d.legal and d.rule is not None
                             and d.rule.condition.robot == rule.condition.robot
                             and ball in d.rule.condition.balls)
    return answered, total


def _timing(engine: Engine, n: int, seed: int) -> dict[str, float]:
    rng = np.random.default_rng(seed)
    f = engine.field
    pairs = [(r, b) for r in f.homes for b in f.homes if r != b]
    idx = rng.integers(0, len(pairs), n)
    robots = np.array([pairs[i][0] for i in idx])
    balls = np.array([pairs[i][1] for i in idx])
    queries = [(int(r), int(b)) for r, b in zip(robots, balls, strict=True)]
    decide = engine.decide
    samples = []
    for chunk in range(0, n, 1000):
        batch = queries[chunk:chunk + 1000]
        t = time.perf_counter()
        for r, b in batch:
            decide(r, b)
        samples.append((time.perf_counter() - t) / len(batch))
    masks = np.zeros(n, dtype=np.uint64)
    engine.decide_batch(robots[:10], balls[:10], masks[:10])  # compile once
    t = time.perf_counter()
    engine.decide_batch(robots, balls, masks)
    rate = n / (time.perf_counter() - t)
    return {"decide_median_us": round(statistics.median(samples) * 1e6, 3),
            "batch_decisions_per_s": round(rate)}


def reproduce_stage(out: Path, *, seed: int, quick: bool, progress: Reporter = SILENT
                    ) -> dict[str, Any]:
    """Build, check and grow the knowledge base under ``out``; return the headline numbers."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tables = paper_rules_path()
    paper_kb = out / "paper.sqlite"
    for p in out.glob("*.sqlite*"):
        p.unlink()

    # 1. The paper's tables, and the engine over them.
    with KnowledgeBase(paper_kb) as kb:
        imported = kb.import_file(tables)
        stats = kb.stats()
        engine = Engine.from_kb(kb)
        answered, conditions = _answers_every_condition(engine, tables)
    progress.say(f"imported {imported.added} rules; answers {answered}/{conditions} "
                   f"conditions of Tables 2-17")

    examples: list[dict[str, Any]] = []
    row3: dict[tuple[int, ...], int | None] = {}
    row19: dict[tuple[int, ...], int | None] = {}
    for row, robot, ball, occ in EXAMPLES:
        d = engine.decide(robot, ball, occ)
        examples.append({"row": row, "robot": robot, "ball": ball, "occupied": list(occ),
                         "legal": d.legal, "robot_to": d.robot_to, "ball_to": d.ball_to,
                         "skipped": list(d.skipped), "explanation": d.explanation})
        if row == "row 3":
            row3[occ] = d.robot_to
        else:
            row19[occ] = d.ball_to
    (out / "examples.json").write_text(json.dumps(examples, indent=2) + "\n", encoding="utf-8")

    # 2. The learner's rules, compared with the paper's and used where the paper has none.
    learned_file = learned_rules_path()
    learned_cmp: dict[str, Any] = {}
    work_kb = out / "kb.sqlite"
    shutil.copyfile(paper_kb, work_kb)
    with KnowledgeBase(work_kb) as kb:
        if learned_file is not None:
            rf = load_rule_file(learned_file)
            diff = kb.diff(rf)
            learned_cmp = {"agree": len(kb.exploded()) - len(diff.changed) - len(diff.removed),
                           "differ": len(diff.changed), "new": len(diff.added)}
            progress.say(f"{learned_file.name} against the tables: {learned_cmp['agree']} "
                         f"conditions agree, {learned_cmp['differ']} differ, "
                         f"{learned_cmp['new']} are new")

        # 3. Learning on a miss: the conditions the tables lack.
        decider = LearningDecider(kb)
        f = kb.field
        uncovered = [(r, b) for r in f.homes for b in f.homes if r != b and not engine.covers(r, b)]
        for robot, ball in uncovered:
            decider.decide(robot, ball)
        learned_uncovered = decider.learned
        progress.say(f"learned {learned_uncovered} of {len(uncovered)} missing conditions")

        # ... layouts that block every home a paper rule lists.
        blocked = boxed = joint_rows = 0
        for rule in load_rule_file(tables).rules:
            for ball in rule.condition.balls:
                robot = rule.condition.robot
                steps = rule.trace.steps()
                if rule.trace.is_goal or any(isinstance(s, Joint) for s in steps):
                    joint_rows += 1  # a joint or Goal uses the robot's and ball's own homes
                    continue
                blocking = sorted({s.number for s in steps if isinstance(s, Home)} - {robot, ball})
                before = decider.learned
                d = decider.decide(robot, ball, blocking)
                blocked += 1
                boxed += (not d.legal and decider.learned == before)
        progress.say(f"{blocked} layouts block every listed home; {boxed} box the robot in")

        # ... and a partial expert rule whose homes are all occupied.
        kb.import_file(parse_rule_file(EXPERT_RULE, path="expert.etr"))
        decider.refresh()
        before = len(kb)
        expert = decider.decide(6, 16, (7, 10, 11))
        expert_learned = len(kb) - before

        final = kb.stats()
        export_path = out / "kb.etr"
        text = kb.export(export_path)
        lint_errors = sum(1 for d in lint_text(text, str(export_path)) if d.severity == "error")
        counters = decider.counters()
        events = [e.__dict__ for e in decider.events]
        kb_rules = [s.rule for s in kb.rules()]
        why = explain(kb, 6, 16, (7, 10, 11)).text()
    (out / "learning.json").write_text(json.dumps(events, indent=2, default=str) + "\n",
                                       encoding="utf-8")
    (out / "explain.txt").write_text(why + "\n", encoding="utf-8")

    again_path = out / "reimported.sqlite"
    with KnowledgeBase(again_path) as again:
        again.import_file(export_path)
        identical = [s.rule for s in again.rules()] == kb_rules
    again_path.unlink()
    for extra in out.glob("reimported.sqlite-*"):
        extra.unlink()

    timing = _timing(engine, 20_000 if quick else 200_000, seed)
    progress.say(f"decide median {timing['decide_median_us']} µs, batch "
                   f"{timing['batch_decisions_per_s'] / 1e6:.1f} M/s")
    result: dict[str, Any] = {
        "rules_imported": imported.added,
        "traces_summarised": stats["traces_summarised"],
        "conditions_answered": answered,
        "conditions_in_tables": conditions,
        "uncovered_conditions": len(uncovered),
        "learned_on_missing_condition": learned_uncovered,
        "blocked_layouts": blocked,
        "blocked_layouts_boxing_the_robot": boxed,
        "joint_or_goal_conditions_never_blocked": joint_rows,
        "expert_rule_blocked_learned": expert_learned,
        "expert_rule_move": expert.robot_to,
        "rules_after_learning": final["rules"],
        "coverage_after_learning": final["covered"],
        "learned_rules_lint_errors": lint_errors,
        "export_reimport_identical": identical,
        "counters": counters,
        "learned_file": None if learned_file is None else str(learned_file.name),
        "learned_file_vs_paper": learned_cmp,
        **timing,
        "artefacts": ["paper.sqlite", "kb.sqlite", "kb.etr", "examples.json", "learning.json",
                      "explain.txt"],
    }
    comparison: list[dict[str, Any]] = []
    if learned_cmp:
        comparison = [{"what": f"{learned_file.name if learned_file else ''} vs Tables 2-17: "
                          "conditions agreeing / differing",
                  "ours": f"{learned_cmp['agree']} / {learned_cmp['differ']}", "paper": ""}]
    result["headline"] = comparison + [
        {"what": "rules in the KB from Tables 2-17", "ours": imported.added, "paper": 211},
        {"what": "traces they summarise (count column)", "ours": stats["traces_summarised"],
         "paper": 761},
        {"what": "conditions of Tables 2-17 answered", "ours": f"{answered}/{conditions}",
         "paper": ""},
        {"what": "row 3 (robot 1, ball 12): free / 2 occupied / 2, 6 occupied",
         "ours": f"{row3[()]} / {row3[(2,)]} / {row3[(2, 6)]}", "paper": "6 or 2, then 5"},
        {"what": "row 19 (robot 2, ball 6): ball goes to, tail occupied",
         "ours": f"{row19[()]} / {row19[(3, 7, 11, 10, 5, 9)]}", "paper": "the goal (2)"},
        {"what": "missing conditions learned on a miss",
         "ours": f"{learned_uncovered}/{len(uncovered)}", "paper": "10 of 240 have no row"},
        {"what": "layouts blocking every listed home that box the robot in",
         "ours": f"{boxed}/{blocked}", "paper": ""},
        {"what": "partial expert rule with every listed home occupied: rules learned",
         "ours": expert_learned, "paper": ""},
        {"what": "coverage after learning", "ours": f"{final['covered']}/240", "paper": ""},
        {"what": "export then reimport identical", "ours": identical, "paper": ""},
        {"what": "decide, median µs", "ours": timing["decide_median_us"], "paper": ""},
        {"what": "batch decisions per second", "ours": timing["batch_decisions_per_s"],
         "paper": ""},
    ]
    (out / "summary.json").write_text(json.dumps(result, indent=2, default=str) + "\n",
                                      encoding="utf-8")
    return result

"""What a run leaves behind: the results table, per-episode logs and replay pages.

The folder is an :class:`etkb.files.OutputFolder`: files are written atomically, and
only files etkb wrote itself are ever replaced (the folder keeps their list,
``etkb-files.json``). :func:`planned_names` are the files a run writes, for the
command to check them all before the first episode is played.

An episode's log is one JSON object per cycle (``episode-0001.jsonl``); its replay
page (``episode-0001.html``) is the project's match replay
(:func:`etkb.pages.replay_html`), fed with the episode turned into the match log's shape.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..files import OutputFolder
from ..mapping.geometry import RCSS, HalfField
from ..mapping.grid import GridMapper, Mapper
from ..pages import replay_html
from .runner import EpisodeResult, RunResult

__all__ = ["episode_replay_log", "results_markdown", "write_episode", "planned_names"]


def episode_names(i: int) -> tuple[str, str]:
    """The log and the replay page of episode ``i`` (from 0)."""
    return (f"episodes/episode-{i + 1:04d}.jsonl", f"episodes/episode-{i + 1:04d}.html")


def episode_replay_log(result: EpisodeResult, records: list[dict[str, Any]], *,
                       scenario: dict[str, Any], pitch: HalfField = RCSS,
                       mapper: Mapper | None = None) -> dict[str, Any]:
    """The episode in the match log's shape (``header``, ``summary``, ``ticks``)."""
    mapper = mapper or GridMapper(pitch, outside="clip")
    n_rivals = max((len(r["rivals"]) for r in records), default=0)
    roster = [{"name": "ETKB 1", "team": "us", "role": "striker"}]
    roster += [{"name": f"rival {i + 1}", "team": "them", "role": "chaser"
                if scenario.get("rivals") == "chasers" else "zone"} for i in range(n_rivals)]
    header = {
        "format": "etkb-match-log", "version": 1, "seed": scenario.get("seed"),
        "config": {"ticks": len(records), "attack_ticks": scenario.get("cycles"),
                   "teammates": 0, "rivals": [r["role"] for r in roster[1:]],
                   "pitch": pitch.log_dict()},
        "centres": [[round(x, 4), round(y, 4)] for x, y in
                    (pitch.centre(h) for h in pitch.grid.homes)],
        "roster": roster, "deciders": [str(scenario.get("decider"))], "mapper": "grid",
        "source": "rcssserver", "episode": result.episode + 1,
    }
    ticks = []
    half = pitch.width / 2
    for k, r in enumerate(records):
        rivals = r["rivals"] + [r["rivals"][-1]] * (n_rivals - len(r["rivals"])) \
            if r["rivals"] else []
        pts = [r["me"][:2], *rivals, r["ball"][:2]]
        xy = np.array([[min(max(x, 0.0), pitch.length), min(max(y, -half), half)]
                       for x, y in pts], dtype=np.float64)
        homes, memberships = mapper.map(xy)
        c = r["choice"]
        last = k == len(records) - 1
        ticks.append({
            "t": r["t"], "attack": 0, "score": int(last and result.goal),
            "positions": [[round(float(x), 3), round(float(y), 3)] for x, y in pts],
            "homes": [int(h) for h in homes],
            "memberships": np.round(memberships, 3).tolist(),
            "owner": 0 if r["has_ball"] else None,
            "decisions": [{
                "robot": 0,
                "view": {"robot": r["homes"]["read"], "ball": r["homes"]["ball"],
                         "occupied": r["homes"]["occupied"]},
                "kind": c["kind"], "robot_to": c["robot_to"], "ball_to": c["ball_to"],
                "rule": c["rule"], "explanation": c["explanation"], "kb": c["kb"],
                "action": _action(r["action"]),
            }],
            "events": ([result.ending] if last else [])
            + (["decided: " + str(r["why"])] if r["decided"] else []),
        })
    summary = {"goals": int(result.goal), "attacks": 1, "collisions": 0,
               "ending": result.ending, "cycles": result.cycles}
    return {"header": header, "summary": summary, "ticks": ticks}


def _action(text: str) -> str:
    # The replay page draws an arrow for "runs toward ..." and "carries the ball ...".
    if text.startswith("walks toward"):
        return "runs toward" + text[len("walks toward"):]
    if text.startswith("dribbles the ball"):
        return "carries the ball" + text[len("dribbles the ball"):]
    return text


def results_markdown(run: RunResult) -> str:
    """The run's results as a Markdown table, one row per episode after the summary."""
    s = run.summary()
    lo, hi = s["goals_95ci"]
    med = s["median_cycles_to_goal"]
    lines = [
        f"# rcssserver episodes: decider {s['decider']}, rivals {s['rivals']}, "
        f"field {s['field']}", "",
        "| episodes | goals/episode (95% CI) | median cycles to goal | timeouts | tackles "
        "| out | back | stalled |",
        "| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |",
        f"| {s['episodes']} | {s['goals_per_episode']:.2f} ({lo:.2f}-{hi:.2f}) | "
        f"{'-' if med is None else f'{med:g}'} | {s['timeouts']} | {s['tackles']} | "
        f"{s['endings']['out']} | {s['endings']['back']} | {s['endings']['stalled']} |", "",
        "Endings: " + (", ".join(f"{k} {v}" for k, v in s["endings"].items() if v) or "none")
        + f". Side: {'right (the pitch mirrored)' if s['side'] == 'r' else 'left'}."
        + (f" The run failed: {s['failure']}." if s["failure"] else ""), "",
        f"{decisions_text(s['decisions'], s['hits'], s['misses'], s['loops']).capitalize()}; "
        f"{s['fallback_cycles']} cycles of the safe move while learning. Collisions (entries "
        f"into a home a rival held): {s['collisions']}; commands the guard replaced: "
        f"{s['guarded_cycles']}. Rules learned "
        f"before kick-off {s['learned_before_kickoff']}, during play {s['learned']}. "
        f"Server error replies: {s['server_errors']}. Client work per cycle (after "
        f"parsing): median {_us(s['cycle_us_median'])}, 99th percentile "
        f"{_us(s['cycle_us_p99'])}.", "",
        "| episode | ending | cycles | decisions | hits | misses | start ball | start player |",
        "| ---: | --- | ---: | ---: | ---: | ---: | --- | --- |",
    ]
    for e in run.episodes:
        lines.append(f"| {e.episode + 1} | {e.ending} | {e.cycles} | {e.decisions} | {e.hits} "
                     f"| {e.misses} | {e.start['ball']} | {e.start['player']} |")
    return "\n".join(lines) + "\n"


def decisions_text(decisions: int, hits: int, misses: int, loops: int) -> str:
    """``116 decisions: 112 answered by the knowledge base, 0 missed, 4 not asked of it
    (...)``: parts that add up to the whole, each noun in its number."""
    def n(count: int, word: str) -> str:
        return f"{count} {word}{'' if count == 1 else 's'}"

    other = decisions - hits - misses
    text = (f"{n(decisions, 'decision')}: {hits} answered by the knowledge base, "
            f"{misses} missed" + (f" ({n(loops, 'loop')})" if loops else ""))
    if other:
        text += (f", {other} not asked of it (a shot the navigation took, a wait, or a "
                 "decider that does not use it)")
    return text


def _us(value: float | None) -> str:
    return "-" if value is None else f"{value:.0f} us"


def write_episode(out: OutputFolder, result: EpisodeResult, records: list[dict[str, Any]], *,
                  scenario: dict[str, Any], replay: bool = True,
                  pitch: HalfField = RCSS) -> list[Path]:
    """Write an episode's log (and its replay page, on ``pitch``'s homes) into ``out``'s
    ``episodes/``; the paths written. A file there that etkb did not write is refused
    (:class:`~etkb.errors.OutputConflictError`) and left as it was."""
    log_name, page_name = episode_names(result.episode)
    paths = [out.write(log_name, "".join(json.dumps(r, separators=(",", ":")) + "\n"
                                         for r in records))]
    if replay and records:
        log = episode_replay_log(result, records, scenario=scenario, pitch=pitch)
        title = f"etkb on rcssserver: episode {result.episode + 1}, {result.ending}"
        paths.append(out.write(page_name, replay_html(log, title=title)))
    return paths


def planned_names(episodes: int) -> list[str]:
    """Every file a run of ``episodes`` episodes writes (to check before playing)."""
    names = ["results.json", "results.md"]
    for i in range(episodes):
        names += list(episode_names(i))
    return names

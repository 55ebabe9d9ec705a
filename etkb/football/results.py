"""What a run leaves behind: the results table and the replay pages of chosen episodes.

The replay page is the project's (``etkb/templates/replay.html.j2``, the page of the
own match and of the simulator client), fed with an episode of the game in the
match log's shape: our player, the other players on the attacked half and the ball,
each one's place home and membership degrees (the grid mapper's), and the decision
of every step with its explanation. Players in our own half are drawn on the
halfway line, where the knowledge base reads them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..mapping.geometry import HalfField
from ..mapping.grid import GridMapper
from ..pages import render
from .endings import ENDINGS
from .observation import KEEPER_ROLE

__all__ = ["replay_log", "replay_page", "results_markdown", "LEGEND"]

LEGEND = (("#1f5fd1", "ours"), ("#d0312d", "their players"), ("#f29d12", "their keeper"),
          ("#ffffff", "ball"))


def replay_log(records: list[dict[str, Any]], *, pitch: HalfField, scenario: str,
               decider: str, seed: int, episode: int, ending: str) -> dict[str, Any]:
    """An episode's per-step records (:meth:`DeciderPlayer.record`) in the match log's shape."""
    if not records:
        raise ValueError("records must hold at least one step, actual value: 0 steps")
    n_theirs = max(len(r["theirs"]) for r in records)
    n_mates = max(len(r["mates"]) for r in records)
    roles = records[0]["roles"]
    roster = [{"name": "etkb", "team": "us", "role": "striker"}]
    roster += [{"name": "keeper" if roles[i] == KEEPER_ROLE else f"them {i}", "team": "them",
                "role": "keeper" if roles[i] == KEEPER_ROLE else "field"}
               for i in range(n_theirs)]
    roster += [{"name": f"mate {i + 1}", "team": "us", "role": "mate"} for i in range(n_mates)]
    mapper = GridMapper(pitch, outside="clip")
    header = {
        "format": "etkb-match-log", "version": 1, "seed": seed,
        "config": {"ticks": len(records), "attack_ticks": len(records), "teammates": n_mates,
                   "rivals": [r["role"] for r in roster[1:1 + n_theirs]],
                   "pitch": pitch.log_dict()},
        "centres": [[round(x, 4), round(y, 4)] for x, y in
                    (pitch.centre(h) for h in pitch.grid.homes)],
        "roster": roster, "deciders": [decider], "mapper": "grid",
        "source": "gfootball", "scenario": scenario, "episode": episode + 1,
    }
    half = pitch.width / 2
    ticks = []
    for k, r in enumerate(records):
        theirs = (r["theirs"] + [r["theirs"][-1]] * n_theirs)[:n_theirs]
        mates = (r["mates"] + [r["mates"][-1]] * n_mates)[:n_mates] if r["mates"] else []
        pts = [r["me"], *theirs, *mates, r["ball"][:2]]
        xy = np.array([[min(max(x, 0.0), pitch.length), min(max(y, -half), half)]
                       for x, y in pts], dtype=np.float64)
        homes, memberships = mapper.map(xy)
        last = k == len(records) - 1
        events = [ending] if last else []
        c = r.get("choice")
        decision = {
            "robot": 0, "action": r["doing"] if r["doing"] else r["action"],
            "kind": c["kind"] if c else "builtin", "robot_to": c["robot_to"] if c else None,
            "ball_to": c["ball_to"] if c else None, "rule": c["rule"] if c else "builtin",
            "kb": c["kb"] if c else "",
            "explanation": (c["explanation"] if c else "the game's own AI plays our player")
            + f"\ngame action: {r['action']}",
            "view": {"robot": r["homes"]["read"], "ball": r["homes"]["ball"],
                     "occupied": r["homes"]["occupied"]} if "homes" in r else
            {"robot": int(homes[0]), "ball": int(homes[-1]), "occupied": []},
        }
        ticks.append({
            "t": k, "attack": 0, "score": int(last and ending == "goal"),
            "positions": [[round(float(x), 3), round(float(y), 3)] for x, y in xy],
            "homes": [int(h) for h in homes],
            "memberships": np.round(memberships, 3).tolist(),
            "owner": 0 if r["has_ball"] else None, "decisions": [decision], "events": events,
        })
    summary = {"goals": int(ending == "goal"), "attacks": 1, "collisions": 0}
    return {"header": header, "summary": summary, "ticks": ticks}


def replay_page(log: dict[str, Any], *, title: str) -> str:
    """The replay page of a :func:`replay_log` as HTML text."""
    header = log["header"]
    s = log["summary"]
    line = f"{header['scenario']} episode {header['episode']}: " + (
        "goal" if s["goals"] else log["ticks"][-1]["events"][0])
    return render("replay.html.j2", title=title, seed=header["seed"],
                  deciders=", ".join(header["deciders"]), summary_line=line, legend=LEGEND,
                  log=log)


def results_markdown(summaries: list[dict[str, Any]]) -> str:
    """The results table of one or more runs (one row each)."""
    head = ("| scenario | decider | mode | episodes | goals/episode (95%) | "
            + " | ".join(ENDINGS) + " | median steps to goal | collisions | "
            "decisions/step | µs/decision | etkb µs/step | game µs/step |")
    rule = "|" + "---|" * (head.count("|") - 1)
    rows = [head, rule]
    for s in summaries:
        lo, hi = s["goals_95ci"]
        rows.append(
            f"| {s['scenario']} | {s['decider']} | {s['mode']} | {s['episodes']} | "
            f"{s['goals_per_episode']:.3f} ({lo:.3f}–{hi:.3f}) | "
            + " | ".join(str(s["endings"][k]) for k in ENDINGS)
            + f" | {_v(s['median_steps_to_goal'])} | {s['collisions']} | "
            f"{s['decisions_per_step']:.3f} | {_v(s['decide_us_per_decision'])} | "
            f"{_v(s['etkb_us_per_step'])} | {_v(s['game_us_per_step'])} |")
    return "\n".join(rows) + "\n"


def _v(x: Any) -> str:
    return "—" if x is None else f"{x:g}"

"""The match as a page a person can watch (paper: Figure 5, "simulation visualizations").

:func:`write_replay` writes one self-contained HTML file: the half field with its
place homes, the agents and the ball, each object's place home and the membership
shading of the selected object, the decision of every robot of ours with its
explanation, a timeline slider, play/pause and step buttons. The match log is
embedded in the page as JSON and drawn by a small inline script on a canvas; the
page loads nothing from the network. The page is the template
``etkb/templates/replay.html.j2`` with its CSS and JavaScript beside it.

Keys: space plays or pauses, the arrow keys step one tick, Home/End jump; a list
of buttons jumps to every end of an attack and every knowledge-base miss.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..pages import render

__all__ = ["write_replay", "replay_html"]

LEGEND = (("#1f5fd1", "ours"), ("#d0312d", "defenders"), ("#f29d12", "goalkeeper"),
          ("#ffffff", "ball"))
"""The colours of the page's legend, as the script draws them."""

def _summary_line(summary: dict[str, Any]) -> str:
    bits = [f"{summary.get('goals', 0)} goals in {summary.get('attacks', 0)} attacks"]
    if "kb_rules_before" in summary:
        bits.append(f"knowledge base {summary['kb_rules_before']} → "
                    f"{summary['kb_rules_after']} rules ({summary.get('hits', 0)} hits, "
                    f"{summary.get('misses', 0)} misses)")
    bits.append(f"{summary.get('collisions', 0)} collisions with occupied homes")
    return " · ".join(bits)


def replay_html(log: dict[str, Any], *, title: str = "etkb match") -> str:
    """The replay page for a match log (``{"header", "summary", "ticks"}``) as HTML text."""
    for key in ("header", "ticks"):
        if key not in log:
            raise ValueError(f"log must have a {key!r} entry, actual keys: {sorted(log)}")
    if not log["ticks"]:
        raise ValueError("log must hold at least one tick, actual value: 0 ticks")
    header, summary = log["header"], log.get("summary", {})
    return render("replay.html.j2", title=title, seed=header.get("seed"),
                  deciders=", ".join(dict.fromkeys(header.get("deciders", []))) or "?",
                  summary_line=_summary_line(summary), legend=LEGEND, log=log)


def write_replay(path: str | Path, log: dict[str, Any], *, title: str = "etkb match") -> Path:
    """Write the replay page of ``log`` to ``path``; returns the path."""
    path = Path(path)
    path.write_text(replay_html(log, title=title), encoding="utf-8")
    return path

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

from ..pages import LEGEND, replay_html, write_replay

__all__ = ["write_replay", "replay_html", "LEGEND"]

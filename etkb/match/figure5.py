"""One tick of a match as a still picture (the paper's Figure 5, "Soccer match simulation").

:func:`draw_tick` draws, from a match log, the half field with its place homes, the
membership degrees of the ball as shading, every agent with its name, and what each
robot of ours does this tick (where it runs, where the ball goes), with the
decision's rule in the caption. The replay page shows every tick; this is the one
picture for a report.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..files import atomic_figure

__all__ = ["draw_tick", "telling_tick"]

_COLOURS = {"us": "#1f5fd1", "keeper": "#f29d12", "them": "#d0312d"}


def telling_tick(log: dict[str, Any]) -> int:
    """A tick worth a picture: the first shot of the match, else the first tick."""
    for i, tick in enumerate(log["ticks"]):
        if "shot" in tick["events"]:
            return i
    return 0


def _legend(ax: Any, plt: Any) -> None:
    """What each mark is, on the pitch's green so that the white marks show."""
    from matplotlib.lines import Line2D

    def dot(colour: str, edge: str = "white", size: float = 9) -> Line2D:
        return Line2D([], [], ls="none", marker="o", ms=size, mfc=colour, mec=edge, mew=1.5)

    handles = [dot(_COLOURS["us"]), dot(_COLOURS["keeper"]), dot(_COLOURS["them"]),
               dot("white", "black", 7),
               Line2D([], [], color="white", lw=1.6, marker=">", ms=5),
               Line2D([], [], color="#ffe14d", lw=1.6, marker=">", ms=5)]
    labels = ["our robots", "their goalkeeper", "their field players", "the ball (ringed)",
              "where a robot runs", "where the ball goes"]
    legend = ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.01),
                       ncol=3, fontsize=8, frameon=True, facecolor="#2f7d3b",
                       edgecolor="none", labelcolor="white")
    legend.set_zorder(8)


def draw_tick(log: dict[str, Any], index: int, path: str | Path) -> Path:
    """Draw tick ``index`` of ``log`` (``{"header", "ticks"}``) to the PNG ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    ticks = log["ticks"]
    if not 0 <= index < len(ticks):
        raise ValueError(f"index must be a tick 0..{len(ticks) - 1} of the log, "
                         f"actual value: {index!r}")
    header, tick = log["header"], ticks[index]
    pitch = header["config"]["pitch"]
    length, width, goal = pitch["length"], pitch["width"], pitch["goal_width"]
    cols, rows = pitch["grid"]
    cw, cl = width / cols, length / rows
    roster = header["roster"]
    n = len(roster)

    fig, ax = plt.subplots(figsize=(8.4, 7.0), dpi=110)
    # Screen x is the field's y (left to right), screen y the field's x (goal at the top),
    # as in the paper's numbering of the homes.
    ax.add_patch(Rectangle((-width / 2, 0), width, length, color="#2f7d3b", zorder=0))
    ball_u = tick["memberships"][n]
    for h in range(1, cols * rows + 1):
        r, c = divmod(h - 1, cols)
        x0, y0 = -width / 2 + c * cw, length - (r + 1) * cl
        ax.add_patch(Rectangle((x0, y0), cw, cl, fill=True, color="#ffeb3b",
                               alpha=0.75 * ball_u[h - 1], lw=0, zorder=1))
        ax.add_patch(Rectangle((x0, y0), cw, cl, fill=False, ec="white", lw=0.8, ls="--",
                               alpha=0.6, zorder=2))
        # Above the markers, on a dark patch: a robot standing there never hides the number.
        ax.text(x0 + 0.6, y0 + cl - 0.8, str(h), color="white", fontsize=9, va="top", zorder=7,
                bbox={"boxstyle": "round,pad=0.15", "fc": "#1b4d24", "ec": "none",
                      "alpha": 0.8})
        if ball_u[h - 1] >= 0.005:
            ax.text(x0 + cw - 0.6, y0 + 0.6, f"{ball_u[h - 1]:.2f}", color="#222",
                    fontsize=7, ha="right", zorder=3)
    ax.plot([-width / 2, width / 2, width / 2, -width / 2, -width / 2],
            [0, 0, length, length, 0], color="white", lw=1.5, zorder=3)
    ax.plot([-goal / 2, goal / 2], [length, length], color="white", lw=5, zorder=3)
    positions = tick["positions"]
    bx, by = positions[n]
    for d in tick["decisions"]:
        rx, ry = positions[d["robot"]]
        action = d.get("action", "")
        target = None
        if action.startswith("runs toward") and d["robot_to"]:
            target, start, colour = header["centres"][d["robot_to"] - 1], (rx, ry), "white"
        elif action.startswith("carries") and d["ball_to"]:
            target, start, colour = header["centres"][d["ball_to"] - 1], (bx, by), "#ffe14d"
        elif action == "shoots":
            target, start, colour = (length, 0.0), (bx, by), "#ffe14d"
        if target is not None:
            ax.annotate("", xy=(target[1], target[0]), xytext=(start[1], start[0]),
                        arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.6}, zorder=4)
    for agent, (x, y) in zip(roster, positions, strict=False):
        colour = _COLOURS["us"] if agent["team"] == "us" else _COLOURS.get(agent["role"],
                                                                            _COLOURS["them"])
        ax.scatter([y], [x], s=90, color=colour, edgecolors="white", linewidths=1.5, zorder=5)
        # On a dark patch: the keeper's name, beyond the goal line, stays readable too.
        ax.text(y + 1.0, x + 1.0, agent["name"], color="white", fontsize=8, zorder=6,
                bbox={"boxstyle": "round,pad=0.2", "fc": "#222", "ec": "none", "alpha": 0.6})
    ax.scatter([by], [bx], s=320, facecolors="none", edgecolors="#ffe14d", linewidths=2,
               zorder=6)  # a ring: the ball is found at a glance
    ax.scatter([by], [bx], s=60, color="white", edgecolors="black", linewidths=1.2, zorder=6)
    _legend(ax, plt)
    ax.set_xlim(-width / 2 - 1, width / 2 + 1)
    ax.set_ylim(-1, length + 4)
    ax.set_aspect("equal")
    ax.axis("off")
    lines = [f"tick {tick['t']} (attack {tick['attack'] + 1}), seed {header['seed']}: "
             + ", ".join(f"{roster[d['robot']]['name']} {d.get('action', d['kind'])}"
                         f"{' [' + d['rule'] + ']' if d['rule'] else ''}"
                         for d in tick["decisions"]),
             "shading: the ball's membership degrees in the place homes"]
    ax.set_title("\n".join(lines), fontsize=8.5, loc="left")
    path = Path(path)
    atomic_figure(fig, path, bbox_inches="tight")
    plt.close(fig)
    return path

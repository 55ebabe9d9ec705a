"""Draw etkb's layers and the imports between its rooms: ``make architecture``.

Reads the layers from the import-linter contract in ``pyproject.toml`` and the
imports from the code itself (grimp, which import-linter uses), then draws one
box per room, lowest layer at the bottom, and one arrow per room that imports
another. Usage: ``python docs/tools/import_graph.py docs/architecture.png``.
"""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path

import grimp
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def layers() -> list[list[str]]:
    """The contract's layers, lowest first, each a list of its rooms."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    contract = next(c for c in config["tool"]["importlinter"]["contracts"]
                    if c["type"] == "layers")
    out = []
    for layer in reversed(contract["layers"]):
        names = [n.strip().strip("()") for n in layer.replace("|", ":").split(":")]
        out.append([n for n in names if n])
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Draw etkb's layers and the imports "
                                     "between its rooms.")
    parser.add_argument("target", nargs="?", type=Path,
                        default=ROOT / "docs" / "architecture.png",
                        help="the picture to write (default: docs/architecture.png)")
    target = parser.parse_args(argv).target
    graph = grimp.build_graph("etkb")
    rows = [[m for m in row if m in graph.modules] for row in layers()]
    rows = [row for row in rows if row]
    where: dict[str, tuple[float, float]] = {}
    for y, row in enumerate(rows):
        # Rooms alone in their layer zig-zag, so that arrows do not run through boxes.
        shift = 0.0 if len(row) > 1 else (0.15 if y % 2 else -0.15)
        for i, module in enumerate(row):
            where[module] = ((i + 1) / (len(row) + 1) + shift, float(y))
    fig, ax = plt.subplots(figsize=(9, 0.9 * len(rows) + 1), dpi=120)
    for a in where:
        for b in where:
            if a != b and graph.direct_import_exists(importer=a, imported=b, as_packages=True):
                (xa, ya), (xb, yb) = where[a], where[b]
                ax.annotate("", xy=(xb, yb + 0.18), xytext=(xa, ya - 0.18),
                            arrowprops={"arrowstyle": "->", "color": "#7a8ca3", "lw": 0.8,
                                        "alpha": 0.7, "shrinkA": 2, "shrinkB": 2})
    for module, (x, y) in where.items():
        ax.text(x, y, module.removeprefix("etkb."), ha="center", va="center", fontsize=10,
                bbox={"boxstyle": "round,pad=0.35", "fc": "#e8f0e3", "ec": "#2f6b3a"})
    ax.set_xlim(0, 1)
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ax.axis("off")
    ax.set_title("etkb: its rooms in layers, lowest first; an arrow is an import", fontsize=11)
    fig.tight_layout()
    fig.savefig(target)
    print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

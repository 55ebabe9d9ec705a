"""The mapping stage for the pipeline: Figure 6 and the uncalibrated camera frame."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from ..mapping.figure6 import (
    ari_vs_queries,
    camera_frame,
    plot_camera,
    plot_figure6,
    summarise,
    write_scores,
    write_summary,
)
from ..progress import SILENT, Reporter

__all__ = ["reproduce_stage"]


def reproduce_stage(out: Path, *, seed: int, quick: bool, progress: Reporter = SILENT,
                    workers: int | None = None) -> dict[str, Any]:
    """Write Figure 6 (PNG + CSV) and the camera-frame comparison under ``out``.

    ``quick`` uses 300 points, 2 seeds and 3 query budgets (seconds); the default
    1,000 points, 5 seeds and 7 budgets (about half a minute on two cores). Seeds are
    ``seed, seed + 1, ...``. The seeds, methods and budgets run in ``workers``
    processes (default: one per CPU), with the same results as one process.
    """
    if workers is None:
        workers = os.cpu_count() or 1
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    n = 300 if quick else 1000
    seeds = tuple(range(seed, seed + (2 if quick else 5)))
    queries = (0, 100, 200) if quick else (0, 25, 50, 100, 150, 200, 300)
    t0 = time.perf_counter()
    scores = ari_vs_queries(n=n, seeds=seeds, queries=queries, progress=progress,
                            workers=workers)
    write_scores(out / "figure6_scores.csv", scores)
    write_summary(out / "figure6.csv", scores)
    plot_figure6(scores, out / "figure6.png",
                 title=f"Figure 6 on synthetic field data: {n} points, seeds {seeds[0]}.."
                       f"{seeds[-1]}")
    cam = camera_frame(n=n, seeds=seeds, progress=progress, workers=workers)
    write_summary(out / "camera_frame.csv", cam)
    plot_camera(cam, out / "camera_frame.png")
    ari = summarise(scores)
    top = max(queries)
    cam_acc = summarise(cam, "accuracy")

    def pm(m: str, q: int) -> str:
        mean, std = ari[m][q]
        return f"{mean:.3f} ± {std:.3f}"

    where = f"{n} points, seeds {seeds[0]}..{seeds[-1]}"
    headline: list[dict[str, Any]] = [
        {"what": f"ARI, fixed grid ({where}; the ceiling: noise crosses borders)",
         "ours": pm("grid", 0), "paper": ""},
        {"what": "ARI, MKFC (the paper's method) / fuzzy c-means",
         "ours": f"{pm('mkfc', 0)} / {pm('fcm', 0)}",
         "paper": "MKFC beats k-means, HC and MPCK-means (Figure 6)"},
        {"what": "ARI, k-means ×10 / hierarchical (ward)",
         "ours": f"{pm('kmeans', 0)} / {pm('ward', 0)}", "paper": "below MKFC (Figure 6)"},
        {"what": f"ARI, MPCK-means with E&C queries: 0 → {top} queries",
         "ours": f"{pm('mpck_ec', 0)} → {pm('mpck_ec', top)}",
         "paper": "levels off; below MKFC (Figure 6)"},
        {"what": f"ARI, MPCK-means with random queries: 0 → {top} queries",
         "ours": f"{pm('mpck_random', 0)} → {pm('mpck_random', top)}", "paper": ""},
        {"what": f"ARI, MKFC seeded by E&C neighbourhoods: 0 → {top} queries",
         "ours": f"{pm('mkfc_ec', 0)} → {pm('mkfc_ec', top)}",
         "paper": "MKFC rises with the number of queries (Figure 6)"},
        {"what": "uncalibrated camera frame, points in their true home: grid with the true "
                 "calibration / grid with a bounding-box calibration / k-means + projective "
                 "matching / MKFC + projective matching",
         "ours": " / ".join(f"{cam_acc[m][0][0]:.3f}"
                            for m in ("grid_calibrated", "grid_bbox", "kmeans", "mkfc")),
         "paper": ""},
    ]
    return {
        "headline": headline,
        "figures": [
            {"file": "figure6.png",
             "caption": f"Figure 6: adjusted Rand index of each clustering method against the "
                        f"number of must-link/cannot-link queries ({where}; mean ± one standard "
                        "deviation over seeds)"},
            {"file": "camera_frame.png",
             "caption": "An uncalibrated camera frame: share of positions each method maps to "
                        "their true place home"},
        ],
        "artefacts": ["figure6.png", "figure6.csv", "figure6_scores.csv",
                      "camera_frame.png", "camera_frame.csv"],
        "ari": {m: round(by_q[top][0], 4) for m, by_q in ari.items()},
        "ari_at_0_queries": {m: round(by_q[0][0], 4) for m, by_q in ari.items()},
        "queries": top,
        "points": n,
        "seeds": list(seeds),
        "camera_accuracy": {m: round(v[0][0], 4) for m, v in cam_acc.items()},
        "seconds": round(time.perf_counter() - t0, 1),
    }

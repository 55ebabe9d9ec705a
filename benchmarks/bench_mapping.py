"""Mapping speed and the Figure 6 comparison at larger sizes.

    python benchmarks/bench_mapping.py                 # speed and pairing (seconds)
    python benchmarks/bench_mapping.py --figure 10000  # plus ARI per method on 10k points

Speed: mapping the 23 objects of a full tick (22 players and the ball) with the fixed
grid, printed against a baseline measured in the same run (the scalar ``home_of`` per
object, a plain Python loop), and MKFC's fit on 1,000 points and its out-of-sample map
of one tick.
"""

from __future__ import annotations

import argparse

import harness
import numpy as np
from sklearn.metrics import adjusted_rand_score

from etkb.mapping.clustering import ClusterMapper, match_homes, method
from etkb.mapping.figure6 import ari_vs_queries, summarise
from etkb.mapping.fuzzy import MultipleKernelFCM
from etkb.mapping.geometry import RCSS
from etkb.mapping.grid import GridMapper
from etkb.mapping.synthetic import field_sample, random_camera


def speed() -> None:
    rng = np.random.default_rng(0)
    tick = rng.uniform([0, -34], [52.5, 34], size=(23, 2))
    grid = GridMapper()
    t = harness.interleaved({"base": lambda: [RCSS.home_of(x, y) for x, y in tick],
                             "full": lambda: grid.map(tick), "homes": lambda: grid.homes(tick)},
                            rounds=5, number=2000)
    base, full, homes = (t[k].best for k in ("base", "full", "homes"))
    print(f"baseline  scalar home_of x 23 (Python loop)  {base * 1e6:8.1f} us")
    print(f"grid      map(23) homes + memberships      {full * 1e6:8.1f} us"
          f"  ({base / full:5.1f}x faster than baseline)")
    print(f"grid      homes(23) only                    {homes * 1e6:8.1f} us"
          f"  ({base / homes:5.1f}x faster than baseline)")
    data = field_sample(1000, seed=0)
    with harness.stopwatch() as fitting:
        mk = MultipleKernelFCM(seed=0).fit(data.points)
    fit = fitting.wall
    km = ClusterMapper(method("kmeans", seed=0)).fit(data.points)
    t = harness.interleaved({"mk": lambda: mk.memberships(tick), "km": lambda: km.map(tick)},
                            rounds=5, number=200)
    mk_map, km_map = t["mk"].best, t["km"].best
    print(f"MKFC      fit on 1,000 points ({len(mk.objective_)} iterations)  {fit * 1e3:8.1f} ms")
    print(f"MKFC      map(23) against 1,000 training points {mk_map * 1e6:8.1f} us"
          f"  ({mk_map / full:5.1f}x the grid)")
    print(f"k-means   map(23) after fit                 {km_map * 1e6:8.1f} us"
          f"  ({km_map / full:5.1f}x the grid)")


def pairing(n: int = 1000, seeds: int = 4) -> None:
    """Clusters to homes, one to one (Hungarian) against nearest home: points right."""
    print(f"\nclusters -> homes on {n} points, seeds 0..{seeds - 1}: fraction in the true home")
    for name in ("kmeans", "fcm", "mkfc", "ward"):
        acc = {"hungarian": [], "nearest": []}
        for seed in range(seeds):
            data = field_sample(n, seed=seed)
            model = method(name, seed=seed).fit(data.points)
            for how in acc:
                homes = match_homes(model.centres_, pairing=how)[0][model.labels_]
                acc[how].append(float((homes == data.truth).mean()))
        print(f"  {name:<7} hungarian {np.mean(acc['hungarian']):.3f}"
              f"   nearest {np.mean(acc['nearest']):.3f}")


def mkfc_weights(n: int = 1000, seeds: int = 5) -> None:
    """The kernel weights MKFC learns on field data (default kernels)."""
    ws = np.array([MultipleKernelFCM(seed=s).fit(field_sample(n, seed=s).points).weights_
                   for s in range(seeds)])
    print(f"\nMKFC weights on {n} points, seeds 0..{seeds - 1} (Gaussian 0.15, 0.3, 0.6 "
          f"x RMS radius, linear): mean {np.round(ws.mean(0), 3).tolist()}")


def camera_failures(n: int = 800, seeds: int = 12) -> None:
    """k-means + projective matching per camera seed: points right against the best pairing."""
    print(f"\ncamera frame, k-means on {n} points: fraction right (majority-vote pairing)")
    for seed in range(seeds):
        data = field_sample(n, seed=seed)
        px = random_camera(seed).to_image(data.points)
        mapper = ClusterMapper(method("kmeans", seed=0), transform="projective").fit(px)
        labels = mapper.clusterer.labels_
        best = np.array([np.bincount(data.truth[labels == c], minlength=17).argmax()
                         for c in range(16)])
        print(f"  camera seed {seed:>2}: {(mapper.fitted_homes() == data.truth).mean():.3f}"
              f"  ({(best[labels] == data.truth).mean():.3f})")


def figure(n: int, seeds: int) -> None:
    with harness.stopwatch() as run:
        scores = ari_vs_queries(n=n, seeds=tuple(range(seeds)), queries=(0, 200),
                                methods=("grid", "kmeans", "ward", "fcm", "mkfc", "mpck_ec"))
        ari = summarise(scores)
    print(f"\nARI on {n} points, {seeds} seeds ({run.wall:.0f} s):")
    for m, by_q in ari.items():
        cells = "  ".join(f"{q:>3} queries {mean:.3f} ± {std:.3f}"
                          for q, (mean, std) in by_q.items())
        print(f"  {m:<8} {cells}")
    data = field_sample(n, seed=0)
    homes, _ = GridMapper().map(data.points)
    print(f"  (grid on seed 0: {adjusted_rand_score(data.truth, homes):.3f})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--figure", type=int, metavar="N", help="also score methods on N points")
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args()
    speed()
    pairing()
    mkfc_weights()
    camera_failures()
    if args.figure:
        figure(args.figure, args.seeds)


if __name__ == "__main__":
    main()

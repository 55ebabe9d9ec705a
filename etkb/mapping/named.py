"""The mappers by name, as every world's ``--mapper`` chooses them.

``grid`` is the fixed grid; the others are the clustering methods of
:mod:`etkb.mapping.clustering`, fitted on synthetic positions around the home
centres and matched to the place homes (the paper's is ``mkfc``).
"""

from __future__ import annotations

from .geometry import HalfField
from .grid import GridMapper, Mapper

__all__ = ["MAPPERS", "named_mapper"]

MAPPERS = ("grid", "mkfc", "fcm", "kmeans", "ward")
"""How positions become place homes: the fixed grid (the run-time default) or a
clustering method fitted on a synthetic sample of field positions (the paper's own
method is ``mkfc``, multiple-kernel fuzzy c-means)."""


def named_mapper(name: str, pitch: HalfField, *, seed: int = 0, sample: int = 1000) -> Mapper:
    """The mapper called ``name`` (:data:`MAPPERS`) for ``pitch``'s place homes.

    A clustering mapper is fitted on ``sample`` positions drawn around the home
    centres (:func:`etkb.mapping.synthetic.field_sample`, seeded), its clusters matched
    to the place homes; the grid needs no fitting.
    """
    if name == "grid":
        return GridMapper(pitch)
    if name not in MAPPERS:
        raise ValueError(f"mapper must be one of {', '.join(MAPPERS)}, actual value: {name!r}")
    from .clustering import ClusterMapper, method
    from .synthetic import field_sample

    data = field_sample(sample, seed=seed, geometry=pitch)
    return ClusterMapper(method(name, seed=seed), geometry=pitch).fit(data.points)

"""Continuous positions to place homes: field geometry, the grid, fuzzy clustering, Figure 6."""

from __future__ import annotations

from ..exports import lazy_exports

__all__, __getattr__ = lazy_exports(__name__, {
    "geometry": ("HalfField", "RCSS", "SSL_DIV_A", "SSL_DIV_B"),
    "grid": ("Mapper", "GridMapper", "mapped_homes"),
    "named": ("MAPPERS", "named_mapper"),
    "clustering": ("ClusterMapper",),
})

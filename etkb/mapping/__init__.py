"""Continuous positions to place homes: field geometry, the grid, fuzzy clustering, Figure 6."""

"""Stage 4 of the paper: the continuous field, mapping positions to place homes, the match."""

"""The match on the half field (Figure 5): physics, rivals, deciders, play, comparisons, replay."""

"""The navigation policy below every world: views, choices, deciders, commitments, rules.

A world (the own match :mod:`etkb.match`, the rcssserver client :mod:`etkb.rcss`)
reads its state into a :class:`View`, asks a :class:`Decider` for a :class:`Choice`,
keeps it as a :class:`Commitment` and carries it out. Worlds import from here and
never from each other (the import contract in ``pyproject.toml``).
"""

from .choice import KINDS, Choice, Decider, DeciderBase, Kind, View
from .commitment import COMMITMENTS, Commitment, CommitmentRules
from .deciders import EngineDecider, HeuristicDecider, RandomDecider, StraightDecider
from .world import PolicyPlayer, Scene, World

__all__ = ["KINDS", "Kind", "View", "Choice", "Decider", "DeciderBase", "Commitment",
           "CommitmentRules", "COMMITMENTS", "EngineDecider", "StraightDecider", "HeuristicDecider",
           "RandomDecider", "World", "Scene", "PolicyPlayer"]

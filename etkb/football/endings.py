"""How an episode of the game ended, read from its last two frames.

The academy scenarios end an episode on a score, when the ball goes out of play
(the game leaves its ``normal`` mode), when the other team takes the ball, and after
the scenario's ``game_duration`` steps. :func:`ending` names the way it ended:

- ``goal``: our score went up;
- ``keeper``: their keeper holds the ball (a catch), or the ball was turned behind
  their goal line (a corner: a save or a block);
- ``lost``: another of their players took the ball (a tackle, an interception);
- ``out``: the ball left the pitch off us (a goal kick or a throw-in);
- ``foul``: the game stopped for a free kick or a penalty;
- ``conceded``: their score went up;
- ``time``: the steps ran out (or the game ended for none of these).

A step that does not end the episode has no ending (``None``), however the game
mode changes: a full game goes on after a goal or a throw-in.

>>> from etkb.football.observation import Frame
>>> f = Frame(((0.0, 0.0),), ((54.0, 0.0),), (0,), (50.0, 0.0, 0.1), (0.0, 0.0), -1, -1, 0,
...           0, (0, 0), 100, (0,) * 13)
>>> from dataclasses import replace
>>> ending(f, replace(f, score=(1, 0)), done=True)
'goal'
>>> ending(f, replace(f, owner_team=1, owner_player=0), done=True)
'keeper'
>>> ending(f, replace(f, game_mode=5), done=True), ending(f, f, done=False)
('out', None)
"""

from __future__ import annotations

from .observation import KEEPER_ROLE, THEIRS, Frame

__all__ = ["ENDINGS", "ending"]

ENDINGS: tuple[str, ...] = ("goal", "keeper", "lost", "out", "foul", "conceded", "time")
"""Every ending, in the order the results list them."""

_MODE_ENDING = {2: "out", 3: "foul", 4: "keeper", 5: "out", 6: "foul"}
"""goal kick, free kick, corner, throw-in, penalty (the game's ``e_GameMode``)"""


def ending(before: Frame, after: Frame, *, done: bool) -> str | None:
    """The ending of the step from ``before`` to ``after`` (``None`` unless ``done``)."""
    if not done:
        return None
    if after.score[0] > before.score[0]:
        return "goal"
    if after.score[1] > before.score[1]:
        return "conceded"
    if after.owner_team == THEIRS and 0 <= after.owner_player < len(after.their_roles):
        return "keeper" if after.their_roles[after.owner_player] == KEEPER_ROLE else "lost"
    if after.game_mode != before.game_mode and after.game_mode in _MODE_ENDING:
        return _MODE_ENDING[after.game_mode]
    return "time"

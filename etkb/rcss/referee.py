"""How an attack ends on the referee's calls, for the team playing on ``side``.

rcssserver's referee announces every change of play mode (the trainer hears them:
``(hear referee T kick_in_r)``) and every goal (``goal_l_3``: the third goal of the
left team). An episode is one attack, so the first call that stops play ends it,
with that call's own ending; the attack never goes on into the set play, so a touch
twice at a set play (``free_kick_fault_l``) does not arise. The referee puts the
ball back on the line in the step it goes out, so a ball "out" is known only from
its call (``kick_in``, ``goal_kick``, ``corner_kick``).

The calls (the server's play modes, ``PlayMode`` in upstream's ``types.h``, and its
referee's messages), with ``s`` our side and ``o`` the other:

=====================================================  ===============
call                                                   ending
=====================================================  ===============
``goal_s_N``                                           ``goal``
``goal_o_N``                                           ``conceded``
``goalie_catch_ball_o`` (and its ``free_kick_o``)      ``caught``
``kick_in_l``, ``kick_in_r``                           ``kick_in``
``goal_kick_l``, ``goal_kick_r``                       ``goal_kick``
``corner_kick_l``, ``corner_kick_r``                   ``corner_kick``
``foul_charge_*``, ``foul_push_*``,                    ``foul``
``foul_multiple_attack_*``, ``foul_ballout_*``
``free_kick_*``, ``indirect_free_kick_*``              ``free_kick``
``offside_*``                                          ``offside``
``back_pass_*``                                        ``back_pass``
``drop_ball``                                          ``drop_ball``
``free_kick_fault_*``, ``catch_fault_*``               ``fault``
``illegal_defense_*``, ``penalty_*``                   ``penalty``
``time_over``, ``time_up``, ``half_time``, ...         ``time_up``
=====================================================  ===============

``play_on``, the kick-offs, ``before_kick_off``, ``pause``, ``human_judge`` and the
cards (``yellow_card_l_5``: a booking, the foul is its own call) end nothing.

>>> ending(["play_on", "goalie_catch_ball_r", "free_kick_r"], "l")
'caught'
>>> ending(["goal_r_1"], "r"), ending(["goal_r_1"], "l")
('goal', 'conceded')
>>> ending(["yellow_card_r_2", "play_on"], "l") is None
True
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["ending", "call_ending", "REFEREE_ENDINGS"]

REFEREE_ENDINGS = ("goal", "conceded", "caught", "kick_in", "goal_kick", "corner_kick",
                   "foul", "free_kick", "offside", "back_pass", "drop_ball", "fault",
                   "penalty", "time_up")
"""Every ending a referee's call gives, in the order the results list them."""

_BY_PREFIX = (
    ("kick_in_", "kick_in"), ("goal_kick_", "goal_kick"), ("corner_kick_", "corner_kick"),
    ("foul_", "foul"), ("free_kick_fault_", "fault"), ("catch_fault_", "fault"),
    ("free_kick_", "free_kick"), ("indirect_free_kick_", "free_kick"),
    ("offside_", "offside"), ("back_pass_", "back_pass"), ("illegal_defense_", "penalty"),
    ("penalty_", "penalty"),
)
_TIME = frozenset({"time_over", "time_up", "time_up_without_a_team", "half_time",
                   "first_half_over", "time_extended"})


def call_ending(call: str, side: str) -> str | None:
    """The ending one referee's call gives the team on ``side`` (``l`` or ``r``), or None."""
    if side not in ("l", "r"):
        raise ValueError(f"side must be 'l' or 'r', actual value: {side!r}")
    other = "r" if side == "l" else "l"
    if call.startswith("goal_") and not call.startswith("goal_kick_"):
        parts = call.split("_")
        if len(parts) == 3 and parts[1] in ("l", "r"):
            return "goal" if parts[1] == side else "conceded"
        return None
    if call.startswith("goalie_catch_ball_"):
        return "caught" if call.endswith("_" + other) else "free_kick"
    if call == "drop_ball":
        return "drop_ball"
    if call in _TIME:
        return "time_up"
    for prefix, name in _BY_PREFIX:
        if call.startswith(prefix):
            return name
    return None


def ending(calls: Iterable[str], side: str) -> str | None:
    """The ending of the first call that stops play, ``calls`` in the order heard.

    A goal outranks what follows it in the same step; so does a goalie's catch the
    free kick the referee gives for it.
    """
    for call in calls:
        end = call_ending(call, side)
        if end is not None:
            return end
    return None

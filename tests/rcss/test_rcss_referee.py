"""Every call rcssserver's referee can make has its place: an ending, or none on purpose.

The calls are the server's play modes (``PLAYMODE_STRINGS`` in upstream's ``types.h``,
as the trainer hears them) and its referee's other announcements (the goals with
their count, the keeper's catch, the cards, the clock's words, the penalty
shoot-out's), written from upstream's documentation of its messages.
"""

from __future__ import annotations

import pytest

from etkb.rcss.referee import REFEREE_ENDINGS, call_ending

PLAY_MODES = (
    "before_kick_off", "time_over", "play_on", "kick_off_l", "kick_off_r", "kick_in_l",
    "kick_in_r", "free_kick_l", "free_kick_r", "corner_kick_l", "corner_kick_r",
    "goal_kick_l", "goal_kick_r", "goal_l", "goal_r", "drop_ball", "offside_l", "offside_r",
    "penalty_kick_l", "penalty_kick_r", "first_half_over", "pause", "human_judge",
    "foul_charge_l", "foul_charge_r", "foul_push_l", "foul_push_r",
    "foul_multiple_attack_l", "foul_multiple_attack_r", "foul_ballout_l", "foul_ballout_r",
    "back_pass_l", "back_pass_r", "free_kick_fault_l", "free_kick_fault_r",
    "catch_fault_l", "catch_fault_r", "indirect_free_kick_l", "indirect_free_kick_r",
    "penalty_setup_l", "penalty_setup_r", "penalty_ready_l", "penalty_ready_r",
    "penalty_taken_l", "penalty_taken_r", "penalty_miss_l", "penalty_miss_r",
    "penalty_score_l", "penalty_score_r", "illegal_defense_l", "illegal_defense_r",
)
ANNOUNCEMENTS = (
    "goal_l_1", "goal_r_3", "half_time", "time_extended", "time_up_without_a_team",
    "time_up", "foul_l", "foul_r", "goalie_catch_ball_l", "goalie_catch_ball_r",
    "penalty_onfield_l", "penalty_onfield_r", "penalty_foul_l", "penalty_foul_r",
    "penalty_winner_l", "penalty_winner_r", "penalty_draw", "yellow_card_l_5",
    "yellow_card_r_11", "red_card_l_2", "red_card_r_7",
)
ENDS_NOTHING = frozenset({
    "before_kick_off", "play_on", "kick_off_l", "kick_off_r", "pause", "human_judge",
    # a play mode's bare name; the referee announces a goal with its count (goal_l_1)
    "goal_l", "goal_r",
    # a booking: the foul that earned it is a call of its own
    "yellow_card_l_5", "yellow_card_r_11", "red_card_l_2", "red_card_r_7",
})


@pytest.mark.parametrize("side", ["l", "r"])
@pytest.mark.parametrize("call", PLAY_MODES + ANNOUNCEMENTS)
def test_every_call_ends_the_attack_with_an_ending_or_ends_nothing_on_purpose(call, side):
    end = call_ending(call, side)
    if call in ENDS_NOTHING:
        assert end is None
    else:
        assert end in REFEREE_ENDINGS, f"{call} on the {side} gives no ending"


def test_every_referee_ending_is_some_call():
    made = {call_ending(c, s) for c in PLAY_MODES + ANNOUNCEMENTS for s in "lr"}
    assert made - {None} == set(REFEREE_ENDINGS)


@pytest.mark.parametrize(("call", "left", "right"), [
    ("goal_l_1", "goal", "conceded"), ("goal_r_2", "conceded", "goal"),
    ("goalie_catch_ball_r", "caught", "free_kick"),
    ("goalie_catch_ball_l", "free_kick", "caught"),
    ("free_kick_fault_l", "fault", "fault"), ("time_up_without_a_team", "time_up", "time_up"),
    ("illegal_defense_r", "penalty", "penalty"), ("foul_ballout_l", "foul", "foul"),
])
def test_a_call_of_one_side_reads_for_the_side_we_play(call, left, right):
    assert (call_ending(call, "l"), call_ending(call, "r")) == (left, right)


def test_the_guide_names_every_ending_the_client_can_give():
    from pathlib import Path

    from etkb.rcss.runner import ENDINGS

    guide = (Path(__file__).resolve().parents[2] / "docs" / "rcss.md").read_text("utf-8")
    section = guide.split("## What an episode is", 1)[1].split("\n## ", 1)[0]
    assert [e for e in ENDINGS if f"**{e}**" not in section] == []

"""The replay page reads as one story: a card never contradicts itself, the robot's home
on its card is the one drawn, the legend names what is on the field. Read in chromium."""

import re

from etkb.pages import _summary_line, legend, replay_html
from tests.match.test_match_replay import _chromium, needs_chromium

PITCH = {"width": 68.0, "length": 52.5, "grid": [4, 4], "goal_width": 14.02}


def _log(roster, decisions, homes, seed=7):
    n = len(roster)
    return {"header": {"seed": seed, "deciders": ["kb"], "config": {"pitch": PITCH},
                       "roster": roster, "centres": [[10.0, 0.0]] * 16},
            "summary": {"goals": 1, "attacks": 1, "collisions": 0},
            "ticks": [{"t": t, "attack": 0, "score": 0, "positions": [[20.0, 0.0]] * (n + 1),
                       "homes": homes, "memberships": [[0.0] * 16] * (n + 1), "owner": 0,
                       "events": [], "decisions": decisions} for t in (30, 115)]}


STRIKER = {"name": "striker", "team": "us", "role": "striker"}
MATE = {"name": "mate 1", "team": "us", "role": "mate"}


def test_one_goal_in_one_attack_is_said_in_the_singular():
    assert _summary_line({"goals": 1, "attacks": 1, "collisions": 1}) == \
        "1 goal in 1 attack · 1 collision with occupied homes"


def test_the_legend_names_only_what_plays():
    chasers = [STRIKER, {"name": "chaser 1", "team": "them", "role": "chaser"},
               {"name": "chaser 2", "team": "them", "role": "chaser"}]
    assert [label for _, label in legend(chasers)] == ["ours", "their field players",
                                                       "the ball"]
    keeper = [STRIKER, {"name": "keeper", "team": "them", "role": "keeper"}]
    assert [label for _, label in legend(keeper)] == ["ours", "their goalkeeper", "the ball"]


def test_the_title_says_the_seed_once():
    page = replay_html(_log([STRIKER], [], [3, 3]), title="etkb match (mixed, seed 7)")
    heading = re.search(r"<h1>(.*?)</h1>", page).group(1)
    assert heading.count("seed 7") == 1
    page = replay_html(_log([STRIKER], [], [3, 3]), title="etkb match (mixed line-up)")
    assert re.search(r"<h1>(.*?)</h1>", page).group(1).count("seed 7") == 1


def test_the_legend_dot_of_the_white_ball_has_an_edge():
    page = replay_html(_log([STRIKER], [], [3, 3]))
    assert re.search(r"\.legend span\{[^}]*border:[^}]*#333", page)


@needs_chromium
def test_a_card_says_what_the_robot_does_and_where_it_stands(tmp_path):
    carrier = {"robot": 0, "view": {"robot": 14, "ball": 10, "occupied": [7]},
               "kind": "dribble", "robot_to": 10, "ball_to": 6, "rule": "tables.etr:223",
               "explanation": "", "kb": "hit",
               "action": "carries the ball toward the centre of home 6"}
    waiting = {"robot": 1, "view": {"robot": 13, "ball": 10, "occupied": [7]},
               "kind": "dribble", "robot_to": 10, "ball_to": 6, "rule": "tables.etr:209",
               "explanation": "", "kb": "hit", "action": "waits: a teammate has the ball"}
    page = tmp_path / "replay.html"
    page.write_text(replay_html(_log([STRIKER, MATE], [carrier, waiting], [10, 13, 10])),
                    encoding="utf-8")
    dom = _chromium("--dump-dom", page.as_uri(), tmp_path=tmp_path).stdout
    assert 'data-drawn="yes"' in dom
    # the striker stands in 10 with the ball; its rule read it beside the ball, in 14
    assert "14 as the rules read it (it stands in 10)" in dom
    # the mate waits: its rule's dribble is not announced as decided
    card = dom[dom.index("mate 1: waits"):]
    card = card[:card.index("rule: ")]
    assert "decided:" not in card and "not carried out: it waits" in card
    # both numbers of the tick line are ticks, as the jump list's are
    assert "tick 30 of 115" in dom

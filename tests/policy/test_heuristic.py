"""The heuristic decider: the straight runner carried out with the same levers, in every world."""

from __future__ import annotations

from dataclasses import replace

from click.testing import CliRunner

from etkb.cli import cli
from etkb.mapping.geometry import RCSS
from etkb.match import play as P
from etkb.match.navigation import NavigationDecider, navigation_mode
from etkb.match.sim import Match, MatchConfig
from etkb.policy import HeuristicDecider, StraightDecider
from etkb.rcss.deciders import build_decider
from etkb.rcss.runner import Scenario


def _config(mode: str) -> MatchConfig:
    return MatchConfig(ticks=300, rivals=P.SCENARIOS["mixed"], navigation=navigation_mode(mode))


def _result(seed: int, decider: str, mode: str) -> dict[str, object]:
    d = P.play_match(seed, decider=decider, config=_config(mode), record=False).result.as_dict()
    d.pop("decider")
    return d


def test_without_levers_the_heuristic_is_the_straight_runner():
    for seed in (5, 6):
        assert _result(seed, "heuristic", "paper") == _result(seed, "straight", "paper")


def test_with_the_navigation_levers_it_is_the_straight_runner_carried_out_with_them():
    config = _config("navigation")
    shots = P._shot_model(config.pitch, config.physics)
    for seed in (5, 6):
        by_hand = [NavigationDecider(StraightDecider(RCSS.grid, RCSS.goal_centre), RCSS,
                                     config.navigation, shots, config.physics)
                   for _ in range(1 + config.teammates)]
        hand = Match(by_hand, seed=seed, config=config, record=False).play().as_dict()
        hand.pop("decider")
        assert _result(seed, "heuristic", "navigation") == hand
    # the levers change how it plays: the straight baseline plays the same in every mode
    assert _result(5, "straight", "navigation") == _result(5, "straight", "paper")
    assert any(_result(s, "heuristic", "navigation") != _result(s, "straight", "navigation")
               for s in (5, 6, 7))


def test_the_simulator_client_and_both_commands_offer_it():
    decider, _ = build_decider("heuristic", RCSS)
    assert decider.name == "heuristic" and isinstance(decider.inner, HeuristicDecider)
    assert replace(Scenario(decider="heuristic", mode="navigation")).decider == "heuristic"
    runner = CliRunner()
    for command in (["match"], ["rcss", "play"]):
        assert "heuristic" in runner.invoke(cli, [*command, "--help"]).output


def test_the_rivals_words_of_one_world_name_the_same_line_up_in_the_other(tmp_path):
    runner = CliRunner()
    for word, own in (("static", "zones"), ("chasers", "press")):
        got = runner.invoke(cli, ["match", "compare", "--matches", "1", "--rivals", word,
                                  "--decider", "straight", "--workers", "1", "--json"])
        assert got.exit_code == 0, got.output
        assert f'"{own}"' in got.output
    rcss_help = runner.invoke(cli, ["rcss", "play", "--help"]).output
    assert "zones" in rcss_help and "press" in rcss_help

"""A seeded match: reproducible to the byte, and consistent with itself."""

import json

import numpy as np
import pytest

from etkb.engine.core import Engine
from etkb.lang.paper import paper_rules_path
from etkb.mapping.geometry import RCSS
from etkb.match.deciders import EngineDecider, RandomDecider, StraightDecider
from etkb.match.play import SCENARIOS, play_match
from etkb.match.sim import ENDINGS, Match, MatchConfig

ROW_FILE = "field 4x4 goal 2 3\nrow 19: robot 2 ball 6 -> 2<>6-(3-7-11-10-5-9) count 1\n"


def _log_bytes(run):
    return json.dumps(run.log, sort_keys=True).encode()


def test_a_seeded_match_reproduces_its_log_exactly():
    config = MatchConfig(ticks=250, rivals=SCENARIOS["mixed"], teammates=1)
    a = play_match(7, decider="kb", config=config)
    b = play_match(7, decider="kb", config=config)
    assert _log_bytes(a) == _log_bytes(b)
    assert a.result == b.result


def test_another_seed_plays_another_match():
    config = MatchConfig(ticks=120)
    a = play_match(1, decider="straight", config=config)
    b = play_match(2, decider="straight", config=config)
    assert a.log["ticks"][0]["positions"] != b.log["ticks"][0]["positions"]


def test_the_random_baseline_is_reproducible_too():
    config = MatchConfig(ticks=150)
    a = play_match(4, decider="random", config=config)
    b = play_match(4, decider="random", config=config)
    assert _log_bytes(a) == _log_bytes(b)


def test_every_decider_meets_the_same_kickoff_layout():
    config = MatchConfig(ticks=5)
    firsts = {kind: play_match(11, decider=kind, config=config).log["ticks"][0]["positions"]
              for kind in ("straight", "random", "kb")}
    assert len({json.dumps(p) for p in firsts.values()}) == 1


def test_the_log_has_one_record_per_tick_with_homes_memberships_and_decisions():
    config = MatchConfig(ticks=60, teammates=1)
    run = play_match(0, decider="kb", config=config)
    header, ticks = run.log["header"], run.log["ticks"]
    assert [t["t"] for t in ticks] == list(range(60))
    n_objects = len(header["roster"]) + 1
    for t in ticks:
        assert len(t["positions"]) == len(t["homes"]) == len(t["memberships"]) == n_objects
        assert np.allclose(np.sum(t["memberships"], axis=1), 1.0, atol=0.01)
        # The home of each object is the cell its logged position lies in.
        assert t["homes"] == [RCSS.home_of(x, y) for x, y in t["positions"]]
        assert len(t["decisions"]) == 2
        for d in t["decisions"]:
            assert d["view"]["robot"] != d["view"]["ball"]
            assert d["view"]["robot"] not in d["view"]["occupied"]
            assert d["kind"] in ("move", "dribble", "shoot", "chase", "hold")


def test_attacks_and_their_endings_add_up():
    result = play_match(3, decider="straight", config=MatchConfig(ticks=600)).result
    assert sum(result.endings.values()) == result.attacks
    assert set(result.endings) == set(ENDINGS)
    assert result.goals == result.endings["goal"] == len(result.ticks_to_goal)
    assert result.decisions == 600


def test_a_robot_with_the_ball_in_a_goal_home_and_an_open_goal_scores():
    # No rivals at all: the straight runner carries the ball in and shoots.
    config = MatchConfig(ticks=150, rivals=())
    result = play_match(0, decider="straight", config=config).result
    assert result.goals >= 1
    assert result.endings["tackle"] == result.endings["save"] == 0


def test_the_engine_never_chooses_an_occupied_home():
    engine = Engine.from_rule_file(paper_rules_path())
    m = Match([EngineDecider(engine)], seed=2, config=MatchConfig(ticks=300))
    m.play()
    for t in m.log:
        d = t["decisions"][0]
        occupied = set(d["view"]["occupied"])
        if d["kind"] == "move":
            assert d["robot_to"] not in occupied
        if d["kind"] == "dribble":
            assert d["ball_to"] not in occupied


def test_a_rule_file_engine_drives_the_match_through_the_engine_decider(tmp_path):
    path = tmp_path / "one.etr"
    path.write_text(ROW_FILE)
    engine = Engine.from_rule_file(path)
    m = Match([EngineDecider(engine)], seed=0, config=MatchConfig(ticks=20))
    m.play()
    # Only robot 2 / ball 6 has a rule: every other situation holds, with the reason.
    kinds = {t["decisions"][0]["kind"] for t in m.log}
    assert "hold" in kinds
    assert all("no rule" in t["decisions"][0]["explanation"] for t in m.log
               if t["decisions"][0]["kind"] == "hold")


@pytest.mark.parametrize("kwargs, message", [
    ({"ticks": 0}, "ticks must be a whole number >= 1, actual value: 0"),
    ({"teammates": 5}, "teammates must be a whole number 0..4, actual value: 5"),
    ({"rivals": ("keeper", "sweeper")}, "rivals must be roles ['chaser', 'keeper', 'marker', "
                                        "'zone'], actual value: 'sweeper'"),
])
def test_bad_match_configs_are_refused_naming_the_field(kwargs, message):
    with pytest.raises(ValueError) as err:
        MatchConfig(**kwargs)
    assert str(err.value) == message


def test_a_match_needs_one_decider_per_robot_and_a_whole_seed():
    straight = StraightDecider(RCSS.grid, RCSS.goal_centre)
    with pytest.raises(ValueError, match="one decider per robot of ours"):
        Match([straight], seed=0, config=MatchConfig(teammates=1))
    with pytest.raises(ValueError, match="seed must be a whole number >= 0, actual value: -1"):
        Match([straight], seed=-1)
    with pytest.raises(ValueError, match="rng must be a numpy Generator"):
        RandomDecider(RCSS.grid, 3)  # type: ignore[arg-type]


def test_a_match_maps_through_a_fitted_clustering_mapper_reproducibly():
    from etkb.match.play import make_mapper

    config = MatchConfig(ticks=80)
    runs = [play_match(3, decider="kb", config=config,
                       mapper=make_mapper("kmeans", config=config, seed=3)) for _ in range(2)]
    assert runs[0].log == runs[1].log
    assert runs[0].log["header"]["mapper"] == "KMeans"
    assert play_match(3, decider="kb", config=config).log["header"]["mapper"] == "grid"
    with pytest.raises(ValueError, match="mapper must be one of grid, mkfc"):
        make_mapper("dbscan", config=config)

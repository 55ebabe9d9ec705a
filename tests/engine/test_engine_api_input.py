"""The Python API on hostile input: a clear ValueError naming the argument, or the right answer."""

import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from etkb.engine.core import Engine, occupied_mask
from etkb.lang.paper import paper_rules_path


@pytest.fixture(scope="module")
def paper():
    return Engine.from_rule_file(paper_rules_path())


@pytest.mark.parametrize("homes,value", [([10**11], "100000000000"), ([0], "0"), ([-3], "-3"),
                                         ([1.5], "1.5"), ([True], "True"), (["2"], "'2'")])
def test_occupied_mask_refuses_homes_off_any_field(homes, value):
    with pytest.raises(ValueError) as err:
        occupied_mask(homes)
    assert str(err.value) == f"homes must be home numbers 1..256, actual value: {value}"


def test_occupied_mask_takes_a_field_size_and_numpy_arrays():
    assert occupied_mask(np.array([1, 16], dtype=np.int8), 16) == 1 | 1 << 15
    with pytest.raises(ValueError, match=r"^homes must be home numbers 1\.\.16, actual value: 17$"):
        occupied_mask([17], 16)
    with pytest.raises(ValueError, match="^homes must be a sequence of home numbers"):
        occupied_mask(5)  # type: ignore[arg-type]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(min_value=-2**70, max_value=2**70), max_size=6))
def test_occupied_mask_is_bounded_or_refused(homes):
    try:
        mask = occupied_mask(homes)
    except ValueError as e:
        assert str(e).startswith("homes must be home numbers 1..256")
        assert any(not 1 <= h <= 256 for h in homes)
    else:
        assert mask == sum({1 << (h - 1) for h in homes}) and mask < 1 << 256


def test_decide_takes_a_numpy_array_of_occupied_homes(paper):
    assert paper.decide(1, 12, np.array([2, 6])) is paper.decide(1, 12, [2, 6])
    assert paper.decide(1, 12, np.array([], dtype=np.int64)) is paper.decide(1, 12)
    assert paper.decide(1, 12, (h for h in (2,))) is paper.decide(1, 12, [2])


@pytest.mark.parametrize("occupied", ["26", b"2", 7, np.array([[2, 6]])])
def test_decide_refuses_occupied_that_is_not_a_sequence_of_homes(paper, occupied):
    with pytest.raises(ValueError, match="^occupied must be a sequence of home numbers"):
        paper.decide(1, 12, occupied)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.integers(min_value=-5, max_value=40), max_size=5))
def test_decide_on_an_array_is_decide_on_its_list(paper, homes):
    try:
        want = paper.decide(1, 12, homes)
    except ValueError as e:
        with pytest.raises(ValueError, match=str(e).replace(".", r"\.")):
            paper.decide(1, 12, np.array(homes, dtype=np.int64))
    else:
        assert paper.decide(1, 12, np.array(homes, dtype=np.int64)) is want


@pytest.mark.parametrize("dtype", [np.int8, np.uint8, np.int16, np.int32, np.uint32, np.uint64])
def test_decide_batch_reads_small_integer_rows_as_given(paper, dtype):
    rng = np.random.default_rng(1)
    robots = rng.integers(1, 17, 500)
    balls = (robots - 1 + rng.integers(1, 16, 500)) % 16 + 1
    masks = rng.integers(0, 1 << 16, 500).astype(np.uint64)
    want = paper.decide_batch(robots, balls, masks)
    got = paper.decide_batch(robots.astype(dtype), balls.astype(dtype), masks)
    for name in ("outcome", "robot_to", "ball_to", "legal", "goal", "rule", "tier"):
        assert np.array_equal(getattr(got, name), getattr(want, name)), name


def test_decide_batch_of_int8_rows_allocates_only_its_answers(paper):
    n = 200_000
    robots = np.full(n, 1, dtype=np.int8)
    balls = np.full(n, 12, dtype=np.int8)
    masks = np.zeros(n, dtype=np.uint64)
    paper.decide_batch(robots[:10], balls[:10], masks[:10])  # compiled, laid out
    tracemalloc.start()
    try:
        paper.decide_batch(robots, balls, masks)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 20 * n  # the answers are 16 bytes a row; no int64 copy of the rows


def test_decide_batch_refuses_a_robot_past_the_int8_range_read_as_negative(paper):
    with pytest.raises(ValueError, match="robots must be homes 1..16 of the field, actual value "
                                         "at index 0: -56"):
        paper.decide_batch(np.array([200], dtype=np.uint8).view(np.int8), np.array([3]), 0)


@pytest.mark.parametrize("n_rules", [0, 2000])
def test_decide_on_a_tuple_is_decide_on_its_array_everywhere(paper, n_rules):
    """A tuple or list of whole numbers is read in one pass, an array on the checked path:
    the same decision for every robot and ball, with repeated homes and the robot's and
    the ball's own homes among the occupied ones."""
    from etkb.engine.core import EngineRule
    from etkb.engine.synthetic import occupancy_rules
    from etkb.field import Field

    field = Field(4, 4)
    engine = paper if not n_rules else Engine(
        [EngineRule(r) for r in occupancy_rules(field, n_rules, seed=3)], field)
    rng = np.random.default_rng(n_rules)
    for robot in range(1, 17):
        for ball in range(1, 17):
            others = [int(h) for h in rng.integers(1, 17, 12)]
            for occupied in ([], [others[0]], [others[0], others[0]], [robot], [ball],
                             [others[1], robot, others[2], others[1]], others[3:8],
                             [ball, *others[8:]]):
                for contested in (False, True):
                    want = engine.decide(robot, ball, np.array(occupied, dtype=np.int64),
                                         contested=contested)
                    assert engine.decide(robot, ball, tuple(occupied),
                                         contested=contested) is want
                    assert engine.decide(robot, ball, occupied, contested=contested) is want

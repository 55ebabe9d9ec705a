"""The one validation helper: each check accepts exactly its kind and names the argument."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from etkb.validate import choice, number, probability, whole


def test_whole_accepts_an_int_in_range_and_returns_it():
    assert whole(0, "seed", low=0) == 0
    assert whole(4, "teammates", low=0, high=4) == 4


@pytest.mark.parametrize("value", [True, False, 1.0, "1", None, -1])
def test_whole_refuses_what_is_not_a_whole_number_in_range(value):
    with pytest.raises(ValueError, match=r"^seed must be a whole number >= 0, actual value: "):
        whole(value, "seed", low=0)


def test_whole_messages_read_as_the_bounds_given():
    with pytest.raises(ValueError, match=r"^n must be a whole number 1\.\.3, actual value: 4$"):
        whole(4, "n", low=1, high=3)
    with pytest.raises(ValueError, match=r"^defer must be a whole number of ticks >= 0, "):
        whole(-1, "defer", low=0, unit="of ticks")


@given(st.integers(), st.integers(-5, 5), st.integers(-5, 5))
def test_whole_agrees_with_the_comparison(value, low, high):
    inside = low <= value <= high
    if inside:
        assert whole(value, "x", low=low, high=high) == value
    else:
        with pytest.raises(ValueError, match=rf"actual value: {value}$"):
            whole(value, "x", low=low, high=high)


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_number_never_passes_nan_and_keeps_its_bounds(value):
    try:
        number(value, "gamma", low=0, high=1, low_open=True)
    except ValueError as e:
        assert str(e).startswith("gamma must be a number in (0, 1], actual value: ")
        assert math.isnan(value) or not 0 < value <= 1
    else:
        assert 0 < value <= 1


def test_number_reads_one_bound_as_a_comparison():
    with pytest.raises(ValueError, match=r"^m must be a number > 1, actual value: 1$"):
        number(1, "m", low=1, low_open=True)
    with pytest.raises(ValueError, match=r"^x must be a finite number >= 0, actual value: inf$"):
        number(math.inf, "x", low=0, finite=True)
    with pytest.raises(ValueError, match=r"^noise must be a number in \[0, 1\), actual value: 1$"):
        number(1, "noise", low=0, high=1, high_open=True)
    with pytest.raises(ValueError, match="actual value: True"):
        number(True, "tol", low=0)


@pytest.mark.parametrize("value", [-0.1, 1.1, math.nan, True, "0.5"])
def test_probability_refuses_what_is_not_in_0_1(value):
    with pytest.raises(ValueError, match=r"^p must be a probability 0\.\.1, actual value: "):
        probability(value, "p")


def test_choice_lists_the_options_in_order():
    assert choice("b", "kind", ("a", "b")) == "b"
    with pytest.raises(ValueError, match=r"^kind must be one of a, b, actual value: 'c'$"):
        choice("c", "kind", ("a", "b"))
    with pytest.raises(ValueError, match=r"actual value: \[1\]$"):
        choice([1], "kind", {"a": 1})

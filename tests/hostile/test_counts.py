"""Counts without end, round 3: the counts the first rounds left open, and counts that
are each within their bound but not together.

Each case runs etkb in a capped child (tests/hostile/runner.py): a count over its
documented bound is refused at once, naming the option (or, in the API, the
argument) and the bound; one within it is accepted.
"""

from __future__ import annotations

import pytest

from tests.hostile.runner import classify, etkb

BIG = str(10**15)
CASES = {
    # a pool of a hundred thousand processes for two matches (before: still starting
    # them a minute later)
    "compare-workers": (["match", "compare", "--matches", "2", "--ticks", "5", "--workers",
                         "100000"], r"Invalid value for '--workers': 100000 is not in the "
                                    r"range 1<=x<=256"),
    "compare-workers-zero": (["match", "compare", "--matches", "2", "--workers", "0"],
                             r"Invalid value for '--workers': 0 is not in the range"),
    # a score every 10^15 episodes of a 10-episode run (before: an IndexError)
    "figure4-eval-every-past-the-run": (["learn", "figure4", "--episodes", "10", "--seeds",
                                         "1", "--eval-every", BIG, "--out", "f4"],
                                        r"eval_every must be a whole number of episodes \(a "
                                        r"point of the curve needs one score\) 1\.\.10, actual "
                                        r"value: 1000000000000000"),
    "figure4-eval-every-11-of-10": (["learn", "figure4", "--episodes", "10", "--seeds", "1",
                                     "--eval-every", "11", "--out", "f4"],
                                    r"eval_every must be a whole number of episodes .* 1\.\.10,"
                                    r" actual value: 11"),
    "match-ticks": (["match", "--ticks", BIG], r"Invalid value for '--ticks'"),
    "compare-matches": (["match", "compare", "--matches", BIG], r"Invalid value for "
                                                                r"'--matches'"),
    "rcss-episodes": (["rcss", "play", "--episodes", BIG], r"Invalid value for '--episodes'"),
    "learn-exact-workers": (["learn", "exact", "--workers", BIG], r"Invalid value for "
                                                                  r"'--workers'"),
    "learn-obstacles-layouts": (["learn", "obstacles", "--layouts", BIG],
                                r"Invalid value for '--layouts'"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_count_over_its_bound_is_refused_at_once_naming_it(tmp_path, name):
    argv, says = CASES[name]
    run = etkb(*argv, cwd=tmp_path)
    assert classify(run, says) == "clear", run
    assert list(tmp_path.iterdir()) == []  # refused before anything was written


def test_a_count_within_its_bound_runs(tmp_path):
    run = etkb("match", "compare", "--matches", "2", "--ticks", "5", "--workers", "2",
               "--rivals", "static", "--json", cwd=tmp_path)
    assert classify(run, check=lambda r: '"matches": 2' in r.stdout) == "accepted", run

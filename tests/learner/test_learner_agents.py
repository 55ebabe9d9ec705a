"""learner.algorithm.core and .agents: update rules, determinism, checkpoints, compiled = plain."""

from __future__ import annotations

import numpy as np
import pytest

from etkb.learner.algorithm import core
from etkb.learner.algorithm.agents import Agent, AgentConfig
from etkb.learner.algorithm.mdp import HalfFieldMDP
from etkb.learner.algorithm.values import percent_optimal, value_iteration


def run_tiny(alg, trace, n_steps, next_state, reward, q, alpha=0.5, lam=0.5, compiled=False):
    """One episode on a hand-built model, greedy (epsilon 0), from state 0."""
    mask = next_state >= 0
    terminal = np.zeros(next_state.shape[0], dtype=np.bool_)
    terminal[-1] = True
    fn = core.run_block_jit if compiled else core.run_block
    steps, rets = np.zeros(1, np.int64), np.zeros(1)
    with np.errstate(over="ignore"):
        fn(core.LoopTables(next_state, reward, mask, terminal, np.array([0], np.int64)),
           core.LoopParams(alg, trace, n_steps, lam, 1.0, 0.0, 0.0, alpha, 0.0, 100, -1.0, -1.0),
           core.LoopState(q, np.array([7], np.uint64), np.zeros(q.shape[0], np.int64),
                          np.zeros(q.shape, np.int64), np.zeros(q.shape, np.int64)),
           0, 1, steps, rets)
    return q, int(steps[0]), float(rets[0])


# State 0 has a self-loop (action 0, reward -1) and an exit (action 1, reward 0) to the
# terminal state 1. Greedy: the loop (Q 0 > -0.1), the loop again (chosen before the
# update), then the exit. Hand-computed with alpha 0.5, lambda 0.5, gamma 1:
#   step 1  delta -1:               Q(0,0) = -0.5
#   step 2  delta -1 - 0.1 + 0.5:   accumulating e = 1 + 0.5 -> Q(0,0) = -0.95
#                                   replacing    e = 1       -> Q(0,0) = -0.8
#   step 3  delta 0 + 0.1:          Q(0,1) = -0.05; Q(0,0) += 0.05 * e
#                                   accumulating e = 0.5 + 0.25, replacing e = 0.5
LOOP_NEXT = np.array([[0, 1], [-1, -1]], dtype=np.int64)
LOOP_REWARD = np.array([[-1.0, 0.0], [0.0, 0.0]])


def loop_q() -> np.ndarray:
    return np.array([[0.0, -0.1], [0.0, 0.0]])


@pytest.mark.parametrize("compiled", [False, True])
def test_accumulating_traces_sum_the_visits(compiled):
    q, steps, ret = run_tiny(core.SARSA_LAMBDA, core.ACCUMULATING, 10, LOOP_NEXT, LOOP_REWARD,
                             loop_q(), compiled=compiled)
    assert (steps, ret) == (3, -2.0)
    assert q[0, 0] == pytest.approx(-0.95 + 0.05 * 0.75)
    assert q[0, 1] == pytest.approx(-0.05)


def test_replacing_traces_keep_only_the_latest_visit():
    q, _, _ = run_tiny(core.SARSA_LAMBDA, core.REPLACING, 10, LOOP_NEXT, LOOP_REWARD, loop_q())
    assert q[0, 0] == pytest.approx(-0.8 + 0.05 * 0.5)


# A chain 0 -> 1 -> 2 -> terminal 3, one action, reward -1 per step.
CHAIN_NEXT = np.array([[1], [2], [3], [-1]], dtype=np.int64)
CHAIN_REWARD = np.array([[-1.0], [-1.0], [-1.0], [0.0]])


def test_sarsa_lambda_spreads_the_error_back_along_the_trace():
    q, _, _ = run_tiny(core.SARSA_LAMBDA, core.REPLACING, 10, CHAIN_NEXT, CHAIN_REWARD,
                       np.zeros((4, 1)))
    # deltas are -1 each step; eligibility 1, 0.5, 0.25 back in time
    assert q[:3, 0] == pytest.approx([-0.5 - 0.25 - 0.125, -0.5 - 0.25, -0.5])


def test_truncation_to_n_steps_forgets_older_pairs():
    q, _, _ = run_tiny(core.SARSA_LAMBDA, core.REPLACING, 2, CHAIN_NEXT, CHAIN_REWARD,
                       np.zeros((4, 1)))
    assert q[0, 0] == pytest.approx(-0.75)  # the third step no longer reaches state 0


def test_n_step_sarsa_backs_up_n_rewards():
    q, _, _ = run_tiny(core.NSTEP_SARSA, core.REPLACING, 2, CHAIN_NEXT, CHAIN_REWARD,
                       np.zeros((4, 1)))
    # G(0) = -1 - 1 + Q(2) = -2; G(1) = -1 - 1 (episode ends); G(2) = -1
    assert q[:3, 0] == pytest.approx([-1.0, -1.0, -0.5])


def reference_lambda(mdp, alg, trace, episodes, eps, alpha, lam, seed):
    """Sutton & Barto's full-table eligibility traces (12.7, 12.10), same random draws."""
    t = mdp.tables
    q = np.zeros((t.n_states, t.n_actions))
    mask, n_a = t.mask.reshape(-1), t.n_actions  # the loop reads the pairs' rows flat
    rs = np.array([seed], np.uint64)
    with np.errstate(over="ignore"):
        for _ in range(episodes):
            e = np.zeros_like(q)
            s = int(t.starts[int(core.next_u01(rs) * t.starts.size)])
            a = core._choose(q.reshape(-1), mask, s * n_a, n_a, eps, rs)
            while True:
                s2, r = int(t.next_state[s, a]), t.reward[s, a]
                if trace == "replacing":
                    e[s, a] = 1.0
                else:
                    e[s, a] += 1.0
                if t.terminal[s2]:
                    q += alpha * (r - q[s, a]) * e
                    break
                a2 = core._choose(q.reshape(-1), mask, s2 * n_a, n_a, eps, rs)
                best = core._max_q(q.reshape(-1), mask, s2 * n_a, n_a)
                greedy = q[s2, a2] == best
                target = r + (best if alg == "q_lambda" else q[s2, a2])
                q += alpha * (target - q[s, a]) * e
                e *= lam
                if alg == "q_lambda" and not greedy:
                    e[:] = 0.0
                s, a = s2, a2
    return q


@pytest.mark.parametrize("alg, trace", [("sarsa_lambda", "accumulating"),
                                        ("sarsa_lambda", "replacing"),
                                        ("q_lambda", "replacing")])
def test_untruncated_traces_match_the_textbook_full_table_update(alg, trace):
    mdp = HalfFieldMDP()
    cfg = AgentConfig(algorithm=alg, trace=trace, n_steps=0, epsilon=0.3, alpha=0.2, lam=0.8)
    agent = Agent(mdp, cfg, np.random.default_rng(0), compiled=False)
    seed = int(agent._rs[0])
    agent.run(150)
    ref = reference_lambda(mdp, alg, trace, 150, 0.3, 0.2, 0.8, seed)
    assert agent.q == pytest.approx(ref, abs=1e-9)


def test_the_same_seed_gives_the_same_table_bit_for_bit():
    mdp = HalfFieldMDP()
    cfg = AgentConfig(n_steps=3, trace="accumulating")
    a = Agent(mdp, cfg, np.random.default_rng(42))
    b = Agent(mdp, cfg, np.random.default_rng(42))
    sa, sb = a.run(500), b.run(500)
    assert np.array_equal(a.q, b.q) and np.array_equal(sa.steps, sb.steps)
    c = Agent(mdp, cfg, np.random.default_rng(43))
    c.run(500)
    assert not np.array_equal(a.q, c.q)


@pytest.mark.parametrize("algorithm", ["sarsa_lambda", "nstep_sarsa", "q_lambda"])
def test_compiled_and_plain_paths_agree_bit_for_bit(algorithm):
    mdp = HalfFieldMDP()
    cfg = AgentConfig(algorithm=algorithm, epsilon=0.2, epsilon_decay=0.01, alpha_decay=0.01)
    fast = Agent(mdp, cfg, np.random.default_rng(5), compiled=True)
    slow = Agent(mdp, cfg, np.random.default_rng(5), compiled=False)
    sf, ss = fast.run(60), slow.run(60)
    assert np.array_equal(fast.q, slow.q)
    assert np.array_equal(sf.steps, ss.steps) and np.array_equal(sf.returns, ss.returns)


def test_a_resumed_run_equals_an_uninterrupted_one(tmp_path):
    mdp = HalfFieldMDP()
    cfg = AgentConfig(epsilon=0.3, epsilon_decay=0.001)
    whole = Agent(mdp, cfg, np.random.default_rng(9))
    whole.run(800)
    first = Agent(mdp, cfg, np.random.default_rng(9))
    first.run(300)
    path = first.save(tmp_path / "ckpt.npz")
    resumed = Agent.load(path)
    assert resumed.episodes_done == 300 and resumed.config == cfg
    resumed.run(500)
    assert np.array_equal(whole.q, resumed.q)
    assert whole.steps_done == resumed.steps_done


def test_glie_q_lambda_reaches_an_all_optimal_policy():
    from etkb.learner.studies.experiments import GLIE_Q_LAMBDA

    mdp = HalfFieldMDP()
    qs = value_iteration(mdp)
    agent = Agent(mdp, GLIE_Q_LAMBDA, np.random.default_rng(0))
    agent.run(15_000)
    assert percent_optimal(agent.q, qs, mdp.tables) == 100.0


@pytest.mark.parametrize("kwargs, message", [
    ({"algorithm": "td"}, "algorithm must be one of"),
    ({"trace": "dutch"}, "trace must be 'accumulating' or 'replacing'"),
    ({"lam": 1.5}, r"lam must be a number in \[0.0, 1.0\], actual value: 1.5"),
    ({"gamma": 0.0}, r"gamma must be a number in \(0.0, 1.0\]"),
    ({"algorithm": "nstep_sarsa", "n_steps": 0}, "n_steps must be >= 1 for nstep_sarsa"),
    ({"n_steps": -1}, "n_steps must be a whole number 0..1000000"),
])
def test_config_rejects_bad_values_naming_the_field(kwargs, message):
    with pytest.raises(ValueError, match=message):
        AgentConfig(**kwargs)


def test_loading_something_that_is_not_a_checkpoint_raises_checkpoint_error(tmp_path):
    from etkb.learner.algorithm.agents import CheckpointError

    bad = tmp_path / "bad.npz"
    np.savez(bad, q=np.zeros(3))
    with pytest.raises(CheckpointError, match="not an agent checkpoint"):
        Agent.load(bad)


# Digests of what the loop played before its tables were read flat and its plain path ran
# on lists (no pow in these: the bits are IEEE arithmetic's on any machine).
PLAYED = {
    ("sarsa-replacing-4", (4, 4)): "316f5799d9f687e0",
    ("sarsa-replacing-4", (6, 5)): "511005aca7be4b62",
    ("sarsa-accumulating-0", (4, 4)): "8c7c2dd5ae94ae6e",
    ("sarsa-accumulating-0", (6, 5)): "b0d8f142c8bab422",
    ("q-lambda-3", (4, 4)): "d67ec1f4a3371b6a",
    ("q-lambda-3", (6, 5)): "2639cad51f4723c3",
    ("nstep-2", (4, 4)): "199512edfc813118",
    ("nstep-2", (6, 5)): "d4ff76687b4b8652",
}
PLAYED_CONFIGS = {
    "sarsa-replacing-4": AgentConfig(),
    "sarsa-accumulating-0": AgentConfig(trace="accumulating", n_steps=0, epsilon=0.3),
    "q-lambda-3": AgentConfig(algorithm="q_lambda", n_steps=3, epsilon=0.25, epsilon_decay=0.01),
    "nstep-2": AgentConfig(algorithm="nstep_sarsa", n_steps=2, alpha_decay=0.01),
}


@pytest.mark.parametrize("compiled", [False, True])
@pytest.mark.parametrize("name, size", sorted(PLAYED))
def test_the_loop_plays_what_it_played_before(name, size, compiled):
    import hashlib

    from etkb.field import Field

    agent = Agent(HalfFieldMDP(Field(*size)), PLAYED_CONFIGS[name], np.random.default_rng(11),
                  compiled=compiled)
    stats = agent.run(300)
    digest = hashlib.sha256()
    for array in (agent.q, agent._rs, agent.state_visits, agent.pair_visits, agent.last_tried,
                  stats.steps, stats.returns):
        digest.update(np.ascontiguousarray(array).tobytes())
    assert digest.hexdigest()[:16] == PLAYED[name, size]


def test_the_random_stream_draws_what_it_drew_before_on_arrays_and_on_lists():
    expected = ["0x1.8f2f879164c82p-2", "0x1.130f35fd0f180p-6", "0x1.cd30810175625p-1"]
    on_array = np.array([7], np.uint64)
    with np.errstate(over="ignore"):
        assert [float.hex(core.next_u01(on_array)) for _ in range(3)] == expected
    on_list = [7]
    assert [float.hex(core.next_u01(on_list)) for _ in range(3)] == expected
    assert int(on_array[0]) == on_list[0] < 2**64


AUTO = """
import sys
import numpy as np
from dataclasses import asdict
from etkb.learner.algorithm import core
from etkb.learner.algorithm.mdp import HalfFieldMDP
from etkb.learner.studies.experiments import DEFAULT, run_to_optimal

def run():
    r = asdict(run_to_optimal(HalfFieldMDP(), DEFAULT, 3))
    r.pop("seconds")
    return r

plain = run()
assert "numba" not in sys.modules, "a short job started numba"
core.PLAIN_STEPS = core._plain_played + 4000  # the next run moves to numba part way
mixed = run()
assert "numba" in sys.modules and core.compiled_loaded()
compiled = run()
assert plain == mixed == compiled, (plain, mixed, compiled)
print(plain["episode"], plain["steps"])
"""


def test_a_short_job_plays_in_plain_python_and_a_long_one_moves_to_numba_alike():
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-c", AUTO], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    episode, steps = map(int, run.stdout.split())
    assert 0 < episode and 0 < steps


def _reference_block(tables, params, q, seed, episodes):
    """The loop as numba compiles it (``core._play``), run as Python on lists."""
    p, t = params, tables
    cap = p.n_steps if p.n_steps > 0 else p.max_steps + 1
    lists = [a.ravel().tolist() for a in t]
    qs, rs = q.ravel().tolist(), [seed]
    steps, returns = [0] * episodes, [0.0] * episodes
    n_state = [0] * t.terminal.size
    core._play(qs, *lists, t.next_state.shape[1], p.alg, p.trace_kind, p.n_steps, p.lam,
               p.gamma, p.eps0, p.eps_decay, p.alpha0, p.alpha_decay, p.max_steps, 0,
               episodes, rs, steps, returns, p.eps_power, p.alpha_power, n_state, None, None,
               [0] * cap, [0] * cap, [0.0] * (cap + 1))
    return np.array(qs).reshape(q.shape), rs[0], steps, returns, n_state


@pytest.mark.parametrize("n_steps", [1, 3])
@pytest.mark.parametrize("alg", [core.SARSA_LAMBDA, core.Q_LAMBDA])
@pytest.mark.parametrize("odd", ["-inf", "nan", "no-action"])
def test_the_plain_loop_plays_what_the_compiled_ones_source_plays_on_odd_values(alg, odd,
                                                                                  n_steps):
    """The interpreter's loop (``_play_plain``) against ``_play``, the source numba compiles,
    where the plain one hands the choice back to the scan: values of -inf or NaN, and a
    state with no allowed action."""
    rng = np.random.default_rng(1)
    n, a = 12, 4
    next_state = rng.integers(0, n, size=(n, a))
    next_state[rng.random((n, a)) < 0.3] = -1  # disallowed
    next_state[:, 0] = np.where(next_state[:, 0] < 0, n - 1, next_state[:, 0])
    if odd == "no-action":
        next_state[3] = -1
    next_state[n - 1] = -1
    terminal = np.zeros(n, dtype=np.bool_)
    terminal[n - 1] = True
    reward = rng.normal(size=(n, a))
    q = rng.integers(-2, 2, size=(n, a)).astype(np.float64)  # ties
    if odd != "no-action":
        q[rng.random((n, a)) < 0.25] = -np.inf if odd == "-inf" else np.nan
    tables = core.LoopTables(next_state, reward, next_state >= 0, terminal,
                             np.arange(n - 1, dtype=np.int64))
    params = core.LoopParams(alg, core.REPLACING, n_steps, 0.7, 0.9, 0.4, 0.0, 0.3, 0.0, 50,
                             0.5, -1.0)
    want_q, want_rs, want_steps, want_returns, want_visits = _reference_block(
        tables, params, q.copy(), 99, 40)
    state = core.LoopState(q, np.array([99], np.uint64), np.zeros(n, np.int64), None, None)
    steps, returns = np.zeros(40, np.int64), np.zeros(40)
    with np.errstate(over="ignore", invalid="ignore"):
        core.run_block(tables, params, state, 0, 40, steps, returns)
    np.testing.assert_array_equal(state.q, want_q)  # NaN where NaN
    assert int(state.rs[0]) == want_rs
    assert steps.tolist() == want_steps and state.n_state.tolist() == want_visits
    np.testing.assert_array_equal(returns, want_returns)


def test_the_draws_made_at_once_are_the_streams_draws_one_by_one():
    rs = [12345]
    one_by_one = [core.next_u01(rs) for _ in range(1000)]
    assert core.draws(12345, 1000) == one_by_one
    assert rs[0] == (12345 + 1000 * core._GOLDEN) % 2**64

"""The inference engine against a dict, SQLite and CLIPS: one query = facts in, decision out.

For the paper's 211 rules (Tables 2-17), the same random queries (a robot, a ball and
0-4 occupied homes) go to:

* ``etkb decide``        -- :meth:`etkb.engine.core.Engine.decide`, the explanation left unbuilt;
* ``etkb batch``         -- :meth:`etkb.engine.core.Engine.decide_batch`, arrays in, arrays out;
* ``dict + ties``        -- a plain dict of (robot, ball) -> tiers and a right-to-left scan;
* ``sqlite select``      -- one indexed SELECT per query, then the same decode and scan;
* ``clips deffunction``  -- CLIPS (clipspy), the whole query in one deffunction (at best);
* ``clips step``         -- CLIPS driven as a production system: assert the facts, run the
  rules, read the answer; facts are not retracted, so they pile up as in a long match.

Run ``python benchmarks/bench_engine.py`` (``--quick`` for a short run). It prints the
median time per query and each one's ratio to ``etkb decide``, measured in this run.
The deciders take turns chunk by chunk (1,000 queries each, in a rotating order:
``harness.alternate``), so a change of the machine's load hits them all alike, and each
is timed for at least ``--seconds`` (default 1 s) in all; CLIPS step by step runs last,
on its own, since its facts pile up.
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import statistics
import sys
from collections.abc import Callable, Sequence

import harness
import numpy as np

from etkb.engine.core import Engine, destination_tiers, occupied_mask
from etkb.lang.paper import paper_rules_path
from etkb.lang.parser import load_rule_file

Query = tuple[int, int, tuple[int, ...]]

def make_queries(engine: Engine, n: int, seed: int) -> list[Query]:
    """Random situations over the conditions the paper's tables answer."""
    rng = np.random.default_rng(seed)
    f = engine.field
    pairs = [(r, b) for r in f.homes for b in f.homes if r != b and engine.covers(r, b)]
    out = []
    for i in rng.integers(0, len(pairs), n):
        r, b = pairs[i]
        others = [h for h in f.homes if h not in (r, b)]
        k = int(rng.integers(0, 5))
        out.append((r, b, tuple(int(h) for h in rng.choice(others, size=k, replace=False))))
    return out


# -- the baselines -----------------------------------------------------------------------


def scan_table(engine: Engine) -> dict[tuple[int, int], tuple[tuple[int, int, int], ...]]:
    """(robot, ball) -> candidates in scan order: (robot_to, ball_to or -1, must-be-free or 0)."""
    table = {}
    for er in engine.rules:
        c = er.rule.condition
        for ball in c.balls:
            if (c.robot, ball) in table:
                continue  # the first rule decides (rows 206 and 208)
            cands = []
            for tier in destination_tiers(engine.field, er.rule, c.robot, ball):
                for t in reversed(tier):
                    cands.append((t.robot_to, -1 if t.ball_to is None else t.ball_to,
                                  t.must_be_free or 0))
            table[(c.robot, ball)] = tuple(cands)
    return table


def dict_decider(table: dict[tuple[int, int], tuple[tuple[int, int, int], ...]]
                 ) -> Callable[[int, int, tuple[int, ...]], tuple[int, int] | None]:
    def decide(robot: int, ball: int, occupied: tuple[int, ...]) -> tuple[int, int] | None:
        for robot_to, ball_to, need in table.get((robot, ball), ()):
            if not need or need not in occupied:
                return robot_to, ball_to
        return None
    return decide


def sqlite_decider(table: dict[tuple[int, int], tuple[tuple[int, int, int], ...]]
                   ) -> tuple[Callable[..., object], Callable[..., object]]:
    db = sqlite3.connect(":memory:")
    db.execute("create table rules (robot integer, ball integer, scan text)")
    db.execute("create index rules_condition on rules (robot, ball)")
    db.executemany("insert into rules values (?, ?, ?)",
                   [(r, b, json.dumps(c)) for (r, b), c in table.items()])
    select = "select scan from rules where robot = ? and ball = ?"
    execute = db.execute

    def select_only(robot: int, ball: int, occupied: tuple[int, ...]) -> object:
        return execute(select, (robot, ball)).fetchone()

    def decide(robot: int, ball: int, occupied: tuple[int, ...]) -> tuple[int, int] | None:
        row = execute(select, (robot, ball)).fetchone()
        if row is None:
            return None
        for robot_to, ball_to, need in json.loads(row[0]):
            if not need or need not in occupied:
                return robot_to, ball_to
        return None
    return select_only, decide


def clips_deffunction(table: dict[tuple[int, int], tuple[tuple[int, int, int], ...]]
                      ) -> Callable[..., object]:
    """The whole query in one deffunction: a switch on the condition, then the scan."""
    import clips

    env = clips.Environment()
    cases = []
    for (r, b), cands in table.items():
        body = []
        for robot_to, ball_to, need in cands:
            answer = robot_to * 100 + (ball_to if ball_to > 0 else 0)
            if need:
                body.append(f"(if (not (member$ {need} $?occ)) then (return {answer}))")
            else:
                body.append(f"(return {answer})")
        cases.append(f"(case {r * 100 + b} then {' '.join(body)} (return -1))")
    env.build(f"(deffunction decide (?r ?b $?occ) (switch (+ (* ?r 100) ?b) "
              f"{' '.join(cases)} (default (return -1))))")
    fn = env.find_function("decide")

    def decide(robot: int, ball: int, occupied: tuple[int, ...], _env: object = env) -> object:
        # _env keeps the environment alive as long as the function is.
        return fn(robot, ball, *occupied)
    return decide


def clips_step(table: dict[tuple[int, int], tuple[tuple[int, int, int], ...]]
               ) -> Callable[..., object]:
    """CLIPS as a production system: one defrule per candidate, salience by rank."""
    import clips

    env = clips.Environment()
    env.build("(deftemplate query (slot id) (slot robot) (slot ball) (slot done (default no)))")
    env.build("(deftemplate occ (slot id) (slot home))")
    env.build("(defglobal ?*result* = 0)")
    for (r, b), cands in table.items():
        for k, (robot_to, ball_to, need) in enumerate(cands):
            answer = robot_to * 100 + (ball_to if ball_to > 0 else 0)
            blocked = f"(not (occ (id ?id) (home {need})))" if need else ""
            env.build(f"(defrule c{r}_{b}_{k} (declare (salience {-k})) "
                      f"?q <- (query (id ?id) (robot {r}) (ball {b}) (done no)) {blocked} "
                      f"=> (modify ?q (done yes)) (bind ?*result* {answer}))")
    env.build("(defrule none (declare (salience -100)) ?q <- (query (done no)) "
              "=> (modify ?q (done yes)) (bind ?*result* -1))")
    query = env.find_template("query")
    occ_t = env.find_template("occ")
    result = env.find_global("result")
    counter = [0]

    def decide(robot: int, ball: int, occupied: tuple[int, ...], _env: object = env) -> object:
        counter[0] += 1
        i = counter[0]
        query.assert_fact(id=i, robot=robot, ball=ball)
        for h in occupied:
            occ_t.assert_fact(id=i, home=h)
        env.run()
        return result.value
    return decide


# -- the run ---------------------------------------------------------------------------


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer queries")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                        help="time with the wall clock, or with this process's CPU time "
                             "(steadier on a machine shared with other work)")
    parser.add_argument("--seconds", type=float, default=1.0,
                        help="time each decider for at least this long")
    args = parser.parse_args(argv)
    harness.set_clock(args.clock)
    n_fast = 100_000 if args.quick else 1_000_000
    n_slow = 2_000 if args.quick else 20_000
    seconds = 0.2 if args.quick else args.seconds

    engine = Engine.from_rule_file(load_rule_file(paper_rules_path()))
    queries = make_queries(engine, n_fast, args.seed)
    table = scan_table(engine)

    # Every decider must give the same answers as the engine.
    dict_decide = dict_decider(table)
    select_only, sql_decide = sqlite_decider(table)
    for r, b, occ in queries[:2000]:
        d = engine.decide(r, b, occ)
        want = None if not d.legal else (d.robot_to, -1 if d.ball_to is None else d.ball_to)
        assert dict_decide(r, b, occ) == want and sql_decide(r, b, occ) == want, (r, b, occ)

    results: dict[str, float] = {}
    notes: dict[str, str] = {}
    fns: dict[str, Callable[..., object]] = {
        "etkb decide": engine.decide, "dict + ties": dict_decide,
        "sqlite select only": select_only, "sqlite select + scan": sql_decide,
    }
    try:
        import clips  # noqa: F401
    except ImportError:
        clips_ok = False
        notes["clips"] = "clipspy is not installed (pip install -e '.[bench]')"
    else:
        clips_ok = True
        best = clips_deffunction(table)
        for r, b, occ in queries[:2000]:
            got = best(r, b, occ)
            d = engine.decide(r, b, occ)
            want = -1 if not d.legal else d.robot_to * 100 + (d.ball_to or 0)
            assert got == want, (r, b, occ, got, want)
        fns["clips deffunction"] = best
    # Every decider sees each chunk of the queries in the same round, the first to go
    # changing each round, for at least ``seconds`` each and every query once.
    n_chunks = -(-len(queries) // 1000)
    rounds = {name: harness.chunked(fn, queries) for name, fn in fns.items()}
    all_samples = harness.alternate(rounds, n_chunks)
    while min(sum(t.samples()) * 1000 for t in all_samples.values()) < seconds:
        for name, more in harness.alternate(rounds, n_chunks).items():
            all_samples[name].wall += more.wall
            all_samples[name].cpu += more.cpu
    for name, timing in all_samples.items():
        results[name] = timing.median
    samples = all_samples["etkb decide"].samples()
    tenth = max(1, len(samples) // 10)
    notes["etkb decide"] = (f"first/last tenth of {len(samples):,} chunks: "
                            f"{statistics.median(samples[:tenth]) * 1e6:.2f} / "
                            f"{statistics.median(samples[-tenth:]) * 1e6:.2f} µs")

    robots = np.array([q[0] for q in queries])
    balls = np.array([q[1] for q in queries])
    masks = np.array([occupied_mask(q[2]) for q in queries], dtype=np.uint64)
    engine.decide_batch(robots[:10], balls[:10], masks[:10])
    once = harness.measure(lambda: engine.decide_batch(robots, balls, masks), rounds=1)
    rounds_needed = max(5, int(seconds / max(once.median, 1e-9)) + 1)
    runs = [s / len(queries) for s in harness.measure(
        lambda: engine.decide_batch(robots, balls, masks), rounds=rounds_needed).samples()]
    results["etkb batch"] = statistics.median(runs)
    notes["etkb batch"] = (f"{1 / results['etkb batch'] / 1e6:.1f} M decisions/s, "
                           f"median of {len(runs)} runs")

    if clips_ok:
        step = clips_step(table)
        part = queries[:n_slow]
        step_samples = harness.alternate({"step": harness.chunked(step, part, chunk=100)},
                                         -(-len(part) // 100))["step"].samples()
        results["clips step"] = statistics.median(step_samples)
        k = max(1, len(step_samples) // 10)
        notes["clips step"] = (f"first/last {n_slow // 10:,} queries: "
                               f"{statistics.median(step_samples[:k]) * 1e6:.0f} / "
                               f"{statistics.median(step_samples[-k:]) * 1e6:.0f} µs "
                               f"(facts pile up)")

    base = results["etkb decide"]
    print(f"{len(engine.rules)} rules, {len(queries):,} queries, deciders interleaved chunk "
          f"by chunk, each timed >= {seconds:g} s (CLIPS step: {n_slow:,}, alone); "
          f"{harness.machine()}; {args.clock} clock; "
          f"median time per query; ratio = time / etkb decide")
    print(f"{'':24}{'median':>12}{'ratio':>10}")
    for name, seconds in results.items():
        print(f"{name:24}{seconds * 1e6:>10.3f} µs{seconds / base:>9.2f}x   {notes.get(name, '')}")
    for name, note in notes.items():
        if name not in results:
            print(f"{name}: {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

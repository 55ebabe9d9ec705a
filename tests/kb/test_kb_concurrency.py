"""Two processes writing at once lose nothing; a process killed mid-import changes nothing."""

import os
import signal
import subprocess
import sys
import textwrap
import time

from etkb.kb.store import KnowledgeBase
from etkb.lang.paper import paper_rules_path

WRITER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from etkb.kb.store import KnowledgeBase
    from etkb.lang.parser import parse_rule
    path, me, go = sys.argv[1], int(sys.argv[2]), Path(sys.argv[3])
    kb = KnowledgeBase(path)
    while not go.exists():          # start both writers together
        time.sleep(0.005)
    for occupied in range(1, 17):
        if occupied in (me, 16):
            continue
        # Each writer its own robot home: the two never write the same condition.
        ball = 16 if me != 16 else 15
        rule = parse_rule(f"rule: robot {me} ball {ball} occupied {occupied} -> {me + 1}")
        kb.add_rule(rule, algorithm="test", seed=me)
    print("done", flush=True)
""")

KILLED = textwrap.dedent("""
    import sys, time
    from etkb.kb.store import KnowledgeBase
    from etkb.lang.parser import parse_rule_file
    kb = KnowledgeBase(sys.argv[1])
    rules = "".join(f"rule: robot 1 ball 16 occupied {h} -> 2\\n" for h in range(3, 16))
    def stop_after_three(i, rule):
        if i == 2:
            print("inside the transaction", flush=True)
            time.sleep(60)          # killed here, with three rules written
    kb.import_file(parse_rule_file(rules), progress=stop_after_three)
""")


def _env():
    return {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}


def test_two_processes_writing_at_once_lose_nothing(tmp_path):
    path = tmp_path / "kb.sqlite"
    KnowledgeBase(path).close()
    go = tmp_path / "go"
    procs = [subprocess.Popen([sys.executable, "-c", WRITER, str(path), str(me), str(go)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              env=_env()) for me in (1, 2)]
    time.sleep(0.5)
    go.touch()
    outs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [err for _, err in outs]
    with KnowledgeBase(path) as kb:
        rules = kb.rules()
        assert len(rules) == 2 * 14
        assert sorted({s.rule.condition.robot for s in rules}) == [1, 2]
        assert len(kb.sources()) == 2 * 14


def test_a_process_killed_mid_import_leaves_the_previous_contents(tmp_path):
    path = tmp_path / "kb.sqlite"
    with KnowledgeBase(path) as kb:
        kb.import_file(paper_rules_path())
        before = kb.export()
    proc = subprocess.Popen([sys.executable, "-c", KILLED, str(path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env())
    assert proc.stdout is not None
    line = proc.stdout.readline()
    assert line.strip() == "inside the transaction", proc.stderr.read() if proc.stderr else ""
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    with KnowledgeBase(path) as kb:
        assert kb.db.execute("pragma integrity_check").fetchone()[0] == "ok"
        assert len(kb) == 211 and kb.export() == before
        assert kb.query(1, 16) == []
        # The killed writer's lock is gone: the next import goes through.
        report = kb.import_file(paper_rules_path())
        assert report.unchanged == 211

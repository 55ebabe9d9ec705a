"""Files that are not ours, round 3: no command quotes a line of a file that is no rule
file. `etkb lint` already named a secret's bad lines by position alone
(tests/cli/test_hostile_files.py); `fmt`, `show`, `mirror`, `symmetry`, `kb import`
and the commands that read `--rules` or `--base` quoted the first 80 characters of
its first line, a password's own line. A rule file with a bad line still shows it.

Each case runs in a capped child (tests/hostile/runner.py): a refusal in one line (with
click's context lines, where the command adds them), no byte of the secret printed.
"""

from __future__ import annotations

import pytest

from tests.hostile.runner import SECRET, classify, etkb

COMMANDS = {
    "fmt": ["fmt", "{f}"], "fmt-check": ["fmt", "--check", "{f}"], "show": ["show", "{f}"],
    "mirror": ["mirror", "{f}"], "symmetry": ["symmetry", "{f}"],
    "kb-import": ["kb", "import", "{f}", "--kb", "k.sqlite"],
    "decide-rules": ["decide", "--robot", "1", "--ball", "12", "--rules", "{f}"],
    "explain-rules": ["explain", "--robot", "1", "--ball", "12", "--rules", "{f}"],
    "lint": ["lint", "{f}"], "lint-json": ["lint", "--format", "json", "{f}"],
}
SECRETS = {
    "password-line": f"password = {SECRET}\n",
    "env-file": f"API_KEY={SECRET}\nOTHER=1\n",
    "key-file": f"-----BEGIN PRIVATE KEY-----\n{SECRET}\n-----END PRIVATE KEY-----\n",
    "secret-after-comment": f"# my notes\nsecret: {SECRET}\n",
    "long-line": f"token {SECRET} " + "x" * 5000 + "\n",
}


@pytest.mark.parametrize("kind", sorted(SECRETS))
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_file_that_is_no_rule_file_is_never_quoted(tmp_path, command, kind):
    (tmp_path / "secret.txt").write_text(SECRETS[kind], encoding="utf-8")
    argv = [a.replace("{f}", "secret.txt") for a in COMMANDS[command]]
    run = etkb(*argv, cwd=tmp_path)
    verdict = classify(run, r"secret\.txt:\d+:\d+: E001")
    if command.startswith("lint"):  # findings on stdout, the summary on stderr
        verdict = "leak" if SECRET in run.stdout + run.stderr else (
            "clear" if run.status == 1 and "E001" in run.stdout else "wrong")
    elif verdict == "wrong" and SECRET not in run.stdout + run.stderr and run.status == 1:
        verdict = "clear"  # a refusal with its hint line ("run `etkb lint`")
    assert verdict == "clear", run


@pytest.mark.parametrize("command", ["fmt", "show", "kb-import"])
def test_a_rule_file_with_a_bad_line_still_shows_the_line(tmp_path, command):
    (tmp_path / "r.etr").write_text("row 3: robot 1 ball 12 -> 6\nrow 4: robot 1 ball -> 2\n",
                                    encoding="utf-8")
    argv = [a.replace("{f}", "r.etr") for a in COMMANDS[command]]
    run = etkb(*argv, cwd=tmp_path)
    assert run.status == 1 and "row 4: robot 1 ball -> 2" in run.stderr, run

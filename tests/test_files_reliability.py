"""The file promises: bounded reads, atomic writes, one line rule, fmt that cannot break a file."""

import os
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from etkb.cli import cli
from etkb.errors import OutputConflictError, RuleSyntaxError, UnreadableFileError
from etkb.files import OutputFolder, atomic_write, discard, read_bounded
from etkb.lang.lint import lint_file, lint_text
from etkb.lang.parser import MAX_LINE_LENGTH, load_rule_file, read_rule_text
from tests.support import write

RULE = "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n"


def test_read_bounded_refuses_a_file_over_the_limit(tmp_path):
    path = write(tmp_path, b"x" * 101)
    assert read_bounded(path, 101) == b"x" * 101
    with pytest.raises(UnreadableFileError, match="larger than the 100 bytes"):
        read_bounded(path, 100)


def test_read_bounded_refuses_a_fifo_without_waiting_for_a_writer(tmp_path):
    fifo = tmp_path / "pipe.etr"
    os.mkfifo(fifo)
    with pytest.raises(UnreadableFileError, match="a FIFO"):
        read_bounded(fifo, 100)
    with pytest.raises(OSError, match="a FIFO"):
        load_rule_file(fifo)


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_a_link_to_a_device_is_refused_before_any_read(tmp_path):
    link = tmp_path / "zero.etr"
    link.symlink_to("/dev/zero")
    with pytest.raises(UnreadableFileError, match="character device"):
        read_rule_text(link)


def test_a_byte_order_mark_is_accepted_by_the_reader_and_the_linter(tmp_path):
    path = write(tmp_path, "\ufeff".encode() + RULE.encode())
    assert len(load_rule_file(path).rules) == 1
    assert lint_file(path) == []


@pytest.mark.parametrize("text", [
    "row 1: robot 1 ball 12 -> [6-2]-5\rrow 2: robot 1 ball 11 -> 6-7\n",  # a lone CR
    "row 1: robot 1 ball 12 -> [6-2]-5\r\nrow 2: robot 1 ball 11 -> 6-7-2-5\r\n",
    "row 1: robot 1 ball 12 -> [6-2]-5\r\r\nrow 2: robot 1 ball 11 -> 6-7-2-5\n",
])
def test_the_linter_and_the_reader_split_lines_alike(tmp_path, text):
    path = write(tmp_path, text)
    syntax_errors = [d for d in lint_file(path) if d.code == "E001"]
    try:
        load_rule_file(path)
    except RuleSyntaxError as err:
        assert syntax_errors and (syntax_errors[0].line, syntax_errors[0].column) == (
            err.line, err.column)
    else:
        assert not syntax_errors


def test_atomic_write_keeps_permissions_and_leaves_no_temporary_file(tmp_path):
    path = tmp_path / "r.etr"
    path.write_text("old")
    path.chmod(0o640)
    atomic_write(path, "new")
    assert path.read_text() == "new" and stat.S_IMODE(path.stat().st_mode) == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["r.etr"]


def test_atomic_write_refuses_a_read_only_file_and_leaves_it():
    # Root may write any file, so as root the write is tried by an unprivileged child
    # (``setpriv``), in a folder it may write, on a read-only file it does not own.
    prefix = _unprivileged()
    if prefix is None:
        pytest.skip("needs setpriv to drop root")
    folder = Path(tempfile.mkdtemp(prefix="etkb-read-only-"))
    try:
        folder.chmod(0o777)
        path = folder / "r.etr"
        path.write_text("old")
        path.chmod(0o444)
        child = subprocess.run(
            [*prefix, sys.executable, "-c",
             "import sys\n"
             "from etkb.files import atomic_write\n"
             "try:\n"
             "    atomic_write(sys.argv[1], 'new')\n"
             "except PermissionError:\n"
             "    print('refused')\n",
             str(path)],
            capture_output=True, text=True, timeout=60, check=False)
        assert (child.returncode, child.stdout.strip()) == (0, "refused"), child.stderr
        assert path.read_text() == "old"
        assert [p.name for p in folder.iterdir()] == ["r.etr"]
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _unprivileged() -> list[str] | None:
    """The prefix that runs a command as an unprivileged user, or None where none can."""
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    return None if setpriv is None else [
        setpriv, "--reuid=65534", "--regid=65534", "--clear-groups", "--"]


def test_atomic_write_through_a_link_replaces_the_target_not_the_link(tmp_path):
    target = tmp_path / "real.etr"
    target.write_text("old")
    link = tmp_path / "link.etr"
    link.symlink_to(target)
    atomic_write(link, "new")
    assert link.is_symlink() and target.read_text() == "new"


def test_an_output_folder_writes_beside_unknown_files_and_never_over_them(tmp_path):
    (tmp_path / "mine.txt").write_text("mine")
    with OutputFolder(tmp_path):
        atomic_write(tmp_path / "a.json", "1")
        atomic_write(tmp_path / "a.json", "2")  # its own file: replaced
        with pytest.raises(OutputConflictError, match="mine.txt: exists and was not written"):
            atomic_write(tmp_path / "mine.txt", "x")
        with pytest.raises(OutputConflictError):
            discard(tmp_path / "mine.txt")
        discard(tmp_path / "a.json")
    assert (tmp_path / "mine.txt").read_text() == "mine"
    assert not (tmp_path / "a.json").exists()
    with OutputFolder(tmp_path):  # a second run knows what the first wrote
        atomic_write(tmp_path / "a.json", "3")


def test_an_output_folder_writes_a_named_file_atomically_in_a_sub_folder(tmp_path):
    """``OutputFolder.write``: relative names, a sub-folder made as needed, etkb's own
    file replaced, the list kept, no temporary file left, a foreign file refused."""
    import json

    folder = OutputFolder(tmp_path)  # used without entering it: the list is read on use
    folder.write("results.json", "{}\n")
    folder.write("results.json", "[]\n")  # etkb's own: replaced
    assert folder.write("episodes/episode-0001.jsonl", b"{}\n") == \
        tmp_path / "episodes" / "episode-0001.jsonl"
    assert (tmp_path / "results.json").read_text() == "[]\n"
    names = json.loads((tmp_path / "etkb-files.json").read_text())["files"]
    assert names == ["episodes/episode-0001.jsonl", "results.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["episodes", "etkb-files.json",
                                                          "results.json"]
    (tmp_path / "results.md").write_text("mine")
    with pytest.raises(OutputConflictError, match="results.md: exists and was not written"):
        OutputFolder(tmp_path).write("results.md", "x")
    assert (tmp_path / "results.md").read_text() == "mine"
    for bad in ("", "/tmp/x", "../x", "episodes/../../x"):
        with pytest.raises(ValueError, match="name must be a path inside"):
            folder.write(bad, "x")
    shutil.rmtree(tmp_path / "episodes")  # a later run makes the sub-folder again
    with OutputFolder(tmp_path) as again:
        again.write("episodes/episode-0001.jsonl", "{}\n")
        atomic_write(tmp_path / "episodes" / "episode-0001.jsonl", "[]\n")
    assert (tmp_path / "episodes" / "episode-0001.jsonl").read_text() == "[]\n"


def test_an_output_folder_checks_every_planned_file_before_writing_one(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.txt").write_text("mine")
    with OutputFolder(tmp_path) as folder:
        folder.write("a.txt", "etkb's")
        folder.check_all([tmp_path / "a.txt", tmp_path / "new.txt"])  # its own, and free
        with pytest.raises(OutputConflictError, match="b.txt: exists and was not written"):
            folder.check_all([tmp_path / "c.txt", tmp_path / "sub" / "b.txt"])
        with pytest.raises(OutputConflictError, match="etkb's own list"):
            folder.check_all([tmp_path / "etkb-files.json"])
    assert not (tmp_path / "c.txt").exists() and (tmp_path / "sub" / "b.txt").read_text() == \
        "mine"
    (tmp_path / "file").write_text("mine")
    with pytest.raises(OutputConflictError, match="exists and is not a folder"):
        OutputFolder(tmp_path / "file").__enter__()
    (tmp_path / "etkb-files.json").write_text("not a list")
    with pytest.raises(OutputConflictError, match="not etkb's list"):
        OutputFolder(tmp_path).write("a.txt", "x")
    assert (tmp_path / "a.txt").read_text() == "etkb's"


def test_lint_reports_a_duplicate_once_with_its_count():
    found = lint_text(RULE.replace("row 3", "rule") * 1000)
    assert [d.code for d in found] == ["W401"]
    assert "999 copies in all" in found[0].message


def test_lint_groups_conflicts_one_report_per_rule():
    text = "".join(f"rule: robot 1 ball 12 -> {t}\n" for t in ("6-2-5", "2-6-5", "5-6-2") * 50)
    found = [d for d in lint_text(text) if d.code in ("E402", "W401")]
    assert sorted(d.code for d in found) == ["E402", "E402", "W401", "W401", "W401"]


def test_fmt_refuses_to_write_a_line_the_parser_would_refuse(runner, tmp_path):
    # The printer adds spaces around the arrow: the canonical line is too long to parse.
    line = "rule:robot 1 ball 12->6-2-5#" + "x" * (MAX_LINE_LENGTH - 28)
    assert len(line) == MAX_LINE_LENGTH
    path = write(tmp_path, line + "\n")
    before = open(path, "rb").read()
    result = runner.invoke(cli, ["fmt", path])
    assert result.exit_code == 1 and "not formatted" in result.output
    assert open(path, "rb").read() == before


def test_fmt_goes_on_past_a_bad_file_and_exits_1(runner, tmp_path):
    first = write(tmp_path, "rule:  robot 1 ball 12 -> 6-2-5\n", "a.etr")
    bad = write(tmp_path, "rule: robot 1 ball\n", "b.etr")
    last = write(tmp_path, "rule:  robot 1 ball 11 -> 6-7-2-5\n", "c.etr")
    result = runner.invoke(cli, ["fmt", first, bad, last])
    assert result.exit_code == 1
    assert "b.etr:1:" in result.output and "Traceback" not in result.output
    assert open(first).read() == "rule: robot 1 ball 12 -> 6-2-5\n"
    assert open(last).read() == "rule: robot 1 ball 11 -> 6-7-2-5\n"


def test_two_writers_of_one_output_folder_keep_both_their_files(tmp_path):
    """A stage run in a second process claims files while the first process claims
    others: the list of etkb's files keeps every name (each save merges the disk's)."""
    import json

    from etkb.files import OutputFolder

    first, second = OutputFolder(tmp_path), OutputFolder(tmp_path)
    with first:
        with second:
            second.claim(tmp_path / "learn" / "figure3.png")
        first.claim(tmp_path / "mapping" / "figure6.png")  # knew nothing of figure3
    names = json.loads((tmp_path / "etkb-files.json").read_text())["files"]
    assert names == ["learn/figure3.png", "mapping/figure6.png"]
    with OutputFolder(tmp_path) as again:
        assert again.owns(tmp_path / "learn" / "figure3.png")

"""Files that are not ours, round 3: what `fmt` and `lint --fix` must keep of a file they
replace beyond its text, mode, owner and links (tests/cli/test_hostile_files.py): its
extended attributes (a POSIX ACL, a `user.*` note, a `trusted.*` label), its set-id
bits, and the files whose attributes forbid replacing them (append-only, immutable).

Each case runs etkb in a capped child (tests/hostile/runner.py) and asserts the class
and the file afterwards: accepted with the text formatted and every attribute kept, or
refused in one line with the file byte-identical.
"""

from __future__ import annotations

import os
import struct
import subprocess
from pathlib import Path

import pytest

from etkb.errors import OutputConflictError
from etkb.files import atomic_write
from tests.hostile.runner import classify, etkb

UGLY = "row 3:  robot 1 ball 12 -> <u>6-2</u>-5   count 2×1=2\n"
CANONICAL = "row 3: robot 1 ball 12 -> <u>6-2</u>-5 count 2×1=2\n"


def _acl() -> bytes:
    """A POSIX access ACL (the kernel's xattr format, version 2): the owner rw, user
    65534 rw, the group r, the mask rw, others r."""
    entries = [(0x01, 6, 0xFFFFFFFF), (0x02, 6, 65534), (0x04, 4, 0xFFFFFFFF),
               (0x10, 6, 0xFFFFFFFF), (0x20, 4, 0xFFFFFFFF)]
    return struct.pack("<I", 2) + b"".join(struct.pack("<HHI", *e) for e in entries)


ATTRIBUTES = {"user.note": b"reviewed by the coach", "system.posix_acl_access": _acl(),
              "trusted.origin": b"\x00\x01binary"}


def _set(path: Path, name: str, value: bytes) -> None:
    try:
        os.setxattr(path, name, value)
    except OSError as err:
        pytest.skip(f"this file system takes no {name} ({err.strerror})")


def _attributes(path: Path) -> dict[str, bytes]:
    return {n: os.getxattr(path, n) for n in os.listxattr(path)}


@pytest.mark.parametrize("argv", [["fmt"], ["lint", "--fix"]], ids=["fmt", "lint-fix"])
@pytest.mark.parametrize("name", sorted(ATTRIBUTES))
def test_a_formatted_file_keeps_its_extended_attributes(tmp_path, argv, name):
    if name.startswith("trusted.") and os.geteuid() != 0:
        pytest.skip("trusted.* attributes are root's")
    rules = tmp_path / "r.etr"
    text = UGLY if argv == ["fmt"] else "row 3: robot 1 ball 12 -> 6-2-5 count 1\n" * 2
    rules.write_text(text, encoding="utf-8")
    _set(rules, name, ATTRIBUTES[name])
    before = _attributes(rules)
    mode = os.stat(rules).st_mode
    run = etkb(*argv, "r.etr", cwd=tmp_path)
    assert classify(run, check=lambda r: rules.read_text(encoding="utf-8") != text) \
        == "accepted", (run, rules.read_text(encoding="utf-8"))
    assert _attributes(rules) == before
    assert os.stat(rules).st_mode == mode


def test_a_set_id_file_keeps_its_bits(tmp_path):
    rules = tmp_path / "r.etr"
    rules.write_text(UGLY, encoding="utf-8")
    os.chmod(rules, 0o6755)
    run = etkb("fmt", "r.etr", cwd=tmp_path)
    assert classify(run, check=lambda r: rules.read_text(encoding="utf-8") == CANONICAL) \
        == "accepted", run
    assert oct(os.stat(rules).st_mode & 0o7777) == oct(0o6755)


@pytest.mark.parametrize("flag, says", [("a", r"r\.etr: .*could not be written \(Operation "
                                              r"not permitted\); the file was left as it was"),
                                        ("i", r"r\.etr: .*(read-only|not permitted)")],
                         ids=["append-only", "immutable"])
def test_a_file_whose_flags_forbid_replacing_it_is_refused_unchanged(tmp_path, flag, says):
    rules = tmp_path / "r.etr"
    rules.write_text(UGLY, encoding="utf-8")
    if subprocess.run(["chattr", f"+{flag}", str(rules)], capture_output=True).returncode:
        pytest.skip(f"chattr +{flag} is not available here (needs root and ext4 or alike)")
    try:
        run = etkb("fmt", "r.etr", cwd=tmp_path)
        assert classify(run, says) == "clear", run
        assert rules.read_text(encoding="utf-8") == UGLY
    finally:
        subprocess.run(["chattr", f"-{flag}", str(rules)], check=True)


def test_an_attribute_that_cannot_be_copied_refuses_the_write(tmp_path, monkeypatch):
    rules = tmp_path / "r.etr"
    rules.write_text(UGLY, encoding="utf-8")
    _set(rules, "user.note", b"keep me")

    def refuse(*args: object, **kwargs: object) -> None:
        raise OSError(95, "Operation not supported")

    monkeypatch.setattr(os, "setxattr", refuse)
    with pytest.raises(OutputConflictError, match=r"r\.etr: its extended attribute "
                       r"'user\.note' cannot be given to a new file \(Operation not "
                       r"supported\), and replacing the file would lose it; not changed"):
        atomic_write(rules, CANONICAL)
    assert rules.read_text(encoding="utf-8") == UGLY
    assert [p.name for p in tmp_path.iterdir()] == ["r.etr"]  # no temporary file left

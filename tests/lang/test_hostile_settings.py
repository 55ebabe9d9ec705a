"""A hostile corpus for the settings file: every pyproject.toml `[tool.etkb.lint]` may meet.

Each case is a pyproject.toml (text, bytes, or something that is not a file) in a
folder; it is either refused with a :class:`SettingsError` naming the file and, where
there is one, the key, or read to the settings it says. Reading is bounded: a 3 GB
file, a FIFO or /dev/zero is refused before anything is read.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from etkb.lang.selection import (
    MAX_SETTINGS_BYTES,
    Settings,
    SettingsError,
    find_settings,
    load_settings,
)

LINT = "[tool.etkb.lint]\n"

# name -> (content, the key the message must name, or None: accepted)
REFUSED = {
    "tool-number": ("tool = 3\n", "[tool]"),
    "tool-string": ('tool = "x"\n', "[tool]"),
    "tool-list": ("tool = [1]\n", "[tool]"),
    "etkb-number": ("[tool]\netkb = 3\n", "[tool.etkb]"),
    "etkb-list": ("[tool]\netkb = [{}]\n", "[tool.etkb]"),
    "lint-number": ("[tool.etkb]\nlint = 3\n", "[tool.etkb.lint]"),
    "lint-string": ('[tool.etkb]\nlint = "W"\n', "[tool.etkb.lint]"),
    "select-numbers": (LINT + "select = [1, 2]\n", "select"),
    "select-string": (LINT + 'select = "W2"\n', "select"),
    "select-table": (LINT + "select = {a = 1}\n", "select"),
    "select-nested": (LINT + 'select = [["W2"]]\n', "select"),
    "select-bool": (LINT + "select = [true]\n", "select"),
    "select-unknown-code": (LINT + 'select = ["X999"]\n', "select"),
    "select-empty-string-prefix": (LINT + 'select = ["Q"]\n', "select"),
    "ignore-number": (LINT + "ignore = 3\n", "ignore"),
    "ignore-date": (LINT + "ignore = [1979-05-27]\n", "ignore"),
    "extend-select-float": (LINT + "extend-select = [1.5]\n", "extend-select"),
    "coverage-string": (LINT + 'coverage = "yes"\n', "coverage"),
    "coverage-number": (LINT + "coverage = 1\n", "coverage"),
    "unknown-key": (LINT + "selct = []\n", "selct"),
    "unknown-long-key": (LINT + f'"{"k" * 5000}" = 1\n', "has no setting"),
    "invalid-toml": ("[tool.etkb.lint\n", "not valid TOML"),
    "duplicate-key": (LINT + "coverage = true\ncoverage = false\n", "not valid TOML"),
    "deeply-nested-arrays": ("a = " + "[" * 100_000 + "]" * 100_000 + "\n", "nested too deeply"),
    "deeply-nested-tables": ("a = " + "{b = " * 50_000 + "1" + "}" * 50_000 + "\n",
                             "nested too deeply"),
    "not-utf8": (b"\xff\xfe[tool]\n", "not UTF-8"),
    "utf16": ("[tool.etkb.lint]\n".encode("utf-16"), "not UTF-8"),
    "nul": (b"[tool]\x00\n", "not valid TOML"),
    "over-the-cap": (b"#" * (MAX_SETTINGS_BYTES + 1), "larger than"),
}
ACCEPTED = {
    "empty": ("", Settings()),
    "other-tools-only": ("[tool.ruff]\nline-length = 99\n", Settings()),
    "etkb-without-lint": ("[tool.etkb]\nother = 1\n", Settings()),
    "select": (LINT + 'select = ["W2", "e"]\n', Settings(select=("W2", "E"))),
    "all-keys": (LINT + 'select = ["ALL"]\nextend-select = ["W601"]\nignore = ["W3"]\n'
                 "coverage = true\n",
                 Settings(select=("ALL",), extend_select=("W601",), ignore=("W3",),
                          coverage=True)),
    "bom-free-crlf": (LINT.replace("\n", "\r\n") + 'ignore = ["W202"]\r\n',
                      Settings(ignore=("W202",))),
    "comma-list-in-one": (LINT + 'ignore = ["W202, W302"]\n', Settings(ignore=("W202", "W302"))),
}


def _write(folder, content):
    path = folder / "pyproject.toml"
    path.write_bytes(content.encode() if isinstance(content, str) else content)
    return path


@pytest.mark.parametrize("name", REFUSED)
def test_a_bad_settings_file_is_refused_naming_the_file_and_the_key(tmp_path, name):
    content, key = REFUSED[name]
    path = _write(tmp_path, content)
    with pytest.raises(SettingsError) as err:
        find_settings(tmp_path)
    message = str(err.value)
    assert message.startswith(f"{path}: ") and key in message
    assert len(message) < 400 and "\n" not in message


@pytest.mark.parametrize("name", ACCEPTED)
def test_good_settings_are_read_as_they_say(tmp_path, name):
    content, expected = ACCEPTED[name]
    _write(tmp_path, content)
    assert load_settings(tmp_path / "pyproject.toml") == expected


@pytest.mark.parametrize("kind", ["fifo", "dev-zero", "folder", "sparse-3GB", "dangling-link",
                                  "link-loop", "unreadable"])
def test_a_settings_file_that_is_no_plain_file_is_refused_unread(tmp_path, kind):
    path = tmp_path / "pyproject.toml"
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "dev-zero":
        path.symlink_to("/dev/zero")
    elif kind == "folder":
        path.mkdir()
    elif kind == "sparse-3GB":
        with open(path, "wb") as f:
            f.truncate(3 * 1024 ** 3)
    elif kind == "dangling-link":
        path.symlink_to(tmp_path / "nowhere")
    elif kind == "link-loop":
        path.symlink_to(path)
    else:
        path.write_text(LINT)
        path.chmod(0)
        if os.access(path, os.R_OK):
            pytest.skip("running as root: every file is readable")
    with pytest.raises(SettingsError, match=f"^{path}: "):
        find_settings(tmp_path)


def test_the_nearest_settings_file_above_is_found_and_a_bad_one_between_is_said(tmp_path):
    _write(tmp_path, LINT + 'ignore = ["W202"]\n')
    inner = tmp_path / "a" / "b"
    inner.mkdir(parents=True)
    assert find_settings(inner).ignore == ("W202",)
    _write(tmp_path / "a", "tool = 3\n")
    with pytest.raises(SettingsError, match="a/pyproject.toml"):
        find_settings(inner)


def test_etkb_lint_says_what_is_wrong_in_one_line_and_exits_2(tmp_path):
    _write(tmp_path, LINT + "select = [1, 2]\n")
    (tmp_path / "r.etr").write_text("row 1: robot 1 ball 2 -> Goal\n")
    run = subprocess.run([sys.executable, "-m", "etkb", "lint", "r.etr"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2, run.stderr
    assert run.stderr.count("\n") == 1 and "pyproject.toml" in run.stderr
    assert "select" in run.stderr and "Traceback" not in run.stderr
    isolated = subprocess.run([sys.executable, "-m", "etkb", "lint", "--isolated", "r.etr"],
                              cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert isolated.returncode == 0, isolated.stderr

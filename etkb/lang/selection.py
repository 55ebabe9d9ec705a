"""Which findings to report: ruff's and flake8's conventions for rule files.

* **Selection by code prefix**: ``select`` (default ``ALL``), ``extend-select`` and
  ``ignore`` take codes or prefixes (``W2`` is W202, W206 and W207; ``E`` is every
  error). Of the prefixes matching a code, the longest decides; between a selected
  and an ignored prefix of one length, ``ignore`` wins, as in ruff.
* **``# noqa`` comments**: ``# noqa`` at the end of a line hides every finding on
  that line, ``# noqa: W202, W302`` only those codes; ``# etkb: noqa`` on a line of
  its own hides the whole file, ``# etkb: noqa: W302`` one code in the whole file.
  Syntax errors (E001) and unreadable files (E002) are never hidden: the line a
  comment would stand on did not parse.
* **Settings in ``pyproject.toml``** under ``[tool.etkb.lint]``: ``select``,
  ``extend-select``, ``ignore`` (lists of codes) and ``coverage`` (bool), found in
  the working folder or the nearest folder above it with such a table; the command
  line's ``--select`` replaces ``select``, its other options add to the settings.

>>> s = Selection(select=("W2",), ignore=("W207",))
>>> [c for c in CODES if s.enabled(c)]
['W202', 'W206']
>>> suppressed("row 7: robot 1 ball 5 -> 2-6-1<>5 count 1  # noqa: W202", "W202")
True
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from .lint import CODES, Diagnostic, lint_bytes

__all__ = ["Selection", "Settings", "suppressed", "filter_findings", "load_settings",
           "find_settings", "parse_codes", "lint_selected", "UNSUPPRESSIBLE", "SettingsError",
           "MAX_SETTINGS_BYTES"]

UNSUPPRESSIBLE = frozenset({"E001", "E002"})
"""Codes no ``# noqa`` hides: the line (or the file) could not be read as rules."""

_CODES = r"(?::\s*(?P<codes>[A-Z]+[0-9]+(?:[\s,]+[A-Z]+[0-9]+)*))?"
_NOQA = re.compile(r"#\s*noqa" + _CODES, re.IGNORECASE)
_FILE_NOQA = re.compile(r"^\s*#\s*etkb:\s*noqa" + _CODES, re.IGNORECASE)
_CODE_LIST = re.compile(r"[A-Z]+[0-9]+", re.IGNORECASE)


def parse_codes(values: Iterable[str], what: str) -> tuple[str, ...]:
    """Codes and prefixes from options (``W202,W3`` or repeated), checked against CODES."""
    out: list[str] = []
    for value in values:
        if not isinstance(value, str):
            raise TypeError(f"{what} must list codes as strings, actual value: {value!r}")
        for part in re.split(r"[\s,]+", value.strip()):
            if not part:
                continue
            prefix = part.upper()
            if prefix != "ALL" and not any(code.startswith(prefix) for code in CODES):
                raise ValueError(f"{what}: {part!r} is no code or prefix of one "
                                 f"(codes: {', '.join(CODES)}; or ALL)")
            out.append(prefix)
    return tuple(out)


def _longest(prefixes: Iterable[str], code: str) -> int:
    return max((0 if p == "ALL" else len(p) for p in prefixes
                if p == "ALL" or code.startswith(p)), default=-1)


@dataclass(frozen=True)
class Selection:
    """Which codes are reported; see the module's docstring for the precedence."""

    select: tuple[str, ...] = ("ALL",)
    extend_select: tuple[str, ...] = ()
    ignore: tuple[str, ...] = ()

    def enabled(self, code: str) -> bool:
        chosen = max(_longest(self.select, code), _longest(self.extend_select, code))
        return chosen >= 0 and chosen > _longest(self.ignore, code)

    def asks_for(self, code: str) -> bool:
        """True when a prefix longer than a letter (``W6``, ``W601``) selects ``code``:
        how the opt-in W601 is switched on without ``--coverage``."""
        named = [p for p in (*self.select, *self.extend_select) if p != "ALL" and len(p) > 1]
        return self.enabled(code) and any(code.startswith(p) for p in named)


@dataclass(frozen=True)
class Settings:
    """``[tool.etkb.lint]`` of a pyproject.toml (or nothing), and where it was read."""

    select: tuple[str, ...] | None = None
    extend_select: tuple[str, ...] = ()
    ignore: tuple[str, ...] = ()
    coverage: bool = False
    source: Path | None = field(default=None, compare=False)

    def selection(self, *, select: tuple[str, ...] = (), extend_select: tuple[str, ...] = (),
                  ignore: tuple[str, ...] = ()) -> Selection:
        """These settings with the command line's options on top."""
        return Selection(select=select or self.select or ("ALL",),
                         extend_select=self.extend_select + extend_select,
                         ignore=self.ignore + ignore)


_KEYS = {"select", "extend-select", "ignore", "coverage"}
MAX_SETTINGS_BYTES = 1024 * 1024
"""Largest pyproject.toml read for settings: more is refused unread (a real one is a few KB)."""


class SettingsError(ValueError):
    """A pyproject.toml whose ``[tool.etkb.lint]`` cannot be used; the message names the
    file and, where there is one, the key."""


def _table(value: object, path: Path, key: str) -> dict[str, object] | None:
    if value is None:
        return None
    if not isinstance(value, dict):
        raise SettingsError(f"{path}: [{key}] must be a table, actual value: "
                            f"{_shown(value)}")
    return value


def _shown(value: object) -> str:
    """A value as the message quotes it: its type for containers, a bounded repr else."""
    if isinstance(value, dict | list):
        return f"a {'table' if isinstance(value, dict) else 'list'}"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _read_toml(path: Path) -> dict[str, object]:
    import tomllib  # only where there is a pyproject.toml to read

    from ..files import read_bounded

    try:
        data = read_bounded(path, MAX_SETTINGS_BYTES, what="pyproject.toml")
    except OSError as err:
        reason = err.strerror or str(err).removeprefix(f"{path}: ")
        raise SettingsError(f"{path}: cannot read the settings: {reason}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise SettingsError(f"{path}: not UTF-8 text ({err.reason} at byte {err.start})"
                            ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SettingsError(f"{path}: not valid TOML ({err})") from None
    except RecursionError:
        raise SettingsError(f"{path}: not read as TOML: nested too deeply") from None


def load_settings(pyproject: str | Path) -> Settings:
    """The ``[tool.etkb.lint]`` table of one pyproject.toml (empty settings if it has none).

    The file is read bounded (:data:`MAX_SETTINGS_BYTES`, regular files only) and every
    value is checked; any problem is a :class:`SettingsError` naming the file and key.
    """
    path = Path(pyproject)
    data = _read_toml(path)
    tool = _table(data.get("tool"), path, "tool")
    etkb = _table(tool.get("etkb"), path, "tool.etkb") if tool else None
    table = _table(etkb.get("lint"), path, "tool.etkb.lint") if etkb else None
    if table is None:
        return Settings(source=None)
    unknown = sorted(set(table) - _KEYS)
    if unknown:
        raise SettingsError(f"{path}: [tool.etkb.lint] has no setting "
                            f"{', '.join(_shown(u)[1:-1] for u in unknown)} "
                            f"(settings: {', '.join(sorted(_KEYS))})")

    def codes(key: str) -> tuple[str, ...]:
        value = table.get(key, [])
        where = f"{path}: [tool.etkb.lint] {key}"
        if not isinstance(value, list):
            raise SettingsError(f"{where} must be a list of codes, actual value: "
                                f"{_shown(value)}")
        for item in value:
            if not isinstance(item, str):
                raise SettingsError(f"{where} must list codes as strings, actual value: "
                                    f"{_shown(item)}")
        try:
            return parse_codes(value, where)
        except ValueError as err:
            raise SettingsError(str(err)) from None

    coverage = table.get("coverage", False)
    if not isinstance(coverage, bool):
        raise SettingsError(f"{path}: [tool.etkb.lint] coverage must be true or false, "
                            f"actual value: {_shown(coverage)}")
    return Settings(select=codes("select") if "select" in table else None,
                    extend_select=codes("extend-select"), ignore=codes("ignore"),
                    coverage=coverage, source=path)


_PATH_MAX = 4096
"""The longest path Linux opens (PATH_MAX, the terminating NUL included)."""


def find_settings(start: str | Path | None = None) -> Settings:
    """The settings of the nearest pyproject.toml with ``[tool.etkb.lint]``, from ``start``
    (the working folder) up; none found, the defaults.

    A pyproject.toml that cannot be read or checked is a :class:`SettingsError`, not
    passed over: the settings it may hold would be silently lost.
    """
    name = str(start or Path.cwd())
    if len(name) > _PATH_MAX:
        # No folder of a longer name can be opened (the system refuses it), and looking
        # at each of its parents would cost its length squared: start where one can.
        name = name[:name.rfind(os.sep, 0, _PATH_MAX) + 1] or os.sep
    try:
        here = Path(name).resolve()
    except (OSError, ValueError):  # the working folder is gone: there is nowhere to look
        return Settings()
    folder = here
    while True:
        candidate = folder / "pyproject.toml"
        try:
            exists = os.path.lexists(candidate)
        except (OSError, ValueError):
            continue
        if exists:
            settings = load_settings(candidate)
            if settings.source is not None:
                return settings
        if folder.parent == folder:
            return Settings()
        folder = folder.parent


def _codes_of(match: re.Match[str]) -> frozenset[str] | None:
    codes = match.group("codes")
    return None if codes is None else frozenset(c.upper() for c in _CODE_LIST.findall(codes))


def suppressed(line: str, code: str) -> bool:
    """True when ``line`` carries a ``# noqa`` that covers ``code``."""
    if code in UNSUPPRESSIBLE:
        return False
    for match in _NOQA.finditer(line):
        codes = _codes_of(match)
        if codes is None or code in codes:
            return True
    return False


def filter_findings(diagnostics: Iterable[Diagnostic], text: str | None,
                    selection: Selection = Selection()) -> list[Diagnostic]:
    """The findings ``selection`` enables and no ``# noqa`` in ``text`` hides."""
    lines = text.split("\n") if text is not None else []
    whole_file: set[str] | None = set()
    for line in lines:
        match = _FILE_NOQA.match(line)
        if match:
            codes = _codes_of(match)
            if codes is None:
                whole_file = None
                break
            assert whole_file is not None
            whole_file |= codes
    kept = []
    for d in diagnostics:
        if not selection.enabled(d.code):
            continue
        if d.code not in UNSUPPRESSIBLE:
            if whole_file is None or d.code in whole_file:
                continue
            if 0 < d.line <= len(lines) and suppressed(lines[d.line - 1], d.code):
                continue
        kept.append(d)
    return kept


def lint_selected(data: bytes, path: str, selection: Selection = Selection(), *,
                  coverage: bool = False) -> list[Diagnostic]:
    """Lint the bytes of one rule file and keep what ``selection`` and ``# noqa`` allow.

    The coverage check (W601) runs when ``coverage`` is set or a prefix other than
    ``ALL`` selects W601.
    """
    found = lint_bytes(data, path, coverage=coverage or selection.asks_for("W601"))
    try:
        text: str | None = data.decode("utf-8")
    except UnicodeDecodeError:
        text = None
    return filter_findings(found, text, selection)

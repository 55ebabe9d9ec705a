"""Small helpers shared by the test modules (``from tests.support import ...``)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
"""The checkout the tests run in."""

DATA = ROOT / "tests" / "data"
"""Recorded inputs the tests read."""


def write(tmp_path, text, name="r.etr"):
    """Write a rule file (text or raw bytes) under ``tmp_path``; returns its path as str."""
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return str(path)

"""Reading the recorded rcssserver 19.0.0 transcripts (``../shared/rcss/`` beside the repo).

``ETKB_RCSS_TRANSCRIPTS`` names another folder of them (a checkout that is not beside
``shared/``, such as a second work tree of the repository)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared"
TRANSCRIPTS = Path(os.environ.get("ETKB_RCSS_TRANSCRIPTS") or SHARED / "rcss")

FILES = (
    "episode_v15_nonoise.player.jsonl", "episode_v15_nonoise.trainer.jsonl",
    "episode_v15_nonoise.player2.jsonl", "episode_v15_noise.player.jsonl",
    "episode_v15_noise.trainer.jsonl", "errors_v15.jsonl", "session_v19.player.jsonl",
    "session_v19.trainer.jsonl",
)


def records(name: str) -> list[dict]:
    """The records of one transcript file; skips the test where the file is missing."""
    path = TRANSCRIPTS / name
    if not path.is_file():
        pytest.skip(f"recorded transcript {name} not found beside the repository")
    with path.open(encoding="utf-8") as f:
        return [json.loads(line) for line in f if line.strip()]


def datagram(record: dict) -> bytes:
    """The datagram as the server sent it: the message and its trailing NUL."""
    return record["msg"].encode("utf-8") + b"\0"

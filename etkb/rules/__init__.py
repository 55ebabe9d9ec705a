"""Rule files shipped with etkb: the paper's Tables 2-17 (``paper/``) and learned ones."""

from pathlib import Path

RULES_DIR = Path(__file__).resolve().parent
"""The folder of the shipped rule files (``rules/`` in a checkout)."""

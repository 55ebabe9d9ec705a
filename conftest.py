"""Shared pytest set-up for the tests, the module doctests and the docs."""

import pytest
from click.testing import CliRunner

# tests/test_docs_tutorial.py runs the tutorial's shell steps first and then its
# Python block in the same folder; collected alone, that block would find no
# knowledge base.
collect_ignore = ["docs/tutorial.md"]


@pytest.fixture()
def runner():
    """A click runner for driving the ``etkb`` CLI in-process."""
    return CliRunner()

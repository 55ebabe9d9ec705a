"""Fixtures shared by the test modules."""

import pytest
from click.testing import CliRunner


@pytest.fixture()
def runner():
    """A click runner for driving the ``etkb`` CLI in-process."""
    return CliRunner()

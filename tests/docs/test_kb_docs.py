"""The Python session in docs/python-session.md runs as written."""

import doctest

from tests.support import ROOT

DOC = ROOT / "docs" / "python-session.md"


def test_the_python_session_runs_as_written():
    result = doctest.testfile(str(DOC), module_relative=False,
                              optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 20 and result.failed == 0

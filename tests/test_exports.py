"""Each package of etkb re-exports its public names, loaded on first use."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

PACKAGES = ["etkb.kb", "etkb.engine", "etkb.decide", "etkb.mapping", "etkb.match", "etkb.rcss",
            "etkb.football", "etkb.stages", "etkb.learner", "etkb.policy", "etkb.lang"]


@pytest.mark.parametrize("package", PACKAGES)
def test_each_exported_name_is_the_object_its_module_defines(package):
    pkg = importlib.import_module(package)
    assert pkg.__all__, f"{package} exports nothing"
    for name in pkg.__all__:
        value = getattr(pkg, name)
        assert not isinstance(value, type(sys)), f"{package}.{name} is a module"
        module = getattr(value, "__module__", None)
        if module is not None and module.startswith("etkb."):
            assert module.startswith(package), f"{package}.{name} comes from {module}"
    with pytest.raises(AttributeError, match="no attribute"):
        pkg.__getattr__("no_such_name")


def test_importing_the_packages_loads_none_of_their_modules():
    code = ("import sys; import " + ", ".join(p for p in PACKAGES if p not in (
                "etkb.policy", "etkb.lang")) + "; "
            "heavy = {'numba', 'sqlite_utils', 'sklearn', 'matplotlib', 'etkb.kb.store', "
            "'etkb.engine.core', 'etkb.match.play', 'etkb.rcss.runner'}; "
            "print(sorted(heavy & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"

"""Public names that load on first use, so importing a package of etkb stays cheap.

A package lists where each of its names lives; :func:`lazy_exports` gives it the
``__all__`` and the module ``__getattr__`` (PEP 562) that import the module only when a
name is first read. The learner's loop pulls in numba, the knowledge base sqlite-utils,
the worlds numpy's heavier users: ``import etkb.kb`` (or any package) must not import
them, and ``etkb --help`` imports no library module at all.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any


def lazy_exports(package: str, where: Mapping[str, Sequence[str]]
                 ) -> tuple[list[str], Callable[[str], Any]]:
    """``(__all__, __getattr__)`` for ``package``, whose module ``where[m]`` holds ``names``.

    ``where`` maps a module path relative to ``package`` (``"mdp"``, ``"algorithm.mdp"``)
    to the public names it defines; a name listed twice is a mistake and raises.
    """
    home: dict[str, str] = {}
    for module, names in where.items():
        for name in names:
            if name in home:
                raise ValueError(f"{package}: {name!r} is exported by {home[name]} and {module}")
            home[name] = module

    def __getattr__(name: str) -> Any:
        if name in home:
            return getattr(importlib.import_module(f".{home[name]}", package), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return list(home), __getattr__

"""Every public method of the knowledge base carries its error promise as a decorator."""

from __future__ import annotations

import inspect
import sqlite3

import pytest

from etkb.errors import KnowledgeBaseError
from etkb.kb.guard import guarded
from etkb.kb.store import KnowledgeBase

# Not guarded: closing the file, and the two transactions (the guarded methods open them).
UNGUARDED = {"close", "transaction", "snapshot"}


def _public(cls: type) -> dict[str, object]:
    return {name: member for name, member in vars(cls).items()
            if not name.startswith("_") and name not in UNGUARDED}


def test_each_public_method_is_guarded_by_the_decorator():
    members = _public(KnowledgeBase)
    assert {"import_file", "query", "export", "diff", "stats"} <= set(members)
    for name, member in members.items():
        function = member.fget if isinstance(member, property) else member
        assert callable(function), name
        # functools.wraps leaves the undecorated method beside the guard
        assert inspect.unwrap(function) is not function, f"{name} is not @guarded"
    assert inspect.unwrap(KnowledgeBase.__len__) is not KnowledgeBase.__len__


def test_the_guard_names_the_file_and_lets_the_arguments_errors_pass():
    class Thing:
        path = "rules.kb"

        @guarded
        def broken(self, kind: type[Exception]) -> None:
            raise kind("boom")

    with pytest.raises(KnowledgeBaseError, match=r"^rules.kb: boom$"):
        Thing().broken(sqlite3.OperationalError)
    with pytest.raises(KnowledgeBaseError, match="rules.kb: inconsistent contents"):
        Thing().broken(KeyError)
    with pytest.raises(ValueError, match="boom"):
        Thing().broken(ValueError)

"""The syntax tree's nodes behave as the frozen dataclasses they were written as: the same
fields, ``__init__``, equality, hash, ``repr``, frozenness, pickling and ``replace``, but
made without compiling generated methods at import."""

from __future__ import annotations

import copy
import dataclasses
import inspect
import pickle

import pytest

from etkb.lang import syntax

NODES = [getattr(syntax, name) for name in syntax.__all__
         if isinstance(getattr(syntax, name), type) and issubclass(getattr(syntax, name),
                                                                  syntax.Node)
         and getattr(syntax, name) is not syntax.Node]


def _reference(cls: type) -> type:
    """The frozen dataclass ``cls`` was written as, made by the dataclass machinery."""
    specs = [(f.name, f.type, dataclasses.field(default=f.default, compare=f.compare,
                                                repr=f.repr))
             if f.default is not dataclasses.MISSING else (f.name, f.type)
             for f in dataclasses.fields(cls)]
    return dataclasses.make_dataclass(cls.__name__, specs, frozen=True, slots=True)


def test_every_node_is_checked():
    assert len(NODES) == 19


@pytest.mark.parametrize("cls", NODES, ids=lambda c: c.__name__)
def test_a_node_is_the_frozen_dataclass_it_was_written_as(cls):
    ref = _reference(cls)
    found = dataclasses.fields(cls)
    params = list(inspect.signature(cls).parameters.values())
    assert [p.name for p in params] == [f.name for f in found]
    assert [p.default for p in params] == [
        inspect.Parameter.empty if f.default is dataclasses.MISSING else f.default
        for f in found]
    assert cls.__match_args__ == ref.__match_args__
    values = list(range(1, len(found) + 1))
    other = [v + 100 for v in values]  # every field differs
    compared = [i for i, f in enumerate(found) if f.compare]
    for args in (values, other, [v if i in compared else v + 100
                                 for i, v in enumerate(values)]):
        node, twin = cls(*args), ref(*args)
        assert repr(node) == repr(twin)
        assert dataclasses.asdict(node) == dataclasses.asdict(twin)
        assert pickle.loads(pickle.dumps(node)) == node == copy.deepcopy(node)
        assert dataclasses.replace(node) == node
    for left in (values, other):
        for right in (values, other, [v if i in compared else v + 100
                                      for i, v in enumerate(values)]):
            assert (cls(*left) == cls(*right)) == (ref(*left) == ref(*right))
            if cls(*left) == cls(*right):
                assert hash(cls(*left)) == hash(cls(*right))
    node = cls(*values)
    assert node != ref(*values) and node.__eq__(object()) is NotImplemented
    for f in found:
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(node, f.name, 0)
        with pytest.raises(dataclasses.FrozenInstanceError):
            delattr(node, f.name)
    with pytest.raises(AttributeError):
        node.__dict__  # noqa: B018  (slots: no instance dictionary)

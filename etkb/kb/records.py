"""What the knowledge base hands out: sources, stored rules, import reports and diffs."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

from ..lang.printer import format_rule
from ..lang.syntax import Condition, Rule

__all__ = ["Source", "StoredRule", "ImportReport", "KBDiff"]


class _TreeReader(Protocol):
    """What builds a stored rule from its tree (the knowledge base it was read from)."""

    def _from_tree(self, row: dict[str, Any], tree: str) -> Rule: ...


@dataclass(frozen=True)
class Source:
    """Where rules came from: a rule file, or a learning run."""

    id: int
    kind: str
    """``file`` or ``learned``"""
    file: str | None = None
    sha256: str | None = None
    algorithm: str | None = None
    params: dict[str, Any] = field(default_factory=dict)
    seed: int | None = None
    episodes: int | None = None
    created_at: str = ""

    def describe(self) -> str:
        if self.kind == "file":
            return f"rule file {self.file}"
        bits = [f"learned by {self.algorithm}"]
        if self.seed is not None:
            bits.append(f"seed {self.seed}")
        if self.episodes is not None:
            bits.append(f"{self.episodes} episodes")
        return ", ".join(bits)


class StoredRule:
    """A rule as stored: the rule itself, its KB id, source, line and tier values.

    Read from a knowledge base, the :class:`~etkb.lang.syntax.Rule` is built from its
    stored tree the first time :attr:`rule` is asked for, so listing many rules
    (:attr:`text`) costs no tree at all. Immutable; equal when id, rule, source, line
    and tier values are.
    """

    __slots__ = ("id", "source", "line", "q_values", "_rule", "_text", "_tree", "_kb")

    id: int
    source: Source
    line: int | None
    q_values: tuple[float, ...] | None
    _rule: Rule | None
    _text: str | None
    _tree: str | None
    _kb: _TreeReader | None

    def __init__(self, id: int, rule: Rule | None, source: Source, line: int | None,
                 q_values: tuple[float, ...] | None = None, *, text: str | None = None) -> None:
        if not isinstance(rule, Rule):
            raise ValueError(f"rule must be a Rule, actual value: {rule!r}")
        self._fill(id, source, line, q_values, rule, text, None, None)

    def _fill(self, id: int, source: Source, line: int | None,
              q_values: tuple[float, ...] | None, rule: Rule | None, text: str | None,
              tree: str | None, kb: _TreeReader | None) -> None:
        """Set every slot (past the immutability of :meth:`__setattr__`)."""
        put = object.__setattr__
        put(self, "id", id)
        put(self, "source", source)
        put(self, "line", line)
        put(self, "q_values", q_values)
        put(self, "_rule", rule)
        put(self, "_text", text)
        put(self, "_tree", tree)
        put(self, "_kb", kb)

    @classmethod
    def _stored(cls, kb: _TreeReader, id: int, source: Source, line: int | None,
                q_values: tuple[float, ...] | None, text: str, tree: str) -> StoredRule:
        """A stored rule whose :attr:`rule` ``kb`` builds from ``tree`` when first asked."""
        self = cls.__new__(cls)
        self._fill(id, source, line, q_values, None, text, tree, kb)
        return self

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"a StoredRule is immutable: cannot set {name!r}")

    @property
    def rule(self) -> Rule:
        """The rule (built from its stored tree on first use)."""
        rule = self._rule
        if rule is None:
            assert self._kb is not None and self._text is not None and self._tree is not None
            rule = self._kb._from_tree({"id": self.id, "line": self.line, "text": self._text},
                                       self._tree)
            object.__setattr__(self, "_rule", rule)
            object.__setattr__(self, "_tree", None)
            object.__setattr__(self, "_kb", None)
        return rule

    @property
    def text(self) -> str:
        """The rule's line in the paper's markup, as ``etkb kb list`` prints it: the
        stored text when etkb wrote it (its tree's digest matches), else the parsed
        rule printed."""
        if self._text is None:
            object.__setattr__(self, "_text", format_rule(self.rule, "paper"))
        assert self._text is not None
        return self._text

    @property
    def condition(self) -> Condition:
        return self.rule.condition

    def _key(self) -> tuple[object, ...]:
        return (self.id, self.rule, self.source, self.line, self.q_values)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, StoredRule):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # Pickled and copied with its rule built: the knowledge base stays behind.
        return _stored_rule, (self.id, self.rule, self.source, self.line, self.q_values,
                              self._text)

    def __repr__(self) -> str:
        return (f"StoredRule(id={self.id!r}, rule={self.rule!r}, source={self.source!r}, "
                f"line={self.line!r}, q_values={self.q_values!r})")


def _stored_rule(id: int, rule: Rule, source: Source, line: int | None,
                 q_values: tuple[float, ...] | None, text: str | None) -> StoredRule:
    return StoredRule(id, rule, source, line, q_values, text=text)


@dataclass(frozen=True)
class ImportReport:
    """What an import did: rules added, rules already present, and the source id."""

    added: int
    unchanged: int
    source_id: int | None
    path: str | None


@dataclass(frozen=True)
class KBDiff:
    """Exploded conditions ``robot ball [occupied] [free]`` present in one side only or changed."""

    added: tuple[tuple[str, str], ...]
    removed: tuple[tuple[str, str], ...]
    changed: tuple[tuple[str, str, str], ...]

    @property
    def empty(self) -> bool:
        return not (self.added or self.removed or self.changed)

    def lines(self) -> list[str]:
        out = [f"+ {c} -> {t}" for c, t in self.added]
        out += [f"- {c} -> {t}" for c, t in self.removed]
        out += [f"~ {c}: {a} => {b}" for c, a, b in self.changed]
        return out

"""Why a knowledge base decides what it does: the rule, where it came from, its values.

:func:`explain` is ``etkb explain``: the engine's decision over the knowledge base,
the stored rule that gave it (its source, line and the values behind each tier)
and the other rules for the same robot and ball.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from ..engine.core import Decision, Engine
from ..kb.store import KnowledgeBase, StoredRule
from ..lang.printer import format_rule

__all__ = ["Why", "explain"]


@dataclass(frozen=True)
class Why:
    """``etkb explain``: a decision, the rule behind it, where that came from, its values."""

    decision: Decision
    stored: StoredRule | None
    others: tuple[StoredRule, ...]
    """the other rules for the same robot and ball, most specific first"""

    def text(self) -> str:
        lines = [self.decision.explanation]
        s = self.stored
        if s is not None:
            where = s.source.describe() + (f", line {s.line}" if s.line else "")
            lines.append(f"from: knowledge-base rule {s.id}, {where}"
                         f" (added {s.source.created_at})")
            if s.source.kind == "learned" and s.source.params:
                params = _plain(s.source.params)
                lines.append(f"learning run: {params}")
            if s.q_values is not None:
                tiers = s.rule.trace.ranked()
                shown = ["-".join(str(getattr(x, "number", x)) for x in t) for t in tiers]
                pairs = [f"tier {i + 1} ({h}): {v:g}" for i, (h, v)
                         in enumerate(zip(shown, s.q_values, strict=False))]
                lines.append("values behind each tier: " + "; ".join(pairs))
            else:
                lines.append("values behind each tier: not recorded (imported from a rule file)")
        for o in self.others:
            lines.append(f"also for this robot and ball: knowledge-base rule {o.id}: "
                         f"{format_rule(o.rule, 'paper')}")
        return "\n".join(lines)

    def as_dict(self) -> dict[str, Any]:
        s = self.stored
        out: dict[str, Any] = {"decision": self.decision.as_dict()}
        if s is not None:
            out["rule"] = {"kb_id": s.id, "text": format_rule(s.rule, "plain"), "line": s.line,
                           "q_values": None if s.q_values is None else list(s.q_values),
                           "source": {"id": s.source.id, "kind": s.source.kind,
                                      "file": s.source.file, "algorithm": s.source.algorithm,
                                      "params": s.source.params, "seed": s.source.seed,
                                      "episodes": s.source.episodes,
                                      "created_at": s.source.created_at}}
        out["others"] = [{"kb_id": o.id, "text": format_rule(o.rule, "plain")}
                         for o in self.others]
        return out


_NOTHING = object()


def _plain(value: Any, top: bool = True) -> str:
    """A learning run's parameters as words (``gamma 1; occupied none; rewards: away
    -100, goal 0``), never a Python repr; a nested setting equal to one said at the top
    (the metric, kept both in the run and in its rewards) is said once."""
    if isinstance(value, dict) and top:
        value = {k: ({n: x for n, x in v.items() if value.get(n, _NOTHING) != x}
                     if isinstance(v, dict) else v) for k, v in value.items()}
    if isinstance(value, dict):
        parts = [f"{k}: {_plain(v, False)}" if isinstance(v, dict) else f"{k} {_plain(v, False)}"
                 for k, v in sorted(value.items())]
        return ("; " if top else ", ").join(parts)
    if isinstance(value, (list, tuple)):
        return " ".join(_plain(v, False) for v in value) or "none"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def explain(kb: KnowledgeBase, robot: int, ball: int, occupied: Iterable[int] = (), *,
            contested: bool = False, teammates: Iterable[int] = ()) -> Why:
    """Why the engine over ``kb`` decides what it does: rule, provenance, values
    (``contested``, ``teammates``: see :meth:`etkb.engine.core.Engine.decide`)."""
    if occupied is None:
        occupied = ()
    if isinstance(occupied, str | bytes) or not isinstance(occupied, Iterable):
        raise TypeError(f"occupied must be an iterable of home numbers, actual value: "
                        f"{occupied!r}")
    occ = tuple(occupied)
    d = Engine.from_kb(kb).decide(robot, ball, occ, contested=contested, teammates=teammates)
    stored = kb.get(d.ref) if d.ref is not None else None
    others = tuple(s for s in kb.query(d.robot, d.ball)
                   if stored is None or s.id != stored.id)
    return Why(d, stored, others)

"""What the studio's page asks for: the decision of the rules as edited, drawn.

The page sends the whole text of its editor and a situation; the answer is the
engine's decision (as ``etkb decide --json`` gives it), a one-line summary, the
trace in the paper's notation, and the
field of the text's header with the situation and the move drawn on it. A text that
does not parse answers with its first error, ``path:line:col``, and no decision.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

from ..engine.core import Engine
from ..engine.decision import Decision
from ..errors import RuleSyntaxError
from ..field import Field
from ..lang.parser import MAX_FILE_BYTES, parse_rule_file
from ..lang.printer import format_trace

__all__ = ["decide_text", "headline"]


@functools.lru_cache(maxsize=8)
def _engine(text: str, path: str) -> Engine:
    # The page asks again for every click on an unchanged text: compile it once.
    return Engine.from_rule_file(parse_rule_file(text, path=path))


def headline(d: Decision) -> str:
    """The decision in one line, in the words of ``etkb decide``'s first line."""
    if not d.legal:
        return "no legal move"
    if d.goal:
        return f"goal: score from home {d.robot}"
    if d.move == "walk":
        return f"walk: the robot to {d.robot_to}"
    return f"{d.move}: the ball to {d.ball_to}, the robot to {d.robot_to}"


def _homes(value: object, name: str) -> list[int]:
    if not isinstance(value, list | tuple) or len(value) > 10_000:
        raise ValueError(f"{name} must be a list of homes, actual value: {str(value)[:80]}")
    return [_home(v, name) for v in value]


def _home(value: object, name: str) -> int:
    if type(value) is not int:
        raise ValueError(f"{name} must be a home number, actual value: {str(value)[:80]!r}")
    return value


def _field(f: Field) -> dict[str, Any]:
    return {"width": f.width, "height": f.height, "goals": list(f.goals)}


def decide_text(text: str, robot: int, ball: int, occupied: Sequence[int] = (),
                contested: bool = False, path: str = "<studio>") -> dict[str, Any]:
    """The answer to one decide request (see the module); never raises on bad rules or
    a bad situation: the answer's ``error`` says what is wrong, in one line."""
    if not isinstance(text, str):
        raise ValueError(f"text must be a string, actual value: {type(text).__name__}")
    if len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        return {"error": f"the text is larger than the {MAX_FILE_BYTES // (1024 * 1024)} MB "
                         "a rule file may have"}
    try:
        engine = _engine(text, path)
    except RuleSyntaxError as err:
        return {"error": f"the rules do not parse: {str(err).splitlines()[0]}"}
    except ValueError as err:  # a header etkb cannot use, say
        return {"error": f"the rules cannot be used: {str(err).splitlines()[0]}"}
    f = engine.field
    answer: dict[str, Any] = {"field": _field(f), "rules": len(engine.rules)}
    try:
        robot, ball = _home(robot, "robot"), _home(ball, "ball")
        homes = _homes(occupied, "occupied")
        d = engine.decide(robot, ball, homes, contested=bool(contested))
    except ValueError as err:
        answer["error"] = str(err).splitlines()[0]
        answer["svg"] = f.picture().svg
        return answer
    shown = [h for h in homes if h not in (robot, ball)]
    # the trace as the paper writes it, <u>6-2</u>, as the explanation does (JSON's [6-2])
    trace = None if d.rule is None else format_trace(d.rule.trace, "paper")
    answer.update(decision=d.as_dict(), headline=headline(d), trace=trace,
                  svg=f.picture(robot=robot, ball=ball, occupied=shown,
                                robot_to=d.robot_to, ball_to=d.ball_to).svg)
    return answer


"""The rcssserver text protocol (versions 15 to 19): datagrams in, typed messages out.

Every server datagram holds one S-expression ending in a NUL byte (two trainer
replies, ``(ok team_names ...)`` and ``(ok recover)``, end in ``\\n`` before it).
:func:`parse` turns one datagram into one of the message classes below; anything
malformed raises :class:`ProtocolError` (a ``ValueError``) saying what and where,
never another exception. Numbers may be in exponent form (``1.19514e-20``) or
``-0``.

The referee's ``hear`` has its fields in a different order for the trainer
(``(hear referee 68 goal_l_1)``) and for players (``(hear 68 referee goal_l_1)``);
both give a :class:`Hear` with ``sender == "referee"``.

>>> m = parse(b"(see_global 70 ((g r) 52.5 0) ((b) 52.78 -1.19514e-20 0.5 0)"
...           b" ((p \\"PyKB\\" 1) 40 2 0 0 -71.1 0))\\0")
>>> m.time, m.ball.x, m.players[0].unum
(70, 52.78, 1)
>>> parse(b"(hear referee 70 goal_l_1)\\0").mode
'goal_l_1'
>>> parse(b"(dash 100")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
etkb.rcss.protocol.ProtocolError: malformed datagram: unbalanced parentheses: ...
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal, TypeAlias

from ..errors import EtkbError

__all__ = [
    "ProtocolError", "Sexp", "tokenize", "parse_sexp", "parse", "decode", "Message",
    "Init", "Reconnect", "ServerParam", "PlayerParam", "PlayerType", "See", "Seen",
    "SeeGlobal", "GlobalObject", "GlobalPlayer", "SenseBody", "Hear", "Ok", "WarningReply",
    "ErrorReply", "Think", "Score", "ChangePlayerType", "Unknown", "Skipped",
    "PLAY_MODES", "MAX_DEPTH", "MAX_UNUM", "ACTIONS", "CARDS",
]

Sexp: TypeAlias = "str | list[Sexp]"


class ProtocolError(EtkbError, ValueError):
    """A datagram that is not a well-formed server message."""


MAX_UNUM = 11
"""The largest uniform number (rcssserver's ``MAX_PLAYER``): a team has 11 players."""
MAX_DEPTH = 16
"""The deepest nesting of parentheses read; the server's messages nest at most 4 deep,
and anything deeper is a malformed datagram, not a reason to recurse."""

_TOKEN = re.compile(r'\(|\)|"[^"]*"|[^\s()"]+|"')

PLAY_MODES = frozenset({
    "before_kick_off", "time_over", "play_on", "kick_off_l", "kick_off_r", "kick_in_l",
    "kick_in_r", "free_kick_l", "free_kick_r", "corner_kick_l", "corner_kick_r",
    "goal_kick_l", "goal_kick_r", "drop_ball", "offside_l", "offside_r", "penalty_kick_l",
    "penalty_kick_r", "first_half_over", "pause", "human_judge", "foul_charge_l",
    "foul_charge_r", "foul_push_l", "foul_push_r", "foul_multiple_attack_l",
    "foul_multiple_attack_r", "foul_ballout_l", "foul_ballout_r", "back_pass_l",
    "back_pass_r", "free_kick_fault_l", "free_kick_fault_r", "catch_fault_l",
    "catch_fault_r", "indirect_free_kick_l", "indirect_free_kick_r", "penalty_setup_l",
    "penalty_setup_r", "penalty_ready_l", "penalty_ready_r", "penalty_taken_l",
    "penalty_taken_r", "penalty_miss_l", "penalty_miss_r", "penalty_score_l",
    "penalty_score_r", "illegal_defense_l", "illegal_defense_r", "penalty_onfield_l",
    "penalty_onfield_r", "penalty_foul_l", "penalty_foul_r", "goalie_catch_ball_l",
    "goalie_catch_ball_r", "time_up_without_a_team", "time_up", "half_time", "time_extended",
})
"""The server's play modes (a referee ``hear`` may also carry ``goal_l_N``, ``yellow_card_..``)."""


# -- S-expressions --------------------------------------------------------------


def decode(datagram: bytes | str) -> str:
    """The text of a datagram: UTF-8, less the trailing NUL and the trainer's ``\\n``."""
    if isinstance(datagram, bytes | bytearray | memoryview):
        raw = bytes(datagram)
        if raw.endswith(b"\0"):
            raw = raw[:-1]
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ProtocolError(f"malformed datagram: not UTF-8 text at byte {exc.start}: "
                                f"{_show(raw.decode('utf-8', 'replace'))}") from None
    elif isinstance(datagram, str):
        text = datagram[:-1] if datagram.endswith("\0") else datagram
    else:
        raise ProtocolError(f"malformed datagram: expected bytes, got {type(datagram).__name__}")
    if "\0" in text:
        raise ProtocolError(f"malformed datagram: NUL byte inside the message: {_show(text)}")
    return text.rstrip("\n\r")


def tokenize(text: str) -> list[str]:
    """The tokens of a message: ``(``, ``)``, quoted strings (quotes kept) and atoms."""
    tokens = _TOKEN.findall(text)
    if '"' in tokens:
        raise ProtocolError(f"malformed datagram: unterminated quoted string: {_show(text)}")
    return tokens


def parse_sexp(text: str) -> list[Sexp]:
    """One S-expression (the whole message) as nested lists of strings."""
    tokens = tokenize(text)
    if not tokens:
        raise ProtocolError("malformed datagram: empty message")
    if tokens[0] != "(":
        raise ProtocolError(f"malformed datagram: does not start with '(': {_show(text)}")
    stack: list[list[Sexp]] = []
    top: list[Sexp] | None = None
    for i, tok in enumerate(tokens):
        if tok == "(":
            if len(stack) >= MAX_DEPTH:
                raise ProtocolError(f"malformed datagram: nested more than {MAX_DEPTH} deep "
                                    f"(token {i + 1}): {_show(text)}")
            new: list[Sexp] = []
            if stack:
                stack[-1].append(new)
            elif top is not None:
                raise ProtocolError(f"malformed datagram: text after the message's closing "
                                    f"')' (token {i + 1}): {_show(text)}")
            stack.append(new)
        elif tok == ")":
            if not stack:
                raise ProtocolError(f"malformed datagram: unbalanced parentheses: ')' without "
                                    f"'(' at token {i + 1}: {_show(text)}")
            top = stack.pop()
        else:
            if not stack:
                raise ProtocolError(f"malformed datagram: text after the message's closing "
                                    f"')' (token {i + 1}): {_show(text)}")
            stack[-1].append(tok)
    if stack:
        raise ProtocolError(f"malformed datagram: unbalanced parentheses: {len(stack)} '(' left "
                            f"open at the end: {_show(text)}")
    assert top is not None
    return top


def _show(text: str, limit: int = 80) -> str:
    return repr(text if len(text) <= limit else text[:limit] + "...")


# -- typed messages -------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Init:
    """``(init l 1 before_kick_off)`` to a player; ``(init ok)`` to the trainer."""

    side: Literal["l", "r"] | None
    unum: int | None
    play_mode: str | None


@dataclass(frozen=True, slots=True)
class Reconnect:
    """``(reconnect l before_kick_off)``."""

    side: Literal["l", "r"]
    play_mode: str


Param = int | float | str


@dataclass(frozen=True, slots=True)
class ServerParam:
    """``(server_param (name value)...)``: the server's parameters."""

    params: dict[str, Param]


@dataclass(frozen=True, slots=True)
class PlayerParam:
    """``(player_param (name value)...)``: the heterogeneous-type ranges."""

    params: dict[str, Param]


@dataclass(frozen=True, slots=True)
class PlayerType:
    """``(player_type (id N) (name value)...)``: one heterogeneous player type."""

    id: int
    params: dict[str, Param]


@dataclass(frozen=True, slots=True)
class Seen:
    """One object of a ``see``: its name, distance and direction, and what else is given.

    ``kind`` is ``flag``, ``goal``, ``ball``, ``player`` or ``line``; ``behind`` is true
    for the uppercase names of objects behind the player within ``visible_distance``.
    ``name`` is the name's parts without the kind letter (``("r", "t")`` for
    ``(f r t)``, ``('"PyKB"', "2")`` for a player, quotes kept).
    """

    kind: Literal["flag", "goal", "ball", "player", "line"]
    name: tuple[str, ...]
    dist: float | None
    direction: float
    dist_change: float | None = None
    dir_change: float | None = None
    body: float | None = None
    head: float | None = None
    point: float | None = None
    action: str | None = None
    """``k`` (kicking), ``t`` (tackling) or ``f`` (a foul charge), when shown"""
    behind: bool = False
    card: str | None = None
    """``y`` (a yellow card) or ``r`` (a red card): a booked player, in every later sight"""

    @property
    def team(self) -> str | None:
        """A player's team name without quotes, when shown."""
        if self.kind == "player" and self.name:
            return self.name[0].strip('"')
        return None

    @property
    def unum(self) -> int | None:
        """A player's uniform number, when shown."""
        if self.kind == "player" and len(self.name) >= 2 and self.name[1].isdigit():
            return int(self.name[1])
        return None


@dataclass(frozen=True, slots=True)
class See:
    """``(see T obj...)``: what a player sees, relative to its head."""

    time: int
    objects: tuple[Seen, ...]

    @property
    def ball(self) -> Seen | None:
        """The ball, if seen."""
        for o in self.objects:
            if o.kind == "ball":
                return o
        return None


@dataclass(frozen=True, slots=True)
class GlobalObject:
    """A goal or the ball in ``see_global``: position (left team's frame) and velocity."""

    x: float
    y: float
    vx: float = 0.0
    vy: float = 0.0


@dataclass(frozen=True, slots=True)
class GlobalPlayer:
    """A player in ``see_global``: ``((p "Team" unum [goalie]) x y vx vy body neck ...)``.

    A player slot the server never initialised (taken by a bare ``reconnect``) comes
    without a name; it is read with ``team`` ``""`` and ``unum`` 0.
    """

    team: str
    unum: int
    goalie: bool
    x: float
    y: float
    vx: float
    vy: float
    body: float
    neck: float
    point: float | None = None
    action: str | None = None
    """``t`` (tackling), ``k`` (kicked) or ``f`` (charged with a foul), when shown"""
    card: str | None = None
    """``y`` (yellow) or ``r`` (red), on every ``see_global`` after the booking"""


@dataclass(frozen=True, slots=True)
class SeeGlobal:
    """``(see_global T ...)`` (or the trainer's ``(ok look T ...)``): the ground truth."""

    time: int
    ball: GlobalObject | None
    players: tuple[GlobalPlayer, ...]
    goals: dict[str, GlobalObject] = field(default_factory=dict)

    def player(self, team: str, unum: int) -> GlobalPlayer | None:
        """The player of ``team`` with ``unum``, if on the field."""
        for p in self.players:
            if p.team == team and p.unum == unum:
                return p
        return None


@dataclass(frozen=True, slots=True)
class SenseBody:
    """``(sense_body T (name values...)...)``: the body's state and command counters.

    ``fields`` keeps every group by its name, values as given (nested groups such as
    ``(tackle (expires 0) (count 0))`` as a dict). The properties read the common ones.
    """

    time: int
    fields: dict[str, object]

    def count(self, command: str) -> int | None:
        """The cumulative counter of a command (``kick``, ``dash``, ``turn``...)."""
        v = self.fields.get(command)
        if isinstance(v, tuple) and v and isinstance(v[0], int | float):
            return int(v[0])
        if isinstance(v, dict) and "count" in v:
            c = v["count"]
            return int(c[0]) if isinstance(c, tuple) and c else None
        return None

    @property
    def stamina(self) -> float | None:
        v = self.fields.get("stamina")
        return float(v[0]) if isinstance(v, tuple) and v else None  # type: ignore[arg-type]

    @property
    def speed(self) -> tuple[float, float]:
        """``(amount, direction)``; old protocols give the amount only (direction 0)."""
        v = self.fields.get("speed")
        if isinstance(v, tuple) and v:
            return (float(v[0]), float(v[1]) if len(v) > 1 else 0.0)  # type: ignore[arg-type]
        return (0.0, 0.0)

    @property
    def head_angle(self) -> float:
        v = self.fields.get("head_angle")
        return float(v[0]) if isinstance(v, tuple) and v else 0.0  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True)
class Hear:
    """A ``hear``: the referee, the coach, oneself, a teammate or an opponent speaking.

    ``sender`` is ``referee``, ``coach``, ``self``, ``our``, ``opp``, ``player`` (the
    trainer hears ``(p "Team" N)``), or a direction-only sender (``unknown``).
    ``mode`` is the referee's message when it is a bare word (a play mode or an event
    like ``goal_l_1``); ``message`` is the text without quotes.
    """

    time: int
    sender: str
    message: str
    direction: float | None = None
    unum: int | None = None
    team: str | None = None

    @property
    def mode(self) -> str | None:
        """The referee's play mode or event word (``None`` for other senders)."""
        return self.message if self.sender == "referee" else None


@dataclass(frozen=True, slots=True)
class Ok:
    """``(ok command args...)``: a command accepted. ``args`` keep the raw S-expression."""

    command: str
    args: tuple[Sexp, ...]


@dataclass(frozen=True, slots=True)
class WarningReply:
    """``(warning text)``: a command half-accepted (e.g. ``message_not_null_terminated``)."""

    text: str


@dataclass(frozen=True, slots=True)
class ErrorReply:
    """``(error text)``: a command refused (``illegal_command_form``, ``unknown_command``...)."""

    text: str


@dataclass(frozen=True, slots=True)
class Think:
    """``(think)``: synch mode's turn; answer with ``(done)``."""


@dataclass(frozen=True, slots=True)
class Score:
    """``(score T ours theirs)``."""

    time: int
    ours: int
    theirs: int


@dataclass(frozen=True, slots=True)
class ChangePlayerType:
    """``(change_player_type unum type)`` to a player (no time field)."""

    unum: int
    type: int | None


@dataclass(frozen=True, slots=True)
class Unknown:
    """A well-formed message of a kind this client does not read (kept, not fatal)."""

    head: str
    body: tuple[Sexp, ...]


@dataclass(frozen=True, slots=True)
class Skipped:
    """A message of a kind the caller asked not to read (see :func:`parse`), kept as text."""

    head: str
    text: str


Message = (Init | Reconnect | ServerParam | PlayerParam | PlayerType | See | SeeGlobal
           | SenseBody | Hear | Ok | WarningReply | ErrorReply | Think | Score | ChangePlayerType
           | Unknown | Skipped)


def parse(datagram: bytes | str, skip: frozenset[str] = frozenset()) -> Message:
    """One server datagram as a typed message; :class:`ProtocolError` if malformed.

    ``skip`` names message kinds the caller does not read (a player that takes its
    world from the trainer skips its own ``see`` and ``sense_body``): those come back
    as :class:`Skipped`, checked only for their shape (one balanced expression).
    """
    text = decode(datagram)
    if skip:
        end = len(text)
        for stop in (" ", ")"):
            k = text.find(stop, 1)
            if 0 < k < end:
                end = k
        head = text[1:end]
        if head in skip:
            if not (text.startswith("(") and text.endswith(")")
                    and text.count("(") == text.count(")")):
                raise ProtocolError(f"malformed datagram: unbalanced parentheses: "
                                    f"{_show(text)}")
            # Not built into a tree, a skipped message cannot recurse however deep it
            # nests; its depth goes unchecked (checking it took about 20 us a see, a
            # sixth of the client's median cycle).
            return Skipped(head, text)
    sexp = parse_sexp(text)
    if not sexp or not isinstance(sexp[0], str):
        raise ProtocolError(f"malformed datagram: the message has no name: {_show(text)}")
    head = sexp[0]
    reader = _READERS.get(head)
    if reader is None:
        return Unknown(head, tuple(sexp[1:]))
    try:
        return reader(sexp)
    except ProtocolError:
        raise
    except (ValueError, IndexError, TypeError, KeyError) as exc:
        raise ProtocolError(f"malformed {head} message ({exc}): {_show(text)}") from None


# -- readers --------------------------------------------------------------------


def _atom(x: Sexp, what: str) -> str:
    if not isinstance(x, str):
        raise ProtocolError(f"malformed message: {what} must be a word, got a list")
    return x


def _num(x: Sexp, what: str = "number") -> float:
    s = _atom(x, what)
    try:
        return float(s)
    except ValueError:
        raise ProtocolError(f"malformed message: {what} must be a number, got {s!r}") from None


def _int(x: Sexp, what: str) -> int:
    s = _atom(x, what)
    try:
        return int(s)
    except ValueError:
        try:
            f = float(s)
        except ValueError:
            f = float("nan")
        if f.is_integer():
            return int(f)
        raise ProtocolError(f"malformed message: {what} must be a whole number, "
                            f"got {s!r}") from None


def _time(x: Sexp, kind: str) -> int:
    """A message's simulation cycle: a whole number from 0 (the server counts up)."""
    time = _int(x, "time")
    if time < 0:
        raise ProtocolError(f"malformed {kind}: time {time} is negative (the server's cycles "
                            "count from 0)")
    return time


def _unum(x: Sexp, kind: str) -> int:
    """A player's uniform number: 1 to :data:`MAX_UNUM`."""
    unum = _int(x, "player number")
    if not 1 <= unum <= MAX_UNUM:
        raise ProtocolError(f"malformed {kind}: player number {unum} is not one of 1 to "
                            f"{MAX_UNUM}")
    return unum


_INT = re.compile(r"-?\d+\Z")


def _param(x: Sexp) -> Param:
    if not isinstance(x, str):
        raise ProtocolError("malformed message: a parameter value must be a word")
    if x[0] == '"':
        return x[1:-1]
    if _INT.match(x):
        return int(x)
    try:
        return float(x)
    except ValueError:
        return x


def _params(items: list[Sexp], what: str) -> dict[str, Param]:
    out: dict[str, Param] = {}
    for item in items:
        if not isinstance(item, list) or len(item) != 2 or not isinstance(item[0], str):
            raise ProtocolError(f"malformed {what}: each parameter must be (name value)")
        out[item[0]] = _param(item[1])
    return out


def _init(s: list[Sexp]) -> Init:
    if len(s) == 2 and s[1] == "ok":
        return Init(None, None, None)
    if len(s) != 4 or s[1] not in ("l", "r"):
        raise ProtocolError(f"malformed init reply: expected (init l|r unum mode) or (init ok), "
                            f"got {len(s) - 1} fields")
    side: Literal["l", "r"] = "l" if s[1] == "l" else "r"
    return Init(side, _unum(s[2], "init reply"), _atom(s[3], "play mode"))


def _reconnect(s: list[Sexp]) -> Reconnect:
    if len(s) != 3 or s[1] not in ("l", "r"):
        raise ProtocolError("malformed reconnect reply: expected (reconnect l|r mode)")
    return Reconnect("l" if s[1] == "l" else "r", _atom(s[2], "play mode"))


def _player_type(s: list[Sexp]) -> PlayerType:
    params = _params(s[1:], "player_type")
    pid = params.pop("id", None)
    if not isinstance(pid, int):
        raise ProtocolError("malformed player_type: no (id N)")
    return PlayerType(pid, params)


_KINDS: dict[str, Literal["flag", "goal", "ball", "player", "line"]] = {
    "f": "flag", "g": "goal", "b": "ball", "p": "player", "l": "line",
    "F": "flag", "G": "goal", "B": "ball", "P": "player",
}


ACTIONS = frozenset({"k", "t", "f"})
"""What a player is shown doing: kicking, tackling, charged with a foul (at most one)."""
CARDS = frozenset({"y", "r"})
"""A booked player's mark, after the action (upstream's coach serializer, v14 on)."""


def _flags(vals: list[Sexp]) -> tuple[list[Sexp], str | None, str | None]:
    """The values of an object less its trailing flags: ``[t|k|f] [y|r]``, in that order."""
    card = action = None
    if vals and vals[-1] in CARDS:
        card = _atom(vals[-1], "card")
        vals = vals[:-1]
    if vals and vals[-1] in ACTIONS:
        action = _atom(vals[-1], "action")
        vals = vals[:-1]
    return vals, action, card


def _seen(item: Sexp) -> Seen:
    if not isinstance(item, list) or len(item) < 2 or not isinstance(item[0], list) \
            or not item[0] or not isinstance(item[0][0], str):
        raise ProtocolError("malformed see: each object must be ((name...) values...)")
    name = item[0]
    letter = name[0]
    assert isinstance(letter, str)
    kind = _KINDS.get(letter)
    if kind is None:
        raise ProtocolError(f"malformed see: unknown object kind {letter!r}")
    parts = tuple(_atom(p, "object name") for p in name[1:])
    if kind == "player" and len(parts) >= 2:
        _unum(parts[1], "see")
    behind = letter.isupper()
    vals, action, card = _flags(item[1:])
    nums = [_num(v, "see value") for v in vals]
    n = len(nums)
    if n == 1:  # a direction only (beyond the visible distance)
        return Seen(kind, parts, None, nums[0], action=action, behind=behind, card=card)
    if n not in (2, 4, 6, 7):
        raise ProtocolError(f"malformed see: {n} values for a {kind} (expected 1, 2, 4, 6 or 7)")
    return Seen(kind, parts, nums[0], nums[1],
                nums[2] if n >= 4 else None, nums[3] if n >= 4 else None,
                nums[4] if n >= 6 else None, nums[5] if n >= 6 else None,
                nums[6] if n == 7 else None, action, behind, card)


def _see(s: list[Sexp]) -> See:
    if len(s) < 2:
        raise ProtocolError("malformed see: no time")
    return See(_time(s[1], "see"), tuple(_seen(item) for item in s[2:]))


def _global(time: int, items: list[Sexp], message: str = "see_global") -> SeeGlobal:
    ball: GlobalObject | None = None
    players: list[GlobalPlayer] = []
    goals: dict[str, GlobalObject] = {}
    for item in items:
        if isinstance(item, list) and len(item) in (6, 7) and isinstance(item[0], str):
            # A player without a name: the server prints "( x y vx vy body neck)" for a
            # player slot taken by (reconnect Team N) that was never initialised.
            nums = [_num(v, "see_global value") for v in item]
            players.append(_global_player("", 0, False, nums, None, None))
            continue
        if not isinstance(item, list) or len(item) < 3 or not isinstance(item[0], list) \
                or not item[0]:
            raise ProtocolError("malformed see_global: each object must be ((name...) x y...)")
        name = item[0]
        vals, action, card = _flags(item[1:])
        nums = [_num(v, "see_global value") for v in vals]
        kind = name[0]
        if kind == "b":
            if len(nums) != 4:
                raise ProtocolError(f"malformed see_global: the ball has {len(nums)} values, "
                                    f"expected 4")
            ball = GlobalObject(*nums)
        elif kind == "g":
            if len(name) != 2 or len(nums) != 2:
                raise ProtocolError("malformed see_global: a goal is ((g l|r) x y)")
            goals[_atom(name[1], "goal side")] = GlobalObject(nums[0], nums[1])
        elif kind == "p":
            if len(name) < 3:
                raise ProtocolError("malformed see_global: a player is ((p \"Team\" N) ...)")
            if len(nums) not in (6, 7):
                raise ProtocolError(f"malformed see_global: a player has {len(nums)} values, "
                                    f"expected 6 or 7")
            players.append(_global_player(
                _atom(name[1], "team").strip('"'), _unum(name[2], message),
                len(name) > 3 and name[3] == "goalie", nums, action, card))
        else:
            raise ProtocolError(f"malformed see_global: unknown object kind {kind!r}")
    return SeeGlobal(time, ball, tuple(players), goals)


def _global_player(team: str, unum: int, goalie: bool, nums: list[float],
                   action: str | None, card: str | None) -> GlobalPlayer:
    x, y, vx, vy, body, neck = nums[:6]
    return GlobalPlayer(team, unum, goalie, x, y, vx, vy, body, neck,
                        nums[6] if len(nums) == 7 else None, action, card)


def _see_global(s: list[Sexp]) -> SeeGlobal:
    if len(s) < 2:
        raise ProtocolError("malformed see_global: no time")
    return _global(_time(s[1], "see_global"), s[2:])


def _body_value(item: list[Sexp]) -> object:
    rest = item[1:]
    if rest and all(isinstance(v, list) for v in rest):
        out: dict[str, object] = {}
        for sub in rest:
            assert isinstance(sub, list)
            if not sub or not isinstance(sub[0], str):
                raise ProtocolError("malformed sense_body: a nested group has no name")
            out[sub[0]] = _body_value(sub)
        return out
    return tuple(_param(v) if isinstance(v, str) else _body_value(v)  # type: ignore[arg-type]
                 for v in rest)


def _sense_body(s: list[Sexp]) -> SenseBody:
    if len(s) < 2:
        raise ProtocolError("malformed sense_body: no time")
    fields: dict[str, object] = {}
    for item in s[2:]:
        if not isinstance(item, list) or not item or not isinstance(item[0], str):
            raise ProtocolError("malformed sense_body: each group must be (name values...)")
        fields[item[0]] = _body_value(item)
    return SenseBody(_time(s[1], "sense_body"), fields)


def _text(x: Sexp) -> str:
    s = _atom(x, "message")
    return s[1:-1] if len(s) >= 2 and s.startswith('"') and s.endswith('"') else s


def _hear(s: list[Sexp]) -> Hear:
    if len(s) < 4:
        raise ProtocolError(f"malformed hear: {len(s) - 1} fields, expected at least 3")
    if s[1] == "referee":  # the trainer's order: (hear referee T msg)
        return Hear(_time(s[2], "hear"), "referee", _text(s[3]))
    time = _time(s[1], "hear")
    who = s[2]
    if isinstance(who, list):  # the trainer hears (p "Team" N)
        if len(who) < 3 or who[0] != "p":
            raise ProtocolError("malformed hear: the speaker must be (p \"Team\" N)")
        return Hear(time, "player", _text(s[3]), team=_atom(who[1], "team").strip('"'),
                    unum=_unum(who[2], "hear"))
    if who in ("referee", "self", "coach", "online_coach_left", "online_coach_right"):
        return Hear(time, who, _text(s[3]))
    # (hear T dir our|opp unum "msg"), or (hear T dir "msg") from an unknown speaker
    direction = _num(who, "direction")
    if len(s) == 4:
        return Hear(time, "unknown", _text(s[3]), direction=direction)
    side = _atom(s[3], "side")
    if side not in ("our", "opp"):
        raise ProtocolError(f"malformed hear: expected our or opp, got {side!r}")
    if len(s) == 5:
        return Hear(time, side, _text(s[4]), direction=direction)
    return Hear(time, side, _text(s[5]), direction=direction, unum=_unum(s[4], "hear"))


def _ok(s: list[Sexp]) -> Ok | SeeGlobal:
    if len(s) < 2:
        raise ProtocolError("malformed ok: no command")
    cmd = _atom(s[1], "command")
    if cmd == "look" and len(s) >= 3:
        return _global(_time(s[2], "ok look"), s[3:], "ok look")
    return Ok(cmd, tuple(s[2:]))


def _one_word(kind: str) -> Callable[[list[Sexp]], Message]:
    def read(s: list[Sexp]) -> Message:
        if len(s) != 2:
            raise ProtocolError(f"malformed {kind}: expected ({kind} text)")
        text = _atom(s[1], kind)
        return WarningReply(text) if kind == "warning" else ErrorReply(text)
    return read


def _think(s: list[Sexp]) -> Think:
    if len(s) != 1:
        raise ProtocolError("malformed think: expected (think)")
    return _THINK


_THINK = Think()


def _score(s: list[Sexp]) -> Score:
    if len(s) != 4:
        raise ProtocolError("malformed score: expected (score T ours theirs)")
    return Score(_time(s[1], "score"), _int(s[2], "ours"), _int(s[3], "theirs"))


def _change_player_type(s: list[Sexp]) -> ChangePlayerType:
    if len(s) == 2:
        return ChangePlayerType(_unum(s[1], "change_player_type"), None)
    if len(s) != 3:
        raise ProtocolError("malformed change_player_type: expected (change_player_type unum type)")
    return ChangePlayerType(_unum(s[1], "change_player_type"), _int(s[2], "type"))


_READERS: dict[str, Callable[[list[Sexp]], Message]] = {
    "init": _init,
    "reconnect": _reconnect,
    "server_param": lambda s: ServerParam(_params(s[1:], "server_param")),
    "player_param": lambda s: PlayerParam(_params(s[1:], "player_param")),
    "player_type": _player_type,
    "see": _see,
    "see_global": _see_global,
    "sense_body": _sense_body,
    "hear": _hear,
    "ok": _ok,
    "warning": _one_word("warning"),
    "error": _one_word("error"),
    "think": _think,
    "score": _score,
    "change_player_type": _change_player_type,
}

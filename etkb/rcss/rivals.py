"""Rival players: simple opponents, each its own process, started and ended by the runner.

Two behaviours, both on the other team (they defend the goal our player attacks;
the first team to connect is the left one, so these, started first, are on the left):

- ``static``: stands where the trainer put it (answers every ``think`` with ``done``);
- ``chaser``: runs at the ball by its own sight (turn toward the ball, dash), and
  kicks it toward the goal its side attacks when it reaches it.

Each rival is a process (``python -m etkb.rcss.rivals``) so that it has its own
socket and its own pace, as a real opponent does. :class:`RivalProcess` starts one and
ends it (``SIGTERM``, then ``SIGKILL`` after a grace period); a rival also ends by
itself when the server goes quiet for ``--idle`` seconds or its parent process exits.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from typing import Literal

from .player import Player, check_team
from .protocol import See

__all__ = ["RivalProcess", "Behaviour", "BEHAVIOURS", "chaser_command", "main"]

Behaviour = Literal["static", "chaser"]
BEHAVIOURS: tuple[Behaviour, ...] = ("static", "chaser")


def chaser_command(see: See | None, kickable: float = 1.085, *, fresh: bool = True,
                   last: str | None = None, attacks: str = "l") -> str | None:
    """The chaser's command for what it sees: look for the ball, turn to it, run, kick.

    The server sends a player in the normal view a ``see`` every second cycle, so
    half the cycles the chaser still holds the one it acted on (``fresh`` False).
    A turn is made from a fresh sight only: turning again by the angle of a sight
    already turned by faces the chaser as far off the other way, and it would swing
    from side to side for ever. On a stale sight after a turn to the ball (or a
    dash) it runs; after a look-round turn it looks on. ``attacks`` names the goal
    it kicks toward (``l`` for a player on the right, ``r`` for one on the left).

    >>> chaser_command(None)
    '(turn 60)'
    >>> from etkb.rcss.protocol import parse
    >>> chaser_command(parse(b"(see 3 ((b) 10 30))"))
    '(turn 30)'
    >>> chaser_command(parse(b"(see 3 ((b) 10 30))"), fresh=False, last="(turn 30)")
    '(dash 100)'
    >>> chaser_command(parse(b"(see 3 ((b) 10 4))"))
    '(dash 100)'
    >>> chaser_command(parse(b"(see 3 ((b) 0.8 4) ((g l) 40 -20))"))
    '(kick 100 -20)'
    >>> chaser_command(parse(b"(see 3 ((b) 0.8 4) ((g l) 40 -20) ((g r) 60 170))"),
    ...                attacks="r")
    '(kick 100 170)'
    """
    ball = see.ball if see is not None else None
    if not fresh and last is not None and (last.startswith("(dash")
                                           or (last.startswith("(turn") and ball is not None)):
        return "(dash 100)"
    if ball is None or ball.dist is None:
        return "(turn 60)"
    if ball.dist <= kickable:
        goal = next((o for o in see.objects if o.kind == "goal" and o.name == (attacks,)),
                    None) if see is not None else None
        return f"(kick 100 {goal.direction:g})" if goal is not None else "(kick 100 0)"
    if abs(ball.direction) > 8.0:
        return f"(turn {ball.direction:g})"
    return "(dash 100)"


def run_rival(behaviour: Behaviour, *, team: str, host: str, port: int, version: int,
              idle: float, cycles: int | None) -> int:
    """Play one rival until the server goes quiet, the parent exits or ``cycles`` pass."""
    player = Player(team, host=host, port=port, version=version)
    stop = {"now": False}

    def on_term(signum: int, frame: object) -> None:
        stop["now"] = True

    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGINT, on_term)
    parent = os.getppid()
    try:
        player.connect(timeout=idle)
        print(f"rival {behaviour} {team} {player.state.unum} ready", flush=True)
        n = 0
        acted: int | None = None  # the time of the sight last acted on
        last: str | None = None  # the command sent last cycle
        while not stop["now"] and (cycles is None or n < cycles):
            if not player.pump(idle):
                return 0  # the server went quiet: the scenario is over
            if os.getppid() != parent:
                return 0
            if behaviour == "chaser" and player.state.play_mode == "play_on":
                see = player.state.see
                fresh = see is not None and see.time != acted
                cmd = chaser_command(see, fresh=fresh, last=last,
                                     attacks="r" if player.state.side == "l" else "l")
                acted = see.time if see is not None else acted
                if cmd is not None:
                    player.command(cmd)
                last = cmd
            player.done()
            n += 1
        return 0
    finally:
        player.bye()


class RivalProcess:
    """One rival player in its own process (see the module doc)."""

    def __init__(self, behaviour: Behaviour, *, team: str = "Rivals", host: str = "127.0.0.1",
                 port: int = 6000, version: int = 15, idle: float = 10.0) -> None:
        if behaviour not in BEHAVIOURS:
            raise ValueError(f"behaviour must be one of {', '.join(BEHAVIOURS)}, "
                             f"actual value: {behaviour!r}")
        self.behaviour = behaviour
        self.team = check_team(team)
        self.args = [sys.executable, "-m", "etkb.rcss.rivals", behaviour, "--team", team,
                     "--host", host, "--port", str(port), "--version", str(version),
                     "--idle", f"{idle:g}"]
        self.proc: subprocess.Popen[str] | None = None
        self.unum: int | None = None

    def start(self, timeout: float = 10.0) -> int:
        """Start the process and wait until it has joined the server; its uniform number."""
        self.proc = subprocess.Popen(self.args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     stdin=subprocess.DEVNULL, text=True)
        assert self.proc.stdout is not None
        deadline = time.monotonic() + timeout
        import selectors

        sel = selectors.DefaultSelector()
        sel.register(self.proc.stdout, selectors.EVENT_READ)
        try:
            while time.monotonic() < deadline:
                if not sel.select(max(deadline - time.monotonic(), 0.0)):
                    continue
                line = self.proc.stdout.readline()
                if not line:
                    break
                if line.startswith("rival ") and line.rstrip().endswith(" ready"):
                    self.unum = int(line.split()[3])
                    return self.unum
        finally:
            sel.close()
        err = self.stop()
        raise ConnectionError(f"the {self.behaviour} rival did not join the server within "
                              f"{timeout:g} s{': ' + err if err else ''}")

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc is not None else None

    def stop(self, grace: float = 3.0) -> str:
        """End the process (TERM, then KILL after ``grace`` s); its stderr, if any."""
        if self.proc is None:
            return ""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(grace)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(grace)
        # A second stop (start's own on a failed join, then the run's) finds the
        # streams closed and has nothing more to say.
        stderr = self.proc.stderr
        err = stderr.read() if stderr is not None and not stderr.closed else ""
        for stream in (self.proc.stdout, stderr):
            if stream is not None:
                stream.close()
        return err.strip()[-500:]

    @property
    def ended(self) -> bool:
        """True once the process has exited (and been reaped)."""
        return self.proc is None or self.proc.poll() is not None


def main(argv: list[str] | None = None) -> int:
    """``python -m etkb.rcss.rivals static|chaser --team T --host H --port P``."""
    ap = argparse.ArgumentParser(prog="python -m etkb.rcss.rivals",
                                 description="One rival player for an etkb rcss scenario.")
    ap.add_argument("behaviour", choices=BEHAVIOURS)
    ap.add_argument("--team", default="Rivals")
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=6000)
    ap.add_argument("--version", type=int, default=15)
    ap.add_argument("--idle", type=float, default=10.0,
                    help="end when the server sends nothing for this many seconds")
    ap.add_argument("--cycles", type=int, default=None, help="end after this many thinks")
    a = ap.parse_args(argv)
    try:
        return run_rival(a.behaviour, team=a.team, host=a.host, port=a.port, version=a.version,
                         idle=a.idle, cycles=a.cycles)
    except (ConnectionError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())

"""``etkb rcss play``, ``server`` and ``doctor``: the knowledge base in the real simulator."""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path
from typing import Any

import click

from . import cli
from .options import (
    decider_option,
    errors,
    json_option,
    kb_option,
    mapper_option,
    mode_options,
    out_option,
    print_json,
    quiet_option,
    rivals_choice,
    rules_option,
    seed_option,
)

__all__ = ["rcss", "rcss_play", "rcss_server", "rcss_doctor"]

DECIDERS = ("kb", "engine", "straight", "heuristic")
"""The deciders of :data:`etkb.rcss.deciders.DECIDERS`, spelled here so that ``etkb --help``
imports no library module (a test checks that they agree)."""


@cli.group()
def rcss() -> None:
    """Play in the RoboCup Soccer Simulator 2D (rcssserver 19, protocol 15-19).

    rcssserver is yours to install: upstream publishes it at
    https://github.com/rcsoccersim/rcssserver with its own build instructions
    (docs/rcss.md). etkb finds it through $ETKB_RCSSSERVER, then PATH. Start one with
    `etkb rcss server` and play with `etkb rcss play`.
    """


_RIVALS = rivals_choice("rcss", ("none", "static", "wall", "chasers", "external"))


@rcss.command("play")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="The server's host; the trainer's port is --port + 1.")
@click.option("--port", type=click.IntRange(1024, 65533), default=6000, show_default=True,
              help="The server's player port.")
@click.option("--episodes", type=click.IntRange(1, 10_000), default=30, show_default=True,
              help="Episodes to play (at most 10000: each writes a log and a replay page); "
                   "each starts from a seeded random placement.")
@click.option("--rivals", type=_RIVALS[0], callback=_RIVALS[1],
              default="none", show_default=True,
              help="none; static (or zones, as etkb match names it): 3 rivals standing in "
                   "random homes; wall: 3 rivals standing on the line from the ball to the "
                   "goal; chasers (or press): 2 rivals running at the ball. Each rival is its "
                   "own process, ended by the run. "
                   "external: no process of ours; every player of whatever other team is "
                   "connected (see --rival-places).")
@decider_option(DECIDERS, "kb: the knowledge base, learning on a miss in the background; "
                          "engine: the paper's rules only; straight: straight at the ball, "
                          "then the goal; heuristic: the straight runner with the --mode's "
                          "or --lever's levers.")
@seed_option
@click.option("--cycles", type=click.IntRange(1, 6000), default=300, show_default=True,
              help="An episode not over after this many server cycles (at most 6000) is a "
                   "timeout.")
@click.option("--episode-seconds", type=click.FloatRange(0.1, 3600.0), default=60.0,
              show_default=True, help="Wall-clock bound of one episode, at most 3600 s (then: "
                                      "stalled, and the run fails).")
@mapper_option("How positions become place homes: the grid, or a clustering mapper.")
@kb_option("Knowledge base the kb decider uses and grows (default: kb.sqlite in --out, "
           "filled with --rules when new). An existing one plays on the field it records.")
@rules_option("Rule file for kb (a new knowledge base) and engine (repeatable: the files of "
              "one field, read in order; default: the paper's Tables 2-17). Its field "
              "header decides the pitch's place homes (rules/learned/8x6.etr plays on "
              "8x6); rules of different fields are refused.")
@out_option("out/rcss",
            "Folder for results.json, results.md and episodes/ (a log and a replay "
            "page per episode). Only files etkb wrote there are ever replaced.")
@click.option("--replay/--no-replay", default=True, show_default=True,
              help="Write each episode's replay page (episodes/episode-NNNN.html).")
@click.option("--start-server", is_flag=True,
              help="Start a local rcssserver for this run (synch mode, noise off unless "
                   "--noise) and end it afterwards. It listens on every interface of this "
                   "network namespace: run inside `unshare -n` where you can.")
@click.option("--noise/--no-noise", default=False, show_default=True,
              help="With --start-server: the server's movement, kick and wind noise.")
@click.option("--server", "server_binary", type=click.Path(dir_okay=False, path_type=Path),
              default=None,
              help="With --start-server: the rcssserver binary (default: $ETKB_RCSSSERVER, "
                   "then PATH).")
@click.option("--protocol", type=click.IntRange(15, 19), default=15, show_default=True,
              help="The protocol version the player, the trainer and the rivals speak.")
@click.option("--rival-places", default="fair", show_default=True, metavar="fair|leave|FILE",
              help="With --rivals external, where the trainer puts the other team at each "
                   "kick-off: fair (its goalie on its goal line, the others at defensive "
                   "places), leave (where they stand), or a formation FILE of 'unum x y' "
                   "lines in that team's own frame (its goal at x = -52.5). The ball is "
                   "never placed within 2 m of a rival.")
@click.option("--server-param", "server_params", multiple=True, metavar="NAME=VALUE",
              help="With --start-server: a server parameter (repeatable), e.g. "
                   "use_offside=true, half_time=300, player_rand=0.05 (server:: is "
                   "implied). The run reports what the server says it uses.")
@mode_options("rcss", "the kb, engine and heuristic deciders")
@json_option
@quiet_option
def rcss_play(as_json: bool, quiet: bool, **options: Any) -> None:
    """Play episodes against a running rcssserver and write the results.

    The server must run in synch mode with the trainer on (`etkb rcss server` starts
    one so). Each episode the trainer places the ball and the player at random on the
    attacked half; it ends with a goal, a referee's call (the keeper's catch, a kick-in,
    goal kick, corner, foul, free kick, offside...), the ball back over the halfway line,
    a rival winning the ball (a tackle), or a timeout (docs/rcss.md lists every ending).
    The side is the server's: on the right the player plays the mirrored pitch. Prints
    the results table (or JSON with --json); progress goes to standard error, one line
    per episode. A run whose world stalls, or that drops more than 5 malformed
    datagrams, stops and exits 1 with the reason (its results are written).

    The player reads the pitch as the place homes of the knowledge base's field: the
    field of --rules (e.g. rules/learned/8x6.etr) or of an existing --kb, else the
    paper's 4x4. Rules and a knowledge base of different fields are refused.
    """
    from ..rcss.session import PlayRequest, play_run

    request = PlayRequest(**options)
    say = (lambda text: None) if quiet or as_json else (
        lambda text: click.echo(text, err=True))

    def on_term(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)  # unwinds: the server and the rivals are ended

    signal.signal(signal.SIGTERM, on_term)
    with errors():
        outcome = play_run(request, say=say)
    run = outcome.run
    if as_json:
        print_json(outcome.summary)
    else:
        click.echo(outcome.table.split("\n\n| episode |")[0].rstrip())
        click.echo(f"\nwritten: {request.out}/results.json, results.md, episodes/")
    if run.failure is not None:
        click.echo(f"Error: the run failed after {len(run.episodes)} of {request.episodes} "
                   f"episode(s): {run.failure}", err=True)
        sys.exit(1)
    if run.server_errors:
        click.echo(f"the server refused {len(run.server_errors)} command(s): "
                   f"{run.server_errors[:3]}", err=True)
        sys.exit(1)


@rcss.command("server")
@click.option("--port", type=click.IntRange(1024, 65533), default=6000, show_default=True,
              help="The player port; the trainer's is port + 1, the online coach's + 2.")
@click.option("--noise/--no-noise", default=False, show_default=True,
              help="The server's movement, kick and wind noise (off: a noise-free world).")
@click.option("--server", "server_binary", type=click.Path(dir_okay=False, path_type=Path),
              default=None, help="The rcssserver binary (default: $ETKB_RCSSSERVER, then "
                                 "PATH).")
@click.option("--seconds", type=click.FloatRange(min=0.1), default=None,
              help="Stop after this many seconds (default: run until Ctrl-C).")
@click.option("--server-param", "server_params", multiple=True, metavar="NAME=VALUE",
              help="A server parameter (repeatable), e.g. use_offside=true (server:: is "
                   "implied); etkb's own (ports, synch_mode, coach) are refused.")
@json_option
def rcss_server(port: int, noise: bool, server_binary: Path | None, seconds: float | None,
                server_params: tuple[str, ...], as_json: bool) -> None:
    """Start a local rcssserver for `etkb rcss play`, in the foreground.

    Synch mode, trainer (offline coach) on, half time and game logs off, offside
    off; noise as chosen. The server listens on UDP ports PORT..PORT+2 on every
    interface of this network namespace and has no option to bind loopback only:
    on a shared machine run it inside `unshare -n` (then `ip link set lo up`).
    Its configuration files go to a temporary folder, removed when it stops.
    """
    from ..rcss.server import LocalServer, user_options

    with errors():
        server = LocalServer(server_binary, port=port, noise=noise,
                             extra=user_options(server_params)).start()
        info = {"pid": server.pid, "binary": str(server.binary), "port": port,
                "trainer_port": port + 1, "noise": noise, "options": server.options}
        if as_json:
            print_json(info)
        else:
            click.echo(f"rcssserver running (pid {server.pid}) on UDP {port} (players), "
                       f"{port + 1} (trainer), {port + 2} (coach); noise "
                       f"{'on' if noise else 'off'}. Ctrl-C stops it.")
        sys.stdout.flush()
        try:
            deadline = None if seconds is None else time.monotonic() + seconds
            while server.proc is not None and server.proc.poll() is None:
                if deadline is not None and time.monotonic() >= deadline:
                    break
                time.sleep(0.2)
        except KeyboardInterrupt:
            pass
        finally:
            code = server.stop()
        if not as_json:
            click.echo(f"rcssserver stopped (exit status {code})")


@rcss.command("doctor")
@click.option("--server", "server_binary", type=click.Path(dir_okay=False, path_type=Path),
              default=None, help="The rcssserver binary to check (default: "
                                 "$ETKB_RCSSSERVER, then PATH).")
@json_option
def rcss_doctor(server_binary: Path | None, as_json: bool) -> None:
    """Check the installed rcssserver: where it is, its version, the private network.

    Prints the binary's path, the version from the server's banner, whether a private
    network namespace (`unshare -n`) is usable here, and what to do about anything
    missing. Exits 1 when no working server is found; a missing namespace is advice
    only. etkb builds no server: install one from upstream (docs/rcss.md).
    """
    from ..rcss.server import check_server

    with errors():
        report = check_server(server_binary)
    if as_json:
        print_json(report)
    else:
        click.echo(f"server:  {report['server'] or 'not found'}")
        click.echo(f"version: {report['version'] or 'unknown'}")
        click.echo(f"unshare: {'usable' if report['unshare'] else 'not usable'} "
                   f"({report['unshare_detail']})")
        for line in report["advice"]:
            click.echo(f"to do:   {line}")
    if not report["ok"]:
        sys.exit(1)

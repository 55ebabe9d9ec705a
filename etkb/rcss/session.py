"""One ``etkb rcss play`` run as a library call: a request in, the written results out.

:class:`PlayRequest` holds what the command line asks for; :func:`play_run` checks it,
finds the field (the rule files' or the knowledge base's), claims the output folder's
files before the first episode, starts and stops a local server when asked, plays the
episodes (:func:`etkb.rcss.runner.play_episodes`) and writes ``results.json``,
``results.md`` and each episode's log and replay page. Every file it writes is one
:class:`~etkb.files.OutputFolder` made, so a file of the user's is never replaced.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..files import OutputFolder
from ..mapping.named import named_mapper
from ..policy.rules import match_pitch
from .deciders import play_field
from .formation import read_places
from .results import decisions_text, planned_names, results_markdown, write_episode
from .runner import FAIR_PLACES, RunResult, Scenario, play_episodes, scenario_dict
from .server import LocalServer, find_server, user_options
from .transport import ServerGone

__all__ = ["PlayRequest", "PlayOutcome", "play_run"]


@dataclass(frozen=True)
class PlayRequest:
    """What one run plays, against which server, and where it writes (the options of
    ``etkb rcss play``, whose help says what each means)."""

    out: Path
    host: str = "127.0.0.1"
    port: int = 6000
    episodes: int = 30
    rivals: str = "none"
    decider: str = "kb"
    seed: int = 0
    cycles: int = 300
    episode_seconds: float = 60.0
    mapper: str = "grid"
    kb_path: Path | None = None
    rules: tuple[Path, ...] = ()
    replay: bool = True
    start_server: bool = False
    noise: bool = False
    server_binary: Path | None = None
    protocol: int = 15
    rival_places: str = "fair"
    server_params: tuple[str, ...] = ()
    mode: str = "paper"
    levers: tuple[str, ...] = ()


@dataclass(frozen=True)
class PlayOutcome:
    """A finished run: the runner's result, the ``results.json`` written and the
    ``results.md`` table."""

    run: RunResult
    summary: dict[str, Any]
    table: str


def _quiet(text: str) -> None:
    pass


def play_run(request: PlayRequest, *, say: Callable[[str], None] = _quiet) -> PlayOutcome:
    """Play ``request`` and write its results; ``say`` is told of each episode and of the
    server. ``ValueError`` for options that do not go together; a server that stops
    answering is :class:`~etkb.rcss.transport.ServerGone`, its message says what to check.
    """
    r = request
    extra = user_options(r.server_params)
    if r.server_params and not r.start_server:
        raise ValueError("--server-param is for --start-server; a server you started "
                         "yourself takes its parameters on its own command line")
    places = (None if r.rival_places == "leave" else FAIR_PLACES if r.rival_places == "fair"
              else read_places(r.rival_places))
    if r.rivals != "external" and r.rival_places != "fair":
        raise ValueError("--rival-places is for --rivals external")
    # A run that cannot start its server stops before it makes its output folder.
    binary = find_server(r.server_binary) if r.start_server else None
    scenario = Scenario(episodes=r.episodes, rivals=r.rivals,  # type: ignore[arg-type]
                        decider=r.decider, seed=r.seed,  # type: ignore[arg-type]
                        cycles=r.cycles, episode_seconds=r.episode_seconds, mode=r.mode,
                        rival_places=places, levers=r.levers or None)
    # The field comes first: rules of different fields are refused before anything
    # is written or started.
    kb_path = r.kb_path
    field = play_field(r.rules, kb_path if r.decider == "kb" else None)
    pitch = match_pitch(field)
    out = r.out
    with OutputFolder(out) as outdir:
        # Every file of the run is checked before the first episode: a run that would
        # stop at its end on a file of the user's stops before it starts.
        outdir.check_all(out / name for name in planned_names(r.episodes))
        if r.decider == "kb" and kb_path is None:
            kb_path = outdir.claim(out / "kb.sqlite")
            field = play_field(r.rules, kb_path)  # a kb.sqlite left in out by an earlier run
            pitch = match_pitch(field)
        # The runner's own grid clips positions off the pitch to the nearest home.
        mapper = None if r.mapper == "grid" else named_mapper(r.mapper, pitch, seed=r.seed)
        sc = scenario_dict(scenario)

        def on_episode(result: Any, log: list[dict[str, Any]] | None) -> None:
            if log is not None:
                write_episode(outdir, result, log, scenario=sc, replay=r.replay, pitch=pitch)
            counts = decisions_text(result.decisions, result.hits, result.misses, result.loops)
            say(f"episode {result.episode + 1}/{r.episodes}: {result.ending} after "
                f"{result.cycles} cycles ({counts})")

        server = None
        processes: dict[str, Any] = {}
        t0 = time.monotonic()
        host = r.host
        if r.rivals == "external":
            say("external rivals: " + ("left where they stand at each kick-off"
                                       if places is None else
                                       f"placed at each kick-off ({r.rival_places} places)"))
        try:
            if r.start_server:
                server = LocalServer(binary, port=r.port, noise=r.noise,
                                     extra=extra).start()
                host = "127.0.0.1"
                say(f"rcssserver started (pid {server.pid}, ports {r.port}-{r.port + 2}, "
                    f"noise {'on' if r.noise else 'off'})")
            try:
                run = play_episodes(scenario, host=host, port=r.port, kb_path=kb_path,
                                    mapper=mapper, pitch=pitch, record=True,
                                    on_episode=on_episode, version=r.protocol, rules=r.rules)
            except ServerGone as exc:
                raise ServerGone(f"{exc} (is an rcssserver running in synch mode with "
                                 f"server::coach=true at {host}:{r.port}? `etkb rcss "
                                 f"server` starts one)") from None
        finally:
            if server is not None:
                code = server.stop()
                processes["server"] = {"pid": server.pid, "exit": code, "ended": server.ended,
                                       "missed_cycles": server.console.count("missed a cycle")}
        processes["rivals"] = [{"pid": pid} for pid in run.rival_pids]
        processes["rivals_ended"] = run.rivals_ended
        summary = run.summary()
        summary["wall_s"] = round(time.monotonic() - t0, 2)
        summary["errors"] = [list(e) for e in run.server_errors]
        summary["warnings"] = [list(w) for w in run.warnings]
        summary["processes"] = processes
        summary["scenario"] = sc
        summary["protocol"] = r.protocol
        summary["mapper"] = r.mapper
        summary["goal_homes"] = list(field.goals)
        summary["rules"] = [str(p) for p in r.rules]
        summary["out"] = str(out)
        summary["rival_places"] = r.rival_places if r.rivals == "external" else None
        summary["episodes_detail"] = [
            {"episode": e.episode + 1, "ending": e.ending, "cycles": e.cycles,
             "decisions": e.decisions, "hits": e.hits, "misses": e.misses, "loops": e.loops,
             "collisions": e.collisions, "guarded": e.guarded,
             "fallbacks": e.fallbacks, "start": e.start} for e in run.episodes]
        outdir.write("results.json", json.dumps(summary, indent=1) + "\n")
        table = results_markdown(run)
        outdir.write("results.md", table)
    return PlayOutcome(run, summary, table)

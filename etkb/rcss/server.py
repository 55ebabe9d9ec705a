"""Finding and starting a local rcssserver with the options a scenario needs.

rcssserver is on no package registry: ``make rcssserver RCSS_TARBALL=...`` builds
it from the upstream release tarball into ``.cache/rcssserver/build/`` (see
``docs/rcss.md``). :func:`find_server` looks, in order, at an explicit path, the
``ETKB_RCSSSERVER`` environment variable, that cache, the user's shared build cache
(:func:`user_cache`) and ``PATH``.

:class:`LocalServer` runs it in synch mode with the trainer on, half time off,
logging off and noise on or off, in a private temporary folder that it also gives
as ``RCSS_CONF_DIR`` (the server would otherwise write ``~/.rcssserver/``, finding
``~`` through ``$USER``). The server listens on every interface of its network
namespace; the live tests run it inside a private one (``unshare -n``).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

__all__ = ["find_server", "server_options", "LocalServer", "ServerNotFound", "NOISE_OFF",
           "private_network", "user_cache"]

_REPO = Path(__file__).resolve().parents[2]
CACHED = _REPO / ".cache" / "rcssserver" / "build" / "rcssserver"
"""Where ``make rcssserver`` puts the binary (in a source checkout)."""


def user_cache() -> Path:
    """A build folder shared by every checkout of one user (``$XDG_CACHE_HOME/etkb``).

    The live tests build the server there, once per machine and user, when no
    checkout has one: ``make rcssserver RCSS_CACHE=...`` with a lock held, so that
    test runs in several checkouts at once wait for one build instead of each
    compiling their own.
    """
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "etkb" / "rcssserver-19.0.0"

NOISE_OFF = {
    "server::ball_rand": "0", "server::player_rand": "0", "server::kick_rand": "0",
    "server::kick_rand_factor_l": "0", "server::kick_rand_factor_r": "0",
    "server::wind_none": "true",
}
"""The server options that turn its noise off (movement, kicks and wind)."""


class ServerNotFound(FileNotFoundError):
    """No rcssserver binary where it was looked for."""


def find_server(explicit: str | Path | None = None) -> Path:
    """The rcssserver binary: ``explicit``, ``$ETKB_RCSSSERVER``, the build cache or ``PATH``."""
    tried = []
    for candidate, where in ((explicit, "--server"),
                             (os.environ.get("ETKB_RCSSSERVER"), "ETKB_RCSSSERVER"),
                             (CACHED, "the build cache"),
                             (user_cache() / "build" / "rcssserver", "the user's build cache")):
        if candidate:
            p = Path(candidate)
            if p.is_file() and os.access(p, os.X_OK):
                return p
            tried.append(f"{p} ({where})")
            if where in ("--server", "ETKB_RCSSSERVER"):
                raise ServerNotFound(f"no executable rcssserver at {p} (from {where})")
    found = shutil.which("rcssserver")
    if found:
        return Path(found)
    raise ServerNotFound("no rcssserver found (tried " + ", ".join(tried + ["PATH"]) +
                         "); build it with `make rcssserver RCSS_TARBALL=...` "
                         "(docs/rcss.md) or set ETKB_RCSSSERVER")


def server_options(*, port: int = 6000, noise: bool = False, synch: bool = True,
                   extra: dict[str, str] | None = None) -> list[str]:
    """The command-line options: synch mode, trainer on, half time and logs off, no offside.

    ``port`` is the players' port; the trainer's is ``port + 1`` and the online
    coach's ``port + 2``.
    """
    if isinstance(port, bool) or not isinstance(port, int) or not 1024 <= port <= 65533:
        raise ValueError(f"port must be a UDP port 1024..65533, actual value: {port!r}")
    opts = {
        "server::port": str(port), "server::coach_port": str(port + 1),
        "server::olcoach_port": str(port + 2),
        "server::synch_mode": "true" if synch else "false",
        "server::coach": "true", "server::coach_w_referee": "true",
        "server::half_time": "-1", "server::nr_normal_halfs": "1",
        "server::nr_extra_halfs": "0", "server::penalty_shoot_outs": "false",
        "server::use_offside": "false", "server::game_logging": "false",
        "server::text_logging": "false", "server::keepaway_logging": "false",
        "server::auto_mode": "false", "server::connect_wait": "0",
        "player::random_seed": "42",
    }
    if not noise:
        opts.update(NOISE_OFF)
    opts.update(extra or {})
    return [f"{k}={v}" for k, v in opts.items()]


class LocalServer:
    """A server process of our own, in a temporary folder; :meth:`stop` ends it.

    Use as a context manager. ``log`` is the server's console output (its banner,
    "Someone missed a cycle" warnings...), kept in the temporary folder until stop.
    """

    def __init__(self, binary: str | Path | None = None, *, port: int = 6000,
                 noise: bool = False, synch: bool = True) -> None:
        self.binary = find_server(binary)
        self.port = port
        self.options = server_options(port=port, noise=noise, synch=synch)
        self.proc: subprocess.Popen[bytes] | None = None
        self._dir: tempfile.TemporaryDirectory[str] | None = None
        self.console = ""

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc is not None else None

    def start(self, timeout: float = 10.0) -> LocalServer:
        """Start the server and wait until its trainer port answers."""
        self._dir = tempfile.TemporaryDirectory(prefix="etkb-rcss-")
        home = self._dir.name
        env = dict(os.environ, RCSS_CONF_DIR=home, HOME=home)
        self._log = open(os.path.join(home, "console.log"), "wb")  # noqa: SIM115
        self.proc = subprocess.Popen([str(self.binary), *self.options], cwd=home, env=env,
                                     stdin=subprocess.DEVNULL, stdout=self._log,
                                     stderr=subprocess.STDOUT, start_new_session=True,
                                     preexec_fn=_die_with_parent)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                self.stop()
                raise RuntimeError(f"rcssserver exited with status {self.proc.returncode} "
                                   f"at start: {self.console[-400:]}")
            if _port_bound(self.port + 1):
                return self
            time.sleep(0.05)
        self.stop()
        raise RuntimeError(f"rcssserver did not open its ports within {timeout:g} s")

    def stop(self, grace: float = 3.0) -> int | None:
        """End the server (INT, then KILL after ``grace`` s); its exit status."""
        code = None
        if self.proc is not None:
            if self.proc.poll() is None:
                self.proc.send_signal(signal.SIGINT)
                try:
                    self.proc.wait(grace)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait(grace)
            code = self.proc.returncode
        if self._dir is not None:
            self._log.close()
            try:
                self.console = Path(self._dir.name, "console.log").read_text("utf-8", "replace")
            except OSError:
                pass
            self._dir.cleanup()
            self._dir = None
        return code

    @property
    def ended(self) -> bool:
        return self.proc is None or self.proc.poll() is not None

    def __enter__(self) -> LocalServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _die_with_parent() -> None:
    """In the child, before exec: end the server if the process that started it dies."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: stop() is then the only way
        pass


def _port_bound(port: int) -> bool:
    """True when a UDP socket is bound to ``port`` in this network namespace."""
    want = f":{port:04X}"
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            with open(table, encoding="ascii") as f:
                next(f, None)
                for line in f:
                    parts = line.split()
                    if len(parts) > 1 and parts[1].endswith(want):
                        return True
        except OSError:
            continue
    return False


def private_network(argv: list[str]) -> list[str]:
    """``argv`` run inside a new network namespace with only loopback, brought up.

    ``unshare -n`` needs root; as another user ``unshare -rn`` maps the user to root
    inside a new user namespace first. Raises :class:`FileNotFoundError` when
    ``unshare`` or ``ip`` is missing.
    """
    for tool in ("unshare", "ip"):
        if shutil.which(tool) is None:
            raise FileNotFoundError(f"{tool} is not installed (util-linux / iproute2)")
    flags = "-n" if os.geteuid() == 0 else "-rn"
    ip = shutil.which("ip")
    return ["unshare", flags, "sh", "-c", f'{ip} link set lo up && exec "$0" "$@"', *argv]

"""Finding and starting a local rcssserver with the options a scenario needs.

rcssserver is the user's to install: upstream publishes it at
<https://github.com/rcsoccersim/rcssserver> with its own build instructions (see
``docs/rcss.md``). :func:`find_server` looks, in order, at an explicit path, the
``ETKB_RCSSSERVER`` environment variable and ``PATH``.

:class:`LocalServer` runs it in synch mode with the trainer on, half time off,
logging off and noise on or off, in a private temporary folder that it also gives
as ``RCSS_CONF_DIR`` (the server would otherwise write ``~/.rcssserver/``, finding
``~`` through ``$USER``). The server listens on every interface of its network
namespace; the live tests run it inside a private one (``unshare -n``).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

__all__ = ["find_server", "server_options", "LocalServer", "ServerNotFound", "ServerFailed",
           "NOISE_OFF", "private_network", "check_server", "banner_version", "namespace_usable",
           "user_options", "OWN_OPTIONS"]

NOISE_OFF = {
    "server::ball_rand": "0", "server::player_rand": "0", "server::kick_rand": "0",
    "server::kick_rand_factor_l": "0", "server::kick_rand_factor_r": "0",
    "server::wind_none": "true",
}
"""The server options that turn its noise off (movement, kicks and wind)."""


class ServerNotFound(FileNotFoundError):
    """No rcssserver binary where it was looked for."""


class ServerFailed(ChildProcessError):
    """The server etkb started exited at start, or never opened its ports (a one-line
    message: the commands print it as their error)."""


def find_server(explicit: str | Path | None = None) -> Path:
    """The rcssserver binary: ``explicit``, else ``$ETKB_RCSSSERVER``, else ``PATH``.

    An explicit path or ``ETKB_RCSSSERVER`` that names no executable file is an error
    of its own (the user asked for that binary), never a silent fall-through to ``PATH``.
    """
    for candidate, where in ((explicit, "--server"),
                             (os.environ.get("ETKB_RCSSSERVER"), "ETKB_RCSSSERVER")):
        if candidate:
            p = Path(candidate)
            if p.is_file() and os.access(p, os.X_OK):
                return p
            fix = ("give the path of an installed rcssserver" if where == "--server" else
                   "point it at an installed rcssserver, or unset it to use the one on PATH")
            raise ServerNotFound(f"no executable rcssserver at {p} (from {where}); {fix} "
                                 "(docs/rcss.md)")
    found = shutil.which("rcssserver")
    if found:
        return Path(found)
    raise ServerNotFound("no rcssserver found (ETKB_RCSSSERVER is unset and none is on "
                         "PATH); install one from https://github.com/rcsoccersim/rcssserver "
                         "(docs/rcss.md) and put it on PATH or set ETKB_RCSSSERVER")


def banner_version(console: str) -> str | None:
    """The version in the server's banner (its first line, ``rcssserver-19.0.0``), or None."""
    for line in console.splitlines()[:5]:
        m = re.match(r"\s*rcssserver-(\d+(?:\.\d+)*\S*)\s*$", line)
        if m:
            return m.group(1)
    return None


def _banner(binary: Path, timeout: float) -> str:
    """What the server prints for ``--help``: its banner first, then its options.

    Run in a temporary folder given as ``RCSS_CONF_DIR`` and ``HOME`` (the server
    writes its configuration files there) and ended after ``timeout`` seconds if it
    does not exit by itself.
    """
    with tempfile.TemporaryDirectory(prefix="etkb-rcss-") as home:
        env = dict(os.environ, RCSS_CONF_DIR=home, HOME=home)
        try:
            proc = subprocess.run([str(binary), "--help"], cwd=home, env=env,
                                  stdin=subprocess.DEVNULL, capture_output=True,
                                  timeout=timeout, start_new_session=True)
        except subprocess.TimeoutExpired as e:
            out = e.stdout or b""
        else:
            out = proc.stdout + proc.stderr
        return out.decode("utf-8", "replace")


def namespace_usable(timeout: float = 5.0) -> tuple[bool, str]:
    """Whether a private network namespace can be made here, and how or why not."""
    if shutil.which("unshare") is None:
        return False, "unshare is not installed (util-linux)"
    if shutil.which("ip") is None:
        return False, "ip is not installed (iproute2)"
    flags = "-n" if os.geteuid() == 0 else "-rn"
    try:
        proc = subprocess.run(["unshare", flags, "true"], capture_output=True, text=True,
                              stdin=subprocess.DEVNULL, timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as e:
        return False, f"unshare {flags} failed: {e}"
    if proc.returncode != 0:
        why = (proc.stderr.strip().splitlines() or [f"exit status {proc.returncode}"])[-1]
        return False, f"unshare {flags} is refused here: {why}"
    return True, f"unshare {flags} works"


def check_server(explicit: str | Path | None = None, *, timeout: float = 5.0) -> dict[str, Any]:
    """What ``etkb rcss doctor`` reports: the binary, its version, the namespace, what to do.

    ``ok`` is true when a server was found and printed its banner; ``advice`` lists one
    line per missing thing. A private network namespace is advised, not required.
    """
    report: dict[str, Any] = {"ok": False, "server": None, "version": None,
                              "unshare": False, "unshare_detail": "", "advice": []}
    try:
        binary = find_server(explicit)
    except ServerNotFound as e:
        report["advice"].append(str(e))
    else:
        report["server"] = str(binary)
        version = banner_version(_banner(binary, timeout))
        report["version"] = version
        if version is None:
            report["advice"].append(f"{binary} printed no rcssserver banner for --help; "
                                    "is it rcssserver?")
        else:
            report["ok"] = True
            if int(version.split(".")[0]) < 15:
                report["ok"] = False
                report["advice"].append(f"rcssserver {version} is older than etkb's oldest "
                                        "protocol (15); install release 19 from upstream")
    usable, detail = namespace_usable(timeout)
    report["unshare"], report["unshare_detail"] = usable, detail
    if not usable:
        report["advice"].append(f"{detail}: the server listens on every interface, so run "
                                "it only on a machine whose network you trust (docs/rcss.md)")
    return report


OWN_OPTIONS = frozenset({"port", "coach_port", "olcoach_port", "synch_mode", "coach"})
"""The server options etkb sets for itself and a user may not (its ports, synch mode and
the trainer it plays through)"""

_OPTION = re.compile(r"(?:(server|player)::)?([a-z][a-z0-9_]*)=([^\s()\"]+)\Z")


def user_options(pairs: tuple[str, ...] | list[str]) -> dict[str, str]:
    """``NAME=VALUE`` server parameters a user passes, as server options.

    ``server::`` is implied (``player::`` may be given); ``ValueError`` names a pair
    that is not one, or one of :data:`OWN_OPTIONS`.

    >>> user_options(["use_offside=true", "player::random_seed=7"])
    {'server::use_offside': 'true', 'player::random_seed': '7'}
    """
    out: dict[str, str] = {}
    for pair in pairs:
        m = _OPTION.match(pair) if isinstance(pair, str) else None
        if m is None:
            raise ValueError(f"server parameter must be NAME=VALUE (a lower-case name, a value "
                             f"without spaces or parentheses), actual value: {pair!r}")
        group, name, value = m.group(1) or "server", m.group(2), m.group(3)
        if group == "server" and name in OWN_OPTIONS:
            raise ValueError(f"server parameter {name} is etkb's own (it plays in synch mode "
                             f"through the trainer on its ports), actual value: {pair!r}")
        out[f"{group}::{name}"] = value
    return out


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
                 noise: bool = False, synch: bool = True,
                 extra: dict[str, str] | None = None) -> None:
        self.binary = find_server(binary)
        self.port = port
        self.options = server_options(port=port, noise=noise, synch=synch, extra=extra)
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
                said = [ln.strip() for ln in self.console.splitlines() if ln.strip()]
                raise ServerFailed(f"rcssserver exited with status {self.proc.returncode} "
                                   "at start" + (f"; its last words: {said[-1][:300]}"
                                                 if said else ""))
            if _port_bound(self.port + 1):
                return self
            time.sleep(0.05)
        self.stop()
        raise ServerFailed(f"rcssserver did not open its ports within {timeout:g} s")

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

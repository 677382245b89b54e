"""Starting Ray for cceea: the address checked, a cluster waited for with a stated limit, a local Ray cleaned up.

Both Ray backends (a run's evaluation pool, ``parallel.backend: ray``, and a sweep's ``--backend ray``) start
Ray through :func:`init_ray`:

- an address (``parallel.address``, ``--address`` or ``RAY_ADDRESS``) must be ``auto``, ``local``,
  ``HOST:PORT`` or ``ray://HOST:PORT``; anything else is one line naming the allowed forms;
- before Ray is asked to connect, the cluster's port must accept a TCP connection. While it does not, one
  ``note:`` line says what is waited for, and after ``CCEEA_RAY_TIMEOUT`` seconds (default 60) the wait
  ends in one line (Ray itself would retry for minutes without a word);
- a local Ray started here is watched by a small process of its own: when this process dies, even by
  SIGKILL, the watcher kills every process that Ray started for it (the raylet, the GCS, the dashboard and
  runtime-env agents, the workers), which Ray alone leaves running for ten seconds or more.

The watcher is this file run as a script (``python -I ray_support.py --watch ...``); it imports nothing of
cceea and uses the psutil that Ray ships.
"""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["ADDRESS_FORMS", "TIMEOUT_VARIABLE", "RayError", "check_address", "ray_timeout", "init_ray"]

#: What an address may be, for the error line.
ADDRESS_FORMS = "auto, local, HOST:PORT or ray://HOST:PORT (e.g. 10.0.0.5:6379)"
#: The environment variable that sets how long to wait for a cluster, in seconds.
TIMEOUT_VARIABLE = "CCEEA_RAY_TIMEOUT"
_DEFAULT_TIMEOUT = 60.0
_HOST_PORT = re.compile(r"^(?:ray://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[^\s:/\[\]]+):(?P<port>[0-9]+)$")


def _config_error():
    from cceea.running.config import ConfigError

    return ConfigError


class RayError(Exception):
    """Ray cannot be started or reached; the message is one line. :func:`init_ray` raises it as the caller's
    error type (a ConfigError for a run, a SweepError for a sweep)."""


def check_address(address: str, source: str = "parallel.address") -> tuple[str, int] | None:
    """``(host, port)`` of a cluster address, None for ``auto`` and ``local``; RayError naming ``source``
    and the allowed forms for anything else."""
    text = address.strip() if isinstance(address, str) else address
    if text in ("auto", "local"):
        return None
    m = _HOST_PORT.match(text) if isinstance(text, str) else None
    if m is None or not 1 <= int(m["port"]) <= 65535:
        raise RayError(f"{source} {address!r}: not a Ray address; expected {ADDRESS_FORMS}")
    return m["host"].strip("[]"), int(m["port"])


def ray_timeout() -> float:
    """Seconds to wait for a Ray cluster: ``CCEEA_RAY_TIMEOUT``, default 60; RayError for a bad value."""
    text = os.environ.get(TIMEOUT_VARIABLE)
    if text is None or not text.strip():
        return _DEFAULT_TIMEOUT
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0 < value < float("inf"):
        raise RayError(f"{TIMEOUT_VARIABLE} {text!r}: expected a number of seconds above 0")
    return value


def _auto_address() -> tuple[str, int] | None:
    """The address ``auto`` would connect to (Ray's record of the cluster started on this machine), if any."""
    import tempfile

    record = Path(os.environ.get("RAY_TMPDIR", tempfile.gettempdir())) / "ray" / "ray_current_cluster"
    try:
        text = record.read_text().strip()
    except OSError:
        return None
    m = _HOST_PORT.match(text)
    return (m["host"].strip("[]"), int(m["port"])) if m else None


def _wait_for_port(host: str, port: int, address: str, timeout: float, say: Callable[[str], None]) -> None:
    """Return once ``host:port`` accepts a TCP connection; RayError after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    told = False
    while True:
        try:
            with socket.create_connection((host, port), timeout=min(5.0, timeout)):
                return
        except OSError as exc:
            why = exc.strerror or type(exc).__name__
        if time.monotonic() >= deadline:
            raise RayError(f"no Ray cluster answered at {address} within {timeout:g} s ({why}); start one "
                           f"(ray start --head) or fix the address; {TIMEOUT_VARIABLE} sets the wait")
        if not told:
            say(f"note: waiting for the Ray cluster at {address} ({why}); giving up after {timeout:g} s "
                f"({TIMEOUT_VARIABLE} sets it)")
            told = True
        time.sleep(min(1.0, max(0.0, deadline - time.monotonic())))


def init_ray(address: str | None, num_cpus: int, runtime_env: dict | None = None,
             error: type[Exception] | None = None, say: Callable[[str], None] | None = None,
             flag: str = "parallel.address") -> bool:
    """Make sure Ray is initialised in this process; True when it was started here (the caller shuts it down).

    ``address`` (else ``RAY_ADDRESS``) names a cluster to join, checked by :func:`check_address` and waited
    for up to :func:`ray_timeout` seconds; without one a local Ray of ``num_cpus`` CPUs is started (with
    ``runtime_env``) and watched, so its processes end with this one. Failures raise ``error`` (default
    ConfigError) with one line naming ``flag`` or ``RAY_ADDRESS``; ``say`` prints the waiting note (default:
    stderr).
    """
    import ray

    error = error or _config_error()
    say = say or (lambda line: print(line, file=sys.stderr, flush=True))
    if ray.is_initialized():
        return False
    source = flag if address else "RAY_ADDRESS"
    address = address or os.environ.get("RAY_ADDRESS") or None
    try:
        if address:
            target = check_address(address, source) or (_auto_address() if address.strip() == "auto" else None)
            if target is not None:
                _wait_for_port(*target, address=address, timeout=ray_timeout(), say=say)
            try:
                ray.init(address=address.strip(), log_to_driver=False)
            except (ConnectionError, ValueError, RuntimeError) as exc:
                raise RayError(f"Ray at {address!r}: {' '.join(str(exc).split())[:300]}") from None
            return True
        before = _child_pids()
        kwargs: dict[str, Any] = {"runtime_env": runtime_env} if runtime_env else {}
        ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False, **kwargs)
        _watch_local_ray(sorted(_child_pids() - before))
        return True
    except RayError as exc:
        raise error(str(exc)) from None


# ---------------------------------------------------------------------------------------------- the watcher


def _child_pids() -> set[int]:
    try:
        import psutil
    except ImportError:
        return set()
    return {p.pid for p in psutil.Process().children()}


def _watch_local_ray(roots: list[int]) -> None:
    """Start the watcher of the Ray processes ``roots`` (the children ray.init started) and their descendants.

    It reads a pipe from this process: end of file means this process is gone, and it kills what is left."""
    if not roots:
        return
    import psutil  # Ray ships its own copy, on sys.path once ray is imported: the watcher is told where

    where = str(Path(psutil.__file__).resolve().parents[1])
    read, write = os.pipe()
    try:
        subprocess.Popen([sys.executable, "-I", str(Path(__file__).resolve()), "--watch", where,
                          *map(str, roots)], stdin=read, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True, close_fds=True)  # its own session: a group kill spares it
    except OSError:
        os.close(write)
        return
    finally:
        os.close(read)
    os.set_inheritable(write, False)
    _LIFELINES.append(write)  # kept open for the life of this process; the kernel closes it at death


_LIFELINES: list[int] = []


def _watch(roots: list[int]) -> None:
    """The watcher's loop: follow the descendants of ``roots`` until they are all gone (a clean shutdown), or
    until stdin ends (the driver died), then end every one still running (SIGTERM, then SIGKILL after 2 s)."""
    import select

    import psutil

    known: dict[int, psutil.Process] = {}

    def refresh() -> None:
        for pid in roots:
            try:
                p = psutil.Process(pid)
                found = [p, *p.children(recursive=True)]
            except psutil.Error:
                continue
            for q in found:
                known.setdefault(q.pid, q)
        for q in list(known.values()):
            try:
                for c in q.children(recursive=True):
                    known.setdefault(c.pid, c)
            except psutil.Error:
                pass

    while True:
        refresh()
        alive = [q for q in known.values() if q.is_running()]
        if known and not alive:
            return  # Ray was shut down cleanly
        ready, _, _ = select.select([sys.stdin.buffer], [], [], 0.5)
        if ready and not os.read(sys.stdin.fileno(), 1):
            break  # the driver is gone
    refresh()
    alive = [q for q in known.values() if q.is_running()]
    for q in alive:
        try:
            q.terminate()
        except psutil.Error:
            pass
    _, alive = psutil.wait_procs(alive, timeout=2.0)
    for q in alive:
        try:
            q.kill()
        except psutil.Error:
            pass


if __name__ == "__main__" and sys.argv[1:2] == ["--watch"]:
    sys.path.append(sys.argv[2])
    _watch([int(x) for x in sys.argv[3:]])

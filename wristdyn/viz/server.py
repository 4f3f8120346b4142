"""Starting, stopping and probing the meshcat server process of the live viewers.

:func:`_start_server` runs :mod:`wristdyn.viz.bridge` (meshcat's ZMQ/websocket bridge
with its web page bound to one host) in its own session and reads the two URLs it
announces; :func:`_stop_server` ends its process group; every server still running
is stopped when the interpreter exits. :func:`_probe_zmq` checks that a server given
by address answers (meshcat itself would block forever).
"""

from __future__ import annotations

import atexit
import contextlib
import os
import subprocess
import sys
import time as _time
from pathlib import Path
from typing import Any

from ..errors import ViewerError

__all__ = ["DEFAULT_HOST", "SERVER_START_TIMEOUT"]

BRIDGE_MODULE = "wristdyn.viz.bridge"
"""The module a new server process runs (``python -m``)."""

DEFAULT_HOST = "127.0.0.1"
"""Address the live viewer's web page listens on unless told otherwise (this machine only)."""

SERVER_START_TIMEOUT = 60.0
"""How long a new meshcat server may take to announce its URLs [s]."""

_RUNNING_SERVERS: set[subprocess.Popen[bytes]] = set()


def _start_server(host: str) -> tuple[subprocess.Popen[bytes], str]:
    """Start a meshcat server whose page listens on host (:mod:`wristdyn.viz.bridge`).

    Returns:
        (the server process, the ZMQ address to connect to).

    Raises:
        ViewerError: If it exits or stays silent before announcing its URLs.
    """
    import selectors

    args = [sys.executable, "-u", "-m", BRIDGE_MODULE, "--host", host, "--parent", str(os.getpid())]
    env = dict(os.environ)
    package_root = str(Path(__file__).resolve().parents[2])  # the folder holding wristdyn/
    import site

    installed_in = {str(Path(p).resolve()) for p in [*site.getsitepackages(), site.getusersitepackages()]}
    if package_root not in installed_in:  # a checkout or a sys.path entry: let the server import wristdyn too
        env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH", "")) if p)
    proc = subprocess.Popen(
        args, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, start_new_session=True
    )
    _RUNNING_SERVERS.add(proc)
    try:
        assert proc.stdout is not None
        lines: dict[str, str] = {}
        deadline = _time.monotonic() + SERVER_START_TIMEOUT
        with selectors.DefaultSelector() as sel:
            sel.register(proc.stdout, selectors.EVENT_READ)
            while "web_url" not in lines:
                if not sel.select(timeout=max(0.0, deadline - _time.monotonic())):
                    raise ViewerError(f"the meshcat server did not start within {SERVER_START_TIMEOUT:g} s")
                line = proc.stdout.readline().decode("utf-8", "replace").strip()
                if not line and proc.poll() is not None:
                    err = proc.stderr.read().decode("utf-8", "replace") if proc.stderr else ""
                    raise ViewerError(
                        f"the meshcat server exited with code {proc.returncode} on {host!r}: {err.strip()[-800:]}"
                    )
                key, sep, value = line.partition("=")
                if sep:
                    lines[key] = value
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
        return proc, lines["zmq_url"]
    except BaseException:
        _stop_server(proc)
        raise


def _stop_server(proc: subprocess.Popen[bytes]) -> None:
    """Terminate a server's process group (kill it if it lingers), reap it and close its pipes."""
    import signal

    def signal_group(sig: int) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, sig)

    if proc.poll() is None:
        signal_group(signal.SIGTERM)
        try:
            proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            signal_group(signal.SIGKILL)
            proc.wait(timeout=5.0)
    signal_group(signal.SIGKILL)  # anything the server left in its group
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            with contextlib.suppress(Exception):
                stream.close()
    _RUNNING_SERVERS.discard(proc)


@atexit.register
def _stop_running_servers() -> None:
    for proc in list(_RUNNING_SERVERS):
        with contextlib.suppress(Exception):
            _stop_server(proc)


def _probe_zmq(zmq_url: str, timeout: float = 5.0) -> None:
    """Check that a meshcat server answers at zmq_url (meshcat itself would block forever)."""
    import zmq

    ctx: Any = zmq.Context.instance()
    sock = ctx.socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
    try:
        sock.connect(zmq_url)
        sock.send(b"url")
        sock.recv()
    except zmq.error.ZMQError as exc:
        raise ViewerError(f"no meshcat server answers at {zmq_url!r} within {timeout} s ({exc})") from exc
    finally:
        sock.close(linger=0)

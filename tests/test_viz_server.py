"""`wristdyn view` as a process: binds 127.0.0.1, and leaves no meshcat server behind on SIGINT, SIGTERM, SIGHUP."""

from __future__ import annotations

import os
import re
import selectors
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")

EXE = Path(sys.executable).parent / "wristdyn"
URL_LINE = re.compile(r"meshcat viewer at (http://([\d.]+):(\d+)/static/)")


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(*args: str) -> tuple[subprocess.Popen[bytes], re.Match[str]]:
    """Start `wristdyn view` as a terminal would, and wait (≤ 120 s) for the line with its URL.

    SIGINT starts at its default, as for a command typed in a terminal: a test session run in the
    background of a non-interactive shell inherits SIGINT ignored, and Python then never raises
    KeyboardInterrupt in the child.
    """
    proc = subprocess.Popen(
        [str(EXE), "view", *args],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=_default_sigint,
    )
    assert proc.stdout is not None
    seen = []
    deadline = time.monotonic() + 120.0
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stdout, selectors.EVENT_READ)
        while time.monotonic() < deadline:
            if not sel.select(timeout=deadline - time.monotonic()):
                break
            line = proc.stdout.readline().decode()
            if not line:
                break
            seen.append(line)
            match = URL_LINE.search(line)
            if match:
                return proc, match
    proc.kill()
    _, err = proc.communicate(timeout=30)
    raise AssertionError(f"no URL line from wristdyn view: {seen} {err.decode()[-2000:]}")


def _servers(proc: subprocess.Popen[bytes]) -> list[psutil.Process]:
    """The processes `wristdyn view` started (its meshcat server), found by parentage."""
    children = psutil.Process(proc.pid).children(recursive=True)
    assert children, "wristdyn view started no server process"
    return children


def _listening(procs: list[psutil.Process]) -> list[tuple[str, int]]:
    return [
        (c.laddr.ip, c.laddr.port)
        for p in procs
        for c in p.net_connections(kind="inet")
        if c.status == psutil.CONN_LISTEN
    ]


def _gone(p: psutil.Process, timeout: float) -> bool:
    """Whether process p (same pid and start time) has ended (or is a reaped-soon zombie) within timeout [s]."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if not p.is_running() or p.status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.1)
    return False


def _bindable(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _released(port: int, servers: list[psutil.Process], timeout: float = 10.0) -> bool:
    """Whether port becomes bindable within timeout [s], or is held only by processes that are not our servers.

    Other test sessions on this machine start meshcat servers too, and meshcat takes the
    lowest free port from 6000/7000: a port our server gave up may be taken at once.
    """
    ours = {s.pid for s in servers}
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if _bindable(port):
            return True
        holders = {
            c.pid
            for c in psutil.net_connections(kind="inet")
            if c.status == psutil.CONN_LISTEN and c.laddr and c.laddr.port == port
        }
        if holders and not holders & ours:
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=lambda s: s.name)
def test_view_binds_localhost_and_stops_its_server_on_signal(sig):
    """The page listens on 127.0.0.1 only; the signal ends the viewer (exit 0), its server, and frees its ports."""
    proc, match = _start()
    try:
        assert match.group(2) == "127.0.0.1"
        web_port = int(match.group(3))
        servers = _servers(proc)
        listening = _listening(servers)
        ports = {port for _, port in listening}
        assert web_port in ports and len(ports) >= 2, listening  # the web page and the ZMQ socket
        assert all(ip == "127.0.0.1" for ip, _ in listening), listening
        assert proc.poll() is None  # still running: no timeout of its own
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err.decode()[-2000:]
        assert "Traceback" not in err.decode()
        for server in servers:
            assert _gone(server, 10.0), server
        for port in ports:
            assert _released(port, servers), port
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)


def test_view_duration_ends_by_itself():
    """`--duration 1` ends the viewer after about a second, with exit 0 and its server gone."""
    proc, _ = _start("--duration", "1")
    servers = _servers(proc)
    try:
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err.decode()[-2000:]
        assert all(_gone(s, 10.0) for s in servers)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)


def test_orphaned_server_stops_by_itself():
    """A server whose viewer is killed outright (SIGKILL: no clean-up runs) notices and exits within seconds."""
    proc, _ = _start()
    servers = _servers(proc)
    ports = {port for _, port in _listening(servers)}
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    for server in servers:
        assert _gone(server, 15.0), server
    for port in ports:
        assert _released(port, servers), port


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="127.0.0.2 is a loopback address on Linux")
def test_view_host_option_binds_that_address():
    """`--host 127.0.0.2` puts the page on 127.0.0.2 only (and in the URL); the ZMQ socket stays on 127.0.0.1."""
    proc, match = _start("--host", "127.0.0.2")
    try:
        assert match.group(2) == "127.0.0.2"
        listening = _listening(_servers(proc))
        web_port = int(match.group(3))
        assert ("127.0.0.2", web_port) in listening, listening
        assert {ip for ip, port in listening if port != web_port} == {"127.0.0.1"}, listening
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)

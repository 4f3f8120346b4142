"""The meshcat server of the live viewers, with its web page bound to one host.

meshcat 0.3.2's own server (``meshcat.servers.zmqserver``) binds its ZMQ socket to
127.0.0.1 but has tornado listen on every interface, whatever URL it prints, and it
runs in its own session, so it outlives a parent killed by a signal. This server is
the same bridge with two changes: the web page listens on ``--host`` only (ZMQ stays
on 127.0.0.1: only the local Python process talks to it), and it stops by itself
when the process that started it (``--parent``) is gone.

Started by the live viewers (:func:`wristdyn.viz.server._start_server`); by hand::

    python -m wristdyn.viz.bridge --host 127.0.0.1

It prints ``zmq_url=...`` and ``web_url=...`` (one line each), then serves until
terminated.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import socket
import sys
from collections.abc import Sequence
from typing import Any

WILDCARD_HOSTS = ("", "0.0.0.0", "::")
"""Hosts that mean every interface (the URL then names the machine instead)."""

PARENT_POLL_MS = 500
"""How often the server checks that its parent is alive [ms]."""


def url_host(host: str) -> str:
    """The host part of the page's URL for a listening host (a name for every-interface hosts, IPv6 bracketed)."""
    if host in WILDCARD_HOSTS:
        return socket.gethostname()
    return f"[{host}]" if ":" in host else host


def _bridge(host: str) -> Any:
    """A meshcat ZMQ/websocket bridge whose web page listens on host only."""
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class _HostBridge(ZMQWebSocketBridge):
        def __init__(self) -> None:
            self._web_host = host
            super().__init__(host="127.0.0.1")  # the ZMQ socket's host
            self.web_url = f"http://{url_host(host)}:{self.fileserver_port}/static/"

        def make_app(self) -> Any:
            app = super().make_app()
            listen = app.listen

            def listen_on_host(port: int, **kwargs: Any) -> Any:
                return listen(port, address=self._web_host, **kwargs)

            app.listen = listen_on_host
            return app

    return _HostBridge()


def main(argv: Sequence[str] | None = None) -> int:
    """Start the server, print its two URLs, serve until terminated or orphaned; return the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--host", default="127.0.0.1", help="address the web page listens on (default: %(default)s)")
    parser.add_argument("--parent", type=int, default=None, help="stop when this process id is no longer the parent")
    args = parser.parse_args(argv)
    import tornado.ioloop

    bridge = _bridge(args.host)
    print(f"zmq_url={bridge.zmq_url}")
    print(f"web_url={bridge.web_url}")
    sys.stdout.flush()
    # Nobody reads the pipes after the two lines: send later chatter (websocket open/close) nowhere.
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    if args.parent is not None:
        parent = args.parent

        def check_parent() -> None:
            if os.getppid() != parent:
                bridge.ioloop.stop()

        tornado.ioloop.PeriodicCallback(check_parent, PARENT_POLL_MS).start()
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

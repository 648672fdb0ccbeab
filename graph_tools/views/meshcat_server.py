"""meshcat's server, bound to 127.0.0.1 only, ending with the process that started it.

meshcat's own server (`meshcat-server`, meshcat.servers.zmqserver) binds its ZeroMQ socket to
127.0.0.1 but serves the viewer's page on every interface; this one serves both on
127.0.0.1 only, on the first free ports from 7000 (http) and 6000 (ZeroMQ). It prints
`zmq_url=...` and `web_url=...` as meshcat's does, so a meshcat window connects to it.

    python -m graph_tools.views.meshcat_server [--parent PID]

With --parent it exits when that process is gone (a viewer killed with -9 leaves no server).
`start()` runs it as a child process and returns a connected meshcat window.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import subprocess
import sys
import warnings

import tornado.ioloop

with warnings.catch_warnings():  # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop
    warnings.filterwarnings("ignore", "zmq.eventloop.ioloop is deprecated", DeprecationWarning)
    from meshcat.servers.zmqserver import ZMQWebSocketBridge
    from meshcat.visualizer import ViewerWindow

LOCALHOST = "127.0.0.1"
PARENT_CHECK_PERIOD = 1.0  # [s]
START_TIMEOUT = 10.0  # [s] for the server to print its addresses


class LocalBridge(ZMQWebSocketBridge):
    """meshcat's ZeroMQ-to-WebSocket bridge with its http server on 127.0.0.1 only."""

    def make_app(self):
        app = super().make_app()
        listen = app.listen
        app.listen = lambda port, **kwargs: listen(port, address=LOCALHOST, **kwargs)
        return app


def start(timeout: float = START_TIMEOUT) -> ViewerWindow:
    """This server as a child process, and a meshcat window connected to it.

    The window's `server_proc` is the process and `web_url` the page to open; `stop` ends it.
    Raises RuntimeError when the server does not start.
    """
    process = subprocess.Popen(
        [sys.executable, "-u", "-m", __name__, "--parent", str(os.getpid())],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,  # it says "opened:"/"closed:" for every browser tab
        text=True,
    )
    addresses: dict[str, str] = {}
    try:
        for line in iter(process.stdout.readline, ""):
            if match := re.match(r"(zmq_url|web_url)=(\S+)", line):
                addresses[match[1]] = match[2]
            if len(addresses) == 2:
                break
        if len(addresses) < 2:
            raise RuntimeError(f"the meshcat server exited with code {process.wait(timeout)} before it started")
        window = connect(addresses["zmq_url"])
    except BaseException:
        stop_process(process)
        raise
    window.server_proc = process
    return window


def connect(zmq_url: str) -> ViewerWindow:
    """A meshcat window on a running server, by the zmq_url it printed."""
    with contextlib.redirect_stdout(io.StringIO()):
        return ViewerWindow(zmq_url=zmq_url, start_server=False, server_args=[])


def stop(window: ViewerWindow | None, timeout: float = 3.0) -> None:
    """End the server `start` started (nothing for a window connected to another server)."""
    process = getattr(window, "server_proc", None)
    if process is not None:
        stop_process(process, timeout)


def stop_process(process: subprocess.Popen, timeout: float = 3.0) -> None:
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    if process.stdout is not None:
        process.stdout.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m graph_tools.views.meshcat_server", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--parent", type=int, help="exit when the process with this id is gone")
    arguments = parser.parse_args(argv)
    bridge = LocalBridge(host=LOCALHOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    if arguments.parent is not None:

        def exit_without_parent() -> None:
            if os.getppid() != arguments.parent:
                tornado.ioloop.IOLoop.current().stop()

        tornado.ioloop.PeriodicCallback(exit_without_parent, PARENT_CHECK_PERIOD * 1000).start()
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

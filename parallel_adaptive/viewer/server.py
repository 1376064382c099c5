"""The process behind :class:`parallel_adaptive.Viewer`: meshcat's web server.

meshcat's own ``meshcat-server`` listens on every network interface and takes no
option for the web port, so the viewer runs this script instead. It reuses meshcat's
bridge (static viewer files, websocket, scene tree) and changes only where it binds:

* the web server (page and websocket) on ``--host`` and ``--port``, or on the first
  free port from ``--first-port`` when ``--port`` is 0;
* the ZeroMQ command socket always on 127.0.0.1, on a port the system picks.

It prints one JSON line on stdout, either ``{"zmq_url", "web_url", "port", "busy"}``
or ``{"error", "kind", "busy"}``, then silences its output. It exits when its
standard input closes, that is when the process that started it ends, however it ends.

The script imports nothing from parallel_adaptive, so that it starts quickly.
"""

from __future__ import annotations

import argparse
import errno
import json
import os
import socket
import sys
import threading

WILDCARD_HOSTS = ("", "0.0.0.0", "::")


def _announce(**fields) -> None:
    sys.stdout.write(json.dumps(fields) + "\n")
    sys.stdout.flush()


def _url_host(host: str) -> str:
    if host in WILDCARD_HOSTS:
        return socket.gethostname()
    return f"[{host}]" if ":" in host else host


def _make_bridge(host: str, ports: list[int]):
    import tornado.ioloop
    import zmq
    from meshcat.servers.tree import SceneTree
    from meshcat.servers.zmqserver import ZMQWebSocketBridge
    from zmq.eventloop.zmqstream import ZMQStream

    class Bridge(ZMQWebSocketBridge):
        """meshcat's bridge, bound where we ask (its constructor binds elsewhere)."""

        def __init__(self) -> None:
            self.host = host
            self.websocket_pool = set()
            self.app = self.make_app()
            self.ioloop = tornado.ioloop.IOLoop.current()
            self.tree = SceneTree()
            self.busy = []
            for port in ports:
                try:
                    self.app.listen(port, address=host)
                except OSError as error:
                    if error.errno == errno.EADDRINUSE:
                        self.busy.append(port)
                        continue
                    raise
                break
            else:
                raise PortsInUse(self.busy)
            self.fileserver_port = port
            self.web_url = f"http://{_url_host(host)}:{port}/static/"
            zmq_socket = self.context.socket(zmq.REP)
            zmq_port = zmq_socket.bind_to_random_port("tcp://127.0.0.1")
            self.zmq_socket = zmq_socket
            self.zmq_stream = ZMQStream(zmq_socket)
            self.zmq_stream.on_recv(self.handle_zmq)
            self.zmq_url = f"tcp://127.0.0.1:{zmq_port}"

    return Bridge()


class PortsInUse(Exception):
    """Every web port tried is in use.

    Args:
        busy: The ports found in use, in the order tried.
    """

    def __init__(self, busy: list[int]) -> None:
        self.busy = busy
        super().__init__(busy)


def _silence_output() -> None:
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)


def _exit_with_parent(ioloop) -> None:
    """Stop the server when stdin reaches end of file (the parent has gone)."""

    def watch() -> None:
        try:
            while sys.stdin.buffer.read(1024):
                pass
        finally:
            ioloop.add_callback(ioloop.stop)

    threading.Thread(target=watch, daemon=True).start()


def main(argv: list[str] | None = None) -> int:
    """Serve the meshcat page until standard input closes.

    Prints the JSON line of the module's docstring first, on success as on failure.

    Args:
        argv: The command-line arguments (``--host``, ``--port``, ``--first-port``,
            ``--attempts``); ``sys.argv[1:]`` if None.

    Returns:
        The exit status: 0 after serving, 1 when no port could be bound.
    """
    parser = argparse.ArgumentParser(description="meshcat web server for parallel_adaptive.Viewer")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=0, help="web port; 0 picks the first free one")
    parser.add_argument("--first-port", type=int, default=7000)
    parser.add_argument("--attempts", type=int, default=100)
    args = parser.parse_args(argv)
    ports = [args.port] if args.port else list(range(args.first_port, args.first_port + args.attempts))
    try:
        bridge = _make_bridge(args.host, ports)
    except PortsInUse as error:
        _announce(error="in use", kind="port_in_use", busy=error.busy)
        return 1
    except (OSError, socket.gaierror) as error:
        _announce(error=f"{type(error).__name__}: {error}", kind="bind", busy=[])
        return 1
    _announce(zmq_url=bridge.zmq_url, web_url=bridge.web_url, port=bridge.fileserver_port, busy=bridge.busy)
    _silence_output()
    _exit_with_parent(bridge.ioloop)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())

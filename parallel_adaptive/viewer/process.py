"""Start, talk to and stop the viewer's web server process.

The server is :mod:`parallel_adaptive.viewer.server`, run in its own process. It
serves the meshcat page on the chosen host and port and receives scene commands on
a ZeroMQ socket bound to 127.0.0.1. The process ends when :func:`stop_server` runs,
when the Python program exits (a finalizer calls it) and, should the program be
killed, when its standard input closes.

meshcat is imported lazily: ``import parallel_adaptive`` stays fast.
"""

from __future__ import annotations

import json
import queue
import subprocess
import sys
import threading
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..exceptions import ViewerError

if TYPE_CHECKING:
    from meshcat.visualizer import ViewerWindow

#: First port tried when no port is given (meshcat's own default).
DEFAULT_FIRST_PORT = 7000
#: Ports tried from DEFAULT_FIRST_PORT before giving up.
PORT_ATTEMPTS = 100

_SERVER_SCRIPT = Path(__file__).resolve().with_name("server.py")
# runpy rather than ``-m``: the server then imports meshcat only, not the whole package.
_LAUNCH = "import runpy; runpy.run_path({path!r}, run_name='__main__')"


@dataclass
class Server:
    """A running server process.

    Attributes:
        process: The process.
        zmq_url: Where it receives scene commands (always on 127.0.0.1).
        web_url: The page to open in a browser.
        port: Web port it serves on.
        busy: Ports found in use before ``port`` (empty when the first one was free).
    """

    process: subprocess.Popen
    zmq_url: str
    web_url: str
    port: int
    busy: list[int]


def _first_line(process: subprocess.Popen, timeout: float) -> str | None:
    """The first line the process prints, or None when it prints none in time."""
    lines: queue.Queue = queue.Queue()
    reader = threading.Thread(target=lambda: lines.put(process.stdout.readline()), daemon=True)
    reader.start()
    try:
        return lines.get(timeout=timeout).decode("utf-8", "replace")
    except queue.Empty:
        return None


def start_server(host: str, port: int | None, timeout: float) -> Server:
    """Start a server process and wait until it listens.

    Args:
        host: Address the web server binds.
        port: Web port, or None for the first free port from ``DEFAULT_FIRST_PORT``.
        timeout: Seconds to wait for the server to listen.

    Raises:
        ViewerError: The port is in use, the address cannot be bound, or the
            process did not start.
    """
    command = [sys.executable, "-u", "-c", _LAUNCH.format(path=str(_SERVER_SCRIPT)), "--host", host,
               "--port", str(port or 0), "--first-port", str(DEFAULT_FIRST_PORT), "--attempts", str(PORT_ATTEMPTS)]
    try:
        process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                   start_new_session=True)
    except OSError as error:
        raise ViewerError(f"cannot start the viewer's server process: {error}", host, port) from error
    line = _first_line(process, timeout)
    announcement = None
    if line:
        try:
            announcement = json.loads(line)
        except json.JSONDecodeError:
            announcement = None
    if not isinstance(announcement, dict) or "error" in announcement:
        _terminate(process)
        details = process.stderr.read().decode("utf-8", "replace").strip().splitlines()
        process.stdout.close()
        process.stderr.close()
        raise _start_error(host, port, announcement, line, details, timeout)
    process.stdout.close()
    process.stderr.close()
    return Server(process, announcement["zmq_url"], announcement["web_url"], int(announcement["port"]),
                  list(announcement.get("busy", [])))


def _start_error(host, port, announcement, line, details, timeout) -> ViewerError:
    if isinstance(announcement, dict) and announcement.get("kind") == "port_in_use":
        if port is not None:
            return ViewerError(
                f"port {port} on {host} is in use (another viewer or program listens there); "
                "choose another port, or leave the port out to take the first free one", host, port)
        last = DEFAULT_FIRST_PORT + PORT_ATTEMPTS - 1
        return ViewerError(f"ports {DEFAULT_FIRST_PORT}-{last} on {host} are all in use; pass a free port",
                           host, port)
    if isinstance(announcement, dict):
        return ViewerError(
            f"cannot serve the viewer on {host}:{port or 'auto'} ({announcement['error']}); "
            "give an address of this machine, such as 127.0.0.1", host, port)
    if line is None:
        return ViewerError(f"the viewer's server did not start within {timeout:g} s", host, port)
    tail = " | ".join(details[-3:]) or line.strip() or "no output"
    return ViewerError(f"the viewer's server process failed to start: {tail}", host, port)


def _terminate(process: subprocess.Popen) -> None:
    if process.poll() is None:
        process.kill()
    process.wait()


def stop_server(process: subprocess.Popen, window: ViewerWindow | None = None) -> None:
    """Close the command socket and end the process (safe to call twice).

    The process is asked to exit by closing its standard input, and killed if it
    has not within 2 s.

    Args:
        process: The server process.
        window: The command channel to close first, if one was connected.
    """
    if window is not None:
        window.close()
    if process.poll() is None:
        try:
            process.stdin.close()  # the server exits on end of input
            process.wait(timeout=2.0)
        except (OSError, subprocess.TimeoutExpired):
            pass
        _terminate(process)
    elif process.stdin is not None and not process.stdin.closed:
        process.stdin.close()


def connect(server: Server, timeout: float) -> ViewerWindow:
    """A meshcat window (command channel) to a running server.

    Unlike meshcat's own, it prints nothing, and every exchange times out.

    Args:
        server: The running server.
        timeout: Seconds each send and each reply may take; then
            :class:`~parallel_adaptive.ViewerError` is raised.
    """
    import zmq

    with warnings.catch_warnings():  # meshcat 0.3 imports a module that pyzmq deprecates
        warnings.simplefilter("ignore", DeprecationWarning)
        from meshcat.visualizer import ViewerWindow

    class Window(ViewerWindow):
        """meshcat's window without its printing, with timeouts on every exchange."""

        def __init__(self) -> None:
            self.server_proc = server.process
            self.zmq_url = server.zmq_url
            self.web_url = server.web_url
            self.zmq_socket = None
            self.connect_zmq()

        def connect_zmq(self) -> None:
            """A new command socket, with the timeouts set (the previous one closed)."""
            if self.zmq_socket is not None:
                self.zmq_socket.close(linger=0)
            super().connect_zmq()
            milliseconds = int(timeout * 1000)
            self.zmq_socket.setsockopt(zmq.RCVTIMEO, milliseconds)
            self.zmq_socket.setsockopt(zmq.SNDTIMEO, milliseconds)
            self.zmq_socket.setsockopt(zmq.LINGER, 0)

        def send(self, command: object) -> None:
            """Send a meshcat command and wait for the server's reply.

            Raises:
                ViewerError: The window is closed, or the server did not answer in time.
            """
            if self.zmq_socket is None:
                raise ViewerError("the viewer is closed; create a new Viewer")
            try:
                return super().send(command)
            except zmq.Again as error:
                code = self.server_proc.poll()
                state = "is still running" if code is None else f"exited with code {code}"
                self.connect_zmq()  # a REQ socket that missed its reply cannot be used again
                raise ViewerError(
                    f"the viewer's server did not answer within {timeout:g} s (its process {state})"
                ) from error

        def close(self) -> None:
            """Close the command socket (safe to call twice)."""
            if self.zmq_socket is not None:
                self.zmq_socket.close(linger=0)
                self.zmq_socket = None

    return Window()

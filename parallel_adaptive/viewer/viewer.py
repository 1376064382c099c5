"""See a robot in the browser: a meshcat scene of a :class:`~parallel_adaptive.ParallelRobot`.

:class:`Viewer` starts a local web server (see :mod:`parallel_adaptive.viewer.process`),
draws the robot and updates it::

    with pa.Viewer(robot) as viewer:
        print(viewer.url())
        viewer.display(q)
        viewer.play(result)            # any object with t (T,) and q (T, nq)

What is drawn (see :mod:`parallel_adaptive.viewer.scene`), each shape fixed to the joint that
carries it so that a configuration only moves the joints:

* the URDF's visual geometry, except for the links listed under ``rods`` in the
  sidecar: those are drawn as cylinders between their end points in the Pinocchio
  model, so that they follow lengths changed by ``robot.with_parameters``;
* a thin cylinder from each joint to its children where a joint carries nothing else;
* a sphere at every joint (a larger, darker one at actuated joints);
* a translucent green sphere and a green dot at the two frames of every loop
  closure (the dot sits at the centre of the sphere when the loop is closed);
* a red sphere at the end-effector, and on request a purple target, a purple
  reference path and, after :meth:`Viewer.play`, the end-effector's red trail.

The scene is turned so that gravity points down the screen, and the camera frames
the robot. See ``docs/visualization.md``.
"""

from __future__ import annotations

import math
import signal
import threading
import time
import warnings
import weakref
import webbrowser
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .. import validation
from ..exceptions import InvalidInputError, outside_stacklevel
from . import process as process
from .meshcat_objects import meshcat_object
from .motion import Motion, check_motion, check_points, check_task_values
from .network import NetworkExposureWarning, exposure_warning, is_loopback
from .scene import (
    END_EFFECTOR_COLOR,
    Part,
    grid_cell,
    points_of_interest,
    robot_parts,
    robot_size,
    translation,
    up_rotation,
    view_direction,
)

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot

__all__ = ["BACKGROUND", "TARGET_COLOR", "Motion", "NetworkExposureWarning", "Viewer", "exposure_warning",
           "is_loopback"]

#: Colours, 0xRRGGBB.
TARGET_COLOR = 0x8E44AD
BACKGROUND = ((1.0, 1.0, 1.0), (0.80, 0.83, 0.88))  # top, bottom (RGB in [0, 1])

_ROOT = "parallel_adaptive"
_FIELD_OF_VIEW = 75.0  # [deg] vertical field of view of meshcat's default camera
_MAX_TRAIL_POINTS = 5000
_MESHCAT_GRID_CELL = 0.5  # [m] spacing of meshcat's grid (20 m, 40 cells)


class Viewer:
    """A robot in the browser, drawn with meshcat.

    The viewer starts its own web server process, which ends with :meth:`close`, at
    the end of a ``with`` block, or when the program exits.

    Args:
        robot: The robot to draw.
        host: Address the web server binds. The default, 127.0.0.1, is reachable
            from this machine only. Another address (``"0.0.0.0"``: every interface)
            lets other machines watch, without any password or encryption: anyone
            who can reach the port sees the scene. Use it on trusted networks only;
            an SSH tunnel to 127.0.0.1 is safer (see ``docs/visualization.md``). Such
            an address gives a :class:`NetworkExposureWarning` once the server runs.
        port: Web port. None takes the first free port from 7000 (``busy_ports``
            lists those found in use); a given port that is in use raises
            :class:`~parallel_adaptive.ViewerError`.
        open: Open the page in the default web browser.
        q: First configuration shown (Pinocchio order); the default configuration if None.
        visuals: Draw the URDF's visual geometry (rods are drawn from the model anyway).
        timeout: Seconds to wait for the server to start and for each of its answers.

    Raises:
        ViewerError: The port is in use, the address cannot be bound, or the
            server does not start.

    Attributes:
        robot: The robot drawn.
        q: Configuration last shown (nq,).
        busy_ports: Ports found in use before the one served (port=None only).
    """

    def __init__(self, robot: ParallelRobot, host: str = "127.0.0.1", port: int | None = None, open: bool = False,
                 q: ArrayLike | None = None, visuals: bool = True, timeout: float = 20.0) -> None:
        if not isinstance(host, str) or not host:
            raise InvalidInputError(f"host must be an address such as '127.0.0.1', got {host!r}")
        if port is not None and (isinstance(port, bool) or not isinstance(port, int) or not 0 < port < 65536):
            raise InvalidInputError(f"port must be an integer in 1..65535 or None, got {port!r}")
        self.robot = robot
        self._data = robot.model.createData()
        self.q = robot.default_configuration() if q is None else validation.check_configuration(robot, q).copy()
        parts = robot_parts(robot, self.q, visuals=visuals)
        self._server = process.start_server(host, port, timeout)
        self.busy_ports = self._server.busy
        self._window = None
        self._finalizer = weakref.finalize(self, process.stop_server, self._server.process, None)
        try:
            self._window = process.connect(self._server, timeout)
            self._finalizer.detach()
            self._finalizer = weakref.finalize(self, process.stop_server, self._server.process, self._window)
            import meshcat

            self._vis = meshcat.Visualizer(window=self._window)
            self._joints = sorted({part.joint for part in parts if part.joint > 0})
            self._rotation = up_rotation(robot)
            self._size = robot_size(robot, self.q)
            self._scene(parts)
            self.display(self.q)
            self.frame(self._robot_points())
        except BaseException:
            self.close()
            raise
        if not is_loopback(host):
            warnings.warn(exposure_warning(host, self.port), NetworkExposureWarning, stacklevel=outside_stacklevel())
        if open:
            webbrowser.open(self.url(), new=2)

    # -- life cycle ----------------------------------------------------------
    def url(self) -> str:
        """Address of the page, e.g. ``http://127.0.0.1:7000/static/``."""
        return self._server.web_url

    @property
    def port(self) -> int:
        """Web port served."""
        return self._server.port

    @property
    def running(self) -> bool:
        """True while the server process runs."""
        return self._finalizer.alive and self._server.process.poll() is None

    def close(self) -> None:
        """Stop the server process (the page in the browser stops updating)."""
        self._finalizer()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def wait(self, poll: float = 0.5) -> None:
        """Serve until the server stops or the user presses Ctrl-C (KeyboardInterrupt).

        In the main thread, Ctrl-C only sets a flag while the wait polls the server's
        process, and KeyboardInterrupt is raised once the wait has left those calls:
        an interrupt inside them could leave the process handle locked, and closing
        the viewer would then hang. The flag takes no lock: a handler that set a
        ``threading.Event`` would deadlock when Ctrl-C arrived while the main thread
        held the Event's own lock, as ``Event.wait`` does around its checks. Ctrl-C
        ends the wait within ``poll`` seconds.
        """
        if threading.current_thread() is not threading.main_thread():
            while self.running:
                time.sleep(poll)
            return
        interrupted = []  # appending takes no lock
        previous = signal.signal(signal.SIGINT, lambda signum, frame: interrupted.append(signum))
        try:
            while self.running and not interrupted:
                time.sleep(poll)  # resumed after the handler; the flag is checked when it ends
        finally:
            signal.signal(signal.SIGINT, previous)
        if interrupted:
            raise KeyboardInterrupt

    def __repr__(self) -> str:
        state = self.url() if self.running else "closed"
        return f"Viewer({self.robot.name!r}, {state})"

    # -- scene ---------------------------------------------------------------
    def _node(self, *names: str):
        return self._vis[_ROOT + "/" + "/".join(names)]

    def _joint_path(self, joint: int) -> str:
        return f"robot/{joint:02d}_{self.robot.model.names[joint].replace('/', '_')}"

    def _scene(self, parts: list[Part]) -> None:
        self._vis[_ROOT].delete()
        background = self._vis["/Background"]
        background.set_property("top_color", list(BACKGROUND[0]))
        background.set_property("bottom_color", list(BACKGROUND[1]))
        self._vis["/Axes"].set_property("visible", False)
        for part in parts:
            geometry, material, intrinsic = meshcat_object(part)
            path = self._joint_path(part.joint) if part.joint else "robot/base"
            node = self._node(path, part.name)
            node.set_object(geometry, material)
            node.set_transform(part.placement @ intrinsic)

    def display(self, q: ArrayLike) -> None:
        """Show one configuration (nq,), Pinocchio order."""
        q = validation.check_configuration(self.robot, q)
        pin.forwardKinematics(self.robot.model, self._data, q)
        for joint in self._joints:
            self._node(self._joint_path(joint)).set_transform(self._data.oMi[joint].homogeneous)
        self.q = q.copy()

    def end_effector_position(self, q: ArrayLike | None = None) -> np.ndarray:
        """World position of the end-effector frame at ``q`` (the last shown if None) [m]."""
        if self.robot.ee_frame_id is None:
            raise InvalidInputError(f"robot '{self.robot.name}' has no end_effector in its sidecar")
        q = self.q if q is None else validation.check_configuration(self.robot, q)
        pin.forwardKinematics(self.robot.model, self._data, q)
        return pin.updateFramePlacement(self.robot.model, self._data, self.robot.ee_frame_id).translation.copy()

    def task_points(self, x: ArrayLike | pin.SE3 | Sequence[pin.SE3],
                    fill: ArrayLike | None = None) -> np.ndarray:
        """World points (N, 3) of task coordinates ``x`` (task_value_dim,) or (N, task_value_dim).

        The x, y, z task coordinates set the point; the others come from ``fill``
        ((3,) or (N, 3)), by default the end-effector's current position. Rotation
        coordinates (roll, pitch, yaw) are not drawn. For a pose task ``x`` is a
        ``pin.SE3`` or a list of them, or their 7-vectors ``(p, quaternion)``
        (as a result's ``x_desired``); only the origin is drawn.

        Raises:
            InvalidInputError: ``x`` has the wrong shape or is not finite, is a
                ``pin.SE3`` for a vector task, or a ``pin.SE3`` that is not a placement
                (:meth:`~parallel_adaptive.ParallelRobot.check_task_target`).
        """
        robot = self.robot
        x = check_task_values(robot, x)
        fill = self.end_effector_position() if fill is None else np.asarray(fill, dtype=float)
        points = np.array(np.broadcast_to(fill, (x.shape[0], 3)))
        for column, row in enumerate(robot.task_rows):
            if row < 3:
                points[:, row] = x[:, column]
        return points

    def show_target(self, x: ArrayLike | pin.SE3 | None) -> None:
        """Mark task coordinates ``x`` (task_dim,) with a purple sphere; None removes it.

        For a pose task ``x`` is a ``pin.SE3`` (or its 7-vector); its origin is marked.
        """
        node = self._node("target")
        if x is None:
            node.delete()
            return
        import meshcat.geometry as mg

        point = self.task_points(x)[0]
        node.set_object(mg.Sphere(0.035 * self._size), mg.MeshPhongMaterial(color=TARGET_COLOR, opacity=0.6))
        node.set_transform(translation(point))

    def show_path(self, points: ArrayLike | Sequence[pin.SE3] | None, fill: ArrayLike | None = None) -> None:
        """Draw a reference path through task coordinates ``points`` (N, task_dim); None removes it.

        For a pose task ``points`` is a list of ``pin.SE3`` (or their 7-vectors (N, 7)).
        """
        self._line("path", None if points is None else self.task_points(points, fill), TARGET_COLOR)

    def _line(self, name: str, points, color: int) -> None:
        node = self._node(name)
        if points is None:
            node.delete()
            return
        import meshcat.geometry as mg

        if len(points) > _MAX_TRAIL_POINTS:
            points = points[np.linspace(0, len(points) - 1, _MAX_TRAIL_POINTS).round().astype(int)]
        geometry = mg.PointsGeometry(np.ascontiguousarray(points.T, dtype=np.float32))
        node.set_object(mg.Line(geometry, mg.LineBasicMaterial(color=color, linewidth=2.0)))

    # -- replay --------------------------------------------------------------
    def play(self, result: Motion, speed: float = 1.0, fps: int = 30, repetitions: int = 1) -> None:
        """Replay a motion on meshcat's timeline (play, pause and scrub it in the page).

        Args:
            result: Any object with ``t`` (T,) [s] and ``q`` (T, nq), and optionally
                ``x_desired`` (T, task_dim), drawn as the reference path and a moving target.
            speed: Playback speed; 2 plays twice as fast as real time.
            fps: Frames per second of the animation.
            repetitions: How many times it plays.

        The end-effector's trail is drawn as a red line.
        """
        t, q, x_desired = check_motion(self.robot, result)
        if isinstance(speed, bool) or not isinstance(speed, int | float) or not (math.isfinite(speed) and speed > 0):
            raise InvalidInputError(f"speed must be a positive number, got {speed!r}")
        if isinstance(fps, bool) or not isinstance(fps, int) or fps < 1:
            raise InvalidInputError(f"fps must be a positive integer, got {fps!r}")
        import meshcat.animation

        model = self.robot.model
        duration = float(t[-1] - t[0])
        n_frames = int(math.floor(duration / speed * fps + 1e-9)) + 1
        times = np.minimum(t[0] + np.arange(n_frames) * speed / fps, t[-1])
        animation = meshcat.animation.Animation(default_framerate=fps)
        has_ee = self.robot.ee_frame_id is not None
        if x_desired is not None:
            self.show_path(x_desired, fill=self._ee_positions(q))
            self.show_target(x_desired[0])
        for frame, time_ in enumerate(times):
            i = int(np.clip(np.searchsorted(t, time_, side="right") - 1, 0, len(t) - 1))
            j = min(i + 1, len(t) - 1)
            alpha = 0.0 if t[j] <= t[i] else float((time_ - t[i]) / (t[j] - t[i]))
            qk = pin.interpolate(model, q[i], q[j], min(max(alpha, 0.0), 1.0))
            pin.forwardKinematics(model, self._data, qk)
            with animation.at_frame(self._vis, frame) as scene:
                for joint in self._joints:
                    path = f"{_ROOT}/{self._joint_path(joint)}"
                    scene[path].set_transform(self._data.oMi[joint].homogeneous)
                if x_desired is not None:
                    x = x_desired[i] + alpha * (x_desired[j] - x_desired[i])
                    point = self.task_points(x, fill=self._ee_position_now())[0]
                    scene[f"{_ROOT}/target"].set_transform(translation(point))
        if has_ee:
            self._line("trail", self._ee_positions(q), END_EFFECTOR_COLOR)
        self._vis.set_animation(animation, play=True, repetitions=repetitions)
        self.q = q[-1].copy()

    def _ee_position_now(self) -> np.ndarray:
        return pin.updateFramePlacement(self.robot.model, self._data, self.robot.ee_frame_id).translation.copy()

    def _ee_positions(self, q: np.ndarray) -> np.ndarray | None:
        if self.robot.ee_frame_id is None:
            return None
        model, data = self.robot.model, self._data
        points = np.empty((len(q), 3))
        for k, qk in enumerate(q):
            pin.forwardKinematics(model, data, qk)
            points[k] = pin.updateFramePlacement(model, data, self.robot.ee_frame_id).translation
        return points

    # -- camera --------------------------------------------------------------
    def _robot_points(self) -> np.ndarray:
        pin.forwardKinematics(self.robot.model, self._data, self.q)
        return points_of_interest(self.robot, self._data)

    def frame(self, points: ArrayLike | None = None, margin: float = 1.35) -> None:
        """Point the camera at world points (N, 3) [m], all in view; the robot if None.

        Args:
            points: The points to keep in view, (3,) for one.
            margin: How much wider than the points the view is (1: just fits).

        Raises:
            InvalidInputError: ``points`` is not finite numbers of shape (3,) or (N, 3),
                or ``margin`` is not a positive number.
        """
        margin = validation.check_positive(margin, "margin")
        points = self._robot_points() if points is None else check_points(points)
        scene = points @ self._rotation.T
        centre = 0.5 * (scene.max(axis=0) + scene.min(axis=0))
        direction = view_direction(scene)
        offsets = scene - centre
        across = offsets - np.outer(offsets @ direction, direction)
        radius = max(float(np.linalg.norm(across, axis=1).max()), 0.025)
        distance = margin * radius / math.tan(math.radians(_FIELD_OF_VIEW / 2))
        self._look(centre, centre + distance * direction)

    def set_camera(self, position: ArrayLike, target: ArrayLike) -> None:
        """Place the camera at ``position`` looking at ``target``, both world points [m]."""
        position = validation.check_vector(position, 3, "position") @ self._rotation.T
        target = validation.check_vector(target, 3, "target") @ self._rotation.T
        if np.linalg.norm(position - target) < 1e-9:
            raise InvalidInputError("the camera position must differ from its target")
        self._look(target, position)

    def _look(self, target: np.ndarray, position: np.ndarray) -> None:
        """Look at ``target`` from ``position`` (scene frame): meshcat 0.3's camera always looks at the origin.

        So the robot (and the grid) are moved to put ``target`` at the origin instead.
        """
        root = np.eye(4)
        root[:3, :3] = self._rotation
        root[:3, 3] = -target
        self._vis[_ROOT].set_transform(root)
        grid = translation([0.0, 0.0, -target[2]])
        grid[:3, :3] *= grid_cell(self._size) / _MESHCAT_GRID_CELL
        self._vis["/Grid"].set_transform(grid)
        offset = position - target
        self._vis["/Cameras/default"].set_transform(np.eye(4))
        self._vis["/Cameras/default/rotated/<object>"].set_property("position", [offset[0], offset[2], -offset[1]])

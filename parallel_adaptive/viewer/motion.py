"""What :meth:`~parallel_adaptive.viewer.viewer.Viewer.play` replays: a motion, and its checks.

A motion is any object with sample times ``t`` (T,) and configurations ``q``
(T, nq), such as a :class:`~parallel_adaptive.SimulationResult`; an optional
``x_desired`` (T, task_dim) is the reference path. The checks of the other
points the viewer draws (targets, paths, the camera's points) are here too.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np
import pinocchio as pin

from .. import validation
from ..exceptions import InvalidInputError
from ..kinematics.pose import placement_vector

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot


class Motion(Protocol):
    """What :meth:`Viewer.play` reads of a run: a :class:`~parallel_adaptive.SimulationResult` is one.

    An optional ``x_desired`` (T, task_dim) is drawn as the reference path too.
    """

    @property
    def t(self) -> ArrayLike:
        """Sample times (T,) [s], non-decreasing."""

    @property
    def q(self) -> ArrayLike:
        """Configurations (T, nq), Pinocchio order."""


def check_motion(robot: ParallelRobot, result: Motion) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The times (T,), configurations (T, nq) and reference path (T, task_dim) or None of a motion.

    Raises:
        InvalidInputError: ``t`` or ``q`` is missing, not numeric, of the wrong shape,
            not finite, or ``t`` decreases; ``x_desired`` has the wrong shape.
    """
    missing = [name for name in ("t", "q") if not hasattr(result, name)]
    if missing:
        raise InvalidInputError(
            f"play() needs an object with arrays t (T,) and q (T, nq); {type(result).__name__} has no "
            f"{' and no '.join(missing)}")
    try:
        t = np.asarray(result.t, dtype=float)
        q = np.asarray(result.q, dtype=float)
    except (TypeError, ValueError) as error:
        raise InvalidInputError("result.t and result.q must be numeric arrays") from error
    nq = robot.model.nq
    if t.ndim != 1 or len(t) == 0 or q.shape != (len(t), nq):
        raise InvalidInputError(
            f"result.t must have shape (T,) and result.q shape (T, {nq}); got {t.shape} and {q.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise InvalidInputError("result.t or result.q holds NaN or infinite values")
    if np.any(np.diff(t) < 0):
        raise InvalidInputError("result.t must be non-decreasing")
    x_desired = getattr(result, "x_desired", None)
    if x_desired is not None:
        x_desired = np.asarray(x_desired, dtype=float)
        if robot.task_dim == 0 or x_desired.shape != (len(t), robot.task_value_dim):
            raise InvalidInputError(
                f"result.x_desired must have shape ({len(t)}, {robot.task_value_dim}), got {x_desired.shape}")
    return t, q, x_desired


def check_task_values(robot: ParallelRobot, x: ArrayLike | pin.SE3 | Sequence[pin.SE3]) -> np.ndarray:
    """Task values (N, task_value_dim) of ``x``: one (task_value_dim,), N of them, or pose targets.

    For a pose task ``x`` may be a ``pin.SE3`` or a list of them (checked by
    :meth:`~parallel_adaptive.ParallelRobot.check_task_target`), turned into
    7-vectors ``(p, quaternion x, y, z, w)``.

    Raises:
        InvalidInputError: The robot has no task, ``x`` is not numbers of that shape,
            not finite, a ``pin.SE3`` for a vector task, or a ``pin.SE3`` that is not a placement.
    """
    if robot.task_dim == 0:
        raise InvalidInputError(f"robot '{robot.name}' has no task coordinates (no end_effector in its sidecar)")
    if isinstance(x, pin.SE3):
        x = placement_vector(robot.check_task_target(x, "the target"))
    elif isinstance(x, list | tuple) and x and all(isinstance(m, pin.SE3) for m in x):
        x = np.array([placement_vector(robot.check_task_target(m, f"points[{i}]")) for i, m in enumerate(x)])
    try:
        x = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as error:
        raise InvalidInputError(f"task coordinates must be numbers, got {validation.short_repr(x)}") from error
    shape = x.shape
    x = x.reshape(1, -1) if x.ndim == 1 else x
    width = robot.task_value_dim  # a pose's 7-vector (p, quaternion): its first three columns are drawn
    if x.ndim != 2 or x.shape[1] != width or x.shape[0] == 0:
        placements = ", a pin.SE3 or a list of them" if robot.pose_task else ""
        raise InvalidInputError(
            f"task coordinates ({', '.join(robot.task_coordinates)}) must have shape ({width},) or "
            f"(N, {width}){placements}, got shape {shape}")
    if not np.all(np.isfinite(x)):
        raise InvalidInputError("task coordinates hold NaN or infinite values")
    return x


def check_points(points: ArrayLike) -> np.ndarray:
    """World points (N, 3) [m] of ``points`` ((3,) for one), finite, at least one.

    Raises:
        InvalidInputError: Not numbers, another shape, or NaN or infinite values.
    """
    given = validation.check_numbers(points, "points", "world points (N, 3) [m]")
    points = np.atleast_2d(given)
    if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] == 0:
        raise InvalidInputError(f"points must be world points of shape (3,) or (N, 3) [m], got shape {given.shape}")
    if not np.all(np.isfinite(points)):
        raise InvalidInputError("points hold NaN or infinite values")
    return points

"""What :meth:`~parallel_adaptive.viewer.viewer.Viewer.play` replays: a motion, and its checks.

A motion is any object with sample times ``t`` (T,) and configurations ``q``
(T, nq), such as a :class:`~parallel_adaptive.SimulationResult`; an optional
``x_desired`` (T, task_dim) is the reference path.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

from ..exceptions import InvalidInputError

if TYPE_CHECKING:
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

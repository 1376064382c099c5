"""The checks of what a controller is given and returns, with messages that say how to fix it.

The reference a task-space controller can follow (:func:`check_reference`), the
gains (:func:`check_gain`, :func:`check_gain_matrix`), and what ``simulate`` needs of
a controller object and of its output (:func:`check_controller_object`,
:func:`check_output`, :func:`check_torques`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .. import validation
from ..exceptions import InvalidInputError, UnreachableTargetError
from ..references import Reference, SetPoint
from .interface import ControlOutput

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot


def check_reference(robot: ParallelRobot, reference: Reference | None, q: ArrayLike,
                    controller: str = "task-space control") -> None:
    """A task reference a controller can follow on ``robot``, starting from ``q``.

    Its dimension must be the task's, and a :class:`SetPoint` must be reachable:
    inverse kinematics from ``q`` (so in the starting assembly mode) must converge.

    Raises:
        InvalidInputError: No reference, or one of the wrong dimension.
        UnreachableTargetError: The set point lies outside the workspace.
    """
    if reference is None:
        raise InvalidInputError(f"{controller} needs a reference (SetPoint, Circle, ...)")
    pose = getattr(reference, "pose", None)
    if pose is not None and bool(pose) != robot.pose_task:
        if robot.pose_task:
            raise InvalidInputError(
                f"the task of '{robot.name}' is the full pose, so its reference gives pin.SE3 placements "
                f"(SetPoint(pin.SE3(R, p)), PoseCircle), got {validation.short_repr(reference)}"
            )
        raise InvalidInputError(
            f"the reference {validation.short_repr(reference)} gives pin.SE3 placements, but the task of "
            f"'{robot.name}' is the vector ({', '.join(robot.task_coordinates)}); give SetPoint of "
            f"{robot.task_dim} numbers, or declare 'task: [pose]' in the sidecar for a full-pose task"
        )
    dim = getattr(reference, "dim", robot.task_dim)
    if dim != robot.task_dim:
        raise InvalidInputError(
            f"the reference has {dim} coordinates, the task of '{robot.name}' has {robot.task_dim} "
            f"({', '.join(robot.task_coordinates)})"
        )
    if isinstance(reference, SetPoint):
        try:
            robot.inverse_kinematics(reference.target, q)
        except UnreachableTargetError as error:
            target = reference if robot.pose_task else np.round(reference.target, 6).tolist()
            raise UnreachableTargetError(
                f"set point {target} is outside the workspace of '{robot.name}' "
                f"(no assembled configuration reaches it from the start); choose a target inside it. {error}",
                error.residual, error.iterations,
            ) from error


def controller_name(controller: object) -> str:
    """How an error message names a controller: its ``name``, else its function's or class's name."""
    name = getattr(controller, "name", None)
    if not isinstance(name, str):
        name = getattr(controller, "__name__", None) or type(controller).__name__
    return repr(name)


def check_controller_object(controller: object, who: str = "controller") -> None:
    """A controller object with everything simulate() calls, or a clear error.

    That is ``reset``, ``compute`` and ``advance`` methods and a ``state`` vector (1-D).

    Args:
        controller: The object to check.
        who: How the message names it.

    Raises:
        InvalidInputError: A method is missing, or the state is not a 1-D array.
    """
    missing = [name for name in ("reset", "compute", "advance") if not callable(getattr(controller, name, None))]
    if missing:
        raise InvalidInputError(
            f"{who} {controller_name(controller)} lacks {', '.join(missing)}(); a controller object has "
            "reset(robot, measurement, reference), compute(measurement, sample) -> ControlOutput, "
            "advance(output, period) and a state vector (subclass parallel_adaptive.controllers.Controller)"
        )
    state = getattr(controller, "state", None)
    if not isinstance(state, np.ndarray) or state.ndim != 1:
        raise InvalidInputError(
            f"{who} {controller_name(controller)} has state {validation.short_repr(state)}; it must be a 1-D NumPy "
            "array (np.zeros(0) without internal state)"
        )


def check_output(output: object, controller: object) -> ControlOutput:
    """What ``controller.compute`` returned, checked to be a :class:`ControlOutput`."""
    if not isinstance(output, ControlOutput):
        raise InvalidInputError(
            f"the controller {controller_name(controller)} returned {validation.short_repr(output)} from compute(); "
            "it must return a ControlOutput(tau, state_derivative, signals)"
        )
    return output


def check_torques(value: object, joints: Sequence[str], controller: object, t: float,
                  finite: bool = True) -> np.ndarray:
    """A controller's torques as a float vector, one per actuated joint, or a clear error.

    Args:
        value: What the controller returned as torques.
        joints: The robot's active joints, in the torques' order.
        controller: The controller (named in the message).
        t: Time of the sample [s].
        finite: Refuse NaN and infinite torques too.

    Raises:
        InvalidInputError: Not numbers, not one per actuated joint, or (with ``finite``) not finite.
    """
    who = f"the controller {controller_name(controller)}"
    expected = f"it must return {len(joints)} finite torques, one per actuated joint ({', '.join(joints)})"
    try:
        tau = validation.check_numbers(value, "torques")
    except InvalidInputError as error:
        raise InvalidInputError(f"{who} returned {validation.short_repr(value)} at t = {t:g} s; {expected}") from error
    if tau.shape != (len(joints),):
        raise InvalidInputError(
            f"{who} returned torques of shape {tau.shape} at t = {t:g} s ({validation.short_repr(value)}); {expected}"
        )
    if finite and not np.all(np.isfinite(tau)):
        raise InvalidInputError(f"{who} returned non-finite torques {tau.tolist()} at t = {t:g} s; {expected}")
    return tau


def check_gain(value: object, name: str) -> float:
    """A scalar gain: a finite number above zero."""
    return validation.check_positive(value, f"gain {name}")


def check_gain_matrix(value: object, size: int, name: str, allow_zero: bool = False) -> np.ndarray:
    """A gain given as a scalar, a vector (diagonal) or a matrix; symmetric PD (or PSD).

    Args:
        value: A scalar (times the identity), a vector (the diagonal) or a matrix.
        size: The matrix's size.
        name: The gain's name, for messages.
        allow_zero: Accept positive semi-definite gains (eigenvalues ≥ 0).

    Returns:
        The gain as a (size, size) matrix.

    Raises:
        InvalidInputError: Another shape, non-finite entries, or not positive
            (semi-)definite (its symmetric part's eigenvalues are tested).
    """
    expected = f"a finite scalar, a {size}-vector or a {size}x{size} matrix"
    array = validation.check_numbers(value, f"gain {name}", expected)
    if array.ndim == 0:
        array = float(array) * np.eye(size)
    elif array.ndim == 1:
        array = np.diag(array)
    if array.shape != (size, size) or not np.all(np.isfinite(array)):
        raise InvalidInputError(f"gain {name} must be {expected}, got {validation.short_repr(value)}")
    eigenvalues = np.linalg.eigvalsh(0.5 * (array + array.T))
    if (eigenvalues.min() < 0) if allow_zero else (eigenvalues.min() <= 0):
        kind = "positive semi-definite" if allow_zero else "positive definite"
        raise InvalidInputError(f"gain {name} must be {kind}, its eigenvalues are {eigenvalues}")
    return array

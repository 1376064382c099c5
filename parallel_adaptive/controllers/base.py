"""The controller interface and the machinery the adaptive laws share.

A controller maps a :class:`~parallel_adaptive.simulation.plant.Measurement` and a
:class:`~parallel_adaptive.references.ReferenceSample` to a :class:`ControlOutput`:
active torques and the time derivative of its internal state (the parameter
estimates). :func:`~parallel_adaptive.simulate` samples it with a zero-order hold
and integrates the state over each control period with :meth:`Controller.advance`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NoReturn, Protocol

import numpy as np

from .. import validation
from ..exceptions import InvalidInputError, ParallelAdaptiveError, SingularityError, UnreachableTargetError
from ..kinematics import pose
from ..kinematics.pose import PoseError
from ..linalg import inverse_with_bound
from ..references import Reference, ReferenceSample, SetPoint

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot


class MeasuredState(Protocol):
    """What a controller reads of a measurement.

    :class:`~parallel_adaptive.simulation.plant.Measurement` is one; the
    simulation comes after the controllers in the package's layers, so they name
    it by its shape instead of importing it.
    """

    @property
    def t(self) -> float:
        """Time [s]."""

    @property
    def q(self) -> np.ndarray:
        """Full configuration (nq,), Pinocchio order."""

    @property
    def v(self) -> np.ndarray:
        """Full velocity (nv,)."""

    @property
    def x(self) -> np.ndarray:
        """End-effector task coordinates (task_value_dim,), empty without an end-effector.

        For a pose task, the placement as ``(p, quaternion x, y, z, w)`` (7,).
        """

    @property
    def x_dot(self) -> np.ndarray:
        """Their rates (task_dim,); for a pose task the twist ``(ṗ, ω)`` (6,), world axes."""


@dataclass
class ControlOutput:
    """One evaluation of a control law.

    Attributes:
        tau: Active torques (n_active,), ordered as ``robot.active_joints`` [N m].
        state_derivative: Time derivative of the controller state (n_state,).
        signals: Named intermediate signals to record (e.g. ``"rho"``).
    """

    tau: np.ndarray
    state_derivative: np.ndarray
    signals: dict[str, Any] = field(default_factory=dict)


class ControllerObject(Protocol):
    """What ``simulate`` calls on a controller object (:func:`check_controller_object` checks it).

    :class:`Controller` and its subclasses are such objects, and so is any object
    with these members.
    """

    state: np.ndarray

    def reset(self, robot: ParallelRobot, measurement: MeasuredState, reference: Reference | None) -> None:
        """Prepare a run: called once, before the first sample."""

    def compute(self, measurement: MeasuredState, sample: ReferenceSample | None) -> ControlOutput:
        """The torques and state derivative at one sampling instant."""

    def advance(self, output: ControlOutput, period: float) -> None:
        """Integrate the state over one control period [s]."""


class Controller:
    """Base class: no state, ``compute`` to be provided.

    Attributes:
        name: Short name used in results and tables.
        period: Default sampling period [s] (1 kHz).
        state: Internal state vector (parameter estimates), possibly empty.
        time: Time [s] the state was last advanced to.
    """

    name = "controller"
    period = 1e-3

    def __init__(self) -> None:
        self.state = np.zeros(0)
        self.time = 0.0

    def reset(self, robot: ParallelRobot, measurement: MeasuredState, reference: Reference | None) -> None:
        """Called by simulate() before the first sample: start the clock at the measurement's time.

        Subclasses check the robot and the reference here and restore their initial state.

        Args:
            robot: The robot the run drives (the plant).
            measurement: The first measurement.
            reference: The run's reference, or None without one.
        """
        self.time = measurement.t

    def compute(self, measurement: MeasuredState, sample: ReferenceSample | None) -> ControlOutput:
        """The torques and state derivative for one measurement; to be provided by subclasses.

        Args:
            measurement: What is measured at the sampling instant.
            sample: The reference at ``measurement.t``, or None without a reference.
        """
        raise NotImplementedError

    def advance(self, output: ControlOutput, period: float) -> None:
        """Integrate the state over one control period (zero-order hold)."""
        if self.state.size:
            self.state = self.state + period * output.state_derivative
        self.time += period

    def describe(self) -> dict[str, Any]:
        """The controller's name and settings (gains), as recorded in a result's metadata."""
        return {"name": self.name}

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> NoReturn:  # pragma: no cover - convenience
        """Refuse the call ``f(t, q, v)`` of a stateless controller function, with a clear error.

        Raises:
            ParallelAdaptiveError: Always; pass the controller object to ``simulate``.
        """
        raise ParallelAdaptiveError(f"{self.name} is a stateful controller; pass it to simulate()")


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


def pose_task_error(measurement: MeasuredState, sample: ReferenceSample) -> PoseError:
    """The pose error of a measurement (its ``x`` a 7-vector, ``x_dot`` the twist) against a pose sample.

    See :func:`parallel_adaptive.kinematics.pose.pose_error`.
    """
    return pose.pose_error(pose.vector_placement(measurement.x), measurement.x_dot, sample.position,
                           sample.velocity, sample.acceleration)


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


def inverse_task_jacobian(J: np.ndarray, tolerance: float, q: ArrayLike) -> np.ndarray:
    """``J⁻¹`` of a square task Jacobian, or ``J⁺ = Jᵀ(JJᵀ)⁻¹`` of a wide one, with a clear error near a singularity.

    The guard uses ``1/‖J⁻¹‖_F``, a lower bound of σ_min(J) within a factor √n of it
    (``‖·‖_2 ≤ ‖·‖_F ≤ √n ‖·‖_2``): one inversion instead of an SVD per step, and an
    error raised at the latest when σ_min falls below the tolerance. For a wide
    ``J`` (a redundant task), the bound is ``(1/‖(JJᵀ)⁻¹‖_F)^½ ≤ σ_min(J)``.

    Args:
        J: The (estimated) task Jacobian (m, n), m ≤ n.
        tolerance: The bound below which it counts as singular.
        q: The configuration, named in the error.

    Raises:
        SingularityError: The bound is below ``tolerance`` (kind ``"task"``).
    """
    if J.shape[0] < J.shape[1]:
        gram_inverse, bound = inverse_with_bound(J.dot(J.T))
        bound = math.sqrt(bound)
        inverse = None if gram_inverse is None else J.T.dot(gram_inverse)
    else:
        inverse, bound = inverse_with_bound(J)
    if bound < tolerance:
        raise SingularityError(
            "task", bound, np.asarray(q, dtype=float), tolerance,
            reason=f"the estimated task Jacobian is singular: 1/|J^-1|_F = {bound:.3e} < {tolerance:.1e} "
            "(a lower bound of its sigma_min)",
        )
    return inverse


def solve_task_jacobian(J: np.ndarray, rhs: np.ndarray, tolerance: float, q: ArrayLike) -> np.ndarray:
    """``J⁻¹ rhs`` (or the least-squares solution) with a clear error near a singularity.

    Args:
        J: The task Jacobian (task_dim, n_active).
        rhs: The right-hand side (task_dim,).
        tolerance: σ_min(J) below which it counts as singular (an SVD).
        q: The configuration, named in the error.

    Raises:
        SingularityError: σ_min(J) is below ``tolerance`` (kind ``"task"``).
    """
    s = np.linalg.svd(J, compute_uv=False)
    sigma = float(s[-1]) if s.size else 0.0
    if sigma < tolerance:
        raise SingularityError("task", sigma, np.asarray(q, dtype=float), tolerance)
    if J.shape[0] == J.shape[1]:
        return np.linalg.solve(J, rhs)
    return np.linalg.lstsq(J, rhs, rcond=None)[0]


class Projection:
    """Box bounds on parameter estimates, applied after each integration step.

    Args:
        lower: Lower bounds (n,); -inf for none.
        upper: Upper bounds (n,); inf for none.

    Raises:
        InvalidInputError: Not two vectors of one length with ``lower <= upper``, or NaN bounds.
    """

    def __init__(self, lower: ArrayLike, upper: ArrayLike) -> None:
        self.lower = validation.check_numbers(lower, "projection lower bounds", "a vector of numbers")
        self.upper = validation.check_numbers(upper, "projection upper bounds", "a vector of numbers")
        if self.lower.ndim != 1 or self.lower.shape != self.upper.shape or np.any(self.lower > self.upper):
            raise InvalidInputError(
                f"projection bounds must be two vectors of the same length with lower <= upper, got shapes "
                f"{self.lower.shape} and {self.upper.shape}"
            )
        if np.any(np.isnan(self.lower)) or np.any(np.isnan(self.upper)):
            raise InvalidInputError("projection bounds hold NaN (use -inf or inf for an unbounded estimate)")

    @classmethod
    def around(cls, nominal: ArrayLike, relative: float, scale: float | None = None) -> Projection:
        """Bounds ``nominal ± relative · max(|nominal|, scale)``.

        ``scale`` is the typical size of the parameters (by default the median of the
        non-zero ``|nominal|``): a parameter whose nominal value is zero, such as a
        base-parameter combination that vanishes when two masses are equal, still
        gets a box of the group's size instead of none.
        """
        nominal = np.asarray(nominal, dtype=float)
        if scale is None:
            magnitudes = np.abs(nominal[nominal != 0.0])
            scale = float(np.median(magnitudes)) if magnitudes.size else 1.0
        width = relative * np.maximum(np.abs(nominal), scale)
        return cls(nominal - width, nominal + width)

    @classmethod
    def concatenate(cls, *projections: Projection) -> Projection:
        """One box for a state made of several parameter groups."""
        return cls(np.concatenate([p.lower for p in projections]), np.concatenate([p.upper for p in projections]))

    def apply(self, values: np.ndarray) -> np.ndarray:
        """``values`` clipped into the box, a new array."""
        return np.clip(values, self.lower, self.upper)

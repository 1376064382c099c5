"""The controller interface and the machinery the adaptive laws share.

A controller maps a :class:`~parallel_adaptive.simulation.plant.Measurement` and a
:class:`~parallel_adaptive.references.ReferenceSample` to a :class:`ControlOutput`:
active torques and the time derivative of its internal state (the parameter
estimates). :func:`~parallel_adaptive.simulate` samples it with a zero-order hold
and integrates the state over each control period with :meth:`Controller.advance`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import validation as kin
from ..exceptions import InvalidInputError, ParallelAdaptiveError, SingularityError, UnreachableTargetError
from ..linalg import inverse_with_bound
from ..references import SetPoint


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
    signals: dict = field(default_factory=dict)


class Controller:
    """Base class: no state, ``compute`` to be provided.

    Attributes:
        name: Short name used in results and tables.
        period: Default sampling period [s] (1 kHz).
        state: Internal state vector (parameter estimates), possibly empty.
    """

    name = "controller"
    period = 1e-3

    def __init__(self):
        self.state = np.zeros(0)
        self.time = 0.0

    def reset(self, robot, measurement, reference) -> None:
        """Called by simulate() before the first sample."""
        self.time = measurement.t

    def compute(self, measurement, sample) -> ControlOutput:
        raise NotImplementedError

    def advance(self, output: ControlOutput, period: float) -> None:
        """Integrate the state over one control period (zero-order hold)."""
        if self.state.size:
            self.state = self.state + period * output.state_derivative
        self.time += period

    def describe(self) -> dict:
        return {"name": self.name}

    def __call__(self, t, q, v):  # pragma: no cover - convenience
        raise ParallelAdaptiveError(f"{self.name} is a stateful controller; pass it to simulate()")


def check_reference(robot, reference, q, controller: str = "task-space control") -> None:
    """A task reference a controller can follow on ``robot``, starting from ``q``.

    Its dimension must be the task's, and a :class:`SetPoint` must be reachable:
    inverse kinematics from ``q`` (so in the starting assembly mode) must converge.

    Raises:
        InvalidInputError: No reference, or one of the wrong dimension.
        UnreachableTargetError: The set point lies outside the workspace.
    """
    if reference is None:
        raise InvalidInputError(f"{controller} needs a reference (SetPoint, Circle, ...)")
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
            raise UnreachableTargetError(
                f"set point {np.round(reference.target, 6).tolist()} is outside the workspace of '{robot.name}' "
                f"(no assembled configuration reaches it from the start); choose a target inside it. {error}",
                error.residual, error.iterations,
            ) from error


def controller_name(controller) -> str:
    """How an error message names a controller: its ``name``, else its function's or class's name."""
    name = getattr(controller, "name", None)
    if not isinstance(name, str):
        name = getattr(controller, "__name__", None) or type(controller).__name__
    return repr(name)


def check_controller_object(controller, who: str = "controller") -> None:
    """A controller object with everything simulate() calls: ``reset``, ``compute``,
    ``advance`` and a ``state`` vector, or a clear error."""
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
            f"{who} {controller_name(controller)} has state {kin.short_repr(state)}; it must be a 1-D NumPy "
            "array (np.zeros(0) without internal state)"
        )


def check_output(output, controller) -> ControlOutput:
    """What ``controller.compute`` returned, checked to be a :class:`ControlOutput`."""
    if not isinstance(output, ControlOutput):
        raise InvalidInputError(
            f"the controller {controller_name(controller)} returned {kin.short_repr(output)} from compute(); "
            "it must return a ControlOutput(tau, state_derivative, signals)"
        )
    return output


def check_torques(value, joints, controller, t: float, finite: bool = True) -> np.ndarray:
    """A controller's torques as a float vector, one per active joint, or a clear error.

    Args:
        value: What the controller returned as torques.
        joints: The robot's active joints, in the torques' order.
        controller: The controller (named in the message).
        t: Time of the sample [s].
        finite: Refuse NaN and infinite torques too.
    """
    who = f"the controller {controller_name(controller)}"
    expected = f"it must return {len(joints)} finite torques, one per active joint ({', '.join(joints)})"
    try:
        tau = kin.check_numbers(value, "torques")
    except InvalidInputError as error:
        raise InvalidInputError(f"{who} returned {kin.short_repr(value)} at t = {t:g} s; {expected}") from error
    if tau.shape != (len(joints),):
        raise InvalidInputError(
            f"{who} returned torques of shape {tau.shape} at t = {t:g} s ({kin.short_repr(value)}); {expected}"
        )
    if finite and not np.all(np.isfinite(tau)):
        raise InvalidInputError(f"{who} returned non-finite torques {tau.tolist()} at t = {t:g} s; {expected}")
    return tau


def check_gain(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) or value <= 0:
        raise InvalidInputError(f"gain {name} must be a positive number, got {value!r}")
    return float(value)


def check_gain_matrix(value, size: int, name: str, allow_zero: bool = False) -> np.ndarray:
    """A gain given as a scalar, a vector (diagonal) or a matrix; symmetric PD (or PSD)."""
    expected = f"a finite scalar, a {size}-vector or a {size}x{size} matrix"
    array = kin.check_numbers(value, f"gain {name}", expected)
    if array.ndim == 0:
        array = float(array) * np.eye(size)
    elif array.ndim == 1:
        array = np.diag(array)
    if array.shape != (size, size) or not np.all(np.isfinite(array)):
        raise InvalidInputError(f"gain {name} must be {expected}, got {kin.short_repr(value)}")
    eigenvalues = np.linalg.eigvalsh(0.5 * (array + array.T))
    if (eigenvalues.min() < 0) if allow_zero else (eigenvalues.min() <= 0):
        kind = "positive semi-definite" if allow_zero else "positive definite"
        raise InvalidInputError(f"gain {name} must be {kind}, its eigenvalues are {eigenvalues}")
    return array


def inverse_task_jacobian(J: np.ndarray, tolerance: float, q) -> np.ndarray:
    """``J⁻¹`` of a square task Jacobian, with a clear error near a singularity.

    The guard uses ``1/‖J⁻¹‖_F``, a lower bound of σ_min(J) within a factor √n of it
    (``‖·‖_2 ≤ ‖·‖_F ≤ √n ‖·‖_2``): one inversion instead of an SVD per step, and an
    error raised at the latest when σ_min falls below the tolerance.
    """
    inverse, bound = inverse_with_bound(J)
    if bound < tolerance:
        raise SingularityError(
            "task", bound, np.asarray(q, dtype=float), tolerance,
            reason=f"the estimated task Jacobian is singular: 1/|J^-1|_F = {bound:.3e} < {tolerance:.1e} "
            "(a lower bound of its sigma_min)",
        )
    return inverse


def solve_task_jacobian(J: np.ndarray, rhs: np.ndarray, tolerance: float, q) -> np.ndarray:
    """``J⁻¹ rhs`` (or the least-squares solution) with a clear error near a singularity."""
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
        lower: Lower bounds (n,).
        upper: Upper bounds (n,).
    """

    def __init__(self, lower, upper):
        self.lower = kin.check_numbers(lower, "projection lower bounds", "a vector of numbers")
        self.upper = kin.check_numbers(upper, "projection upper bounds", "a vector of numbers")
        if self.lower.ndim != 1 or self.lower.shape != self.upper.shape or np.any(self.lower > self.upper):
            raise InvalidInputError(
                f"projection bounds must be two vectors of the same length with lower <= upper, got shapes "
                f"{self.lower.shape} and {self.upper.shape}"
            )
        if np.any(np.isnan(self.lower)) or np.any(np.isnan(self.upper)):
            raise InvalidInputError("projection bounds hold NaN (use -inf or inf for an unbounded estimate)")

    @classmethod
    def around(cls, nominal, relative: float, scale: float | None = None) -> Projection:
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
        return np.clip(values, self.lower, self.upper)

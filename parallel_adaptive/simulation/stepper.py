"""The body of a closed-loop run's loop: the control law, sampled and held, and one plant step."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..controllers.checks import check_output, check_torques
from ..controllers.interface import Controller
from ..exceptions import ConvergenceError, SingularityError
from ..kinematics import state as ks
from ..kinematics.robot import ParallelRobot
from .checks import Reference, RunSettings, check_sample, check_state_derivative
from .plant import ClosedLoopPlant

_FLOAT = np.dtype(float)


def _finite(x: np.ndarray) -> bool:
    """Whether every entry of a short vector is finite.

    A Python loop over the entries beats two array calls at the sizes of torques and
    active velocities.
    """
    return all(map(math.isfinite, x.tolist()))


class Stepper:
    """Steps a run: the controller at its sampling instants (zero-order hold), then the plant.

    Measures the initial state and resets a controller object on construction.

    Args:
        robot: The true mechanism.
        controller: A callable ``f(t, q, v) -> τ_active`` or a controller object,
            checked (see ``simulate``).
        reference: The task reference, or None.
        plant: The plant of the robot, at the run's initial state.
        settings: The run's checked settings.

    Attributes:
        step: Plant steps done; the time is ``step * settings.dt`` [s].
        v_active: Active velocity (n_active,) at this step.
        measurement: The true state at this step.
        tau: Torques (n_actuators,) [N·m or N] applied from the last sampling instant on,
            saturated at the torque limit.
        sample: The reference sample of the last sampling instant, None without a reference.
        output: The last output of a controller object, None for a callable.
        estimates: A controller object's state (n_state,) before its last
            ``compute``, None for a callable.
    """

    __slots__ = ("robot", "controller", "reference", "plant", "settings", "step", "v_active", "measurement",
                 "orientation", "tau", "sample", "output", "estimates", "_torque_shape")

    def __init__(self, robot: ParallelRobot, controller: Controller | Callable, reference: Reference | None,
                 plant: ClosedLoopPlant, settings: RunSettings):
        self.robot, self.controller, self.reference, self.plant, self.settings = (
            robot, controller, reference, plant, settings)
        self.step = 0
        self.v_active = settings.v_active0
        self.measurement = plant.measure(0.0, settings.q0, self.v_active)
        self.orientation = plant.measured.orientation  # the sign of det(A_p) the run must keep
        if settings.stateful:
            controller.reset(robot, self.measurement, reference)
            check_period = getattr(controller, "check_period", None)
            if callable(check_period):  # warns when the sampled loop is near instability
                check_period(settings.control_period)
        self.tau = np.zeros(robot.n_actuators)
        self.sample = self.output = self.estimates = None
        self._torque_shape = (robot.n_actuators,)

    @property
    def t(self) -> float:
        """The time of this step [s]."""
        return self.step * self.settings.dt

    def control(self) -> None:
        """Sample the control law at this step: new torques, held until the next sampling instant.

        The controller sees the measurement with the sensor noise. Its first output
        (and the first reference sample) is checked in full, and any later torques
        that are not a float vector (n_actuators,).

        Raises:
            InvalidInputError: The reference sample or the controller's output is not
                what it must be, naming which.
        """
        step, settings, controller = self.step, self.settings, self.controller
        t = step * settings.dt
        sample_reference = settings.sample_reference
        sample = sample_reference(t) if sample_reference is not None else None
        if step == 0 and sample is not None:
            check_sample(sample, self.robot, self.reference)
        noise = settings.noise
        seen = noise(self.measurement) if noise is not None else self.measurement
        if settings.stateful:
            self.estimates = controller.state.copy()
            output = check_output(controller.compute(seen, sample), controller)
            tau = output.tau
        else:
            tau = controller(t, seen.q, seen.v)
        # the full check on the first call, and whenever tau is not a float vector of the right size
        if step == 0 or type(tau) is not np.ndarray or tau.dtype != _FLOAT or tau.shape != self._torque_shape:
            tau = check_torques(tau, self.robot.actuated_joints, controller, t, finite=step == 0)
        if settings.stateful:
            if step == 0:
                check_state_derivative(output, controller)
            controller.advance(output, settings.control_period)
            self.output = output
        limit = settings.limit
        if limit is not None:
            tau = np.clip(tau, -limit, limit)
        self.tau, self.sample = tau, sample

    def advance(self) -> str | None:
        """One plant step under the held torques, then the measurement of the new state.

        Returns:
            None, or why the run diverged (a non-finite torque or velocity); the
            step is not taken then.

        Raises:
            SingularityError: σ_min(A_p) is below the robot's tolerance, or det(A_p)
                changed sign during the step (the assembly mode was lost).
            ConvergenceError: The passive coordinates could not be solved.
        """
        step, dt, plant, tau, measurement = self.step, self.settings.dt, self.plant, self.tau, self.measurement
        if not _finite(tau):
            return f"non-finite torque at t = {step * dt:.4f} s: {tau}"
        integrator = self.settings.integrator
        if integrator == "rk4":
            q, v_active = plant.step_projected(measurement.q, self.v_active, tau, dt, v=measurement.v)
        elif integrator == "rk4-reduced":
            q, v_active = plant.step(measurement.q, self.v_active, tau, dt)
        else:
            q, v_active = plant.step_solve_ivp(measurement.q, self.v_active, tau, dt)
        if not _finite(v_active):
            return f"non-finite velocity at t = {(step + 1) * dt:.4f} s"
        self.step = step = step + 1
        self.v_active = v_active
        self.measurement = plant.measure(step * dt, q, v_active)
        if plant.measured.orientation != self.orientation:
            # det(A_p) changed sign: the step went through a parallel singularity,
            # where the closed-loop model (and the real mechanism's control) breaks down
            raise self.orientation_error(q)
        return None

    def orientation_error(self, q: np.ndarray) -> SingularityError:
        """The error of a step into ``q`` (this step's, measured) across which det(A_p) changed sign."""
        robot = self.robot
        sigma_min = ks.passive_sigma_min(robot, self.plant.measured)
        return SingularityError(
            "parallel", sigma_min, q, robot.singularity_tolerance,
            reason=f"det(A_p) changed sign during the step before t = {self.step * self.settings.dt:.4f} s, the "
            f"assembly mode was lost (sigma_min(A_p) = {sigma_min:.3e} after it)",
        )

    def stopped_by(self, error: Exception) -> tuple[str, str]:
        """The status and message of a run that the error stopped at this step.

        Args:
            error: A SingularityError, a ConvergenceError (a failed assembly), or a
                ``numpy.linalg.LinAlgError`` or ``FloatingPointError`` (divergence).
        """
        t = self.step * self.settings.dt
        if isinstance(error, SingularityError):
            return "singularity", f"t = {t:.4f} s: {error}"
        if isinstance(error, ConvergenceError):
            margin = ks.singularity_margins(self.robot, self.plant.data, self.measurement.q).parallel
            return "assembly_failed", (
                f"t = {t:.4f} s: {error}; sigma_min(A_p) at the last assembled state = {margin:.3e}"
            )
        return "diverged", f"t = {t:.4f} s: {error}"

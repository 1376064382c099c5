"""The checks of ``simulate``'s arguments, before any work: one :class:`RunSettings` out.

Every argument is checked in a fixed order, so that of several wrong arguments the
same one is always named: the times, the integrator, the options, the controller
and its period, the initial state (assembled by the plant), the reference, the
sensor noise, the torque limit and the file to stream to. The first reference
sample and the controller's first output are checked at the first step
(:func:`check_sample`, :func:`check_state_derivative`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import pinocchio as pin

from .. import validation as kin
from ..controllers.checks import check_controller_object, controller_name
from ..controllers.interface import Controller, ControlOutput
from ..exceptions import InvalidInputError
from ..files import check_output_file
from ..kinematics.robot import ParallelRobot
from ..references import ReferenceSample
from .plant import ClosedLoopPlant, Measurement
from .results import result_path

INTEGRATORS = ("rk4", "rk4-reduced", "solve_ivp")


class Reference(Protocol):
    """A task reference, such as :class:`~parallel_adaptive.references.SetPoint`."""

    def evaluate(self, t: float) -> ReferenceSample:
        """The desired task position, velocity and acceleration (task_dim,) each, at time t [s]."""


@dataclass(frozen=True)
class RunSettings:
    """The checked settings of one run of ``simulate``.

    Attributes:
        n_steps: Plant steps of the run.
        dt: Plant step [s].
        integrator: ``"rk4"``, ``"rk4-reduced"`` or ``"solve_ivp"``.
        stateful: Whether the controller is an object (``compute``) rather than a
            callable ``f(t, q, v)``.
        control_period: Sampling period of the control law [s].
        hold: Plant steps that one torque is held for (zero-order hold).
        record_every: One plant step recorded in this many.
        record_energy: Whether the total mechanical energy is recorded.
        progress: Whether a progress bar is shown.
        q0: Assembled initial configuration (nq,).
        v_active0: Initial active velocity (n_active,).
        sample_reference: ``reference.evaluate(t) -> ReferenceSample``, None without a reference.
        noise: Adds the sensor noise to a :class:`Measurement`, None without noise.
        limit: Symmetric torque limit per actuator (n_active,) [N·m or N], or None.
        stream_to: The ``.npz`` file the run streams to, or None.
        parts: The folder of the streamed samples (``<stream_to>.parts``), or None.
        on_sample: Called as ``on_sample(measurement, reference_sample)`` at every
            recorded sample, or None.
    """

    n_steps: int
    dt: float
    integrator: str
    stateful: bool
    control_period: float
    hold: int
    record_every: int
    record_energy: bool
    progress: bool
    q0: np.ndarray
    v_active0: np.ndarray
    sample_reference: Callable[[float], ReferenceSample] | None
    noise: Callable[[Measurement], Measurement] | None
    limit: np.ndarray | None
    stream_to: Path | None
    parts: Path | None
    on_sample: Callable[[Measurement, ReferenceSample | None], object] | None


def check_run(robot: ParallelRobot, controller: Controller | Callable, reference: Reference | None,
              duration: float, dt: float, q_active0: np.ndarray | None, v_active0: np.ndarray | None,
              q0: np.ndarray | None, integrator: str, control_period: float | None, record_every: int,
              progress: bool | None, record_energy: bool, sensor_noise: dict | None,
              torque_limit: float | np.ndarray | None, seed: int | None, stream_to: str | os.PathLike | None,
              on_sample: Callable | None) -> tuple[RunSettings, ClosedLoopPlant]:
    """Check the arguments of ``simulate`` (see there) and assemble the initial state.

    Returns:
        The run's settings, and the plant that assembled its initial state.

    Raises:
        InvalidInputError: An argument is of the wrong type, shape or value; the
            message names it.
        OutputError: ``stream_to`` cannot be written.
        ConvergenceError, SingularityError: The initial state cannot be assembled.
    """
    n_steps = _check_steps(duration, dt)
    if not isinstance(integrator, str) or integrator not in INTEGRATORS:
        raise InvalidInputError(f"integrator must be 'rk4', 'rk4-reduced' or 'solve_ivp', got {integrator!r}")
    _check_options(robot, record_every, progress, record_energy, seed, stream_to, on_sample)
    stateful = _check_controller(controller)
    control_period, hold = _check_control_period(controller, control_period, dt, stateful)
    plant = ClosedLoopPlant(robot)
    q, v_active = _initial_state(plant, q_active0, v_active0, q0)
    sample_reference = _reference_sampler(reference, robot)
    noise = _noise_model(sensor_noise, robot, seed)
    limit = _check_torque_limit(torque_limit, robot)
    parts = None
    if stream_to is not None:
        stream_to = check_output_file(result_path(stream_to, "stream_to"), "stream_to")
        parts = stream_to.with_name(stream_to.name + ".parts")
    settings = RunSettings(
        n_steps=n_steps, dt=dt, integrator=integrator, stateful=stateful, control_period=control_period, hold=hold,
        record_every=record_every, record_energy=record_energy,
        progress=progress if progress is not None else n_steps >= 10_000, q0=q, v_active0=v_active,
        sample_reference=sample_reference, noise=noise, limit=limit, stream_to=stream_to, parts=parts,
        on_sample=on_sample,
    )
    return settings, plant


def _initial_state(plant, q_active0, v_active0, q0):
    """The assembled initial configuration and the initial active velocity."""
    robot = plant.robot
    q = robot.default_configuration()
    if q0 is not None:
        if q_active0 is not None:
            raise InvalidInputError("give q_active0 or q0, not both")
        q0 = kin.check_configuration(robot, q0)
        q = plant.assemble(q0[robot.idx_q_active], q0)
    elif q_active0 is not None:
        q = plant.assemble(kin.check_vector(q_active0, robot.n_active, "q_active0"), q)
    v_active = np.zeros(robot.n_active) if v_active0 is None else kin.check_vector(
        v_active0, robot.n_active, "v_active0"
    ).copy()
    return q, v_active


def _noise_model(spec, robot, seed):
    """A function that adds white noise to a Measurement, or None."""
    if spec is None:
        return None
    if not isinstance(spec, dict) or set(spec) - {"q", "v", "x", "x_dot"}:
        raise InvalidInputError(
            f"sensor_noise must be None or a dict mapping some of q, v, x, x_dot to standard deviations, "
            f"got {kin.short_repr(spec)}"
        )
    for name, sigma in spec.items():
        if isinstance(sigma, bool) or not (isinstance(sigma, int | float) and math.isfinite(sigma) and sigma >= 0):
            raise InvalidInputError(f"sensor_noise['{name}'] must be a non-negative number, got {sigma!r}")
    if not spec:
        return None
    return SensorNoise(spec, robot, seed)


class SensorNoise:
    """White measurement noise: ``noise(measurement)`` is the measurement the controller sees.

    Each call draws, in this order, the noise of ``q`` (nv components in the tangent
    space, applied with ``pin.integrate``), ``v``, ``x`` and ``x_dot``, for those with a
    standard deviation; :meth:`block` draws the same values for many calls at once.

    Args:
        spec: Standard deviations by signal name.
        robot: The simulated robot.
        seed: Seed of the generator.
    """

    NAMES = ("q", "v", "x", "x_dot")

    def __init__(self, spec: dict, robot: ParallelRobot, seed: int | None) -> None:
        self.spec = {name: float(spec[name]) for name in self.NAMES if spec.get(name, 0.0)}
        self.rng = np.random.default_rng(seed)
        self.model = robot.model
        self.sizes = {"q": robot.nv, "v": robot.nv, "x": robot.task_value_dim, "x_dot": robot.task_dim}

    def __call__(self, measurement: Measurement) -> Measurement:
        """The measurement with this call's noise (a new one)."""
        noisy = {name: getattr(measurement, name) for name in self.NAMES}
        for name, sigma in self.spec.items():
            value = noisy[name]
            if name == "q":  # on the configuration manifold: a ball joint's quaternion stays a unit one
                noisy[name] = pin.integrate(self.model, value, sigma * self.rng.standard_normal(self.model.nv))
            else:
                noisy[name] = value + sigma * self.rng.standard_normal(value.shape)
        return Measurement(measurement.t, noisy["q"], noisy["v"], noisy["x"], noisy["x_dot"])

    def block(self, count: int) -> dict[str, np.ndarray]:
        """The noise of the next ``count`` calls at once, the values the calls would draw.

        Returns:
            (count, size) arrays by signal name, the standard deviations applied (for
            ``q``, the tangent noise).
        """
        sizes = [self.sizes[name] for name in self.spec]
        draws = self.rng.standard_normal((count, sum(sizes)))
        edges = np.cumsum([0, *sizes])
        return {name: sigma * draws[:, a:b]
                for (name, sigma), a, b in zip(self.spec.items(), edges[:-1], edges[1:], strict=True)}


def _check_steps(duration, dt) -> int:
    """The number of plant steps of a run, or a clear error for bad times."""
    for name, value in (("duration", duration), ("dt", dt)):
        if isinstance(value, bool) or not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise InvalidInputError(f"{name} must be a positive number, got {value!r}")
    if dt > duration:
        raise InvalidInputError(
            f"dt ({dt} s) is longer than the duration ({duration} s): the run would take no step; "
            "give a dt of at most the duration"
        )
    steps = duration / dt
    n_steps = round(steps)
    if abs(steps - n_steps) > 1e-6 * max(1.0, steps):
        raise InvalidInputError(
            f"duration ({duration} s) is not a whole number of steps dt ({dt} s): {steps:.6g} steps; "
            f"give a duration of {n_steps * dt:.10g} s or {(n_steps + (1 if steps > n_steps else -1)) * dt:.10g} s"
        )
    return n_steps


def _check_control_period(controller, control_period, dt: float, stateful: bool) -> tuple[float, int]:
    """The control period [s] and the plant steps it holds a torque for."""
    if control_period is None:
        if not stateful:
            return dt, 1
        period = getattr(controller, "period", dt)
        if isinstance(period, bool) or not (isinstance(period, int | float) and math.isfinite(period) and period > 0):
            raise InvalidInputError(
                f"the controller {controller_name(controller)} has period {kin.short_repr(period)}; "
                "it must be a positive number of seconds"
            )
        if period <= dt:
            return dt, 1  # sampled at every step
        hold = period / dt
        if abs(hold - round(hold)) > 1e-9 * hold:
            raise InvalidInputError(
                f"the period of the controller {controller_name(controller)} ({period} s) is not a whole number "
                f"of steps dt ({dt} s); pass control_period, a multiple of dt"
            )
        return dt * round(hold), round(hold)
    if isinstance(control_period, bool) or not isinstance(control_period, int | float):
        raise InvalidInputError(f"control_period must be None or a number of seconds, got {control_period!r}")
    hold = control_period / dt
    if not (math.isfinite(hold) and control_period > 0 and abs(hold - round(hold)) < 1e-9 and round(hold) >= 1):
        raise InvalidInputError(f"control_period ({control_period}) must be a positive multiple of dt ({dt})")
    return control_period, int(round(hold))


def _check_torque_limit(torque_limit, robot) -> np.ndarray | None:
    """The symmetric torque limit per actuator (n_actuators,), or None."""
    if torque_limit is None:
        return None
    n, joints = robot.n_actuators, ", ".join(robot.actuated_joints)
    expected = f"a positive number, or {n} of them (one per actuated joint: {joints})"
    limit = kin.check_numbers(torque_limit, "torque_limit", expected)
    if limit.ndim == 0:
        limit = np.full(n, float(limit))
    if limit.shape != (n,):
        raise InvalidInputError(f"torque_limit must be {expected}, got shape {limit.shape}")
    if not np.all(limit > 0):  # NaN fails too; inf is no limit
        raise InvalidInputError(f"torque_limit must be {expected}, got {limit.tolist()}")
    return limit


def _check_controller(controller) -> bool:
    """Whether the controller is an object (``compute``) rather than a callable ``f(t, q, v)``."""
    if hasattr(controller, "compute"):
        check_controller_object(controller)
        return True
    if not callable(controller):
        raise InvalidInputError(
            f"controller must be callable f(t, q, v) or have compute(), got {kin.short_repr(controller)}"
        )
    return False


def _check_options(robot, record_every, progress, record_energy, seed, stream_to, on_sample) -> None:
    """The simulate() arguments that are not times, arrays or callables of the loop."""
    if not isinstance(robot, ParallelRobot):
        raise InvalidInputError(f"robot must be a ParallelRobot (load_robot(...)), got {kin.short_repr(robot)}")
    if isinstance(record_every, bool) or not isinstance(record_every, int) or record_every < 1:
        raise InvalidInputError(f"record_every must be a positive integer, got {record_every!r}")
    for name, value in (("progress", progress), ("record_energy", record_energy)):
        if not (isinstance(value, bool) or (value is None and name == "progress")):
            raise InvalidInputError(f"{name} must be True or False, got {value!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0):
        raise InvalidInputError(f"seed must be None or a non-negative integer, got {seed!r}")
    if stream_to is not None and not isinstance(stream_to, str | os.PathLike):
        raise InvalidInputError(f"stream_to must be None or a file path, got {kin.short_repr(stream_to)}")
    if on_sample is not None and not callable(on_sample):
        raise InvalidInputError(
            f"on_sample must be None or callable as on_sample(measurement, reference_sample), got "
            f"{kin.short_repr(on_sample)}"
        )


def check_sample(sample: ReferenceSample, robot: ParallelRobot, reference: Reference) -> ReferenceSample:
    """The reference's first sample: a ReferenceSample of the robot's task coordinates.

    Args:
        sample: What ``reference.evaluate(0.0)`` returned.
        robot: The simulated robot.
        reference: The reference, for the message.

    Returns:
        The sample, whose position, velocity and acceleration are each task_dim
        finite numbers.

    Raises:
        InvalidInputError: It is not, naming the reference.
    """
    who = f"the reference {kin.short_repr(reference)}"
    if not all(hasattr(sample, name) for name in ("position", "velocity", "acceleration")):
        raise InvalidInputError(
            f"{who} returned {kin.short_repr(sample)} from evaluate(0.0); it must return a "
            "ReferenceSample(position, velocity, acceleration)"
        )
    coordinates = f"{robot.task_dim} finite task coordinates of '{robot.name}' ({', '.join(robot.task_coordinates)})"
    names = ("position", "velocity", "acceleration")
    if robot.pose_task:
        if not isinstance(sample.position, pin.SE3):
            raise InvalidInputError(
                f"{who} gives the position {kin.short_repr(sample.position)} at t = 0 s; the task of "
                f"'{robot.name}' is the full pose, so it must be a pin.SE3 placement"
            )
        kin.check_placement(sample.position, "the position", f"{who} at t = 0 s")
        coordinates = "6 finite numbers, the twist (linear, angular) or its rate in world axes of the pose task"
        names = ("velocity", "acceleration")
    elif isinstance(sample.position, pin.SE3):
        raise InvalidInputError(
            f"{who} gives a pin.SE3 position at t = 0 s, but the task of '{robot.name}' is the vector "
            f"({', '.join(robot.task_coordinates)}); it must be {coordinates}, or declare 'task: [pose]' in the "
            "sidecar for a full-pose task"
        )
    for name in names:
        value = getattr(sample, name)
        try:
            kin.check_vector(value, robot.task_dim, name)
        except InvalidInputError as error:
            raise InvalidInputError(
                f"{who} gives the {name} {kin.short_repr(value)} at t = 0 s; it must be {coordinates}"
            ) from error
    return sample


def check_state_derivative(output: ControlOutput, controller: Controller) -> None:
    """Check the first state derivative of a controller object: one number per state entry.

    Args:
        output: The controller's first output; its ``state_derivative`` is replaced
            by the checked float vector (n_state,).
        controller: The controller object.

    Raises:
        InvalidInputError: The derivative is not one finite number per entry of
            ``controller.state``, naming the controller.
    """
    state = controller.state
    if state.size == 0 and output.state_derivative is None:
        return
    try:
        derivative = kin.check_vector(output.state_derivative, state.size, "state_derivative")
    except InvalidInputError as error:
        raise InvalidInputError(
            f"the controller {controller_name(controller)} returned the state derivative "
            f"{kin.short_repr(output.state_derivative)}; it must be {state.size} finite numbers, one per entry "
            f"of its state ({error})"
        ) from error
    output.state_derivative = derivative


def _reference_sampler(reference, robot):
    """``reference.evaluate`` (None without a reference), checked once before a run."""
    if reference is None:
        return None
    if robot.task_dim == 0:
        raise InvalidInputError(
            f"robot '{robot.name}' has no task coordinates (no end_effector in its sidecar) for the reference "
            "to set; pass reference=None"
        )
    if hasattr(reference, "evaluate"):
        return reference.evaluate
    raise InvalidInputError(
        f"reference must have an evaluate(t) method returning a ReferenceSample, got {type(reference).__name__}"
    )

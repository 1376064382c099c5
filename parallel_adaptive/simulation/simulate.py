"""``simulate``: integrate a robot under a controller's torques, and record the run.

The plant is :class:`~parallel_adaptive.simulation.plant.ClosedLoopPlant`. The
default integrator is fixed-step RK4; ``integrator="solve_ivp"`` uses scipy's
adaptive integrators over each step instead.
"""

from __future__ import annotations

import math
import os
import shutil
import sys
from pathlib import Path

import numpy as np

from .. import validation as kin
from ..controllers.base import check_controller_object, check_output, check_torques, controller_name
from ..exceptions import ConvergenceError, InvalidInputError, SingularityError
from ..files import check_output_file
from ..kinematics import state as ks
from ..kinematics.robot import ParallelRobot
from .plant import ClosedLoopPlant, Measurement
from .results import SimulationResult, load_result, pack_interrupted, pack_streamed

_FLOAT = np.dtype(float)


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
    rng = np.random.default_rng(seed)

    def add(measurement):
        noisy = {}
        for name in ("q", "v", "x", "x_dot"):
            value = getattr(measurement, name)
            sigma = spec.get(name, 0.0)
            noisy[name] = value + sigma * rng.standard_normal(value.shape) if sigma else value
        return Measurement(measurement.t, noisy["q"], noisy["v"], noisy["x"], noisy["x_dot"])

    return add


def _finite(x: np.ndarray) -> bool:
    """Whether every entry of a short vector is finite (a Python loop over the
    entries beats two array calls at the sizes of torques and active velocities)."""
    return all(map(math.isfinite, x.tolist()))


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
    """The symmetric torque limit per actuator (n_active,), or None."""
    if torque_limit is None:
        return None
    n, joints = robot.n_active, ", ".join(robot.active_joints)
    expected = f"a positive number, or {n} of them (one per active joint: {joints})"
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


def _check_sample(sample, robot, reference):
    """The reference's first sample: a ReferenceSample of the robot's task coordinates."""
    who = f"the reference {kin.short_repr(reference)}"
    if not all(hasattr(sample, name) for name in ("position", "velocity", "acceleration")):
        raise InvalidInputError(
            f"{who} returned {kin.short_repr(sample)} from evaluate(0.0); it must return a "
            "ReferenceSample(position, velocity, acceleration)"
        )
    coordinates = f"{robot.task_dim} finite task coordinates of '{robot.name}' ({', '.join(robot.task_coordinates)})"
    for name in ("position", "velocity", "acceleration"):
        value = getattr(sample, name)
        try:
            kin.check_vector(value, robot.task_dim, name)
        except InvalidInputError as error:
            raise InvalidInputError(
                f"{who} gives the {name} {kin.short_repr(value)} at t = 0 s; it must be {coordinates}"
            ) from error
    return sample


def _check_state_derivative(output, controller) -> None:
    """The first state derivative of a controller object: one number per state entry."""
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


def simulate(
    robot,
    controller,
    reference=None,
    duration: float = 5.0,
    dt: float = 1e-3,
    q_active0=None,
    v_active0=None,
    q0=None,
    integrator: str = "rk4",
    control_period: float | None = None,
    record_every: int = 1,
    progress: bool | None = None,
    record_energy: bool = False,
    sensor_noise: dict | None = None,
    torque_limit=None,
    seed: int | None = None,
    stream_to: str | None = None,
    on_sample=None,
) -> SimulationResult:
    """Integrate the closed-loop robot under the torques of a controller.

    Args:
        robot: The true mechanism.
        controller: A callable ``f(t, q, v) -> τ_active`` (full coordinates in,
            torques ordered as ``robot.active_joints`` out), or a controller object
            with ``reset(robot, measurement, reference)`` and
            ``compute(measurement, reference_sample) -> ControlOutput``.
        reference: Optional task reference with ``evaluate(t)``; recorded as
            ``x_desired`` and passed to controller objects.
        duration: Simulated time [s], a whole number of steps ``dt``.
        dt: Plant integration step [s], at most ``duration``.
        q_active0: Initial active coordinates; the default configuration if None.
        v_active0: Initial active velocity; rest if None.
        q0: Initial full configuration (assembled), instead of ``q_active0``: it
            fixes the assembly mode to start in.
        integrator: ``"rk4"``: fixed-step RK4 on the tree with Pinocchio's constrained
            dynamics, passive coordinates re-solved after every step (the default);
            ``"rk4-reduced"``: RK4 on the active coordinates with the reduced
            dynamics, passive coordinates re-solved at every stage (the
            straightforward path); ``"solve_ivp"``: scipy's DOP853 over each step.
        control_period: Sampling period of the control law [s] with zero-order hold,
            a whole multiple of ``dt``. If None: ``dt`` for a callable controller;
            for a controller object its ``period`` attribute (1 ms for the
            library's controllers), which must then be a whole multiple of ``dt``,
            or ``dt`` when the period is shorter than ``dt`` (sampled at every step).
        record_every: Record one plant step in this many.
        progress: Show a progress bar; by default only for runs of 10 000 steps or more.
        record_energy: Record the total mechanical energy [J] in ``result.energy``.
        sensor_noise: Standard deviations of white measurement noise seen by the
            controller, by signal: ``{"q": 1e-4, "v": 1e-3, "x": 1e-5, "x_dot": 1e-4}``.
            The recorded states are the true ones.
        torque_limit: Symmetric torque saturation [N m], scalar or per actuator.
        seed: Seed of the noise generator.
        stream_to: Path of an ``.npz`` file: the samples are written as the run goes
            to memory-mapped files in ``<stream_to>.parts/`` (so a long run does not
            hold them in memory), then packed into the ``.npz`` (atomically) and the
            parts removed. The returned result is read back from that file. When the
            run raises (Ctrl-C, a controller's error), the samples recorded until
            then are packed the same way, as a complete result of status
            ``"interrupted"`` whose message names the error, the parts are removed,
            and the error is raised with a note saying where the samples are. Only
            when that file cannot be written do the parts stay (as ``.npy`` files).
        on_sample: Called as ``on_sample(measurement, reference_sample)`` at every
            recorded sample (a live view, a logger); ``reference_sample`` is None
            without a reference.

    Returns:
        The recorded run. A run that meets a singularity, a failed assembly or a NaN
        stops cleanly: ``result.status`` says why and every sample up to then is kept.

    Raises:
        InvalidInputError: An argument is of the wrong type, shape or value, or the
            controller's first torques (or any later ones that are not a float
            vector of ``n_active``) are not ``n_active`` finite numbers; the
            message names the argument or the controller.
    """
    n_steps = _check_steps(duration, dt)
    if not isinstance(integrator, str) or integrator not in ("rk4", "rk4-reduced", "solve_ivp"):
        raise InvalidInputError(f"integrator must be 'rk4', 'rk4-reduced' or 'solve_ivp', got {integrator!r}")
    _check_options(robot, record_every, progress, record_energy, seed, stream_to, on_sample)
    stateful = _check_controller(controller)
    control_period, hold = _check_control_period(controller, control_period, dt, stateful)

    plant = ClosedLoopPlant(robot)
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

    evaluate_reference = _reference_sampler(reference, robot)
    noise = _noise_model(sensor_noise, robot, seed)
    limit = _check_torque_limit(torque_limit, robot)
    torque_shape = (robot.n_active,)
    parts = None
    if stream_to is not None:
        stream_to = check_output_file(Path(stream_to).with_suffix(".npz"), "stream_to")
        parts = stream_to.with_name(stream_to.name + ".parts")
    measurement = plant.measure(0.0, q, v_active)
    orientation = plant.measured.orientation
    if stateful:
        controller.reset(robot, measurement, reference)
    result = SimulationResult.allocate(
        robot, n_records=n_steps // record_every + 1, with_reference=reference is not None,
        controller=controller, dt=dt, control_period=control_period, energy=record_energy, directory=parts,
    )
    output = None
    tau = np.zeros(robot.n_active)
    show = progress if progress is not None else n_steps >= 10_000
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=n_steps, desc=f"simulate {robot.name}", unit="step", file=sys.stderr, mininterval=0.5)
    status, message = "completed", ""
    step = 0
    try:
        while True:
            t = step * dt
            if step % hold == 0 or step == n_steps:
                sample = evaluate_reference(t) if evaluate_reference is not None else None
                if step == 0 and sample is not None:
                    _check_sample(sample, robot, reference)
                seen = noise(measurement) if noise is not None else measurement
                if stateful:
                    record_state = controller.state.copy()
                    output = check_output(controller.compute(seen, sample), controller)
                    tau = output.tau
                else:
                    tau = controller(t, seen.q, seen.v)
                # the full check on the first call, and whenever tau is not a float vector of the right size
                if step == 0 or type(tau) is not np.ndarray or tau.dtype != _FLOAT or tau.shape != torque_shape:
                    tau = check_torques(tau, robot.active_joints, controller, t, finite=step == 0)
                if stateful:
                    if step == 0:
                        _check_state_derivative(output, controller)
                    controller.advance(output, control_period)
                if limit is not None:
                    tau = np.clip(tau, -limit, limit)
            if step % record_every == 0:
                result.record(measurement, tau, sample if reference is not None else None,
                              record_state if stateful else None,
                              plant.energy(measurement.q, measurement.v) if record_energy else None,
                              output.signals if output is not None else None)
                if on_sample is not None:
                    on_sample(measurement, sample if reference is not None else None)
            if step == n_steps:
                break
            if not _finite(tau):
                status, message = "diverged", f"non-finite torque at t = {t:.4f} s: {tau}"
                break
            if integrator == "rk4":
                q, v_active = plant.step_projected(measurement.q, v_active, tau, dt, v=measurement.v)
            elif integrator == "rk4-reduced":
                q, v_active = plant.step(measurement.q, v_active, tau, dt)
            else:
                q, v_active = plant.step_solve_ivp(measurement.q, v_active, tau, dt)
            if not _finite(v_active):
                status, message = "diverged", f"non-finite velocity at t = {(step + 1) * dt:.4f} s"
                break
            step += 1
            measurement = plant.measure(step * dt, q, v_active)
            if plant.measured.orientation != orientation:
                # det(A_p) changed sign: the step went through a parallel singularity,
                # where the closed-loop model (and the real mechanism's control) breaks down
                sigma_min = ks.passive_sigma_min(robot, plant.measured)
                raise SingularityError(
                    "parallel", sigma_min, q, robot.singularity_tolerance,
                    reason=f"det(A_p) changed sign during the step before t = {step * dt:.4f} s, the assembly "
                    f"mode was lost (sigma_min(A_p) = {sigma_min:.3e} after it)",
                )
            if bar is not None:
                bar.update(1)
    except SingularityError as error:
        status, message = "singularity", f"t = {step * dt:.4f} s: {error}"
    except ConvergenceError as error:
        margin = ks.singularity_margins(robot, plant.data, measurement.q).parallel
        status, message = "assembly_failed", (
            f"t = {step * dt:.4f} s: {error}; sigma_min(A_p) at the last assembled state = {margin:.3e}"
        )
    except (np.linalg.LinAlgError, FloatingPointError) as error:
        status, message = "diverged", f"t = {step * dt:.4f} s: {error}"
    except BaseException as error:
        if parts is not None:
            pack_interrupted(result, stream_to, parts, step * dt, error)
        raise
    finally:
        if bar is not None:
            bar.close()
    result = result.finish(status, message)
    if parts is None:
        return result
    path = pack_streamed(result, stream_to, parts)
    del result  # close the memory maps before removing their files
    shutil.rmtree(parts, ignore_errors=True)
    return load_result(path)


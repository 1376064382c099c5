"""A whole run in C++: the compiled law and the default plant, without returning to Python per step.

``simulate`` takes this loop (:class:`~parallel_adaptive.native` ``ClosedLoopRun``) when
every part of the run is compiled: a controller whose reset made a compiled law
(:class:`~parallel_adaptive.controllers.compiled.CompiledLaw`), perhaps with an actuator
fault and a filtered task velocity, the default plant with its compiled step, and no
energy or streamed result to record. The loop calls ``on_sample`` at every recorded
sample, as the Python loop does (with the reference sampled again at the last control
instant). The sensor noise is drawn beforehand, the same values as the Python loop
draws. The reference is sampled beforehand at the control instants, into three arrays;
the result takes the loop's records as its arrays. The run's result, status and message are those of
the Python loop (:mod:`.stepper`), which remains the loop of every other run.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .. import native
from ..controllers.faults import ActuatorFault
from ..controllers.measurement import FilteredTaskVelocity
from ..exceptions import SingularityError
from ..kinematics import assembly
from ..kinematics.pose import placement_vector
from ..kinematics.robot import ParallelRobot
from .checks import RunSettings, check_sample
from .plant import Measurement
from .recorder import Recorder
from .stepper import Stepper

#: the codes of the task coordinates in the compiled measurement (src/run.hpp; none for a pose)
_TASK_CODES = {"x": 0, "y": 1, "z": 2, "roll": 3, "pitch": 4, "yaw": 5}
#: RunStatus of src/run.hpp
(COMPLETED, LAW_FAILED, PARALLEL_SINGULAR, ORIENTATION_LOST, NOT_CONVERGED, TORQUE_NOT_FINITE,
 VELOCITY_NOT_FINITE) = range(7)


def _law_controller(controller):
    """``(controller, fault, filter)``: the controller whose compiled law runs, and its wrappers.

    The actuator fault and the velocity filter around it are None when absent; a fault
    goes outside a filter, as campaigns wrap them.
    """
    fault = velocity_filter = None
    if isinstance(controller, ActuatorFault):
        fault, controller = controller, controller.controller
    if isinstance(controller, FilteredTaskVelocity):
        velocity_filter, controller = controller, controller.controller
    return controller, fault, velocity_filter


def compiled_loop(robot: ParallelRobot, stepper: Stepper, settings: RunSettings):
    """The compiled loop of this run, or None when some part of it must run in Python."""
    controller, _, _ = _law_controller(stepper.controller)
    law = getattr(controller, "law", None)
    plant = stepper.plant
    if (law is None or settings.integrator != "rk4" or plant.compiled is None or settings.record_energy
            or settings.parts is not None or settings.sample_reference is None):
        return None
    codes = [] if robot.pose_task else [_TASK_CODES[name] for name in robot.task_coordinates]
    return native.extension().ClosedLoopRun(plant.compiled, native.closed_loop_kernel(robot), law,
                                            int(robot.ee_frame_id), codes)


def _control_steps(settings: RunSettings):
    """The plant steps of the control instants: every ``hold`` steps, and the run's end."""
    held = range(0, settings.n_steps + 1, settings.hold)
    return held if held[-1] == settings.n_steps else [*held, settings.n_steps]


def _reference_rows(stepper: Stepper, settings: RunSettings) -> tuple:
    """The reference's positions, velocities and accelerations at every control instant (rows)."""
    steps = _control_steps(settings)
    rows = None
    for i, step in enumerate(steps):
        sample = settings.sample_reference(step * settings.dt)
        position = placement_vector(sample.position) if isinstance(sample.position, pin.SE3) else sample.position
        values = (position, sample.velocity, sample.acceleration)
        if rows is None:
            check_sample(sample, stepper.robot, stepper.reference)
            rows = [np.empty((len(steps), np.size(value))) for value in values]
        for row, value in zip(rows, values, strict=True):
            row[i] = value
    return tuple(rows)


def run_compiled(loop, stepper: Stepper, recorder: Recorder, settings: RunSettings) -> tuple[str, str]:
    """Run the whole loop in C++, record it, and leave the controller and stepper where it stopped.

    Returns:
        The run's status and message, as the Python loop gives them.

    Raises:
        SingularityError, ConvergenceError, numpy.linalg.LinAlgError: Where the Python
            loop raises them (``simulate`` turns them into the status).
    """
    controller, fault, velocity_filter = _law_controller(stepper.controller)
    positions, velocities, accelerations = _reference_rows(stepper, settings)
    on_sample = None
    if settings.on_sample is not None:  # called from the loop at every recorded sample, as the Python loop does
        steps = _control_steps(settings)

        def on_sample(step, control, q, v, x, x_dot):  # the last control instant's sample, sampled again
            settings.on_sample(Measurement(step * settings.dt, q, v, x, x_dot),
                               settings.sample_reference(steps[control] * settings.dt))
    projection = getattr(controller, "projection", None)  # the estimates' box of an adaptive law
    lower, upper = (np.zeros(0), np.zeros(0)) if projection is None else (projection.lower, projection.upper)
    limit = np.zeros(0) if settings.limit is None else np.broadcast_to(settings.limit, (stepper.robot.n_actuators,))
    noise = {} if settings.noise is None else settings.noise.block(len(positions))
    none = np.zeros((0, 0))
    status = loop.run(settings.q0, settings.v_active0, controller.state, positions, velocities, accelerations,
                      settings.dt, settings.control_period, settings.n_steps, settings.hold, settings.record_every,
                      np.array(limit, dtype=float), lower, upper, 0.0 if fault is None else fault.time,
                      np.zeros(0) if fault is None else np.array(fault.gain_vector, dtype=float),
                      *(noise.get(name, none) for name in ("q", "v", "x", "x_dot")),
                      -1.0 if velocity_filter is None else velocity_filter.time_constant,
                      [int(i) for i in stepper.robot.units.angle_rows], on_sample)
    signals = controller.signal_slices()
    if velocity_filter is not None:  # the filter's estimate, after the law's signals
        end = max(part.stop for part in signals.values())
        signals["x_dot_filtered"] = slice(end, end + stepper.robot.task_dim)
    recorder.result.record_many(loop.records, signals)
    controller.state = loop.theta.copy()
    controller.time += loop.controls * settings.control_period
    stepper.step = loop.step
    if recorder.bar is not None:
        recorder.bar.update(loop.step)
    return _outcome(status, loop, stepper, settings)


def _outcome(status: int, loop, stepper: Stepper, settings: RunSettings) -> tuple[str, str]:
    """The status and message of the loop's end, or the error the Python loop raises there."""
    robot, plant, step, dt = stepper.robot, stepper.plant, loop.step, settings.dt
    if status == COMPLETED:
        return "completed", ""
    if status == TORQUE_NOT_FINITE:
        return "diverged", f"non-finite torque at t = {step * dt:.4f} s: {loop.tau}"
    if status == VELOCITY_NOT_FINITE:
        return "diverged", f"non-finite velocity at t = {(step + 1) * dt:.4f} s"
    if status == LAW_FAILED:  # the law's Python code raises its error at this state (the true measurement)
        t = step * dt
        controller, _, _ = _law_controller(stepper.controller)
        controller.python_output(plant.measure(t, loop.q, loop.v[robot.idx_v_active]), settings.sample_reference(t))
        raise SingularityError("task", loop.bound, loop.q, math.nan,
                               reason=f"the compiled law {controller.name} could not be evaluated")
    if status == PARALLEL_SINGULAR:  # the measurement's check raises its error
        plant.measure(step * dt, loop.q, np.zeros(robot.n_active))
        raise SingularityError("parallel", loop.bound, loop.q, robot.singularity_tolerance,
                               reason=f"sigma_min(A_p) bound {loop.bound:.3e} at the measured state")
    if status == NOT_CONVERGED:
        stepper.measurement = plant.measure(step * dt, loop.q_last, np.zeros(robot.n_active))
        raise assembly.convergence_error(robot, loop.residual, loop.iterations, loop.q[robot.idx_q_active])
    if status == ORIENTATION_LOST:
        stepper.measurement = plant.measure(step * dt, loop.q, np.zeros(robot.n_active))
        raise stepper.orientation_error(loop.q)
    raise ValueError(f"unknown status {status} of the compiled loop")


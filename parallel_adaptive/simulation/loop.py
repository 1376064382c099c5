"""``simulate``: integrate a robot under a controller's torques, and record the run.

A run is checked whole first (:mod:`.checks`), then stepped (:mod:`.stepper`: the
control law sampled with a zero-order hold, the plant integrated) and recorded
(:mod:`.recorder`) step by step. The default integrator is fixed-step RK4 on the
tree with the closure forces (:mod:`.plant`); ``integrator="solve_ivp"`` uses
scipy's adaptive integrators over each step instead.
"""

from __future__ import annotations

import os
from collections.abc import Callable

import numpy as np

from ..controllers.interface import Controller
from ..exceptions import ConvergenceError, SingularityError
from ..kinematics.robot import ParallelRobot
from ..references import ReferenceSample
from .checks import Reference, RunSettings, check_run
from .compiled import compiled_loop, run_compiled
from .plant import Measurement
from .recorder import Recorder
from .results import SimulationResult
from .stepper import Stepper


def simulate(
    robot: ParallelRobot,
    controller: Controller | Callable[[float, np.ndarray, np.ndarray], np.ndarray],
    reference: Reference | None = None,
    duration: float = 5.0,
    dt: float = 1e-3,
    q_active0: np.ndarray | None = None,
    v_active0: np.ndarray | None = None,
    q0: np.ndarray | None = None,
    integrator: str = "rk4",
    control_period: float | None = None,
    record_every: int = 1,
    progress: bool | None = None,
    record_energy: bool = False,
    sensor_noise: dict | None = None,
    torque_limit: float | np.ndarray | None = None,
    seed: int | None = None,
    stream_to: str | os.PathLike | None = None,
    on_sample: Callable[[Measurement, ReferenceSample | None], object] | None = None,
) -> SimulationResult:
    """Integrate the closed-loop robot under the torques of a controller.

    Args:
        robot: The true mechanism.
        controller: A callable ``f(t, q, v) -> τ_active`` (full coordinates in,
            torques ordered as ``robot.actuated_joints`` out), or a controller object
            with ``reset(robot, measurement, reference)`` and
            ``compute(measurement, reference_sample) -> ControlOutput``.
        reference: Optional task reference with ``evaluate(t)``; recorded as
            ``x_desired`` and passed to controller objects.
        duration: Simulated time [s], a whole number of steps ``dt``.
        dt: Plant integration step [s], at most ``duration``.
        q_active0: Initial active coordinates (n_active,) [rad, m]; the default
            configuration if None.
        v_active0: Initial active velocity (n_active,); rest if None.
        q0: Initial full configuration (nq,) (assembled), instead of ``q_active0``:
            it fixes the assembly mode to start in.
        integrator: ``"rk4"``: fixed-step RK4 on the tree with Pinocchio's constrained
            dynamics, passive coordinates re-solved after every step (the default);
            ``"rk4-reduced"``: RK4 on the active coordinates with the reduced
            dynamics, passive coordinates re-solved at every stage (the
            straightforward path); ``"solve_ivp"``: scipy's DOP853 over each step.
        control_period: Sampling period of the control law [s] with zero-order hold,
            a whole multiple of ``dt``. If None: ``dt`` for a callable controller;
            for a controller object its own ``period`` attribute (1 ms, 1 kHz, for
            the library's controllers), not ``dt``: the period must then be a whole
            multiple of ``dt``, or is ``dt`` when shorter than ``dt`` (sampled at every
            step). So lowering ``dt`` alone refines the plant's integration but keeps
            a library controller at 1 kHz; pass ``control_period`` (or set the
            controller's ``period``) to sample it faster. A controller with a
            ``check_period(period)`` method (the backstepping law) is asked, after its
            reset, whether this period puts its sampled loop near instability; it then
            warns with a :class:`~parallel_adaptive.SamplingWarning` (docs/gains.md).
        record_every: Record one plant step in this many.
        progress: Show a progress bar; by default only for runs of 10 000 steps or more.
        record_energy: Record the total mechanical energy [J] in ``result.energy``.
        sensor_noise: Standard deviations of white measurement noise seen by the
            controller, by signal: ``{"q": 1e-4, "v": 1e-3, "x": 1e-5, "x_dot": 1e-4}``.
            The noise of ``q`` is drawn in the tangent space (nv components) and
            applied with ``pin.integrate``, so a ball joint's quaternion stays a unit
            one. The recorded states are the true ones.
        torque_limit: Symmetric torque saturation [N·m or N], scalar or per actuator (n_actuators,).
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
            vector of ``n_actuators``) are not ``n_actuators`` finite numbers; the
            message names the argument or the controller.
        OutputError: ``stream_to`` cannot be written (checked before the run).
        ConvergenceError, SingularityError: The initial state cannot be assembled.
    """
    settings, plant = check_run(robot, controller, reference, duration, dt, q_active0, v_active0, q0, integrator,
                                control_period, record_every, progress, record_energy, sensor_noise, torque_limit,
                                seed, stream_to, on_sample)
    stepper = Stepper(robot, controller, reference, plant, settings)
    recorder = Recorder(robot, controller, plant, settings)
    loop = compiled_loop(robot, stepper, settings)
    try:
        if loop is not None:
            status, message = run_compiled(loop, stepper, recorder, settings)
        else:
            status, message = _run(stepper, recorder, settings)
    except (SingularityError, ConvergenceError, np.linalg.LinAlgError, FloatingPointError) as error:
        status, message = stepper.stopped_by(error)
    except BaseException as error:
        recorder.interrupt(stepper.t, error)
        raise
    finally:
        recorder.close()
    return recorder.finish(status, message)


def _run(stepper: Stepper, recorder: Recorder, settings: RunSettings) -> tuple[str, str]:
    """Step and record the run to its end: its status and message, unless it raises."""
    n_steps, hold, record_every, bar = settings.n_steps, settings.hold, settings.record_every, recorder.bar
    control, record, advance = stepper.control, recorder.record, stepper.advance
    while True:
        step = stepper.step
        if step % hold == 0 or step == n_steps:
            control()
        if step % record_every == 0:
            record(stepper)
        if step == n_steps:
            return "completed", ""
        message = advance()
        if message is not None:
            return "diverged", message
        if bar is not None:
            bar.update(1)

"""One campaign run: draw a robot, noise and faults from the run's seed, simulate, summarise.

:func:`run_one` is the task every executor runs. It is a module-level function of a
:class:`~.spec.CampaignSpec`, a run id and a controller label, so it pickles by
name; it loads the robot from its name or path in the worker and never raises: a
run that fails records its status and reason in its row. With a run timeout, the
run checks its deadline at every plant step and between its stages, and a run past
it is recorded with the status ``timeout``.

Seeds: run ``i`` of a campaign with seed ``s`` has the seed
``SeedSequence(s, spawn_key=(i,)).generate_state(1, uint64)[0]``, recorded in its
row. From that seed alone, :func:`draw_run` spawns six independent streams
(lengths, masses, noise, fault, torque limit, start), so the draws of one kind do not
shift when another kind is switched on, and every controller of the campaign sees
the same robot and the same noise on the same run.
"""

from __future__ import annotations

import math
import re
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...exceptions import ConvergenceError, SingularityError, UnreachableTargetError
from ...validation import is_positive_number
from .errors import CampaignSpecError
from .identity import check_robot
from .syntax import format_number

if TYPE_CHECKING:
    from ...kinematics.robot import ParallelRobot
    from ...references import ReferenceSample
    from ...simulation.results import SimulationResult
    from ...simulation.simulate import Measurement
    from .spec import CampaignSpec

#: Columns every row has first, in this order.
RUN_COLUMNS = ("run", "controller", "seed", "status", "success", "reason")
#: Metrics recorded per run (fields of :class:`~parallel_adaptive.analysis.metrics.Metrics`, SI units:
#: errors of the position in m, times in s, efforts in each actuator's unit, N·m or N), then the
#: largest estimate norms relative to the initial (nominal) ones.
METRIC_COLUMNS = (
    "duration", "final_error", "rms_error", "max_error", "rms_error_final", "max_error_final", "settling_time",
    "integral_error", "rms_torque_all", "peak_torque_all", "torque_variation_all", "theta1_error_norm",
    "theta1_relative_error", "theta7_error_norm", "theta7_relative_error", "lyapunov_initial", "lyapunov_final",
    "theta1_max_ratio", "theta7_max_ratio", "theta1_max_drift", "theta7_max_drift",
)

#: Metrics of the angle error [rad] (Metrics fields), recorded when the task holds angles.
ANGLE_COLUMNS = ("orientation_rms_error", "orientation_final_error")


_TIMED_OUT = re.compile(r"timed out after (\S+) s")


def run_seed(campaign_seed: int, run_id: int) -> int:
    """The seed of one run, derived from the campaign seed and the run id.

    Args:
        campaign_seed: The campaign's seed (a non-negative integer).
        run_id: The run (its draw), from 0.

    Returns:
        ``SeedSequence(campaign_seed, spawn_key=(run_id,))``'s first 64-bit word.
    """
    sequence = np.random.SeedSequence(campaign_seed, spawn_key=(run_id,))
    return int(sequence.generate_state(1, np.uint64)[0])


@dataclass(frozen=True)
class Draw:
    """What one run draws.

    Attributes:
        lengths: Every length of the true robot [m].
        masses: Every link mass of the true robot [kg].
        noise_seed: Seed of the measurement noise (``simulate``'s ``seed``).
        fault_time, fault_gain: The fault, NaN without one.
        torque_limit: The saturation [N·m or N], NaN without one.
        start: Shift of each active start coordinate [rad or m], by joint; empty without one.
    """

    lengths: dict[str, float]
    masses: dict[str, float]
    noise_seed: int
    fault_time: float = math.nan
    fault_gain: float = math.nan
    torque_limit: float = math.nan
    start: dict[str, float] | None = None

    def columns(self, spec: CampaignSpec) -> dict[str, float]:
        """The drawn values under their CSV column names (see :func:`draw_columns`).

        Args:
            spec: The campaign: the fault and torque limit columns only with a fault
                or a limit.
        """
        values = {f"length_{k}": v for k, v in self.lengths.items()}
        values.update({f"mass_{k}": v for k, v in self.masses.items()})
        if spec.fault is not None:
            values.update(fault_time=self.fault_time, fault_gain=self.fault_gain)
        if spec.torque_limit is not None:
            values["torque_limit"] = self.torque_limit
        values.update({f"start_{k}": v for k, v in (self.start or {}).items()})
        return values


def draw_columns(spec: CampaignSpec, robot: ParallelRobot) -> list[str]:
    """Names of the drawn-value columns of a campaign on ``robot``.

    Args:
        spec: The campaign: ``fault_time`` and ``fault_gain`` with a fault,
            ``torque_limit`` with a limit.
        robot: The robot: ``length_<name>`` per length, ``mass_<link>`` per link mass,
            ``start_<joint>`` per active joint when the start is perturbed.
    """
    columns = [f"length_{k}" for k in robot.parameters] + [f"mass_{k}" for k in robot.masses]
    if spec.fault is not None:
        columns += ["fault_time", "fault_gain"]
    if spec.torque_limit is not None:
        columns.append("torque_limit")
    if spec.perturb.start:
        columns += [f"start_{joint}" for joint in robot.active_joints]
    return columns


def columns(spec: CampaignSpec, robot: ParallelRobot) -> list[str]:
    """Every CSV column of a campaign, in order.

    :data:`RUN_COLUMNS`, the drawn values (:func:`draw_columns`),
    :data:`METRIC_COLUMNS`, :data:`ANGLE_COLUMNS` when the task holds angles, and
    ``wall_time`` [s].

    Args:
        spec: The campaign.
        robot: Its robot (its lengths and link masses name columns, its task the angle columns).
    """
    angles = ANGLE_COLUMNS if robot.units.angle_rows else ()
    return [*RUN_COLUMNS, *draw_columns(spec, robot), *METRIC_COLUMNS, *angles, "wall_time"]


def draw_run(spec: CampaignSpec, base: ParallelRobot, seed: int) -> Draw:
    """The run's robot parameters, noise seed, fault and torque limit, from its seed alone.

    Each length and link mass is its value in ``base`` times ``1 + w u``, ``w`` its
    width in ``spec.perturb`` and ``u ~ U(-1, 1)``; the fault and the torque limit
    are drawn from their ranges, the shift of each active start coordinate from
    ``w_start u``. Each kind has its own stream, spawned from ``seed`` (a campaign
    without a start shift draws the others as before it existed).

    Args:
        spec: The campaign.
        base: The robot with the parameter set the draws centre on (``spec.around``).
        seed: The run's seed (:func:`run_seed`).
    """
    lengths_sequence, masses_sequence, noise_sequence, fault_sequence, limit_sequence, start_sequence = (
        np.random.SeedSequence(seed).spawn(6)
    )
    lengths_rng, masses_rng = np.random.default_rng(lengths_sequence), np.random.default_rng(masses_sequence)
    fault_rng, limit_rng = np.random.default_rng(fault_sequence), np.random.default_rng(limit_sequence)
    perturb = spec.perturb
    lengths = {name: float(value * (1.0 + perturb.width(name, "length") * lengths_rng.uniform(-1.0, 1.0)))
               for name, value in base.parameters.items()}
    masses = {name: float(value * (1.0 + perturb.width(name, "mass") * masses_rng.uniform(-1.0, 1.0)))
              for name, value in base.masses.items()}
    values = {}
    if spec.fault is not None:
        values.update(fault_time=spec.fault.time.draw(fault_rng), fault_gain=spec.fault.gain.draw(fault_rng))
    if spec.torque_limit is not None:
        values["torque_limit"] = spec.torque_limit.draw(limit_rng)
    if perturb.start:
        start_rng = np.random.default_rng(start_sequence)
        values["start"] = {joint: float(perturb.start * start_rng.uniform(-1.0, 1.0)) for joint in base.active_joints}
    noise_seed = int(noise_sequence.generate_state(1, np.uint64)[0])
    return Draw(lengths=lengths, masses=masses, noise_seed=noise_seed, **values)


def _status_of(error: Exception) -> str:
    if isinstance(error, SingularityError):
        return "singularity"
    if isinstance(error, UnreachableTargetError):
        return "unreachable"
    if isinstance(error, ConvergenceError):
        return "assembly_failed"
    return "error"


def _estimate_bounds(result: SimulationResult, n1: int) -> dict[str, float]:
    """How far the estimates went, relative to their initial (nominal) values.

    ``theta*_max_ratio = max_t |θ̂(t)| / |θ̂(0)|`` and
    ``theta*_max_drift = max_t |θ̂(t) − θ̂(0)| / |θ̂(0)|``, per block; NaN without estimates.
    """
    values = {f"theta{k}_max_{kind}": math.nan for k in (1, 7) for kind in ("ratio", "drift")}
    estimates = result.estimates
    if estimates is None or len(estimates) == 0:
        return values
    for k, block in ((1, estimates[:, :n1]), (7, estimates[:, n1:])):
        norms = np.linalg.norm(block, axis=1)  # one computation, so the ratio at t = 0 is exactly 1
        start = float(norms[0]) if block.size else 0.0
        if start > 0:
            values[f"theta{k}_max_ratio"] = float(norms.max() / start)
            values[f"theta{k}_max_drift"] = float(np.linalg.norm(block - block[0], axis=1).max() / start)
    return values


class _TimedOut(Exception):
    """Raised inside a run past its deadline; caught by :func:`simulate_run`, never leaves it."""


class _Stages:
    """The stage a run is in and its deadline, checked on entering each stage and at every plant step."""

    def __init__(self, run_timeout: float | None, duration: float) -> None:
        self.name = "loading the robot"
        self.timeout = run_timeout
        self.duration = duration
        self.end = None if run_timeout is None else time.perf_counter() + run_timeout

    def enter(self, name: str) -> None:
        self.check()
        self.name = name

    def check(self, t: float | None = None) -> None:
        if self.end is not None and time.perf_counter() > self.end:
            where = f", at t = {t:.4f} s of {format_number(self.duration)} s simulated" if t is not None else ""
            raise _TimedOut(f"timed out after {format_number(self.timeout)} s ({self.name}{where})")

    def on_sample(self, measurement: Measurement, reference_sample: ReferenceSample | None) -> None:
        """``simulate``'s ``on_sample``: the deadline at every recorded sample (every plant step)."""
        self.check(measurement.t)


def check_run_timeout(run_timeout: object) -> float | None:
    """The ``run_timeout`` argument, checked: None (no limit) or a positive number of seconds.

    Args:
        run_timeout: The value given.

    Returns:
        None, or the timeout as a float [s].

    Raises:
        CampaignSpecError: Zero, negative, infinite or not a number.
    """
    if run_timeout is None:
        return None
    if not is_positive_number(run_timeout):
        raise CampaignSpecError("run_timeout", run_timeout, "must be a positive number of seconds (leave it out "
                                "for no limit)")
    return float(run_timeout)


def timed_out_after(row: dict[str, Any]) -> float | None:
    """The timeout [s] a recorded run ran out of; None if it did not time out.

    Read from the row's reason (``timed out after N s (...)``) when its status is
    ``timeout``.

    Args:
        row: A recorded row.
    """
    match = _TIMED_OUT.match(str(row.get("reason", ""))) if row.get("status") == "timeout" else None
    return float(match.group(1)) if match else None


_LOCAL = threading.local()


def _parametrizations() -> dict:
    """This thread's cache of parametrizations: a campaign's runs share the controllers' nominal model.

    Building the parametrization is most of a short run's time; its construction is
    seeded, so a run gives the same result with a cached one.
    """
    cache = getattr(_LOCAL, "parametrizations", None)
    if cache is None:
        cache = _LOCAL.parametrizations = {}
    return cache


def _simulate(spec: CampaignSpec, label: str, seed: int, row: dict[str, Any], stages: _Stages) -> SimulationResult:
    """The body of :func:`simulate_run`: fills ``row`` stage by stage; the result."""
    from ...analysis.metrics import compute_metrics
    from ...controllers.faults import ActuatorFault
    from ...description.scenarios import load_scenario
    from ...kinematics.robot import load_robot
    from ...simulation import simulate
    from ..reproduce import make_controller

    base = load_robot(spec.robot, parameters=spec.around)
    draw = draw_run(spec, base, seed)
    row.update(draw.columns(spec))
    stages.enter("building the drawn robot")
    truth = base.with_parameters(lengths=draw.lengths, masses=draw.masses)
    scenario = load_scenario(truth, spec.scenario)
    stages.enter("assembling the start")
    q0 = scenario.initial_configuration(truth)
    if draw.start:
        shift = np.array([draw.start[joint] for joint in truth.active_joints])
        q0 = truth.forward_kinematics(q0[truth.idx_q_active] + shift, q0)
    stages.enter("building the controller")
    choice = spec.controller(label)
    options = dict(choice.options)
    time_constant = options.pop("velocity_filter", None)
    controller, parametrization = make_controller(choice.kind, truth, scenario, options,
                                                  parametrizations=_parametrizations())
    if time_constant is not None:
        from ...controllers.measurement import FilteredTaskVelocity

        controller = FilteredTaskVelocity(controller, time_constant)
    if spec.fault is not None:
        gains = {joint: draw.fault_gain for joint in (spec.fault.joints or truth.actuated_joints)}
        controller = ActuatorFault(controller, draw.fault_time, gains)
    stages.enter("simulation")
    result = simulate(
        truth, controller, scenario.reference, spec.duration, spec.dt, q0=q0, progress=False,
        sensor_noise=dict(spec.noise) or None, seed=draw.noise_seed,
        torque_limit=None if spec.torque_limit is None else draw.torque_limit,
        on_sample=stages.on_sample if stages.end is not None else None,
    )
    stages.enter("metrics")
    metrics = compute_metrics(result, truth, parametrization, settling_tolerance=spec.tolerance)
    n1 = parametrization.dynamic_parameters(truth).size if parametrization is not None else 0
    angles = ANGLE_COLUMNS if truth.units.angle_rows else ()
    row.update({name: float(getattr(metrics, name)) for name in (*METRIC_COLUMNS[:-4], *angles)})
    row.update(_estimate_bounds(result, n1))
    row["status"], row["reason"] = result.status, result.message
    row["success"] = bool(result.completed and metrics.final_error < spec.tolerance)
    return result


def simulate_run(spec: CampaignSpec, run_id: int, label: str, *, run_timeout: float | None = None,
                 robot: dict[str, Any] | None = None) -> tuple[dict[str, Any], SimulationResult | None]:
    """Draw and simulate one run.

    Args:
        spec: The campaign.
        run_id: The run (its seed is derived from the campaign's and this).
        label: The controller's label.
        run_timeout: Seconds of wall time the run may take, or None. The deadline is
            checked on entering each stage and at every plant step; a run past it is
            recorded with the status ``timeout`` and the reason
            ``timed out after N s (stage...)``, with NaN metrics.
        robot: The identity of the campaign's robot (``campaign.json``'s ``robot``);
            if given, the run is refused when the robot loads here as another one.

    Returns:
        ``(row, result)``: the run's CSV row (plain Python values) and its
        :class:`~parallel_adaptive.SimulationResult` (None when it failed before
        simulating or timed out). Failures are in the row, never raised.

    Raises:
        RobotChangedError: ``robot`` is given and differs from the robot loaded here
            (changed files or package version): not the run's failure, so no row.
    """
    if robot is not None:
        check_robot(spec.robot, robot, f"run {run_id} ({label})")
    start = time.perf_counter()
    seed = run_seed(spec.seed, run_id)
    row = {"run": run_id, "controller": label, "seed": seed, "status": "error", "success": False, "reason": ""}
    row.update({name: math.nan for name in METRIC_COLUMNS})
    result = None
    stages = _Stages(check_run_timeout(run_timeout), spec.duration)
    try:
        result = _simulate(spec, label, seed, row, stages)
    except _TimedOut as timeout:
        row.update({name: math.nan for name in METRIC_COLUMNS})
        for name in ANGLE_COLUMNS:
            row.pop(name, None)
        row["status"], row["success"], row["reason"] = "timeout", False, str(timeout)
    except Exception as error:  # a failed run is recorded, never raised
        row["status"] = _status_of(error)
        row["reason"] = f"{stages.name}: {type(error).__name__}: {error}"
    row["reason"] = " ".join(str(row["reason"]).split())[:500]
    row["wall_time"] = time.perf_counter() - start
    return row, result


def run_one(spec: CampaignSpec, run_id: int, label: str, run_timeout: float | None = None,
            robot: dict[str, Any] | None = None) -> dict[str, Any]:
    """The CSV row of one run (the task sent to executors); see :func:`simulate_run`.

    Only the row travels back from a worker; the run's
    :class:`~parallel_adaptive.SimulationResult` is dropped there.

    Args:
        spec: The campaign.
        run_id: The run.
        label: The controller's label.
        run_timeout: Seconds of wall time the run may take, or None.
        robot: The identity of the campaign's robot, or None not to check it.

    Returns:
        The run's row (plain Python values).

    Raises:
        RobotChangedError: The robot loads here as another one than ``robot``.
    """
    return simulate_run(spec, run_id, label, run_timeout=run_timeout, robot=robot)[0]

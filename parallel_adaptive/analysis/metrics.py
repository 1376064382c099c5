"""Performance metrics of a recorded run, and the Lyapunov function of the paper.

:func:`compute_metrics` summarises a :class:`~parallel_adaptive.SimulationResult` in
one :class:`Metrics` record: tracking error (RMS, maximum, settling time, integral),
torque (RMS, peak, total variation) and, when the true robot is known, the final
parameter errors. :func:`lyapunov` evaluates

.. math::

    V = ½|e|² + ½ρᵀM_1ρ + ½β_1|θ̃_1|² + ½β_2|θ̃_7|²

along a run, with ``M1`` of the true robot, whose derivative under the adaptive
backstepping law is ``V̇ = −k1|e|² − k2|ρ|²`` (paper Section 3).

Sample statistics (RMS, maxima) are over the recorded samples, which are equally
spaced; integrals use the trapezoidal rule.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from ..dynamics import reduced as dyn
from ..exceptions import InvalidInputError, ParallelAdaptiveError
from ..model.units import Units

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..identification.parametrization import LinearParametrization
    from ..kinematics.robot import ParallelRobot
    from ..simulation.results import SimulationResult

#: Error threshold of the settling time [m].
SETTLING_TOLERANCE = 1e-3
#: Fraction of the run, at its end, over which the "final" error statistics are taken.
FINAL_FRACTION = 0.2


@dataclass(frozen=True)
class Metrics:
    """Summary of one run. Errors are Euclidean norms of the task error ``e = x − x_d``.

    Lengths and angles are never added in one norm (:mod:`~parallel_adaptive.model.units`):
    the errors (``rms_error``, ...) are of the position, the norm over the task's
    lengths (x, y, z; a pose task's |p − p_d|) [m], and the ``orientation_*`` fields
    are of the angle, the norm over the task's angles (a planar task's |Δyaw|; a
    pose task's |log3(R R_dᵀ)|) [rad]. A task without angles has NaN ones; a task
    without lengths has NaN position errors. The settling time is the position's.

    Efforts are per actuator in its own unit (``actuator_types``): N·m for a
    revolute actuator, N for a prismatic one; rates in rad/s or m/s. The ``*_all``
    aggregates run over every actuator, so they are of one unit only when the
    actuators are of one type (:meth:`effort_groups` splits them by unit).

    Attributes:
        controller: Controller name from the result.
        status: The run's status (``"completed"``, ``"diverged"``, ...).
        duration: Recorded time span [s].
        rms_error: RMS of the position error |e_p| over the run [m].
        max_error: Maximum of |e_p| over the run [m].
        rms_error_final: RMS of |e_p| over the last 20 % of the run [m].
        max_error_final: Maximum of |e_p| over the last 20 % [m].
        final_error: |e_p| at the last sample [m].
        settling_time: First time after which |e_p| stays below ``settling_tolerance``
            until the end [s]; ``inf`` if the last sample is not below it.
        settling_tolerance: The threshold used [m].
        integral_error: ∫|e_p| dt [m s].
        rms_torque: RMS effort per actuator (n_actuators,) [N·m or N].
        peak_torque: max |τ_j| per actuator (n_actuators,) [N·m or N].
        torque_variation: Total variation Σ_k |τ_j(k+1) − τ_j(k)| per actuator (n_actuators,)
            [N·m or N]; a smooth effort has a small one.
        rms_torque_all: RMS over all actuators and samples.
        peak_torque_all: Largest |τ_j| over all actuators and samples.
        torque_variation_all: Sum of the per-actuator total variations.
        theta1_error: Final θ̂1 − θ1 (n1,), or None without the truth.
        theta7_error: Final θ̂7 − θ7 (n7,) [m], or None without the truth.
        theta1_error_norm, theta7_error_norm: Their norms.
        theta1_relative_error, theta7_relative_error: Norms divided by |θ1|, |θ7|.
        theta1_initial_error_norm, theta7_initial_error_norm: The same norms at t = 0.
        theta1_base_error_norm: Final |T θ̂1 − θ_b|: the error of the base parameters the
            estimates stand for (``parametrization.to_base``), the part of θ̃1 the
            dynamics can identify; equal to ``theta1_error_norm`` when θ1 is the base parameters.
        theta1_base_relative_error: It divided by |θ_b|.
        theta1_base_initial_error_norm: It at t = 0.
        lyapunov_initial, lyapunov_final: V at the first and last sample (with the
            truth, ρ recorded and β1, β2 known), else NaN.
        rate_variation: Total variation of each actuated joint's rate (n_actuators,) [rad/s or m/s]:
            how much the joint velocities oscillate (paper Figs. 9–10, 18–19).
        speed_variation: Total variation of the end-effector's linear speed |ṗ| [m/s],
            over the task's lengths (Figs. 6, 15).
        joints: Names of the active joints, the order of the per-joint arrays.
        orientation_rms_error: RMS of the angle error of the task [rad]; NaN for a task without angles.
        orientation_max_error: Its maximum over the run [rad].
        orientation_rms_error_final: Its RMS over the last 20 % [rad].
        orientation_final_error: At the last sample [rad].
        task_coordinates: The task's coordinate names (``("pose",)`` for a pose task).
        actuator_types: ``"revolute"`` or ``"prismatic"`` per active joint (``"unknown"``
            when the run does not say).
    """

    controller: str
    status: str
    duration: float
    rms_error: float
    max_error: float
    rms_error_final: float
    max_error_final: float
    final_error: float
    settling_time: float
    settling_tolerance: float
    integral_error: float
    rms_torque: np.ndarray
    peak_torque: np.ndarray
    torque_variation: np.ndarray
    rms_torque_all: float
    peak_torque_all: float
    torque_variation_all: float
    theta1_error: np.ndarray | None = None
    theta7_error: np.ndarray | None = None
    theta1_error_norm: float = math.nan
    theta7_error_norm: float = math.nan
    theta1_relative_error: float = math.nan
    theta7_relative_error: float = math.nan
    theta1_initial_error_norm: float = math.nan
    theta7_initial_error_norm: float = math.nan
    theta1_base_error_norm: float = math.nan
    theta1_base_relative_error: float = math.nan
    theta1_base_initial_error_norm: float = math.nan
    lyapunov_initial: float = math.nan
    lyapunov_final: float = math.nan
    rate_variation: np.ndarray | None = None
    speed_variation: float = math.nan
    joints: tuple[str, ...] = ()
    orientation_rms_error: float = math.nan
    orientation_max_error: float = math.nan
    orientation_rms_error_final: float = math.nan
    orientation_final_error: float = math.nan
    task_coordinates: tuple[str, ...] = ()
    actuator_types: tuple[str, ...] = ()

    @property
    def units(self) -> Units:
        """The units of the run's task and actuators."""
        joints = self.joints or tuple(f"a{i + 1}" for i in range(len(self.rms_torque)))
        return Units.of(self.task_coordinates, joints, self.actuator_types or None)

    def effort_groups(self) -> list[tuple[str, float, float, float]]:
        """``(unit, rms, peak, total variation)`` over the actuators of each effort unit.

        One group, equal to the ``*_all`` aggregates, when every actuator is of one type.
        """
        groups = []
        rms, peak, variation = (np.asarray(a, dtype=float) for a in (self.rms_torque, self.peak_torque,
                                                                      self.torque_variation))
        for unit, indices in self.units.effort_groups().items():
            columns = list(indices)
            groups.append((unit, float(np.sqrt(np.mean(np.square(rms[columns])))), float(np.max(peak[columns])),
                           float(np.sum(variation[columns]))))
        return groups

    def as_dict(self) -> dict[str, Any]:
        """Plain Python values (lists for arrays), ready for JSON or CSV."""
        out = {}
        for item in fields(self):
            value = getattr(self, item.name)
            out[item.name] = value.tolist() if isinstance(value, np.ndarray) else value
        return out

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> Metrics:
        """The metrics of :meth:`as_dict` (JSON values: arrays as lists); keys that are no field are ignored."""
        names = {item.name for item in fields(cls)}
        arrays = {"rms_torque", "peak_torque", "torque_variation", "theta1_error", "theta7_error", "rate_variation"}
        kept = {}
        for name, value in values.items():
            if name in names:
                if name in arrays and value is not None:
                    value = np.asarray(value, dtype=float)
                elif name in ("joints", "task_coordinates", "actuator_types"):
                    value = tuple(value)
                kept[name] = value
        return cls(**kept)

    def summary(self) -> str:
        """A few lines for a terminal, each quantity in its unit (lengths in mm, angles in deg)."""
        units = self.units
        joints = units.joints
        degrees = 180.0 / math.pi

        def per_joint(values: Iterable[float], unit_of: Callable[[int], str]) -> str:
            """``A 1, E 2 N·m`` for one unit, ``A 1 N·m, P 2 N`` for several."""
            cells = [(name, value, unit_of(j)) for j, (name, value) in enumerate(zip(joints, values, strict=True))]
            if len({unit for *_, unit in cells}) == 1:
                return ", ".join(f"{name} {value:.4g}" for name, value, _ in cells) + f" {cells[0][2]}"
            return ", ".join(f"{name} {value:.4g} {unit}" for name, value, unit in cells)

        groups = self.effort_groups()

        def aggregate(index: int, word: str) -> str:
            if len(groups) == 1:
                return f"{word}: {groups[0][index]:.4g}"
            return ", ".join(f"{word} {group[0]}: {group[index]:.4g}" for group in groups)

        angles = bool(units.angle_rows) or not math.isnan(self.orientation_rms_error)
        lengths = bool(units.position_rows) or not self.task_coordinates
        position = "|p-p_d|" if angles else "|e|"
        lines = [f"status             {self.status}   ({self.duration:.3f} s recorded)"]
        if lengths:
            lines += [
                f"{f'rms {position}':<19}{1e3 * self.rms_error:.4g} mm   "
                f"(last 20 %: {1e3 * self.rms_error_final:.4g} mm)",
                f"{f'max {position}':<19}{1e3 * self.max_error:.4g} mm   (final: {1e3 * self.final_error:.4g} mm)",
            ]
        if angles:
            lines += [f"rms angle error    {degrees * self.orientation_rms_error:.4g} deg   "
                      f"(last 20 %: {degrees * self.orientation_rms_error_final:.4g} deg)",
                      f"max angle error    {degrees * self.orientation_max_error:.4g} deg   "
                      f"(final: {degrees * self.orientation_final_error:.4g} deg)"]
        if lengths:
            lines += [f"{f'settling to {1e3 * self.settling_tolerance:g} mm':<19}{self.settling_time:.4g} s",
                      f"{'integral |e| dt' if not angles else '∫|p-p_d| dt':<19}{1e3 * self.integral_error:.4g} mm s"]
        effort = units.effort_name
        lines += [
            f"{f'rms {effort}':<19}{per_joint(self.rms_torque, units.effort_unit)}   ({aggregate(1, 'all')})",
            f"{f'peak |{effort}|':<19}{per_joint(self.peak_torque, units.effort_unit)}",
            f"{f'{effort} variation':<19}{per_joint(self.torque_variation, units.effort_unit)}"
            f"   ({aggregate(3, 'sum')})",
        ]
        if self.rate_variation is not None:
            lines.append(f"rate variation     {per_joint(self.rate_variation, units.rate_unit)}   "
                         f"(speed |ṗ|: {self.speed_variation:.4g} m/s)")
        if self.theta7_error is not None:
            lines += [
                f"|θ̃7|               {1e3 * self.theta7_initial_error_norm:.4g} -> "
                f"{1e3 * self.theta7_error_norm:.4g} mm"
                f"   (relative {self.theta7_relative_error:.3g})",
                f"|θ̃1|               {self.theta1_initial_error_norm:.4g} -> {self.theta1_error_norm:.4g}"
                f"   (relative {self.theta1_relative_error:.3g})",
            ]
        if not math.isnan(self.lyapunov_initial):
            lines.append(f"Lyapunov V         {self.lyapunov_initial:.4g} -> {self.lyapunov_final:.4g}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        efforts = ", ".join(f"{rms:.4g} {unit}" for unit, rms, _, _ in self.effort_groups())
        return (f"Metrics({self.controller!r}, rms |e| = {self.rms_error:.4g} m, settling = "
                f"{self.settling_time:.4g} s, rms τ = {efforts})")


def actuated_indices(result: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """Columns of q and v that hold the actuated joints' coordinates, in the order of the torques.

    From the result's metadata (``idx_q_actuated``, ``idx_v_actuated``; a result
    recorded before these keys has only the active ones, the same without redundant
    actuation); a result without the indices has them from its robot, loaded by
    name (``meta["robot"]``, ``meta["parameter_set"]``).

    Raises:
        KeyError: The metadata names no robot either.
        ParallelAdaptiveError: The robot named cannot be loaded.
    """
    meta = result.meta
    for kind in ("actuated", "active"):
        if f"idx_q_{kind}" in meta and f"idx_v_{kind}" in meta:
            return np.asarray(meta[f"idx_q_{kind}"], dtype=int), np.asarray(meta[f"idx_v_{kind}"], dtype=int)
    from ..kinematics.robot import load_robot

    robot = load_robot(meta["robot"], parameters=meta.get("parameter_set"))
    return robot.idx_q_actuated, robot.idx_v_actuated


def total_variation(values: np.ndarray) -> np.ndarray:
    """Σ_k |y(k+1) − y(k)| along the first axis."""
    values = np.asarray(values, dtype=float)
    if len(values) < 2:
        return np.zeros(values.shape[1:])
    return np.abs(np.diff(values, axis=0)).sum(axis=0)


def _rate_variation(result) -> np.ndarray | None:
    """Total variation of the actuated joints' rates, None when the result does not say which columns they are."""
    try:
        columns = actuated_indices(result)[1]
    except (KeyError, ParallelAdaptiveError):
        return None
    return total_variation(result.v[:, columns])


def result_units(result: SimulationResult) -> Units:
    """The units of a run's task and actuators, from its metadata.

    A result recorded without ``meta["actuator_types"]`` has them from its robot,
    loaded by name; when that fails too, its actuators are of unknown type (their
    units are printed as "N or N·m"). A result without ``meta["task_coordinates"]``
    has its task coordinates counted as lengths.
    """
    meta = result.meta
    joints = (meta.get("actuated_joints") or meta.get("active_joints")
              or [f"a{i + 1}" for i in range(np.shape(result.tau)[1])])
    task = meta.get("task_coordinates") or [f"x{i + 1}" for i in range(np.shape(result.x)[1])]
    kinds = meta.get("actuator_types")
    if kinds is None and "robot" in meta:
        from ..kinematics.robot import load_robot

        try:
            kinds = load_robot(meta["robot"], parameters=meta.get("parameter_set")).units.actuators
        except ParallelAdaptiveError:
            kinds = None
    return Units.of(task, joints, kinds)


def _pose(result) -> bool:
    """Whether a run's task is the full pose."""
    return bool(getattr(result, "pose_task", False))


def _task_units(result) -> Units:
    """The units of a run's task rows (coordinates without names count as lengths)."""
    names = result.meta.get("task_coordinates") or [f"x{i + 1}" for i in range(np.shape(result.x)[1])]
    return Units.of(names, ())


def _error_rows(result, rows: tuple[int, ...], angles: bool = False) -> np.ndarray:
    """The norm of some rows of the task error at every sample (T,); NaN without a reference or rows.

    With ``angles``, the differences of coordinates are wrapped to [−π, π) first.
    """
    if result.x_desired is None or not rows:
        return np.full(len(result.t), math.nan)
    if _pose(result):
        return np.linalg.norm(result.error[:, list(rows)], axis=1)
    difference = result.x[:, list(rows)] - result.x_desired[:, list(rows)]
    if angles:
        difference = np.remainder(difference + math.pi, 2 * math.pi) - math.pi
    return np.linalg.norm(difference, axis=1)


def error_norm(result: SimulationResult) -> np.ndarray:
    """The position error |e_p| at every sample (T,) [m]: the norm over the task's lengths.

    For a pose task |p − p_d|; for a planar x, y, yaw task |(Δx, Δy)|, the angle
    being :func:`orientation_error`'s. NaN everywhere without a reference, or for a
    task without lengths.
    """
    return _error_rows(result, _task_units(result).position_rows)


def orientation_error(result: SimulationResult) -> np.ndarray:
    """The angle error at every sample (T,) [rad]: the norm over the task's angles.

    For a pose task |log3(R R_dᵀ)|; for a planar x, y, yaw task |Δyaw|, wrapped to
    [−π, π). NaN for a task without angles, or without a reference.
    """
    return _error_rows(result, _task_units(result).angle_rows, angles=True)


def _linear_speed(result) -> np.ndarray:
    """|ṗ|, the norm of the task velocity over the task's lengths (T,) [m/s]."""
    return np.linalg.norm(np.asarray(result.x_dot)[:, list(_task_units(result).position_rows)], axis=1)


def settling_time(t: np.ndarray, values: np.ndarray, tolerance: float = SETTLING_TOLERANCE) -> float:
    """First sample time after which ``values`` stays below ``tolerance`` to the end.

    Returns ``t[0]`` if it never leaves the band, ``inf`` if the last sample is
    outside it (or NaN), NaN for an empty run.
    """
    if len(t) == 0:
        return math.nan
    outside = ~(values < tolerance)
    if not outside.any():
        return float(t[0])
    last = int(np.flatnonzero(outside)[-1])
    return math.inf if last == len(t) - 1 else float(t[last + 1])


def _rms(values: np.ndarray, axis=None):
    return np.sqrt(np.mean(np.square(values), axis=axis)) if np.size(values) else math.nan


def _integral(values: np.ndarray, t: np.ndarray) -> float:
    """Trapezoidal ∫ values dt."""
    if t.size < 2:
        return 0.0
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(t)))


def _final_window(t: np.ndarray) -> np.ndarray:
    start = t[0] + (1.0 - FINAL_FRACTION) * (t[-1] - t[0])
    return t >= start - 1e-12 * max(1.0, abs(t[-1]))


def _adaptation_weights(result, beta1, beta2) -> tuple[float, float]:
    """β1, β2 as given, or from the controller settings (β of backstepping, 1/L of the contrast)."""
    settings = result.meta.get("controller_settings") or {}
    if beta1 is None:
        beta1 = settings.get("beta1", 1.0 / settings["ld"] if settings.get("ld") else None)
    if beta2 is None:
        beta2 = settings.get("beta2", 1.0 / settings["lk"] if settings.get("lk") else None)
    return beta1, beta2


def parameter_errors(result: SimulationResult, truth: ParallelRobot, parametrization: LinearParametrization,
                     index: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """θ̂1 − θ1 (n_dynamic,) and θ̂7 − θ7 (n_kinematic,) at one recorded sample.

    Args:
        result: A run that recorded the estimates.
        truth: The robot that played the plant (its parameters are θ1, θ7).
        parametrization: The controller's LinearParametrization.
        index: The sample; the last by default.

    Raises:
        InvalidInputError: The run recorded no estimates, or not as many as the
            parametrization has parameters.
    """
    if result.estimates is None or len(result.estimates) == 0:
        raise InvalidInputError("the run recorded no parameter estimates (not an adaptive controller)")
    theta1 = parametrization.dynamic_parameters(truth)
    theta7 = parametrization.kinematic_parameters(truth)
    if result.estimates.shape[1] != theta1.size + theta7.size:
        raise InvalidInputError(
            f"the run recorded {result.estimates.shape[1]} estimates but the parametrization has "
            f"{theta1.size} dynamic and {theta7.size} kinematic parameters"
        )
    estimate = result.estimates[index]
    return estimate[: theta1.size] - theta1, estimate[theta1.size:] - theta7


def lyapunov(result: SimulationResult, truth: ParallelRobot, parametrization: LinearParametrization,
             beta1: float | None = None, beta2: float | None = None, samples: ArrayLike | None = None) -> np.ndarray:
    """The paper's Lyapunov function along a run, ``V(t)`` (T,) [J-like units].

    ``V = ½|e|² + ½ρᵀM1ρ + ½β1|θ̃1|² + ½β2|θ̃7|²`` (with scale-free gains
    ``½eᵀPe + ½ρᵀM1ρ + ½θ̃1ᵀΓ1⁻¹θ̃1 + ½θ̃7ᵀΓ7⁻¹θ̃7``, ``P`` and the weights read from
    the controller settings) with ``e = x − x_d``, ``ρ`` the
    recorded ``signals["rho"]``, ``M1`` of the true robot at each recorded state and
    ``θ̃ = θ̂ − θ`` from the recorded estimates.

    Args:
        result: A run of an adaptive controller with a reference.
        truth: The robot that played the plant (its parameters are θ1, θ7).
        parametrization: The controller's LinearParametrization.
        beta1: Adaptation weight of θ1; read from the controller settings if None
            (``beta1`` of backstepping, ``1/ld`` of the contrast).
        beta2: Adaptation weight of θ7; likewise (``beta2``, or ``1/lk``).
        samples: Indices of the samples to evaluate (all if None).

    Returns:
        ``V`` at each sample evaluated (T,), or (len(samples),).

    Raises:
        InvalidInputError: The weights are neither given nor in the settings, or
            the run recorded no ``rho``, no reference or no estimates.
    """
    beta1, beta2 = _adaptation_weights(result, beta1, beta2)
    if beta1 is None or beta2 is None:
        raise InvalidInputError("give beta1 and beta2: the result's controller settings do not name them")
    if "rho" not in result.signals:
        raise InvalidInputError("the run recorded no signal 'rho' (not an adaptive controller)")
    if result.x_desired is None:
        raise InvalidInputError("the run has no reference, so no task error for V")
    index = np.arange(len(result.t)) if samples is None else np.atleast_1d(np.asarray(samples, dtype=int))
    data = truth.create_data()
    e = result.error
    rho = result.signals["rho"]
    v_active = result.v[:, truth.idx_v_active]
    values = np.empty(index.size)
    settings = result.meta.get("controller_settings") or {}
    P = np.asarray(settings["P"], dtype=float) if "P" in settings else None
    for k, i in enumerate(index):
        M1 = dyn.reduced_dynamics(truth, data, result.q[i], v_active[i]).M1
        error1, error7 = parameter_errors(result, truth, parametrization, i)
        task = e[i] @ e[i] if P is None else e[i] @ P @ e[i]
        values[k] = 0.5 * (task + rho[i] @ M1 @ rho[i] + _weighted(beta1, error1) + _weighted(beta2, error7))
    return values


def _weighted(weight, error: np.ndarray) -> float:
    """``errorᵀ B error`` for a weight B given as a scalar, a diagonal (vector) or a matrix."""
    weight = np.asarray(weight, dtype=float)
    if weight.ndim == 2:
        return float(error @ weight @ error)
    return float(np.sum(weight * error * error))


def _base_errors(result, truth, parametrization) -> dict[str, float]:
    """Final and initial |T θ̂1 − θ_b|, and the final one relative to |θ_b| (see :class:`Metrics`).

    A parametrization without ``to_base`` adapts the base parameters themselves.
    """
    theta1 = parametrization.dynamic_parameters(truth)
    to_base = getattr(parametrization, "to_base", None)
    if to_base is None:
        theta_b, to_base = theta1, np.asarray
    else:
        theta_b = parametrization.base_parameters(truth)
    n1 = theta1.size
    final, start = (np.linalg.norm(to_base(result.estimates[i, :n1]) - theta_b) for i in (-1, 0))
    scale = np.linalg.norm(theta_b)
    return {"theta1_base_error_norm": float(final), "theta1_base_initial_error_norm": float(start),
            "theta1_base_relative_error": float(final / scale) if scale else math.nan}


def compute_metrics(result: SimulationResult, truth: ParallelRobot | None = None,
                    parametrization: LinearParametrization | None = None, beta1: float | None = None,
                    beta2: float | None = None, settling_tolerance: float = SETTLING_TOLERANCE) -> Metrics:
    """Summarise a run in one :class:`Metrics` record.

    Args:
        result: The recorded run.
        truth: The true robot; with ``parametrization``, the parameter errors and V
            at the ends of the run are filled in.
        parametrization: The adaptive controller's LinearParametrization.
        beta1: Weight of θ̃1 in V (see :func:`lyapunov`); from the result if None.
        beta2: Weight of θ̃7 in V; from the result if None.
        settling_tolerance: Error band of the settling time [m].

    Raises:
        InvalidInputError: The run recorded no samples.
    """
    t = np.asarray(result.t, dtype=float)
    if t.size == 0:
        raise InvalidInputError("the run recorded no samples")
    norm = error_norm(result)
    units = result_units(result)
    final = _final_window(t)
    tau = np.asarray(result.tau, dtype=float)
    variation = total_variation(tau)
    values = dict(
        controller=str(result.meta.get("controller", "")),
        status=result.status,
        duration=float(t[-1] - t[0]),
        rms_error=float(_rms(norm)),
        max_error=float(np.max(norm)),
        rms_error_final=float(_rms(norm[final])),
        max_error_final=float(np.max(norm[final])),
        final_error=float(norm[-1]),
        settling_time=settling_time(t, norm, settling_tolerance),
        settling_tolerance=float(settling_tolerance),
        integral_error=_integral(norm, t),
        rms_torque=_rms(tau, axis=0),
        peak_torque=np.max(np.abs(tau), axis=0),
        torque_variation=variation,
        rms_torque_all=float(_rms(tau)),
        peak_torque_all=float(np.max(np.abs(tau))),
        torque_variation_all=float(variation.sum()),
        rate_variation=_rate_variation(result),
        speed_variation=float(total_variation(_linear_speed(result))),
        joints=units.joints,
        task_coordinates=tuple(result.meta.get("task_coordinates") or ()),
        actuator_types=units.actuators,
    )
    if units.angle_rows and result.x_desired is not None:
        angle = orientation_error(result)
        values.update(orientation_rms_error=float(_rms(angle)), orientation_max_error=float(np.max(angle)),
                      orientation_rms_error_final=float(_rms(angle[final])), orientation_final_error=float(angle[-1]))
    if truth is not None and parametrization is not None and result.estimates is not None:
        error1, error7 = parameter_errors(result, truth, parametrization)
        start1, start7 = parameter_errors(result, truth, parametrization, 0)
        theta1 = np.linalg.norm(parametrization.dynamic_parameters(truth))
        theta7 = np.linalg.norm(parametrization.kinematic_parameters(truth))
        values.update(
            theta1_error=error1, theta7_error=error7,
            theta1_error_norm=float(np.linalg.norm(error1)), theta7_error_norm=float(np.linalg.norm(error7)),
            theta1_relative_error=float(np.linalg.norm(error1) / theta1) if theta1 else math.nan,
            theta7_relative_error=float(np.linalg.norm(error7) / theta7) if theta7 else math.nan,
            theta1_initial_error_norm=float(np.linalg.norm(start1)),
            theta7_initial_error_norm=float(np.linalg.norm(start7)),
        )
        values.update(_base_errors(result, truth, parametrization))
        weights = _adaptation_weights(result, beta1, beta2)
        if "rho" in result.signals and None not in weights and result.x_desired is not None:
            ends = lyapunov(result, truth, parametrization, *weights, samples=[0, len(t) - 1])
            values.update(lyapunov_initial=float(ends[0]), lyapunov_final=float(ends[1]))
    return Metrics(**values)

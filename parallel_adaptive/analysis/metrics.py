"""Performance metrics of a recorded run, and the Lyapunov function of the paper.

:func:`compute_metrics` summarises a :class:`~parallel_adaptive.SimulationResult` in
one :class:`Metrics` record: tracking error (RMS, maximum, settling time, integral),
torque (RMS, peak, total variation) and, when the true robot is known, the final
parameter errors and the Lyapunov function ``V`` at both ends of the run.

Sample statistics (RMS, maxima) are over the recorded samples, which are equally
spaced; integrals use the trapezoidal rule. The quantities of a run sample by
sample are in :mod:`~parallel_adaptive.analysis.series`, ``V`` along a run in
:mod:`~parallel_adaptive.analysis.lyapunov`; both modules' public names can be
imported from here too.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InvalidInputError
from ..model.units import Units
from .lyapunov import adaptation_weights, lyapunov, parameter_errors
from .series import (
    FINAL_FRACTION,
    SETTLING_TOLERANCE,
    actuated_indices,
    check_result,
    error_norm,
    final_window,
    integral,
    linear_speed,
    orientation_error,
    rate_variation,
    result_units,
    rms,
    settling_time,
    total_variation,
)

if TYPE_CHECKING:
    from ..identification.parametrization import LinearParametrization
    from ..kinematics.robot import ParallelRobot
    from ..simulation.results import SimulationResult

__all__ = [
    "FINAL_FRACTION",
    "SETTLING_TOLERANCE",
    "Metrics",
    "actuated_indices",
    "compute_metrics",
    "error_norm",
    "lyapunov",
    "orientation_error",
    "parameter_errors",
    "result_units",
    "settling_time",
    "total_variation",
]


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


def _check_truth(result: SimulationResult, truth: object) -> None:
    """Refuse a true robot (a ``ParallelRobot``) that is not the one the run simulated."""
    name, recorded = getattr(truth, "name", None), result.meta.get("robot")
    nq = getattr(truth, "nq", None)
    q = getattr(result, "q", None)
    width = np.shape(q)[1] if np.ndim(q) == 2 else None
    if isinstance(name, str) and isinstance(recorded, str) and name != recorded:
        raise InvalidInputError(
            f"truth is the robot '{name}', but the run simulated '{recorded}' (result.meta['robot']); pass the "
            "robot the run simulated, with its true parameters"
        )
    if isinstance(nq, int) and width is not None and width != nq:
        raise InvalidInputError(
            f"truth '{name}' has configurations of {nq} coordinates, but the run recorded q with {width}; pass the "
            "robot the run simulated, with its true parameters"
        )


def compute_metrics(result: SimulationResult | str | os.PathLike[str], truth: ParallelRobot | None = None,
                    parametrization: LinearParametrization | None = None, beta1: float | None = None,
                    beta2: float | None = None, settling_tolerance: float = SETTLING_TOLERANCE) -> Metrics:
    """Summarise a run in one :class:`Metrics` record.

    Args:
        result: The recorded run, or the path of a saved one (read by ``pa.load_result``).
        truth: The true robot: the one the run simulated, with its true parameters;
            with ``parametrization``, the parameter errors and V at the ends of the
            run are filled in.
        parametrization: The adaptive controller's LinearParametrization.
        beta1: Weight of θ̃1 in V (see :func:`lyapunov`); from the result if None.
        beta2: Weight of θ̃7 in V; from the result if None.
        settling_tolerance: Error band of the settling time [m].

    Raises:
        InvalidInputError: ``result`` is neither a result nor a path, the run recorded
            no samples, or ``truth`` is another robot than the run's (its name or its
            number of coordinates differs).
        ResultFileError: The path is not a readable result file.
    """
    result = check_result(result, "compute_metrics")
    if truth is not None:
        _check_truth(result, truth)
    t = np.asarray(result.t, dtype=float)
    if t.size == 0:
        raise InvalidInputError("the run recorded no samples")
    norm = error_norm(result)
    units = result_units(result)
    final = final_window(t)
    tau = np.asarray(result.tau, dtype=float)
    variation = total_variation(tau)
    values = dict(
        controller=str(result.meta.get("controller", "")),
        status=result.status,
        duration=float(t[-1] - t[0]),
        rms_error=float(rms(norm)),
        max_error=float(np.max(norm)),
        rms_error_final=float(rms(norm[final])),
        max_error_final=float(np.max(norm[final])),
        final_error=float(norm[-1]),
        settling_time=settling_time(t, norm, settling_tolerance),
        settling_tolerance=float(settling_tolerance),
        integral_error=integral(norm, t),
        rms_torque=rms(tau, axis=0),
        peak_torque=np.max(np.abs(tau), axis=0),
        torque_variation=variation,
        rms_torque_all=float(rms(tau)),
        peak_torque_all=float(np.max(np.abs(tau))),
        torque_variation_all=float(variation.sum()),
        rate_variation=rate_variation(result),
        speed_variation=float(total_variation(linear_speed(result))),
        joints=units.joints,
        task_coordinates=tuple(result.meta.get("task_coordinates") or ()),
        actuator_types=units.actuators,
    )
    if units.angle_rows and result.x_desired is not None:
        angle = orientation_error(result)
        values.update(orientation_rms_error=float(rms(angle)), orientation_max_error=float(np.max(angle)),
                      orientation_rms_error_final=float(rms(angle[final])), orientation_final_error=float(angle[-1]))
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
        weights = adaptation_weights(result, beta1, beta2)
        if "rho" in result.signals and None not in weights and result.x_desired is not None:
            ends = lyapunov(result, truth, parametrization, *weights, samples=[0, len(t) - 1])
            values.update(lyapunov_initial=float(ends[0]), lyapunov_final=float(ends[1]))
    return Metrics(**values)

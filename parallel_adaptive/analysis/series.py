"""A recorded run sample by sample: its errors, its units, and the statistics of the metrics.

The task errors split by unit (:func:`error_norm` over the task's lengths,
:func:`orientation_error` over its angles), the units of a run's task and
actuators (:func:`result_units`), the actuated columns of its joint arrays
(:func:`actuated_indices`), and the statistics that
:func:`~parallel_adaptive.analysis.metrics.compute_metrics` takes of them: RMS,
trapezoidal integral, total variation, settling time and the final window.
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InvalidInputError, ParallelAdaptiveError
from ..model.units import Units
from ..validation import short_repr

if TYPE_CHECKING:
    from ..simulation.results import SimulationResult

#: Error threshold of the settling time [m].
SETTLING_TOLERANCE = 1e-3
#: Fraction of the run, at its end, over which the "final" error statistics are taken.
FINAL_FRACTION = 0.2


def check_result(result: object, function: str) -> SimulationResult:
    """The run a function is given: a result, or the one saved at a path (read by ``pa.load_result``).

    Args:
        result: A :class:`~parallel_adaptive.SimulationResult` (any object with its
            ``t``, ``tau`` and ``meta``), or the path (str or path) of a saved one.
        function: The function's name, for the message.

    Raises:
        InvalidInputError: ``result`` is neither.
        ResultFileError: The path is not a readable result file (see ``pa.load_result``).
    """
    if isinstance(result, str | os.PathLike):
        from ..simulation.results import load_result

        return load_result(result)
    if not all(hasattr(result, name) for name in ("t", "tau", "meta")):
        raise InvalidInputError(
            f"{function}() takes a SimulationResult (from pa.simulate, or pa.load_result(path)) or the path of "
            f"a saved one, got {type(result).__name__} {short_repr(result)}"
        )
    return result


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


def rate_variation(result: SimulationResult) -> np.ndarray | None:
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


def linear_speed(result: SimulationResult) -> np.ndarray:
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


def rms(values: np.ndarray, axis: int | None = None) -> float | np.ndarray:
    """Root mean square of ``values`` (along ``axis``, of all entries if None); NaN when empty."""
    return np.sqrt(np.mean(np.square(values), axis=axis)) if np.size(values) else math.nan


def integral(values: np.ndarray, t: np.ndarray) -> float:
    """Trapezoidal ∫ values dt."""
    if t.size < 2:
        return 0.0
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(t)))


def final_window(t: np.ndarray) -> np.ndarray:
    """Which samples of times ``t`` lie in the last :data:`FINAL_FRACTION` of the run (a boolean mask)."""
    start = t[0] + (1.0 - FINAL_FRACTION) * (t[-1] - t[0])
    return t >= start - 1e-12 * max(1.0, abs(t[-1]))

"""The numbers of a reproduction beyond its metrics table, as plain values for ``details.json``.

Per scenario: the start (``x(0)``, ``|e(0)|``, the active angles) and, per run,
where the error peaks, how fast it decays, how the kinematic estimates and the
identifiable part of the dynamic ones move, the balance of the paper's Lyapunov
function (``V(0) − V(T)`` against ``∫(k1|e|² + k2|ρ|²)dt``, for the backstepping law
at raw gains) and the margin of the parallel singularity ``σ_min(A_p)`` along the
motion, with the near-singular passages (``σ_min`` below
:data:`~parallel_adaptive.analysis.margins.NEAR_SINGULAR`) and
the share of the kinematic adaptation made in them. Between runs: the largest
torque difference of the contrast with ``K_v = 0`` from the backstepping law (the
two laws coincide then), and of the paper's θ1 law from the base-parameter law.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..analysis.margins import NEAR_SINGULAR, decay_rate, passages, singularity_margin
from ..analysis.metrics import error_norm

if TYPE_CHECKING:
    from ..kinematics.robot import ParallelRobot

#: Length of the windows of the long runs' RMS errors [s].
LONG_WINDOW = 10.0


def _dissipation_balance(item: Any, truth: ParallelRobot) -> dict[str, float] | None:
    """``V(0) − V(T)`` and ``∫(k1|e|² + k2|ρ|²)dt`` of a backstepping run at raw scalar gains."""
    settings = item.result.meta.get("controller_settings") or {}
    k1, k2 = settings.get("k1"), settings.get("k2")
    if item.variant is None or item.variant.kind != "backstepping" or not all(
            isinstance(k, float) and math.isfinite(k) for k in (k1, k2)):
        return None
    metrics = item.metrics
    if not (math.isfinite(metrics.lyapunov_initial) and math.isfinite(metrics.lyapunov_final)):
        return None
    e, rho, t = item.result.signals["e"], item.result.signals["rho"], item.result.t
    rate = k1 * np.sum(e * e, axis=1) + k2 * np.sum(rho * rho, axis=1)
    dissipated = float(np.sum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t)))
    lost = metrics.lyapunov_initial - metrics.lyapunov_final
    return {"lost": float(lost), "dissipated": dissipated, "mismatch": float(lost / dissipated - 1.0)}


def run_details(item: Any, truth: ParallelRobot) -> dict[str, Any]:
    """The numbers of one run (see the module): ``item`` is a :class:`~parallel_adaptive.experiments.reproduce.Run`."""
    result, par = item.result, item.parametrization
    t, norm = result.t, error_norm(result)
    peak = int(np.argmax(norm))
    values: dict[str, Any] = {
        "peak_error_time": float(t[peak]), "decay_rate": decay_rate(t, norm),
        "error_at": {f"{s:g}": float(norm[np.searchsorted(t, s)]) for s in (5.0, 10.0, 15.0) if s <= t[-1]},
    }
    if par is not None and result.estimates is not None and len(result.estimates):
        n1 = par.n_dynamic
        theta7 = result.estimates[:, n1:]
        values["theta7_initial"] = theta7[0].tolist()
        values["theta7_final"] = theta7[-1].tolist()
        values["theta7_true"] = par.kinematic_parameters(truth).tolist()
        base = par.to_base(result.estimates[:, :n1])
        theta_b = par.base_parameters(truth)
        relative = np.linalg.norm(base - theta_b, axis=1) / np.linalg.norm(theta_b)
        values["theta1_base_relative_error"] = {"initial": float(relative[0]), "max": float(relative.max()),
                                                "time_of_max": float(t[int(np.argmax(relative))])}
        values["theta1_path"] = float(np.sum(np.linalg.norm(np.diff(base, axis=0), axis=1)))
        time_steps, margin = singularity_margin(result, truth)
        values["sigma_min"] = {"min": float(margin.min()), "time_of_min": float(time_steps[int(np.argmin(margin))]),
                               "median": float(np.median(margin))}
        windows = passages(time_steps, margin)
        steps = np.linalg.norm(np.diff(theta7, axis=0), axis=1)
        inside = np.zeros(len(t) - 1, dtype=bool)
        for start, end in windows:
            inside |= (t[:-1] >= start) & (t[1:] <= end)
        values["passages"] = [{"start": a, "end": b, "theta7_start": theta7[np.searchsorted(t, a)].tolist(),
                               "theta7_end": theta7[np.searchsorted(t, b)].tolist()} for a, b in windows]
        total = float(steps.sum())
        values["passage_time_share"] = float(sum(b - a for a, b in windows) / (t[-1] - t[0]))
        values["theta7_path"] = total
        values["theta7_share_in_passages"] = float(steps[inside].sum() / total) if total > 0 else math.nan
        balance = _dissipation_balance(item, truth)
        if balance is not None:
            values["lyapunov_balance"] = balance
    return values


def _torque_difference(a: Any, b: Any) -> float | None:
    if a is None or b is None or a.result.tau.shape != b.result.tau.shape:
        return None
    return float(np.abs(a.result.tau - b.result.tau).max())


def _error_difference(a: Any, b: Any) -> float | None:
    if a is None or b is None or a.result.t.shape != b.result.t.shape:
        return None
    return float(np.abs(error_norm(a.result) - error_norm(b.result)).max())


def details(runs: Iterable[Any], truth: ParallelRobot) -> dict[str, Any]:
    """Every number of :func:`run_details`, per scenario and run, with the start and the runs' differences."""
    runs = list(runs)
    out: dict[str, Any] = {"near_singular": NEAR_SINGULAR, "scenarios": {}}
    for scenario in dict.fromkeys(r.scenario for r in runs):
        mine = {r.controller: r for r in runs if r.scenario == scenario}
        first = next(iter(mine.values())).result
        x0 = first.x[0]
        e0 = float(error_norm(first)[0])
        angles = {joint: math.degrees(float(first.q[0, i]))
                  for joint, i in zip(truth.active_joints, truth.idx_q_active, strict=True)}
        out["scenarios"][scenario] = {
            "start": {"x": x0.tolist(), "error": e0, "q_active_deg": angles,
                      "x_desired": first.x_desired[0].tolist() if first.x_desired is not None else None},
            "runs": {label: run_details(item, truth) for label, item in mine.items()},
            "differences": {
                "kv0_torque": _torque_difference(mine.get("adaptive-jacobian-kv0"), mine.get("backstepping")),
                "paper_theta1_torque": _torque_difference(mine.get("backstepping-paper-theta1"),
                                                          mine.get("backstepping")),
                "contrast_torque": _torque_difference(mine.get("adaptive-jacobian"), mine.get("backstepping")),
                "contrast_error": _error_difference(mine.get("adaptive-jacobian"), mine.get("backstepping")),
                "paper_theta1_error": _error_difference(mine.get("backstepping-paper-theta1"),
                                                        mine.get("backstepping")),
            },
        }
    paper = next((r for r in runs if r.parametrization is not None and r.parametrization.adapted_map is not None), None)
    if paper is not None:
        T = paper.parametrization.adapted_map
        eigenvalues = np.linalg.eigvalsh(T @ T.T)
        out["adapted"] = {"n_adapted": int(T.shape[1]), "n_base": int(T.shape[0]),
                          "rank": int(np.linalg.matrix_rank(T)), "gain_eigenvalues": eigenvalues.tolist(),
                          "gain_eigenvalue_min": float(eigenvalues.min()),
                          "gain_eigenvalue_max": float(eigenvalues.max())}
    return out


def long_details(runs: Iterable[Any], truth: ParallelRobot, window: float = LONG_WINDOW) -> list[dict[str, Any]]:
    """The long runs: their metrics and the RMS error of each ``window`` seconds [m]."""
    rows = []
    for item in runs:
        t, norm = item.result.t, error_norm(item.result)
        edges = np.arange(t[0], t[-1] + 0.5 * window, window)
        windows = []
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            keep = (t >= a) & (t < b) if b < edges[-1] else (t >= a) & (t <= b)
            windows.append(float(np.sqrt(np.mean(norm[keep] ** 2))))
        rows.append({**item.metrics.as_dict(), "scenario": item.scenario, "controller": item.controller,
                     "window": window, "rms_error_windows": windows})
    return rows

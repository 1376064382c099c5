"""Figures of the paper's comparison beyond its own: differences, estimates, V, σ_min(A_p), the K_v sweep.

:func:`plot_study_figures` reads the runs of a reproduction (their labels are the
variants of :mod:`~parallel_adaptive.experiments.variants`) and writes, per scenario:

* ``<scenario>_difference.png``: backstepping minus contrast (|e|, |ṗ|, each torque),
  where the paper's figures overlay two curves that cannot be told apart;
* ``<scenario>_theta1_difference.png``: the paper's θ1 law minus the base-parameter law;
* ``<scenario>_estimates.png``: ``|T θ̂1 − θ_b| / |θ_b|`` and each ``θ̂7`` against its true value;
* ``<scenario>_lyapunov.png``: the paper's ``V(t)`` on a log scale;
* ``<scenario>_singularity_margin.png``: ``σ_min(A_p)(t)``, the near-singular passages shaded;

and ``kv_sweep.png`` (the contrast's ∫|e|dt and torque variation against K_v),
``measurement_torque_variation.png`` (the torque variation under each measurement
model), and for long runs ``<scenario>_long_error.png`` and ``<scenario>_long_estimates.png``.
Only ``matplotlib.figure.Figure`` is used, and every file is written atomically.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..files import check_output_folder, save_figure
from .margins import NEAR_SINGULAR, passages, singularity_margin
from .metrics import error_norm, lyapunov

if TYPE_CHECKING:
    from ..kinematics.robot import ParallelRobot

#: Labels of the paper's two laws and of the paper's θ1 law.
BACKSTEPPING, CONTRAST, PAPER_THETA1 = "backstepping", "adaptive-jacobian", "backstepping-paper-theta1"
#: Line style of each run, by label.
STYLES = {BACKSTEPPING: {"color": "tab:blue", "linestyle": "-"},
          CONTRAST: {"color": "tab:red", "linestyle": "--"},
          PAPER_THETA1: {"color": "tab:green", "linestyle": "-."}}
#: Samples between two points of the figures that evaluate the model along a run (V, σ_min).
STRIDE = 10


def _figure(rows: int = 1, size=(6.4, 3.6), sharex: bool = True):
    from matplotlib.figure import Figure

    figure = Figure(figsize=size, layout="constrained")
    axes = figure.subplots(rows, 1, sharex=sharex, squeeze=False)[:, 0]
    return figure, axes


def _finish(axes, xlabel: str = "t [s]") -> None:
    for cell in axes:
        cell.grid(True, alpha=0.3)
    axes[-1].set_xlabel(xlabel)


def _style(label: str) -> dict:
    return STYLES.get(label, {"color": "tab:purple", "linestyle": ":"})


def plot_difference(a, b, title: str, path: Path, dpi: int = 100) -> Path:
    """Four panels of ``a − b`` over time: |e| [mm], |ṗ| [m/s] and each torque [N·m or N]."""
    names = a.meta.get("actuated_joints") or [f"a{i + 1}" for i in range(a.tau.shape[1])]
    figure, axes = _figure(2 + len(names), (6.4, 1.7 * (2 + len(names))))
    axes[0].plot(a.t, 1e3 * (error_norm(a) - error_norm(b)), color="k", linewidth=1.0)
    axes[0].set_ylabel("Δ|e| [mm]")
    speed = [np.linalg.norm(r.x_dot[:, :2], axis=1) for r in (a, b)]
    axes[1].plot(a.t, speed[0] - speed[1], color="k", linewidth=1.0)
    axes[1].set_ylabel("Δ|ṗ| [m/s]")
    for j, name in enumerate(names):
        axes[2 + j].plot(a.t, a.tau[:, j] - b.tau[:, j], color="k", linewidth=1.0)
        axes[2 + j].set_ylabel(f"Δτ_{name}")
    axes[0].set_title(title, fontsize=10)
    _finish(axes)
    return save_figure(figure, path, dpi=dpi)


def plot_estimates(runs: dict, truth: ParallelRobot, title: str, path: Path, dpi: int = 100) -> Path:
    """``|T θ̂1 − θ_b| / |θ_b|`` (the identifiable part) and each ``θ̂7`` over time, the truth dotted."""
    first = next(iter(runs.values()))
    names = first.parametrization.kinematic_parameter_names
    figure, axes = _figure(1 + len(names), (6.4, 2.0 * (1 + len(names))))
    for label, item in runs.items():
        par, result = item.parametrization, item.result
        theta_b = par.base_parameters(truth)
        error = np.linalg.norm(par.to_base(result.estimates[:, :par.n_dynamic]) - theta_b, axis=1)
        axes[0].plot(result.t, error / np.linalg.norm(theta_b), label=label, linewidth=1.2, **_style(label))
        for i in range(len(names)):
            axes[1 + i].plot(result.t, 1e3 * result.estimates[:, par.n_dynamic + i], label=label, linewidth=1.2,
                             **_style(label))
    axes[0].set_ylabel("|T θ̂1 − θ_b| / |θ_b|")
    truths = first.parametrization.kinematic_parameters(truth)
    for i, name in enumerate(names):
        axes[1 + i].axhline(1e3 * truths[i], color="0.35", linestyle=":", linewidth=1.2, label=f"true {name}")
        axes[1 + i].set_ylabel(f"{name} estimate [mm]")
    axes[0].legend(fontsize=8)
    axes[1].legend(fontsize=8)
    axes[0].set_title(title, fontsize=10)
    _finish(axes)
    return save_figure(figure, path, dpi=dpi)


def plot_lyapunov(runs: dict, truth: ParallelRobot, title: str, path: Path, dpi: int = 100) -> Path:
    """The paper's ``V(t)`` of each run on a log scale (θ̃1 in each run's own coordinates)."""
    figure, axes = _figure()
    for label, item in runs.items():
        samples = np.arange(0, len(item.result.t), STRIDE)
        values = lyapunov(item.result, truth, item.parametrization, samples=samples)
        axes[0].semilogy(item.result.t[samples], values, label=label, linewidth=1.2, **_style(label))
    axes[0].set_ylabel("V")
    axes[0].legend(fontsize=8)
    axes[0].set_title(title, fontsize=10)
    _finish(axes)
    return save_figure(figure, path, dpi=dpi)


def plot_singularity_margin(runs: dict, truth: ParallelRobot, threshold: float, title: str, path: Path,
                            dpi: int = 100) -> Path:
    """``σ_min(A_p)(t)`` of each run with the passages below ``threshold`` shaded, and |e| below it."""
    figure, axes = _figure(2, (6.4, 4.8))
    shaded = False
    for label, item in runs.items():
        t, margin = singularity_margin(item.result, truth, STRIDE)
        axes[0].plot(t, margin, label=label, linewidth=1.2, **_style(label))
        axes[1].semilogy(item.result.t, 1e3 * error_norm(item.result), label=label, linewidth=1.2, **_style(label))
        if not shaded:
            for start, end in passages(t, margin, threshold):
                for cell in axes:
                    cell.axvspan(start, end, color="tab:orange", alpha=0.25, linewidth=0,
                                 label=None if shaded else f"σ_min < {threshold:g} ({label})")
                    shaded = True
    axes[0].axhline(threshold, color="0.35", linestyle=":", linewidth=1.0)
    axes[0].set_ylabel("σ_min(A_p)")
    axes[1].set_ylabel("|e| [mm], log scale")
    axes[0].legend(fontsize=8)
    axes[0].set_title(title, fontsize=10)
    _finish(axes)
    return save_figure(figure, path, dpi=dpi)


def plot_sweep(values: dict[str, list[tuple[float, float, float]]], reference: dict[str, tuple[float, float]],
               path: Path, dpi: int = 100) -> Path:
    """∫|e|dt [mm s] and torque total variation against K_v, a line per scenario; the backstepping law dotted.

    Args:
        values: ``{scenario: [(K_v, ∫|e|dt [m s], TV), ...]}``.
        reference: ``{scenario: (∫|e|dt [m s], TV)}`` of the backstepping law.
        path: The PNG file.
        dpi: Resolution.
    """
    figure, axes = _figure(2, (6.4, 4.8))
    for (scenario, points), color in zip(values.items(), ("tab:blue", "tab:red", "tab:green"), strict=False):
        points = sorted(points)
        kv = [p[0] for p in points]
        axes[0].plot(kv, [1e3 * p[1] for p in points], marker="o", color=color, label=f"contrast, {scenario}")
        axes[1].plot(kv, [p[2] for p in points], marker="o", color=color, label=f"contrast, {scenario}")
        if scenario in reference:
            axes[0].axhline(1e3 * reference[scenario][0], color=color, linestyle=":", label=f"backstepping, {scenario}")
            axes[1].axhline(reference[scenario][1], color=color, linestyle=":", label=f"backstepping, {scenario}")
    axes[0].set_ylabel("∫|e|dt [mm s]")
    axes[1].set_ylabel("τ total variation [N·m]")
    axes[0].set_yscale("log")
    axes[1].set_yscale("log")
    axes[0].legend(fontsize=7)
    axes[0].set_title("Contrast against K_v (the other gains at 1)", fontsize=10)
    _finish(axes, "K_v")
    return save_figure(figure, path, dpi=dpi)


def plot_bars(values: dict[str, dict[str, float]], ylabel: str, title: str, path: Path, dpi: int = 100) -> Path:
    """Grouped bars: ``{group: {bar: value}}`` on a log axis."""
    figure, axes = _figure(size=(6.4, 3.6), sharex=False)
    groups = list(values)
    bars = list(dict.fromkeys(name for group in values.values() for name in group))
    width = 0.8 / max(len(bars), 1)
    for k, name in enumerate(bars):
        heights = [values[group].get(name, np.nan) for group in groups]
        axes[0].bar(np.arange(len(groups)) + (k - 0.5 * (len(bars) - 1)) * width, heights, width, label=name)
    axes[0].set_xticks(np.arange(len(groups)), groups, fontsize=8)
    axes[0].set_yscale("log")
    axes[0].set_ylabel(ylabel)
    axes[0].legend(fontsize=7)
    axes[0].set_title(title, fontsize=10)
    axes[0].grid(True, axis="y", alpha=0.3)
    return save_figure(figure, path, dpi=dpi)


def plot_long(runs: dict, truth: ParallelRobot, scenario: str, out_dir: Path, dpi: int = 100) -> list[Path]:
    """The long runs: |e| on a log scale, and the estimates."""
    figure, axes = _figure()
    for label, item in runs.items():
        axes[0].semilogy(item.result.t, 1e3 * error_norm(item.result), label=label, linewidth=1.0, **_style(label))
    axes[0].set_ylabel("|e| [mm], log scale")
    axes[0].legend(fontsize=8)
    duration = next(iter(runs.values())).result.t[-1]
    axes[0].set_title(f"Task error over {duration:.0f} s ({scenario})", fontsize=10)
    _finish(axes)
    paths = [save_figure(figure, out_dir / f"{scenario}_long_error.png", dpi=dpi)]
    paths.append(plot_estimates(runs, truth, f"Estimates over {duration:.0f} s ({scenario})",
                                out_dir / f"{scenario}_long_estimates.png", dpi))
    return paths


def plot_study_figures(runs: Sequence, truth: ParallelRobot, out_dir: str | Path, long_runs: Iterable = (),
                       dpi: int = 100) -> list[Path]:
    """Write the figures of the module for the runs of a reproduction (those whose runs are there).

    Args:
        runs: The :class:`~parallel_adaptive.experiments.reproduce.Run` items.
        truth: The plant.
        out_dir: The folder (created).
        long_runs: The long runs, if any.
        dpi: Resolution of the PNG files.

    Returns:
        The paths written.

    Raises:
        OutputError: ``out_dir`` cannot be written.
    """
    out_dir = check_output_folder(out_dir)
    paths = []
    scenarios = list(dict.fromkeys(r.scenario for r in runs))
    for scenario in scenarios:
        mine = {r.controller: r for r in runs if r.scenario == scenario}
        laws = {label: mine[label] for label in (BACKSTEPPING, PAPER_THETA1, CONTRAST) if label in mine}
        if BACKSTEPPING in mine and CONTRAST in mine:
            paths.append(plot_difference(mine[BACKSTEPPING].result, mine[CONTRAST].result,
                                         f"Backstepping minus contrast ({scenario})",
                                         out_dir / f"{scenario}_difference.png", dpi))
        if BACKSTEPPING in mine and PAPER_THETA1 in mine:
            paths.append(plot_difference(mine[PAPER_THETA1].result, mine[BACKSTEPPING].result,
                                         f"Paper's θ1 law minus base-parameter law ({scenario})",
                                         out_dir / f"{scenario}_theta1_difference.png", dpi))
        adaptive = {label: item for label, item in laws.items() if item.parametrization is not None}
        if adaptive:
            paths.append(plot_estimates(adaptive, truth, f"Estimates ({scenario})",
                                        out_dir / f"{scenario}_estimates.png", dpi))
            backstepping = {label: item for label, item in adaptive.items() if label != CONTRAST}
            if backstepping:
                paths.append(plot_lyapunov(backstepping, truth, f"Lyapunov function V ({scenario})",
                                           out_dir / f"{scenario}_lyapunov.png", dpi))
            margin_runs = {label: item for label, item in adaptive.items() if label != PAPER_THETA1}
            paths.append(plot_singularity_margin(margin_runs, truth, NEAR_SINGULAR,
                                                 f"Margin of the parallel singularity ({scenario})",
                                                 out_dir / f"{scenario}_singularity_margin.png", dpi))
    sweep, reference = {}, {}
    for item in runs:
        variant = item.variant
        if variant is not None and variant.kind == CONTRAST and variant.group in ("kv", "comparison") \
                and variant.measurement == "ideal" and not variant.x_noise:
            kv = dict(variant.options).get("kv", 0.5)
            sweep.setdefault(item.scenario, []).append((float(kv), item.metrics.integral_error,
                                                        item.metrics.torque_variation_all))
        if item.controller == BACKSTEPPING:
            reference[item.scenario] = (item.metrics.integral_error, item.metrics.torque_variation_all)
    if any(len(points) > 1 for points in sweep.values()):
        paths.append(plot_sweep(sweep, reference, out_dir / "kv_sweep.png", dpi))
    bars: dict[str, dict[str, float]] = {}
    for item in runs:
        variant = item.variant
        if variant is not None and (variant.group == "measurement" or item.controller in (BACKSTEPPING, CONTRAST)):
            law = "backstepping" if variant.kind == BACKSTEPPING else "contrast"
            bars.setdefault(f"{item.scenario}\n{law}", {})[variant.measurement_text] = item.metrics.torque_variation_all
    if any(len(group) > 1 for group in bars.values()):
        paths.append(plot_bars(bars, "τ total variation [N·m]", "Torque variation under each measurement model",
                               out_dir / "measurement_torque_variation.png", dpi))
    long_runs = list(long_runs)
    for scenario in dict.fromkeys(r.scenario for r in long_runs):
        mine = {r.controller: r for r in long_runs if r.scenario == scenario and r.parametrization is not None}
        if mine:
            paths += plot_long(mine, truth, scenario, out_dir, dpi)
    return paths

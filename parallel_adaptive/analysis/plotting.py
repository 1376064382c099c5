"""Figures of recorded runs with matplotlib, independent of any display.

:func:`plot_paper_figures` draws the paper's figure set for one scenario with
several runs overlaid (Figs. 4–12 for the set point, 13–21 for the circle):
the path in the plane with the target, the task error norm, the end-effector
speed, each active coordinate, its rate and its torque. :func:`plot_result` draws
a one-page overview of a single run. Only ``matplotlib.figure.Figure`` is used (no
pyplot), so nothing depends on the backend or a display. Every file is written
atomically (:func:`parallel_adaptive.files.save_figure`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..files import check_output_file, check_output_folder, save_figure
from .metrics import actuated_indices, error_norm, orientation_error, result_units
from .series import check_result

if TYPE_CHECKING:
    from ..simulation.results import SimulationResult

#: First figure number of each of the paper's scenarios.
PAPER_FIRST_FIGURE = {"setpoint": 4, "circle": 13}
#: Line styles cycled over the runs of a comparison.
_STYLES = ({"color": "tab:blue", "linestyle": "-"}, {"color": "tab:red", "linestyle": "--"},
           {"color": "tab:green", "linestyle": "-."}, {"color": "tab:purple", "linestyle": ":"})
#: Axis words of the efforts, by ``Units.effort_name``.
_EFFORTS = {"torque": "torques", "force": "forces", "force/torque": "forces/torques"}
_REFERENCE_STYLE = {"color": "0.35", "linestyle": ":", "linewidth": 1.2}


def _figure(size=(6.4, 4.0)):
    from matplotlib.figure import Figure

    return Figure(figsize=size, layout="constrained")


def _joint_names(result) -> list[str]:
    names = result.meta.get("actuated_joints") or result.meta.get("active_joints")
    return list(names) if names else [f"a{i + 1}" for i in range(result.tau.shape[1])]




def _label(name: str, result) -> str:
    return name if result.completed else f"{name} ({result.status})"


def _draw_path(axes, results: dict) -> None:
    """End-effector paths in the plane of the first two task coordinates, with the reference and the start."""
    reference = next((r.x_desired for r in results.values() if r.x_desired is not None), None)
    if reference is not None:
        if np.ptp(reference, axis=0).max() < 1e-12:
            axes.plot(reference[0, 0], reference[0, 1], marker="*", color="k", markersize=12, linestyle="none",
                      label="target")
        else:
            axes.plot(reference[:, 0], reference[:, 1], label="reference", **_REFERENCE_STYLE)
    starts = []
    for (name, result), style in zip(results.items(), _cycle(len(results)), strict=True):
        axes.plot(result.x[:, 0], result.x[:, 1], label=_label(name, result), **style)
        start = (float(result.x[0, 0]), float(result.x[0, 1]))
        axes.plot(*start, marker="o", color=style["color"], markersize=7, markerfacecolor="none", linestyle="none",
                  label=None if starts else "start")
        starts.append(start)
    units = result_units(next(iter(results.values())))
    axes.set_xlabel(units.coordinate_label(0))
    axes.set_ylabel(units.coordinate_label(1))
    if units.task_units[0] == units.task_units[1]:
        axes.set_aspect("equal", adjustable="datalim")


def _cycle(count: int):
    return [_STYLES[i % len(_STYLES)] for i in range(count)]


def _series(result, quantity: str, joint: int = 0) -> tuple[np.ndarray, str]:
    """A time series of a run and its axis label, in the unit of the run's task or actuator."""
    names = _joint_names(result)
    units = result_units(result)
    if quantity == "error":
        label = "|p − p_d| [mm]" if units.angle_rows else "|e| = |x − x_d| [mm]"
        return 1e3 * error_norm(result), label
    if quantity == "angle_error":
        return np.degrees(orientation_error(result)), "angle error [deg]"
    if quantity == "speed":
        return np.linalg.norm(result.x_dot[:, list(units.position_rows)], axis=1), "|ṗ| [m/s]"
    if quantity == "q":
        return result.q[:, actuated_indices(result)[0][joint]], f"q_{names[joint]} [{units.coordinate_unit(joint)}]"
    if quantity == "qdot":
        return result.v[:, actuated_indices(result)[1][joint]], f"q̇_{names[joint]} [{units.rate_unit(joint)}]"
    if quantity == "torque":
        return result.tau[:, joint], f"τ_{names[joint]} [{units.effort_unit(joint)}]"
    raise ValueError(f"unknown quantity {quantity!r}")


def _draw_series(axes, results: dict, quantity: str, joint: int = 0, log: bool = False) -> None:
    label = ""
    for (name, result), style in zip(results.items(), _cycle(len(results)), strict=True):
        values, label = _series(result, quantity, joint)
        draw = axes.semilogy if log else axes.plot
        draw(result.t, values, label=_label(name, result), linewidth=1.2, **style)
    axes.set_xlabel("t [s]")
    axes.set_ylabel(label)
    axes.grid(True, alpha=0.3)


def _limit_log_axis(axes, results: dict, quantity: str = "error") -> None:
    """Keep a log axis of |e| readable: a run that starts on its reference has |e(0)| ≈ 1e-14."""
    floor = []
    for result in results.values():
        values, _ = _series(result, quantity)
        late = values[result.t >= result.t[0] + 0.02 * (result.t[-1] - result.t[0])]
        late = late[np.isfinite(late) & (late > 0)]
        if late.size:
            floor.append(late.min())
    if floor:
        axes.set_ylim(bottom=0.5 * min(floor))


def _save(figure, path: Path, dpi: int) -> Path:
    return save_figure(figure, path, dpi=dpi)


def paper_figure_list(joint_names: Sequence[str], scenario_name: str,
                      first: int | None = None, angles: bool = False) -> list[tuple[str, str, int]]:
    """``(file stem, quantity, joint)`` of each figure, numbered from the paper's first one.

    Args:
        joint_names: The active joints, one figure of each per-joint quantity each.
        scenario_name: Part of the stems; also picks the paper's first number
            (:data:`PAPER_FIRST_FIGURE`, 1 for other names).
        first: Number of the first figure, instead of the paper's.
        angles: Whether the task holds angles: then an angle-error figure follows
            the (position) error's.
    """
    number = PAPER_FIRST_FIGURE.get(scenario_name, 1) if first is None else first
    items = [("path", "path", 0), ("error", "error", 0)]
    if angles:
        items.append(("angle_error", "angle_error", 0))
    items.append(("speed", "speed", 0))
    for quantity, stem in (("q", "q"), ("qdot", "qdot"), ("torque", "torque")):
        items += [(f"{stem}_{name}", quantity, j) for j, name in enumerate(joint_names)]
    return [(f"fig{number + k:02d}_{scenario_name}_{stem}", quantity, joint)
            for k, (stem, quantity, joint) in enumerate(items)]


_TITLES = {"path": "End-effector path", "error": "Task error", "angle_error": "Task angle error",
           "speed": "End-effector speed",
           "q": "Active joint {joint}", "qdot": "Rate of joint {joint}", "torque": "{effort} at joint {joint}"}


def plot_paper_figures(results: dict[str, SimulationResult], scenario_name: str, out_dir: str | Path,
                       first: int | None = None, dpi: int = 100) -> list[Path]:
    """Write the paper's figure set for one scenario, every run overlaid.

    Args:
        results: ``{legend name: SimulationResult}``; all of the same robot.
        scenario_name: Used in file names; ``"setpoint"`` is numbered from Fig. 4 and
            ``"circle"`` from Fig. 13 like the paper, others from 1.
        out_dir: Folder of the PNG files (created).
        first: Number of the first figure, instead of the paper's.
        dpi: Resolution of the PNG files.

    The task-error figure has two panels, linear (as in the paper) and logarithmic.
    Axes are labelled in the units of the robot's task and actuators: the
    position error in mm and the angle error in deg, apart; each actuator's
    coordinate, rate and effort in m, m/s and N (prismatic) or rad, rad/s and N·m
    (revolute).

    Returns:
        The paths written, in figure order: ``figNN_<scenario>_path.png``, ``_error``,
        ``_angle_error`` (a task with angles), ``_speed``, then ``_q_<joint>``, ``_qdot_<joint>``,
        ``_torque_<joint>`` for each active joint.

    Raises:
        OutputError: ``out_dir`` cannot be written (checked before drawing).
        ValueError: ``results`` is empty.
    """
    if not results:
        raise ValueError("plot_paper_figures needs at least one result")
    out_dir = check_output_folder(out_dir)
    first_result = next(iter(results.values()))
    joint_names = _joint_names(first_result)
    units = result_units(first_result)
    angles = bool(units.angle_rows)
    paths = []
    for stem, quantity, joint in paper_figure_list(joint_names, scenario_name, first, angles=angles):
        number = int(stem[3:5])
        effort = "Force" if units.effort_unit(joint) == "N" else "Torque"
        title = f"Fig. {number}: {_TITLES[quantity].format(joint=joint_names[joint], effort=effort)} ({scenario_name})"
        if quantity in ("error", "angle_error"):
            figure = _figure((6.4, 5.6))
            linear, logarithmic = figure.subplots(2, 1, sharex=True)
            _draw_series(linear, results, quantity)
            _draw_series(logarithmic, results, quantity, log=True)
            _limit_log_axis(logarithmic, results, quantity)
            linear.set_xlabel("")
            logarithmic.set_ylabel(f"{_series(first_result, quantity)[1]}, log scale")
            axes = linear
        else:
            figure = _figure((5.2, 4.6) if quantity == "path" else (6.4, 3.6))
            axes = figure.add_subplot()
            if quantity == "path":
                _draw_path(axes, results)
            else:
                _draw_series(axes, results, quantity, joint)
        axes.set_title(title, fontsize=10)
        axes.legend(fontsize=8)
        paths.append(_save(figure, out_dir / f"{stem}.png", dpi))
    return paths


def plot_result(result: SimulationResult | str | Path, path: str | Path, name: str | None = None,
                dpi: int = 100) -> Path:
    """A one-page overview of one run: path, |e|, |ṗ|, active coordinates, rates, efforts.

    Axes are labelled in the units of the robot's task and actuators; a task with
    angles has its angle error [deg] on a right-hand axis of the error panel, and
    a robot with prismatic and revolute actuators names each one's unit in the legends.

    Args:
        result: The run, or the path of a saved one (read by ``pa.load_result``).
        path: The PNG file to write.
        name: The run's name in the title and legend; the controller's by default.
        dpi: Resolution of the PNG file.

    Returns:
        The PNG file written (``.png`` replaces another suffix).

    Raises:
        InvalidInputError: ``result`` is neither a result nor a path.
        ResultFileError: The path is not a readable result file.
        OutputError: The file cannot be written (checked before drawing).
    """
    result = check_result(result, "plot_result")
    path = Path(path)
    if path.suffix != ".png":
        path = path.with_suffix(".png")
    check_output_file(path)
    name = name or str(result.meta.get("controller", "run"))
    single = {name: result}
    figure = _figure((12.0, 7.0))
    grid = figure.subplots(2, 3)
    has_plane = result.x.shape[1] >= 2
    if has_plane:
        _draw_path(grid[0, 0], single)
        grid[0, 0].legend(fontsize=8)
    else:
        grid[0, 0].set_axis_off()
    units = result_units(result)
    log = result.x_desired is not None
    _draw_series(grid[0, 1], single, "error", log=log)
    if log:
        _limit_log_axis(grid[0, 1], single)
    if units.angle_rows and units.position_rows:
        angle_axes = grid[0, 1].twinx()
        values, label = _series(result, "angle_error")
        (angle_axes.semilogy if log else angle_axes.plot)(result.t, values, color="tab:orange", linestyle="--",
                                                           linewidth=1.0, label="angle")
        if log:
            _limit_log_axis(angle_axes, single, "angle_error")
        angle_axes.set_ylabel(f"{label} (dashed)")
    _draw_series(grid[0, 2], single, "speed")
    labels = {"q": f"active coordinates [{units.coordinate_label_of_actuators}]",
              "qdot": f"active rates [{units.rate_label}]",
              "torque": f"{_EFFORTS[units.effort_name]} τ [{units.effort_label}]"}
    mixed = len(units.effort_groups()) > 1
    unit_of = {"q": units.coordinate_unit, "qdot": units.rate_unit, "torque": units.effort_unit}
    for cell, quantity in zip(grid[1], labels, strict=True):
        for joint, joint_name in enumerate(_joint_names(result)):
            values, _ = _series(result, quantity, joint)
            legend = f"{joint_name} [{unit_of[quantity](joint)}]" if mixed else joint_name
            cell.plot(result.t, values, label=legend, linewidth=1.2)
        cell.set_xlabel("t [s]")
        cell.set_ylabel(labels[quantity])
        cell.grid(True, alpha=0.3)
        cell.legend(fontsize=8)
    figure.suptitle(f"{result.meta.get('robot', '')}: {name}, {result.status}", fontsize=11)
    return _save(figure, path, dpi)

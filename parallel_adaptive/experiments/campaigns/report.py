"""A campaign's Markdown summary (``report.md``) and its figures (PNG).

Success means: the run completed and its final |e| is below the campaign's
tolerance (so a settling time to that tolerance exists). Distributions are over the
runs that completed; the settling time over those that settled. When several
controllers ran, they are compared pairwise on the draws both completed (same
robot, same noise): who has the lower RMS error how often, median differences,
and the Wilcoxon signed-rank test of the RMS errors (from 6 pairs on).
"""

from __future__ import annotations

import itertools
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...files import save_figure, write_text
from ...model.units import Units

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .spec import CampaignSpec

_DEGREES = 180.0 / math.pi
#: (column, label, scale to the unit shown, format) of the distributions, for a
#: task of lengths and revolute actuators (see :func:`distributions` for the others).
DISTRIBUTIONS = (
    ("settling_time", "settling time [s]", 1.0, ".3g"),
    ("rms_error", "rms \\|e\\| [mm]", 1e3, ".3g"),
    ("final_error", "final \\|e\\| [mm]", 1e3, ".3g"),
    ("peak_torque_all", "peak \\|τ\\| [N·m]", 1.0, ".3g"),
    ("theta7_error_norm", "final \\|θ̃7\\| [mm]", 1e3, ".3g"),
    ("theta1_relative_error", "final \\|θ̃1\\|/\\|θ1\\|", 1.0, ".3g"),
    ("theta1_max_ratio", "max_t \\|θ̂1\\|/\\|θ̂1(0)\\|", 1.0, ".4g"),
    ("theta7_max_ratio", "max_t \\|θ̂7\\|/\\|θ̂7(0)\\|", 1.0, ".4g"),
    ("theta1_max_drift", "max_t \\|θ̂1 − θ̂1(0)\\|/\\|θ̂1(0)\\|", 1.0, ".3g"),
    ("theta7_max_drift", "max_t \\|θ̂7 − θ̂7(0)\\|/\\|θ̂7(0)\\|", 1.0, ".3g"),
)


def distributions(units: Units) -> tuple[tuple[str, str, float, str], ...]:
    """The distributions' rows for a robot: errors in mm and deg apart, efforts in its actuators' unit.

    A task with angles has its position error called |p − p_d| and the angle
    error's rows (in deg) after it; the peak effort is in N·m (revolute
    actuators), N (prismatic), or both units for a robot with both (the peak is
    then the largest number over all actuators, each in its own unit).
    """
    e = "\\|p−p_d\\|" if units.angle_rows else "\\|e\\|"
    rows = [("settling_time", "settling time [s]", 1.0, ".3g"),
            ("rms_error", f"rms {e} [mm]", 1e3, ".3g"),
            ("final_error", f"final {e} [mm]", 1e3, ".3g")]
    if units.angle_rows:
        rows += [("orientation_rms_error", "rms angle error [deg]", _DEGREES, ".3g"),
                 ("orientation_final_error", "final angle error [deg]", _DEGREES, ".3g")]
    rows.append(("peak_torque_all", f"peak \\|τ\\| [{units.effort_label}]", 1.0, ".3g"))
    return (*rows, *DISTRIBUTIONS[4:])


FAILURE_STATUSES = ("diverged", "singularity", "assembly_failed", "unreachable", "timeout", "error")
#: Failed runs listed in the report.
MAX_LISTED_FAILURES = 30


def _by_controller(spec: CampaignSpec, rows: list[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    return {label: [row for row in rows if row["controller"] == label] for label in spec.labels}


def _completed(rows: list[dict[str, Any]], column: str, scale: float = 1.0) -> np.ndarray:
    values = np.array([scale * row.get(column, math.nan) for row in rows if row["status"] == "completed"],
                      dtype=float)
    return values[np.isfinite(values)]


def _cell(values: np.ndarray, spec: str) -> str:
    if values.size == 0:
        return "–"
    median, low, high = np.median(values), values.min(), values.max()
    return f"{median:{spec}} [{low:{spec}}, {high:{spec}}]"


def _outcomes(groups: dict[str, list[dict[str, Any]]]) -> list[str]:
    lines = ["| controller | runs | success | completed | " + " | ".join(FAILURE_STATUSES) + " |",
             "|---|---:|---:|---:|" + "---:|" * len(FAILURE_STATUSES)]
    for label, rows in groups.items():
        n = len(rows)
        success = sum(row["success"] for row in rows)
        counts = [sum(row["status"] == status for row in rows) for status in ("completed", *FAILURE_STATUSES)]
        rate = f"{success} ({100 * success / n:.0f} %)" if n else "–"
        lines.append(f"| {label} | {n} | {rate} | " + " | ".join(str(c) for c in counts) + " |")
    return lines


def _distributions(groups: dict[str, list[dict[str, Any]]], units: Units) -> list[str]:
    labels = list(groups)
    lines = ["| metric | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    for column, name, scale, spec in distributions(units):
        cells = []
        for rows in groups.values():
            values = _completed(rows, column, scale)
            if column == "settling_time":
                settled = values[np.isfinite(values)]
                completed = sum(row["status"] == "completed" for row in rows)
                cells.append(f"{_cell(settled, spec)}, {settled.size}/{completed} settled")
            else:
                cells.append(_cell(values, spec))
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def _paired(groups: dict[str, list[dict[str, Any]]], units: Units) -> list[str]:
    from scipy.stats import wilcoxon

    e = "\\|p−p_d\\|" if units.angle_rows else "\\|e\\|"
    lines = [f"| A vs B | draws | success both / A only / B only / neither | A lower rms {e} | "
             f"median Δ rms {e} (B − A) [mm] | median Δ peak \\|τ\\| [{units.effort_label}] | "
             f"Wilcoxon p (rms {e}) |",
             "|---|---:|---|---:|---:|---:|---:|"]
    for (a, rows_a), (b, rows_b) in itertools.combinations(groups.items(), 2):
        by_run_b = {row["run"]: row for row in rows_b}
        pairs = [(row, by_run_b[row["run"]]) for row in rows_a if row["run"] in by_run_b]
        both = [(x, y) for x, y in pairs if x["status"] == y["status"] == "completed"]
        success = [sum(x["success"] and y["success"] for x, y in pairs),
                   sum(x["success"] and not y["success"] for x, y in pairs),
                   sum(y["success"] and not x["success"] for x, y in pairs),
                   sum(not x["success"] and not y["success"] for x, y in pairs)]
        rms = np.array([(x["rms_error"], y["rms_error"]) for x, y in both]).reshape(-1, 2)
        peak = np.array([(x["peak_torque_all"], y["peak_torque_all"]) for x, y in both]).reshape(-1, 2)
        lower = f"{int(np.sum(rms[:, 0] < rms[:, 1]))}/{len(both)}" if both else "–"
        delta = f"{1e3 * np.median(rms[:, 1] - rms[:, 0]):.3g}" if both else "–"
        delta_peak = f"{np.median(peak[:, 1] - peak[:, 0]):.3g}" if both else "–"
        p = "–"
        if len(both) >= 6 and np.any(rms[:, 0] != rms[:, 1]):
            p = f"{wilcoxon(rms[:, 0], rms[:, 1]).pvalue:.3g}"
        lines.append(f"| {a} vs {b} | {len(pairs)} | {' / '.join(map(str, success))} | {lower} | {delta} | "
                     f"{delta_peak} | {p} |")
    return lines


def _failures(rows: list[dict[str, Any]]) -> list[str]:
    failed = [row for row in rows if row["status"] != "completed"]
    if not failed:
        return ["None: every run completed."]
    lines = ["| run | controller | seed | status | reason |", "|---:|---|---:|---|---|"]
    for row in failed[:MAX_LISTED_FAILURES]:
        reason = row["reason"].replace("|", "\\|")
        lines.append(f"| {row['run']} | {row['controller']} | {row['seed']} | {row['status']} | "
                     f"{reason[:200]} |")
    if len(failed) > MAX_LISTED_FAILURES:
        lines.append(f"\n… and {len(failed) - MAX_LISTED_FAILURES} more (see runs.csv).")
    return lines


def write_report(spec: CampaignSpec, rows: list[dict[str, Any]], out_dir: str | os.PathLike[str],
                 units: Units | None = None) -> tuple[Path, list[Path]]:
    """Write ``report.md`` and the figures into ``out_dir``, each atomically.

    The report gives the settings, the outcomes per controller, the distributions
    of the metrics over the completed runs, the paired comparison of the
    controllers (with more than one) and the failed runs; the figures are PNGs
    (success rates, settling time, RMS error, peak torque, parameter errors, and
    the paired RMS errors with more than one controller). Every quantity is in
    the robot's units: position errors in mm, angle errors (a task with angles)
    in deg, efforts and the torque limit in N·m for revolute actuators and N for
    prismatic ones.

    Args:
        spec: The campaign.
        rows: Its rows (``runs.csv``'s, typed as :func:`~.store.parse_row` reads them).
        out_dir: The folder to write into.
        units: The units of the campaign's robot (``robot.units``); if None, its
            robot is loaded for them.

    Returns:
        ``(report, figures)``: the path of ``report.md`` and those of the figures.

    Raises:
        OutputError: A file cannot be written.
    """
    if units is None:
        from ...kinematics.robot import load_robot

        units = load_robot(spec.robot, parameters=spec.around).units
    out_dir = Path(out_dir)
    groups = _by_controller(spec, rows)
    figures = _figures(spec, groups, out_dir, units)
    values = spec.to_dict()
    e = "|p−p_d|" if units.angle_rows else "|e|"
    settings = [("robot", values["robot"]), ("scenario", values["scenario"]), ("draws", values["runs"]),
                ("seed", values["seed"]), ("controllers", ", ".join(values["controllers"])),
                ("draws around", f"parameter set '{values['around']}'"), ("perturbation", values["perturb"]),
                ("noise (σ)", values["noise"]), ("fault", values["fault"]),
                (f"{units.effort_name} limit [{units.effort_label}]", values["torque_limit"]),
                ("duration [s]", values["duration"]),
                ("plant step [s]", values["dt"]), ("success", f"completed and final {e} < "
                                                              f"{1e3 * spec.tolerance:g} mm")]
    text = [f"# Campaign: {spec.robot} / {spec.scenario}", "", "| setting | value |", "|---|---|"]
    text += [f"| {key} | {str(value).replace('|', chr(92) + '|')} |" for key, value in settings]
    text += ["", "## Outcomes", "", *_outcomes(groups), "",
             "## Distributions", "",
             "Median [min, max] over the runs that completed (settling time: over those that settled).", "",
             *_distributions(groups, units), ""]
    if len(groups) > 1:
        text += ["## Paired comparison", "",
                 "On the same draws (same robot, same noise); Δ is B − A over the draws both completed.", "",
                 *_paired(groups, units), ""]
    text += ["## Failed runs", "", *_failures(rows), "", "## Figures", ""]
    text += [f"![{path.stem.replace('_', ' ')}]({path.name})" for path in figures]
    path = write_text(out_dir / "report.md", "\n".join(text) + "\n")
    return path, figures


# -- figures -----------------------------------------------------------------------
def _figure(size: tuple[float, float] = (6.4, 3.6)) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=size, layout="constrained")


def _strip(axes: Axes, groups: dict[str, list[dict[str, Any]]], column: str, scale: float, ylabel: str) -> None:
    """Box plot and the individual runs (deterministic jitter), one column per controller."""
    rng = np.random.default_rng(0)
    data = []
    for rows in groups.values():
        data.append(_completed(rows, column, scale))
    positions = np.arange(1, len(data) + 1)
    if any(d.size for d in data):
        axes.boxplot([d if d.size else [np.nan] for d in data], positions=positions, widths=0.5,
                     showfliers=False)
    for x, values in zip(positions, data, strict=True):
        axes.plot(x + rng.uniform(-0.12, 0.12, values.size), values, "o", markersize=3.5, alpha=0.7)
    axes.set_xticks(positions, list(groups), rotation=15, ha="right", fontsize=8)
    axes.set_ylabel(ylabel)
    axes.grid(True, axis="y", alpha=0.3)


def _save(figure: Figure, path: Path) -> Path:
    return save_figure(figure, path, dpi=110)


def _figures(spec: CampaignSpec, groups: dict[str, list[dict[str, Any]]], out_dir: Path,
             units: Units) -> list[Path]:
    paths = []
    labels = list(groups)
    figure = _figure()
    axes = figure.add_subplot()
    rates = [sum(r["success"] for r in rows) / len(rows) if rows else 0.0 for rows in groups.values()]
    bars = axes.bar(range(len(labels)), [100 * r for r in rates], color="tab:blue")
    for bar, rows in zip(bars, groups.values(), strict=True):
        axes.annotate(f"{sum(r['success'] for r in rows)}/{len(rows)}", (bar.get_x() + bar.get_width() / 2,
                      bar.get_height()), ha="center", va="bottom", fontsize=8)
    axes.set_xticks(range(len(labels)), labels, rotation=15, ha="right", fontsize=8)
    axes.set_ylim(0, 110)
    e = "|p−p_d|" if units.angle_rows else "|e|"
    axes.set_ylabel(f"success [%] (final {e} < {1e3 * spec.tolerance:g} mm)")
    paths.append(_save(figure, out_dir / "success_rate.png"))
    strips = [("settling_time", "settling_time", "settling time [s] (runs that settled)", 1.0),
              ("rms_error", "rms_error", f"rms {e} [mm]", 1e3)]
    if units.angle_rows:
        strips.append(("orientation_rms_error", "rms_angle_error", "rms angle error [deg]", _DEGREES))
    strips.append(("peak_torque_all", "peak_torque", f"peak |τ| [{units.effort_label}]", 1.0))
    for column, name, ylabel, scale in strips:
        figure = _figure()
        _strip(figure.add_subplot(), groups, column, scale, ylabel)
        paths.append(_save(figure, out_dir / f"{name}.png"))
    figure = _figure((9.6, 3.6))
    left, right = figure.subplots(1, 2)
    _strip(left, groups, "theta7_error_norm", 1e3, "final |θ̃7| [mm]")
    _strip(right, groups, "theta1_relative_error", 1.0, "final |θ̃1| / |θ1|")
    paths.append(_save(figure, out_dir / "parameter_errors.png"))
    if len(groups) > 1:
        paths.append(_paired_figure(groups, out_dir / "paired_rms_error.png", e))
    return paths


def _paired_figure(groups: dict[str, list[dict[str, Any]]], path: Path, e: str = "|e|") -> Path:
    """Draw by draw, the RMS error of every other controller minus the first one's."""
    (first, reference), *others = groups.items()
    figure = _figure((6.4, 3.6))
    axes = figure.add_subplot()
    by_run = {row["run"]: row for row in reference if row["status"] == "completed"}
    for k, (label, rows) in enumerate(others):
        pairs = [(row["run"], 1e3 * (row["rms_error"] - by_run[row["run"]]["rms_error"])) for row in rows
                 if row["status"] == "completed" and row["run"] in by_run]
        if pairs:
            run, delta = np.array(pairs).T
            offset = 0.25 * (k - (len(others) - 1) / 2) / max(1, len(others))
            axes.plot(run + offset, delta, "o", markersize=4, alpha=0.8, label=label)
    axes.axhline(0.0, color="0.4", linestyle=":", linewidth=1)
    from matplotlib.ticker import MaxNLocator

    axes.xaxis.set_major_locator(MaxNLocator(integer=True))
    axes.set_xlabel("run (draw)")
    axes.set_ylabel(f"rms {e} − rms {e} of {first} [mm]")
    axes.grid(True, alpha=0.3)
    if others:
        axes.legend(fontsize=8)
    return _save(figure, path)

"""The paper's comparison: scenarios × controllers, their figures and metrics table.

:func:`run` simulates one scenario of a robot's sidecar with one controller against
the robot's true parameters, the controller knowing only the scenario's nominal
set; :func:`reproduce` runs the five-bar's set point and circle with the adaptive
backstepping law and its contrast (Section 4 of the paper) and writes the runs, the
figure set and the table of :func:`write_metrics_table` into one folder.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..analysis.metrics import Metrics, compute_metrics
from ..controllers.registry import PAPER_GAINS, controller_kind
from ..exceptions import InvalidInputError
from ..files import Outputs, atomic_file, check_output_folder, write_text

if TYPE_CHECKING:
    from ..controllers.base import Controller
    from ..description.scenarios import Scenario
    from ..identification.parametrization import LinearParametrization
    from ..kinematics.robot import ParallelRobot
    from ..references import ReferenceSample
    from ..simulation.plant import Measurement
    from ..simulation.results import SimulationResult

#: The paper's comparison (Section 4.2).
PAPER_ROBOT = "five_bar"
PAPER_SCENARIOS = ("setpoint", "circle")
PAPER_CONTROLLERS = ("backstepping", "adaptive-jacobian")
#: Plant step and control period [s]: RK4 at 1 ms, control sampled at 1 kHz with zero-order hold.
PLANT_STEP = 1e-3


@dataclass(frozen=True)
class Run:
    """One simulated scenario × controller.

    Attributes:
        scenario: Scenario name.
        controller: Controller name (one of :data:`~parallel_adaptive.controllers.registry.CONTROLLERS`).
        result: The recorded run.
        metrics: Its summary, with parameter errors for the adaptive controllers.
        wall_time: Wall-clock time of the simulation [s].
    """

    scenario: str
    controller: str
    result: SimulationResult
    metrics: Metrics
    wall_time: float


def make_controller(kind: str, truth: ParallelRobot, scenario: Scenario,
                    options: dict[str, Any] | None = None) -> tuple[Controller, LinearParametrization | None]:
    """A controller of the given kind that knows only the scenario's nominal model.

    The backstepping law gets the scale-free default :class:`~parallel_adaptive.Gains`,
    unless the scenario sets ``gains`` (raw or scale-free, docs/gains.md) or
    ``options`` do: ``options`` are keyword arguments of the controller's class
    (e.g. ``{"projection": 0.5}``, the paper's raw ``{"k1": 2.0}``, the others then
    1) or fields of ``Gains`` (``{"bandwidth": 3.0}``, the others the defaults, or
    the scenario's). The other controllers keep their class's defaults.

    Args:
        kind: A controller name (:data:`~parallel_adaptive.controllers.registry.CONTROLLERS`).
        truth: The true robot; the scenario's nominal model is made from it.
        scenario: The scenario (its ``adaptation`` says what is uncertain).
        options: Keyword arguments of the controller's class.

    Returns:
        ``(controller, parametrization)``; the parametrization is None for the
        model-based baselines (computed torque, PD + gravity on the nominal model).

    Raises:
        NameNotFoundError: No controller is called ``kind``.
    """
    from ..identification.parametrization import LinearParametrization

    controller = controller_kind(kind)
    nominal = scenario.nominal_robot(truth)
    gains = dict(options or {})
    if controller.scale_free:
        gains = _backstepping_gains(gains, scenario)
    if not controller.adaptive:
        return controller.cls(nominal, **gains), None
    adaptation = scenario.adaptation
    parametrization = LinearParametrization(nominal, adaptation.uncertain, inertia=adaptation.inertia)
    return controller.cls(parametrization, **gains), parametrization


def _backstepping_gains(options: dict[str, Any], scenario: Scenario) -> dict[str, Any]:
    """The keyword arguments of the backstepping law: raw gains, or ``gains=Gains(...)``.

    Raw gains in ``options`` win; else the fields of Gains in ``options`` over the
    scenario's scale-free gains over the defaults; raw gains of the scenario are used
    when ``options`` set no gain.
    """
    from ..controllers.gains import Gains
    from ..controllers.registry import GAIN_FIELDS, RAW_GAINS

    raw = [key for key in RAW_GAINS if key in options]
    fields = {key: options.pop(key) for key in GAIN_FIELDS if key in options}
    if raw and (fields or "gains" in options):
        raise InvalidInputError(
            f"give either the paper's raw gains ({', '.join(RAW_GAINS)}) or scale-free gains "
            f"({', '.join(GAIN_FIELDS)}), not both: got {', '.join(raw + list(fields))}"
        )
    if raw or "gains" in options:
        return options
    if scenario.raw_gains and not fields:
        return {**options, **scenario.gains}
    base = {} if scenario.raw_gains else dict(scenario.gains or {})
    return {**options, "gains": Gains(**{**base, **fields})}


def run(truth: ParallelRobot, scenario: Scenario, kind: str, duration: float | None = None,
        progress: bool | None = None,
        on_sample: Callable[[Measurement, ReferenceSample | None], object] | None = None,
        options: dict[str, Any] | None = None) -> Run:
    """Simulate one scenario with one controller (plant = ``truth``) and summarise it.

    Args:
        truth: The plant, the robot with its true parameters.
        scenario: The scenario: reference, start, duration, what is uncertain.
        kind: The controller's name (:func:`make_controller`).
        duration: Simulated time [s]; the scenario's if None.
        progress: Progress bar of the simulation (see ``simulate``).
        on_sample: Called at every recorded sample (see ``simulate``).
        options: The controller's options (:func:`make_controller`).

    Returns:
        The run, with the scenario's name in ``result.meta["scenario"]`` and its
        metrics (parameter errors for the adaptive controllers).
    """
    from ..simulation import simulate

    controller, parametrization = make_controller(kind, truth, scenario, options)
    start = time.perf_counter()
    result = simulate(truth, controller, scenario.reference, duration or scenario.duration, PLANT_STEP,
                      q0=scenario.initial_configuration(truth), progress=progress, on_sample=on_sample)
    wall_time = time.perf_counter() - start
    result.meta["scenario"] = scenario.name
    metrics = compute_metrics(result, truth, parametrization)
    return Run(scenario.name, kind, result, metrics, wall_time)


def reproduce(out_dir: str | Path, duration: float | None = None, scenarios: Iterable[str] = PAPER_SCENARIOS,
              controllers: Iterable[str] = PAPER_CONTROLLERS, robot: str = PAPER_ROBOT,
              progress: bool | None = None, log: Callable[[str], None] | None = None) -> list[Run]:
    """Run the paper's comparison and write everything into ``out_dir``.

    The backstepping law runs with the paper's raw gains (``k1 = k2 = β1 = β2 = 1``,
    :data:`~parallel_adaptive.controllers.registry.PAPER_GAINS`), whatever the scenario's
    ``gains``. Writes ``<scenario>_<controller>.npz`` per run, the figure set of
    :func:`~parallel_adaptive.analysis.plotting.plot_paper_figures` per scenario, and
    ``metrics.csv``, ``metrics.md`` and ``metrics.json``, each file atomically.
    ``out_dir`` is checked before the first run. If a write into it still fails
    later, that output and every later one are written to a new folder in the
    temporary directory instead (:class:`~parallel_adaptive.files.Outputs`), and
    the error raised at the end names both.

    Args:
        out_dir: Output folder (created).
        duration: Simulated time of every run [s]; each scenario's own if None.
        scenarios: The scenarios of the robot's sidecar to run.
        controllers: The controllers to run on each (names).
        robot: Robot name or sidecar path; the plant is its ``actual`` set.
        progress: Progress bars of the simulations (see ``simulate``).
        log: Called with one line per finished run.

    Raises:
        OutputError: ``out_dir`` cannot be written (before any run), or a late write
            failed (after every run, with the fallback folder in the message).
    """
    from ..analysis.plotting import plot_paper_figures
    from ..description.scenarios import load_scenario
    from ..kinematics.robot import load_robot

    outputs = Outputs(check_output_folder(out_dir, "output folder"))
    truth = load_robot(robot, parameters="actual")
    runs = []
    for scenario_name in scenarios:
        scenario = load_scenario(truth, scenario_name)
        overlay = {}
        for kind in controllers:
            options = dict(PAPER_GAINS) if controller_kind(kind).scale_free else None
            item = run(truth, scenario, kind, duration, progress, options=options)
            outputs.write(lambda folder, item=item, name=f"{scenario_name}_{kind}.npz": item.result.save(folder / name))
            overlay[kind] = item.result
            runs.append(item)
            if log is not None:
                log(f"{scenario_name:<10} {kind:<18} {item.result.t[-1]:.1f} s simulated in "
                    f"{item.wall_time:.0f} s, {item.result.status}")
        outputs.write(lambda folder, overlay=overlay, name=scenario_name: plot_paper_figures(overlay, name, folder))
    entries = [(r.scenario, r.controller, r.metrics) for r in runs]
    outputs.write(lambda folder: write_metrics_table(entries, folder))
    outputs.finish()
    return runs


# -- the metrics table -------------------------------------------------------------
#: CSV name of each effort unit, in column names.
_UNIT_NAMES = {"N·m": "Nm", "N": "N", "N or N·m": "unknown"}
_DEGREES = 180.0 / math.pi


def _effort(unit: str, index: int) -> Callable[[Metrics], float]:
    """The aggregate ``index`` (1 rms, 2 peak, 3 total variation) of a run's actuators of one effort unit."""
    def value(metrics: Metrics) -> float:
        return next((group[index] for group in metrics.effort_groups() if group[0] == unit), math.nan)

    return value


def table_columns(angles: bool = False, effort_units: Iterable[str] = ("N·m",)) -> tuple[tuple, ...]:
    """The table's columns: (Markdown header, CSV column, value from Metrics, format).

    Errors are in mm (the position's) and deg (the angle's, for a task with
    angles: then the position columns say |p − p_d|); efforts get a column per
    unit that occurs, N·m for revolute actuators and N for prismatic ones, the
    CSV name saying which (``rms_torque_Nm``, ``rms_force_N``).

    Args:
        angles: Whether the task holds angles.
        effort_units: The effort units of the actuators.
    """
    e = "\\|p−p_d\\|" if angles else "\\|e\\|"
    columns = [
        (f"rms {e} [mm]", "rms_error_mm", lambda m: 1e3 * m.rms_error, ".3f"),
        (f"rms {e}, last 20 % [mm]", "rms_error_last20_mm", lambda m: 1e3 * m.rms_error_final, ".3g"),
        (f"max {e} [mm]", "max_error_mm", lambda m: 1e3 * m.max_error, ".2f"),
    ]
    if angles:
        columns += [
            ("rms angle error [deg]", "rms_angle_error_deg", lambda m: _DEGREES * m.orientation_rms_error, ".3g"),
            ("max angle error [deg]", "max_angle_error_deg", lambda m: _DEGREES * m.orientation_max_error, ".3g"),
        ]
    columns += [
        ("settling to 1 mm [s]", "settling_time_1mm_s", lambda m: m.settling_time, ".2f"),
        (f"∫{e}dt [mm s]", "integral_error_mm_s", lambda m: 1e3 * m.integral_error, ".2f"),
    ]
    for unit in dict.fromkeys(effort_units):
        word, suffix = "force" if unit == "N" else "torque", _UNIT_NAMES.get(unit, "unknown")
        columns += [
            (f"rms τ [{unit}]", f"rms_{word}_{suffix}", _effort(unit, 1), ".4f"),
            (f"peak \\|τ\\| [{unit}]", f"peak_{word}_{suffix}", _effort(unit, 2), ".4f"),
            (f"τ total variation [{unit}]", f"{word}_variation_{suffix}", _effort(unit, 3), ".3f"),
        ]
    columns += [
        ("final \\|θ̃7\\| [mm]", "theta7_error_mm", lambda m: 1e3 * m.theta7_error_norm, ".2f"),
        ("final \\|θ̃1\\|/\\|θ1\\|", "theta1_relative_error", lambda m: m.theta1_relative_error, ".3f"),
    ]
    return tuple(columns)


#: The columns of the paper's robot (a task of lengths, revolute actuators).
TABLE_COLUMNS = table_columns()


def _columns_of(metrics: Iterable[Metrics]) -> tuple[tuple, ...]:
    """The columns for some runs: angle columns if a task holds angles, a set per effort unit."""
    metrics = list(metrics)
    if not metrics:
        return TABLE_COLUMNS
    angles = any(m.units.angle_rows or not math.isnan(m.orientation_rms_error) for m in metrics)
    return table_columns(angles, [unit for m in metrics for unit in m.units.effort_units])


def metrics_rows(entries: Iterable[tuple[str, str, Metrics]]) -> list[dict[str, Any]]:
    """One dict per run: scenario, controller, status and every table column (CSV names).

    The columns are those of :func:`table_columns` for the runs' tasks and actuators.
    """
    entries = list(entries)
    columns = _columns_of(m for _, _, m in entries)
    rows = []
    for scenario, controller, metrics in entries:
        row = {"scenario": scenario, "controller": controller, "status": metrics.status}
        row.update({column: float(value(metrics)) for _, column, value, _ in columns})
        rows.append(row)
    return rows


def _cell(value: float, spec: str) -> str:
    if math.isnan(value):
        return "–"
    if math.isinf(value):
        return "never"
    return format(value, spec)


def _row_columns(rows: list[dict]) -> tuple[tuple, ...]:
    """The columns that rows of :func:`metrics_rows` hold, in :func:`table_columns`' order."""
    names = {name for row in rows for name in row}
    units = [unit for unit, suffix in _UNIT_NAMES.items()
             if f"rms_{'force' if unit == 'N' else 'torque'}_{suffix}" in names]
    return table_columns("rms_angle_error_deg" in names, units)


def _table_cells(rows: list[dict]) -> tuple[list[str], list[list[str]]]:
    columns = _row_columns(rows)
    headers = ["scenario", "controller"] + [header for header, *_ in columns]
    body = []
    for row in rows:
        name = row["controller"] if row["status"] == "completed" else f"{row['controller']} ({row['status']})"
        body.append([row["scenario"], name] + [_cell(row.get(column, math.nan), spec)
                                               for _, column, _, spec in columns])
    return headers, body


def format_metrics_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table (runs that did not complete are marked)."""
    headers, body = _table_cells(rows)
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * 2 + "---:|" * (len(headers) - 2)]
    lines += ["| " + " | ".join(cells) + " |" for cells in body]
    return "\n".join(lines) + "\n"


def format_metrics_text(rows: list[dict[str, Any]]) -> str:
    """The rows as aligned plain text for a terminal: one column per run, one line per metric."""
    headers, body = _table_cells(rows)
    headers = [header.replace("\\|", "|") for header in headers]
    columns = [[f"{cells[0]}/{cells[1]}", *cells[2:]] for cells in body]
    names = ["", *headers[2:]]
    width = max(len(name) for name in names)
    widths = [max(len(cell) for cell in column) for column in columns]
    lines = []
    for i, name in enumerate(names):
        cells = [column[i].rjust(w) for column, w in zip(columns, widths, strict=True)]
        lines.append("  ".join([name.ljust(width), *cells]).rstrip())
    return "\n".join(lines) + "\n"


def write_metrics_table(entries: Iterable[tuple[str, str, Metrics]], out_dir: str | Path) -> list[Path]:
    """Write ``metrics.csv``, ``metrics.md`` and ``metrics.json`` (every field) into ``out_dir``, atomically.

    Args:
        entries: ``(scenario, controller, Metrics)`` per run.
        out_dir: The folder (created if missing).

    Returns:
        The three paths.

    Raises:
        OutputError: A file cannot be written.
    """
    entries = list(entries)
    out_dir = Path(out_dir)
    rows = metrics_rows(entries)
    csv_path, md_path, json_path = (out_dir / f"metrics.{suffix}" for suffix in ("csv", "md", "json"))
    with atomic_file(csv_path, text=True, newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]) if rows else ["scenario", "controller"])
        writer.writeheader()
        writer.writerows(rows)
    write_text(md_path, format_metrics_table(rows))
    full = [{"scenario": s, **m.as_dict(), "controller": c} for s, c, m in entries]
    write_text(json_path, json.dumps(full, indent=1, default=str) + "\n")
    return [csv_path, md_path, json_path]

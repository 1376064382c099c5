"""The metrics table of a comparison: columns in the robot's units, Markdown, plain text, CSV and JSON.

One row per run (scenario × controller or variant); the columns follow the robot's
task and actuators (:func:`table_columns`).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from ..analysis.metrics import Metrics
from ..files import atomic_file, write_text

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


def format_grouped_tables(rows: list[dict[str, Any]], groups: dict[str, str]) -> str:
    """One Markdown table per group of controllers, in the order the groups first occur, each under ``### group``.

    Args:
        rows: Rows of :func:`metrics_rows`.
        groups: The group of each controller (label); a controller without one is in ``"comparison"``.
    """
    order = list(dict.fromkeys(groups.get(row["controller"], "comparison") for row in rows))
    parts = []
    for group in order:
        mine = [row for row in rows if groups.get(row["controller"], "comparison") == group]
        parts.append(f"### {group}\n\n{format_metrics_table(mine)}")
    return "\n".join(parts)


def write_metrics_table(entries: Iterable[tuple[str, str, Metrics]], out_dir: str | Path,
                        groups: dict[str, str] | None = None,
                        annotations: dict[str, dict[str, Any]] | None = None) -> list[Path]:
    """Write ``metrics.csv``, ``metrics.md`` and ``metrics.json`` (every field) into ``out_dir``, atomically.

    Args:
        entries: ``(scenario, controller, Metrics)`` per run.
        out_dir: The folder (created if missing).
        groups: The group of each controller; ``metrics.md`` then holds a table per group
            (:func:`format_grouped_tables`), one table without.
        annotations: Further values of each controller for ``metrics.json`` (its variant).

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
    write_text(md_path, format_metrics_table(rows) if groups is None else format_grouped_tables(rows, groups))
    extra = annotations or {}
    full = [{"scenario": s, **m.as_dict(), "controller": c, **extra.get(c, {})} for s, c, m in entries]
    write_text(json_path, json.dumps(full, indent=1, default=str) + "\n")
    return [csv_path, md_path, json_path]

"""run_campaign: Monte-Carlo over drawn robots, noise and faults, on any executor."""

from __future__ import annotations

import concurrent.futures as cf
import math
import os
import sys
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...exceptions import InvalidInputError, NameNotFoundError
from ...files import OutputError
from .draws import FaultSpec, Perturbation, Range
from .errors import ExecutorError, RobotChangedError
from .executors import CONNECT_TIMEOUT, ExecutorHandle, check_executor, check_workers, open_executor
from .identity import robot_identity
from .runner import check_run_timeout, columns, run_one, timed_out_after
from .spec import CampaignSpec, ControllerSpec, make_spec
from .store import CampaignFolder
from .syntax import format_number

if TYPE_CHECKING:
    from distributed import Client

    from ...kinematics.robot import ParallelRobot

#: A run of a campaign: ``(run id, controller label)``.
_Task = tuple[int, str]
#: Columns of ``runs.csv`` that hold text.
_TEXT_COLUMNS = ("controller", "status", "reason")


@dataclass
class CampaignResult:
    """The rows of a campaign, one per (run id, controller).

    Attributes:
        spec: The campaign.
        rows: Every row with ``run < spec.runs``, by run id then controller order;
            columns as in ``runs.csv`` (SI units: m, rad, s, N·m or N; see docs/campaigns.md).
        out_dir: The output folder, or None.
        executed: Runs executed by this call.
        skipped: Runs found finished in the output folder and not executed again.
        executor: Description of where the runs executed.
        report: ``report.md``, when written.
        figures: The report's PNG figures.
        columns: The columns of ``runs.csv``; those of the rows if empty.
    """

    spec: CampaignSpec
    rows: list[dict[str, Any]]
    out_dir: Path | None
    executed: int
    skipped: int
    executor: str
    report: Path | None = None
    figures: list[Path] = field(default_factory=list)
    columns: list[str] = field(default_factory=list)

    def of(self, controller: str) -> list[dict[str, Any]]:
        """The rows of one controller (by label), by run id.

        Args:
            controller: A label of ``spec.labels``.

        Raises:
            NameNotFoundError: ``controller`` is not a label of the campaign (the
                message lists them).
        """
        if controller not in self.spec.labels:
            raise NameNotFoundError("controller", controller, self.spec.labels, "this campaign")
        return [row for row in self.rows if row["controller"] == controller]

    def values(self, column: str, controller: str | None = None) -> np.ndarray:
        """One column as floats, for one controller or all rows.

        Args:
            column: A numeric column of ``runs.csv`` (e.g. ``"rms_error"``, in SI units).
            controller: A controller's label; every row if None.

        Returns:
            The values (n,), in the rows' order (NaN where a run has none).

        Raises:
            NameNotFoundError: ``column`` is not a column of the campaign, or
                ``controller`` not one of its labels (the message lists them).
            InvalidInputError: ``column`` holds text (``controller``, ``status``, ``reason``).
        """
        known = self.columns or list(dict.fromkeys(name for row in self.rows for name in row))
        if column not in known:
            raise NameNotFoundError("column", column, known, "this campaign's runs.csv")
        if column in _TEXT_COLUMNS:
            raise InvalidInputError(f"column '{column}' holds text, not numbers; read it from the rows "
                                    "(result.rows or result.of(controller))")
        rows = self.rows if controller is None else self.of(controller)
        return np.array([float(row.get(column, math.nan)) for row in rows])

    def success_rate(self, controller: str | None = None) -> float:
        """Fraction of runs that completed with final |e| below the tolerance.

        Args:
            controller: A controller's label; over every row if None.

        Returns:
            The fraction in [0, 1], NaN without rows.

        Raises:
            NameNotFoundError: ``controller`` is not a label of the campaign (the
                message lists them).
        """
        rows = self.rows if controller is None else self.of(controller)
        return sum(row["success"] for row in rows) / len(rows) if rows else math.nan

    def failures(self) -> list[dict[str, Any]]:
        """Rows whose run did not complete."""
        return [row for row in self.rows if row["status"] != "completed"]


def run_campaign(robot: str | Path | ParallelRobot, runs: int,
                 controllers: str | ControllerSpec | Iterable[str | ControllerSpec] = ("backstepping",),
                 scenario: str | None = None, *, perturb: str | Mapping[str, float] | Perturbation | None = None,
                 noise: str | Mapping[str, float] | None = None,
                 fault: str | Mapping[str, Any] | FaultSpec | None = None,
                 torque_limit: float | str | tuple[float, float] | Range | None = None,
                 duration: float | None = None, seed: int = 0, around: str | None = None, tolerance: float = 1e-3,
                 dt: float = 1e-3, out_dir: str | os.PathLike[str] | None = None,
                 executor: str | cf.Executor | Client | None = None, workers: int | None = None,
                 run_timeout: float | None = None, progress: bool = True, report: bool = True,
                 connect_timeout: float = CONNECT_TIMEOUT, log: Callable[[str], None] | None = None) -> CampaignResult:
    """Run a robustness campaign: ``runs`` drawn robots × ``controllers``.

    Run ``i`` draws the true robot around the ``around`` parameter set (lengths and
    link masses within the ``perturb`` widths), the measurement noise, and the fault
    and torque limit when they are ranges, all from its own seed (derived from
    ``seed`` and ``i`` with ``numpy.random.SeedSequence``). Every controller runs on
    the same draws with the same noise, so results pair up by run id. Results are
    bit-for-bit the same on every executor.

    Args:
        robot: Robot name in robots/ or sidecar path (a ParallelRobot gives its sidecar).
        runs: Number of draws.
        controllers: Controller labels ``NAME[:option=value,...]`` (e.g.
            ``"backstepping:projection=0.5"``); one, or a sequence.
        scenario: Scenario of the sidecar; its default one if None.
        perturb: Relative half-widths ``"lengths=0.05,masses=0.1"`` (or a dict).
        noise: Measurement noise ``"q=1e-4,v=1e-3,x=1e-5,x_dot=1e-4"`` (or a dict).
        fault: Actuator fault ``"t=5,gain=0.5,joint=A"`` (or a dict); ranges ``LOW..HIGH``.
        torque_limit: Saturation [N·m or N]: a number, or ``"LOW..HIGH"`` drawn per run.
        duration: Simulated time per run [s]; the scenario's if None.
        seed: Campaign seed (a non-negative integer).
        around: Parameter set the draws centre on; the scenario's nominal set if None.
        tolerance: Success threshold on the final |e| [m].
        dt: Plant step [s].
        out_dir: Folder for ``campaign.json``, ``runs.csv``, ``report.md`` and the
            figures; runs already in it are not executed again. None keeps
            everything in memory.
        executor: ``None``/``"local"`` (process pool), ``"serial"``,
            ``"dask://HOST:PORT"``, a ``distributed.Client`` or any
            ``concurrent.futures.Executor``.
        workers: Size of the local pool, an integer >= 1 (one process per core if None).
        run_timeout: Seconds of wall time one run may take (None: no limit). A run
            past it is recorded as failed, status ``timeout``, reason ``timed out
            after N s (...)``, and the campaign goes on; it is done again when the
            campaign is resumed with a longer ``run_timeout`` or none. Checked on
            every executor, at every plant step and between a run's stages (a run
            stuck inside a single call is not stopped; see docs/campaigns.md).
        progress: Show a progress bar (tqdm) on stderr.
        report: Write ``report.md`` and the figures (with ``out_dir``).
        connect_timeout: Seconds to reach a Dask scheduler.
        log: Called with a few lines about the campaign (where it runs, what is skipped).

    Returns:
        The :class:`CampaignResult`.

    Raises:
        CampaignSpecError: A malformed spec (perturbation, noise, fault, controller...).
        CampaignFolderError: ``out_dir`` holds a different campaign, or one run on a
            robot that has changed since (files, parameter values, package version).
        OutputError: ``out_dir`` cannot be written (checked before any run), or the
            report could not be written (the runs are kept in ``runs.csv``).
        ExecutorError: The executor cannot be reached, or failed with runs pending
            (the finished ones are kept: run again to complete).
        RobotChangedError: The robot loaded by a worker is not the one this campaign
            started with (its files changed meanwhile, or differ on that worker).
    """
    from ...kinematics.robot import load_robot

    check_workers(workers)
    check_executor(executor)
    run_timeout = check_run_timeout(run_timeout)
    spec = make_spec(robot, runs, controllers, scenario, perturb, noise, fault, torque_limit, duration, seed,
                     around, dt, tolerance)
    say = log or (lambda line: None)
    base = load_robot(spec.robot, parameters=spec.around)
    names = columns(spec, base)
    identity = robot_identity(spec.robot)
    folder = CampaignFolder(out_dir, spec, names, identity) if out_dir is not None else None
    finished = _open(folder, spec, run_timeout, say) if folder is not None else {}
    wanted = [(i, label) for i in range(spec.runs) for label in spec.labels]
    pending = [task for task in wanted if task not in finished]
    skipped = len(wanted) - len(pending)
    if skipped:
        say(f"resuming    {skipped} of {len(wanted)} runs already in {folder.runs_path}")
    description, lost, handle = "nothing to run", [], None
    if pending:
        handle = open_executor(executor, workers, len(pending), connect_timeout)
        description = handle.description
    if folder is not None:  # only once the executor is there: a refused campaign writes nothing
        try:
            folder.write(finished)
        except BaseException:
            if handle is not None:
                handle.close(True)
            raise
    if pending:
        say(f"executor    {description}: {len(pending)} runs")
        lost = _execute(spec, pending, handle, folder, finished, (len(wanted), skipped, progress),
                        (run_timeout, identity))
    order = {label: k for k, label in enumerate(spec.labels)}
    rows = sorted((finished[task] for task in wanted if task in finished),
                  key=lambda row: (row["run"], order[row["controller"]]))
    result = CampaignResult(spec, rows, Path(out_dir) if out_dir is not None else None,
                            len(pending) - len(lost), skipped, description, columns=names)
    if folder is not None and report and rows:
        from .report import write_report

        try:
            result.report, result.figures = write_report(spec, rows, folder.path, base.units)
        except OutputError as error:
            raise OutputError(error.path, f"{error}; the {len(rows)} finished runs are kept in {folder.runs_path}: "
                              "the same campaign run again writes the report") from error
    if lost:
        raise _lost_error(lost, rows, folder)
    return result


def _lost_error(lost: list[tuple[_Task, Exception]], rows: list[dict[str, Any]],
                folder: CampaignFolder | None) -> ExecutorError | RobotChangedError:
    """The error for runs not done: a robot changed under the campaign, or the executor failed."""
    kept = f"the {len(rows)} finished ones are kept"
    changed = [(task, error) for task, error in lost if isinstance(error, RobotChangedError)]
    if changed:
        (task, error), count = changed[0], len(changed)
        return RobotChangedError(
            f"{count} run(s) were not done because the robot changed during the campaign ({error}); {kept}"
            + (f" in {folder.runs_path}: restore the robot, then run the same campaign again to do the rest"
               if folder else ""), error.differences,
        )
    (task, error), count = lost[0], len(lost)
    return ExecutorError(
        f"{count} run(s) were not done because the executor failed (run {task[0]} {task[1]}: "
        f"{type(error).__name__}: {error}); {kept}"
        + (f" in {folder.runs_path}: run the same campaign again to do the rest" if folder else "")
    )


def _open(folder: CampaignFolder, spec: CampaignSpec, run_timeout: float | None,
          say: Callable[[str], None]) -> dict[_Task, dict[str, Any]]:
    """The rows already in the folder (nothing written yet), less the runs that timed out with a shorter timeout."""

    def redo(row: dict[str, Any]) -> bool:
        timeout = timed_out_after(row)
        return row["run"] < spec.runs and timeout is not None and (run_timeout is None or timeout < run_timeout)

    finished = folder.read(redo=redo)
    if folder.redone:
        now = f"with a shorter run timeout than now ({format_number(run_timeout)} s)" if run_timeout else \
            "(no run timeout now)"
        say(f"redoing     {folder.redone} runs that timed out {now}")
    return finished


def _execute(spec: CampaignSpec, pending: list[_Task], handle: ExecutorHandle, folder: CampaignFolder | None,
             finished: dict[_Task, dict[str, Any]], bar_state: tuple[int, int, bool],
             extra: tuple[float | None, dict[str, Any]]) -> list[tuple[_Task, Exception]]:
    """Run the pending tasks, recording each row as it arrives; the tasks the executor lost.

    ``extra`` are the last arguments of :func:`~.runner.run_one` (run timeout, robot identity).
    """
    from tqdm import tqdm

    total, done, progress = bar_state
    bar = tqdm(total=total, initial=done, desc=f"campaign {spec.scenario}", unit="run", file=sys.stderr,
               disable=not progress, mininterval=0.5)
    failed, lost, cancel = 0, [], False

    def record(row: dict[str, Any]) -> None:
        nonlocal failed
        row = folder.append(row) if folder is not None else row
        finished[(row["run"], row["controller"])] = row
        failed += row["status"] != "completed"
        bar.set_postfix(failed=failed, refresh=False)
        bar.update(1)

    try:
        if handle.executor is None:
            for run_id, label in pending:
                record(run_one(spec, run_id, label, *extra))
        else:
            futures = {handle.executor.submit(run_one, spec, run_id, label, *extra): (run_id, label)
                       for run_id, label in pending}
            for future in cf.as_completed(futures):
                try:
                    row = future.result()
                except Exception as error:  # the executor's failure, not the run's: not recorded
                    lost.append((futures[future], error))
                    continue
                record(row)
    except BaseException:
        cancel = True
        raise
    finally:
        bar.close()
        if folder is not None:
            folder.close()
        handle.close(cancel)
    return lost

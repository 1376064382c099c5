"""A campaign's output folder: ``campaign.json`` and ``runs.csv``.

``campaign.json`` holds the spec and the robot's identity, ``runs.csv`` one row
per run. Rows are appended, flushed and synced to disk as runs finish, so an interrupted
campaign loses at most the runs in flight. Opening the folder again with the same
spec and the same robot returns the rows already there (a torn last line is dropped
and its run done again); a folder that holds a campaign with another spec, or run
on a robot that has changed since (see :mod:`.identity`), is refused. The number of
runs is not part of the identity: a larger ``runs`` extends a campaign.

Floats are written with ``repr``, which reads back to the same bits.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...files import OutputError, check_output_folder, reason_of, write_text
from .errors import CampaignFolderError
from .identity import describe, differences

if TYPE_CHECKING:
    from .spec import CampaignSpec

SPEC_FILE = "campaign.json"
RUNS_FILE = "runs.csv"
_FORMAT = 2  # 2: with the robot's identity
_INTEGERS = ("run", "seed")
_TEXTS = ("controller", "status", "reason")


def _cell(value: object) -> str:
    if isinstance(value, float):
        return repr(value)
    return str(value)


def parse_row(raw: Mapping[str, str]) -> dict[str, Any]:
    """Typed values of a row read from the CSV (int, bool, str, float).

    ``run`` and ``seed`` are integers, ``success`` a bool, ``controller``,
    ``status`` and ``reason`` texts, every other column a float (NaN when empty).

    Args:
        raw: The row's cells by column name.

    Raises:
        ValueError: A cell does not read as its column's type.
    """
    row = {}
    for name, text in raw.items():
        if name in _INTEGERS:
            row[name] = int(text)
        elif name == "success":
            if text not in ("True", "False"):
                raise ValueError(f"success is {text!r}")
            row[name] = text == "True"
        elif name in _TEXTS:
            row[name] = text
        else:
            row[name] = float(text) if text != "" else math.nan
    return row


class CampaignFolder:
    """The output folder of one campaign.

    Args:
        path: The folder (created).
        spec: The campaign's :class:`~.spec.CampaignSpec`.
        columns: The CSV columns (see :func:`~.runner.columns`).
        robot: The identity of the robot as loaded now (:func:`~.identity.robot_identity`).
    """

    def __init__(self, path: str | os.PathLike[str], spec: CampaignSpec, columns: list[str],
                 robot: dict[str, Any]) -> None:
        self.path = Path(path)
        self.spec = spec
        self.robot = robot
        self.columns = list(columns)
        self.spec_path = self.path / SPEC_FILE
        self.runs_path = self.path / RUNS_FILE
        self._stream = None
        self._writer = None
        self._kept = 0  # rows in runs.csv
        self._stored_runs = 0  # runs recorded in campaign.json when read
        #: Rows dropped by the last :meth:`read` (or :meth:`open`) to be done again.
        self.redone = 0

    def open(self, redo: Callable[[dict[str, Any]], bool] | None = None) -> dict[tuple[int, str], dict[str, Any]]:
        """Check or write ``campaign.json``; the finished rows by ``(run, controller)``.

        :meth:`read`, then :meth:`write` of the rows kept: ``runs.csv`` is rewritten
        with them (a torn last line dropped), and ``campaign.json`` records the larger
        of the two numbers of runs.

        Args:
            redo: ``redo(row)`` is True for a recorded run to do again (one that timed
                out, with a longer timeout now): it is removed from ``runs.csv``.

        Returns:
            The rows kept, by ``(run id, controller label)``.

        Raises:
            CampaignFolderError: The folder holds another campaign, a campaign run on a
                robot that has changed since (or whose robot is not recorded), or
                files that are not a campaign's.
            OutputError: The folder cannot be written.
        """
        rows = self.read(redo)
        self.write(rows)
        return rows

    def read(self, redo: Callable[[dict[str, Any]], bool] | None = None) -> dict[tuple[int, str], dict[str, Any]]:
        """Check the folder and read its finished rows, writing nothing (see :meth:`open`).

        Args:
            redo: ``redo(row)`` is True for a recorded run to do again: it is left out.

        Returns:
            The rows kept, by ``(run id, controller label)``.

        Raises:
            CampaignFolderError, OutputError: As for :meth:`open`.
        """
        if self.path.exists() and not self.path.is_dir():
            raise CampaignFolderError(self.path, f"{self.path} is a file; --out must be a folder")
        check_output_folder(self.path, "--out")
        self._stored_runs = 0
        if self.spec_path.exists():
            self._stored_runs = self._check_spec()
        elif self.runs_path.exists():
            raise CampaignFolderError(
                self.path, f"{self.path} holds a {RUNS_FILE} but no {SPEC_FILE}, so it cannot be resumed; "
                "choose another output folder or remove it",
            )
        rows = self._read_rows()
        if redo is not None:
            kept = {task: row for task, row in rows.items() if not redo(row)}
            self.redone, rows = len(rows) - len(kept), kept
        return rows

    def write(self, rows: dict[tuple[int, str], dict[str, Any]]) -> None:
        """Write ``campaign.json`` and ``runs.csv`` with ``rows`` (after :meth:`read`), making the folder.

        Args:
            rows: The rows :meth:`read` returned.

        Raises:
            OutputError: The folder cannot be written.
        """
        values = self.spec.to_dict()
        values["runs"] = max(values["runs"], self._stored_runs)
        stored = {"format": _FORMAT, "spec": values, "robot": self.robot}
        write_text(self.spec_path, json.dumps(stored, indent=1) + "\n", newline="")
        write_text(self.runs_path, self._csv_text(rows.values()), newline="")
        self._kept = len(rows)

    def _check_spec(self) -> int:
        """Compare with the stored spec; returns its number of runs."""
        try:
            content = json.loads(self.spec_path.read_text())
            stored, robot = content["spec"], content.get("robot")
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise CampaignFolderError(
                self.path, f"{self.spec_path} is not a campaign spec ({error}); choose another output folder",
            ) from error
        ours = self.spec.identity()
        differences = {key: (ours.get(key), stored.get(key)) for key in sorted((set(ours) | set(stored)) - {"runs"})
                       if ours.get(key) != stored.get(key)}
        if differences:
            listing = "; ".join(f"{key}: {mine!r} here, {theirs!r} there" for key, (mine, theirs) in
                                differences.items())
            raise CampaignFolderError(
                self.path, f"{self.path} holds a different campaign ({listing}); choose another output folder "
                "or repeat that campaign's options to resume it", differences,
            )
        self._check_robot(robot)
        return int(stored.get("runs", 0))

    def _check_robot(self, stored: object) -> None:
        """The robot loads as it did when the campaign was run, or the folder is refused."""
        if not isinstance(stored, dict) or "hash" not in stored:
            raise CampaignFolderError(
                self.path, f"{self.spec_path} does not record the identity of its robot (it was written by an "
                "earlier version), so resuming it could mix two robots; choose another output folder",
            )
        found = differences(stored, self.robot)
        if found:
            raise CampaignFolderError(
                self.path, f"{self.path} holds a campaign run on a different robot (since then: {describe(found)}); "
                "choose another output folder, or resume with the robot files and the package version it was "
                "run with", found,
            )

    def _read_rows(self) -> dict[tuple[int, str], dict[str, Any]]:
        rows = {}
        if not self.runs_path.exists():
            return rows
        try:
            return self._parse_rows(rows)
        except OSError as error:
            raise CampaignFolderError(self.path, f"cannot read {self.runs_path} ({reason_of(error)}); make it a "
                                      "readable file to resume the campaign, or choose another output folder") \
                from error

    def _parse_rows(self, rows: dict[tuple[int, str], dict[str, Any]]) -> dict[tuple[int, str], dict[str, Any]]:
        with open(self.runs_path, newline="") as stream:
            reader = csv.reader(stream)
            header = next(reader, None)
            if header is None:
                return rows
            if header != self.columns:
                raise CampaignFolderError(
                    self.path, f"{self.runs_path} has other columns than this campaign's; choose another folder",
                )
            for cells in reader:
                if len(cells) != len(header):
                    continue  # a line torn by an interruption: that run is done again
                try:
                    row = parse_row(dict(zip(header, cells, strict=True)))
                except ValueError:
                    continue
                rows[(row["run"], row["controller"])] = row
        return rows

    def _csv_text(self, rows: Iterable[dict[str, Any]]) -> str:
        lines = [self.columns] + [[_cell(row.get(name, "")) for name in self.columns] for row in rows]
        buffer = io.StringIO()
        csv.writer(buffer, lineterminator="\n").writerows(lines)
        return buffer.getvalue()

    def append(self, row: dict[str, Any]) -> dict[str, Any]:
        """Write one finished run and sync it to disk; returns the row as it reads back.

        Args:
            row: The run's row (:func:`~.runner.run_one`); missing columns are left empty.

        Raises:
            OutputError: The row cannot be written (a full disk, a removed folder...);
                the rows written before it stay in ``runs.csv``, and a line the
                failure left torn is dropped when the campaign is opened again.
        """
        try:
            if self._stream is None:
                self._stream = open(self.runs_path, "a", newline="")
                self._writer = csv.writer(self._stream, lineterminator="\n")
            self._writer.writerow([_cell(row.get(name, "")) for name in self.columns])
            self._stream.flush()
            os.fsync(self._stream.fileno())
        except OSError as error:
            self._drop_stream()
            raise OutputError(
                self.runs_path, f"cannot append run {row.get('run')} ({row.get('controller')}) to {self.runs_path}: "
                f"{reason_of(error)}; it keeps the {self._kept} run(s) finished before, and the same campaign run "
                "again does the rest",
            ) from error
        self._kept += 1
        return parse_row({name: _cell(row.get(name, "")) for name in self.columns})

    def _drop_stream(self) -> None:
        """Close the stream, dropping what a failed write left in its buffer."""
        stream, self._stream, self._writer = self._stream, None, None
        if stream is not None:
            with contextlib.suppress(OSError):
                stream.close()

    def close(self) -> None:
        """Close ``runs.csv`` if a row was appended; :meth:`append` opens it again."""
        if self._stream is not None:
            self._drop_stream()


def read_campaign(path: str | os.PathLike[str]) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The stored spec (plain values) and every row of a campaign folder.

    Rows that do not read (a torn last line) are left out.

    Args:
        path: The campaign's output folder.

    Returns:
        ``(spec, rows)``: ``campaign.json``'s spec (as :meth:`~.spec.CampaignSpec.to_dict`
        gives it) and the rows of ``runs.csv``, typed by :func:`parse_row`, in file order.

    Raises:
        CampaignFolderError: The folder has no readable ``campaign.json`` or ``runs.csv``.
    """
    path = Path(path)
    try:
        spec = json.loads((path / SPEC_FILE).read_text())["spec"]
        with open(path / RUNS_FILE, newline="") as stream:
            rows = []
            for raw in csv.DictReader(stream):
                try:
                    rows.append(parse_row(raw))
                except (TypeError, ValueError):
                    continue
    except (OSError, ValueError, KeyError) as error:
        raise CampaignFolderError(path, f"{path} is not a campaign folder ({error})") from error
    return spec, rows

"""SimulationResult: the recorded run, saved atomically as .npz and checked when read back."""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError, ParallelAdaptiveError
from ..files import OutputError, atomic_file
from ..kinematics.pose import placement_vector, pose_errors
from ..model.closed_loop import POSE
from .result_format import FORMAT, read_result_file

if TYPE_CHECKING:  # for the type hints only
    from ..controllers.interface import Controller
    from ..kinematics.robot import ParallelRobot
    from ..references import ReferenceSample
    from .plant import Measurement

_ARRAYS = ("t", "q", "v", "x", "x_dot", "x_desired", "tau", "energy", "estimates")
#: the arrays a compiled run records (all but the energy)
_COMPILED_ARRAYS = tuple(name for name in _ARRAYS if name != "energy")


@dataclass
class SimulationResult:
    """A recorded closed-loop run; every array is time-major.

    Attributes:
        t: Sample times (T,) [s].
        q: Full configurations (T, nq), Pinocchio order.
        v: Full velocities (T, nv).
        x: End-effector task coordinates (T, task_dim) [m, rad]; for a pose task the
            placements as (p, quaternion x, y, z, w) (T, 7).
        x_dot: Task velocities (T, task_dim); for a pose task the twists (ṗ, ω) (T, 6), world axes.
        x_desired: Reference positions (T, task_dim), or None without a reference; (T, 7) for a pose.
        tau: Actuator efforts applied from each sample on (T, n_actuators): torques [N·m] of
            revolute actuators, forces [N] of prismatic ones (``meta["actuator_types"]``).
        energy: Total mechanical energy (T,) [J], when recorded.
        estimates: Controller state (T, n_state), for adaptive controllers.
        status: ``"completed"``, ``"singularity"``, ``"assembly_failed"``, ``"diverged"``, or
            ``"interrupted"`` (a streamed run that raised; see ``simulate``'s ``stream_to``).
        message: Why the run stopped early, empty when completed.
        meta: Robot name, parameter set, joint names, actuator types (``"revolute"`` or
            ``"prismatic"`` per active joint), task coordinates, dt, controller, ...
        signals: Named controller signals (T, n) such as ``"e"`` and ``"rho"``.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    x: np.ndarray
    x_dot: np.ndarray
    tau: np.ndarray
    x_desired: np.ndarray | None = None
    energy: np.ndarray | None = None
    estimates: np.ndarray | None = None
    status: str = "completed"
    message: str = ""
    meta: dict = field(default_factory=dict)
    signals: dict = field(default_factory=dict)
    _count: int = 0
    _empty: object = field(default=None, repr=False, compare=False)

    # -- recording --------------------------------------------------------------
    @classmethod
    def allocate(cls, robot: ParallelRobot, n_records: int, with_reference: bool,
                 controller: Controller | Callable | None = None, dt: float | None = None,
                 control_period: float | None = None, energy: bool = False,
                 directory: Path | None = None) -> SimulationResult:
        """Preallocated arrays for ``n_records`` samples.

        With ``directory``, every array is a memory-mapped ``.npy`` file there,
        written as the run goes: a long run's samples live on disk, not in memory.

        Args:
            robot: The simulated robot (its names and parameters go into ``meta``).
            n_records: Samples to hold.
            with_reference: Whether to hold ``x_desired``.
            controller: The run's controller: its name, settings and state size.
            dt: Plant step [s], for ``meta``.
            control_period: Control period [s], for ``meta``.
            energy: Whether to hold ``energy``.
            directory: The folder of the memory-mapped arrays, or None for memory.
        """
        n_state = int(np.size(getattr(controller, "state", np.zeros(0)))) if hasattr(controller, "compute") else 0
        meta = {
            "robot": robot.name,
            "parameter_set": robot.parameter_set,
            "parameters": robot.parameters,
            "masses": robot.masses,
            "active_joints": list(robot.active_joints),
            "actuated_joints": list(robot.actuated_joints),
            "actuator_types": list(robot.units.actuators),
            "idx_q_active": [int(i) for i in robot.idx_q_active],
            "idx_v_active": [int(i) for i in robot.idx_v_active],
            "idx_q_actuated": [int(i) for i in robot.idx_q_actuated],
            "idx_v_actuated": [int(i) for i in robot.idx_v_actuated],
            "task_coordinates": list(robot.task_coordinates),
            "sidecar": robot.description.path.name,
            "dt": dt,
            "control_period": control_period,
            "controller": getattr(controller, "name", type(controller).__name__),
        }
        if hasattr(controller, "describe"):
            meta["controller_settings"] = controller.describe()
        m, values = robot.task_dim, robot.task_value_dim
        if directory is None:
            empty = _empty_in_memory
        else:
            directory = Path(directory)
            directory.mkdir(parents=True, exist_ok=True)
            meta["stream_directory"] = str(directory)

            def empty(name, shape):
                return np.lib.format.open_memmap(directory / f"{name}.npy", mode="w+", dtype=float, shape=shape)

        result = cls(
            t=empty("t", (n_records,)),
            q=empty("q", (n_records, robot.nq)),
            v=empty("v", (n_records, robot.nv)),
            x=empty("x", (n_records, values)),
            x_dot=empty("x_dot", (n_records, m)),
            tau=empty("tau", (n_records, robot.n_actuators)),
            x_desired=empty("x_desired", (n_records, values)) if with_reference else None,
            energy=empty("energy", (n_records,)) if energy else None,
            estimates=empty("estimates", (n_records, n_state)) if n_state else None,
            meta=meta,
        )
        result._empty = empty
        return result

    def record(self, measurement: Measurement, tau: np.ndarray, sample: ReferenceSample | None = None,
               estimates: np.ndarray | None = None, energy: float | None = None,
               signals: dict[str, np.ndarray] | None = None) -> None:
        """Record the next sample.

        Args:
            measurement: The true state (its t, q, v, x, x_dot).
            tau: The efforts applied from it on (n_actuators,) [N·m or N, per actuator].
            sample: The reference sample (its position goes into ``x_desired``), or None.
            estimates: The controller's state (n_state,), or None.
            energy: The total mechanical energy [J], or None.
            signals: The controller's named signals; a new name gets an array of NaN
                for the samples before it.
        """
        i = self._count
        if signals:
            arrays = self.signals
            for name, value in signals.items():
                array = arrays.get(name)
                if array is None:
                    array = arrays[name] = self._empty(f"signal_{name}", (self.t.shape[0], np.size(value)))
                    array[:] = np.nan
                array[i] = value
        self.t[i] = measurement.t
        self.q[i] = measurement.q
        self.v[i] = measurement.v
        self.x[i] = measurement.x
        self.x_dot[i] = measurement.x_dot
        self.tau[i] = tau
        if self.x_desired is not None and sample is not None:
            position = sample.position
            self.x_desired[i] = placement_vector(position) if isinstance(position, pin.SE3) else position
        if self.energy is not None and energy is not None:
            self.energy[i] = energy
        if self.estimates is not None and estimates is not None:
            self.estimates[i] = estimates
        self._count = i + 1

    def record_many(self, records: dict[str, np.ndarray], signals: dict[str, slice]) -> None:
        """Record a block of samples at once (a compiled run's).

        A result in memory with no samples yet takes the block's arrays as its own
        (views, not copies: a long run is held once); otherwise they are copied in.

        Args:
            records: Arrays of ``t``, ``q``, ``v``, ``x``, ``x_dot``, ``tau``, ``x_desired``,
                ``estimates`` and ``signals`` by name, one row per sample.
            signals: Where each named signal lies in a row of ``records["signals"]``.
        """
        i, n = self._count, records["t"].shape[0]
        if i == 0 and self._empty is _empty_in_memory and not self.signals:
            for name in _COMPILED_ARRAYS:
                if getattr(self, name) is not None:
                    setattr(self, name, records[name])
            self.signals = {name: records["signals"][:, part] for name, part in signals.items()}
            self._count = n
            return
        for name in _COMPILED_ARRAYS:
            target = getattr(self, name)
            if target is not None:
                target[i:i + n] = records[name]
        for name, part in signals.items():
            value = records["signals"][:, part]
            array = self.signals.get(name)
            if array is None:
                array = self.signals[name] = self._empty(f"signal_{name}", (self.t.shape[0], value.shape[1]))
                array[:] = np.nan
            array[i:i + n] = value
        self._count = i + n

    def finish(self, status: str, message: str) -> SimulationResult:
        """Trim to the recorded samples and set the final status."""
        n = self._count
        for name in _ARRAYS:
            value = getattr(self, name)
            if value is not None:
                setattr(self, name, value[:n])
        self.signals = {name: value[:n] for name, value in self.signals.items()}
        self.status = status
        self.message = message
        return self

    # -- summary ------------------------------------------------------------------
    @property
    def completed(self) -> bool:
        """Whether the run reached its duration."""
        return self.status == "completed"

    @property
    def pose_task(self) -> bool:
        """Whether the run's task is the full pose (``x`` holds 7-vectors: p, quaternion x, y, z, w)."""
        return self.meta.get("task_coordinates") == [POSE]

    @property
    def error(self) -> np.ndarray:
        """Task error ``x − x_d`` (T, task_dim); requires a reference.

        For a pose task, ``(p − p_d, log3(R R_dᵀ))`` (T, 6) [m, rad], world axes.
        """
        if self.x_desired is None:
            raise ParallelAdaptiveError("this run has no reference, so no task error")
        if self.pose_task:
            return pose_errors(self.x, self.x_desired)
        return self.x - self.x_desired

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def nbytes(self) -> int:
        """Bytes of the result's arrays, signals included."""
        arrays = [getattr(self, name) for name in _ARRAYS] + list(self.signals.values())
        return sum(array.nbytes for array in arrays if array is not None)

    def __repr__(self) -> str:
        end = f"{self.t[-1]:.3f} s" if len(self) else "empty"
        return f"SimulationResult({self.meta.get('robot')!r}, {len(self)} samples to {end}, status={self.status!r})"

    # -- files ---------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write an .npz file atomically (see :func:`parallel_adaptive.files.atomic_file`).

        Args:
            path: The file to write: ``.npz`` is added when it has no suffix (see
                :func:`result_path`).

        Returns:
            The path written.

        Raises:
            OutputError: The file cannot be written (``path`` is a folder, say); an
                older file there is kept.
            InvalidInputError: ``path`` has another suffix than ``.npz``.
        """
        path = result_path(path, "path")
        arrays = {name: getattr(self, name) for name in _ARRAYS if getattr(self, name) is not None}
        header = {"status": self.status, "message": self.message, "meta": self.meta, "format": FORMAT}
        arrays.update({f"signal_{name}": value for name, value in self.signals.items()})
        arrays["header"] = np.array(json.dumps(header, default=_jsonable))
        with atomic_file(path) as stream:
            np.savez_compressed(stream, **arrays)
        return path


def result_path(path: str | os.PathLike[str], option: str) -> Path:
    """The file a result given as ``path`` goes to: ``path``, with ``.npz`` added when it has no suffix.

    A name whose last dot starts a number (``run_dt0.001``, ``sweep_k1.5``) has no
    suffix: ``.npz`` is added after it. ``.NPZ`` is ``.npz``.

    Args:
        path: The file asked for.
        option: How the user named it (e.g. ``"--out"``, ``"stream_to"``), for the message.

    Raises:
        OutputError: ``path`` is an existing folder.
        InvalidInputError: ``path`` has a suffix other than ``.npz`` (e.g. ``run.txt``).
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(path, f"{option} {path}: is a folder; give the path of a file to write")
    suffix = path.suffix
    if suffix.lower() == ".npz":
        return path.with_suffix(".npz")
    if suffix and not suffix[1:].isdigit():
        raise InvalidInputError(f"{option} {path}: a result file ends in .npz, not {suffix}; give "
                                f"{path.with_suffix('.npz')} (or {path}.npz to keep the whole name)")
    return path.with_name(path.name + ".npz")


def _empty_in_memory(name, shape):
    return np.empty(shape)


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return str(value)


def load_result(path: str | Path) -> SimulationResult:
    """Read a result written by :meth:`SimulationResult.save`, checking it whole.

    Raises:
        ResultFileError: The file is missing, a folder, unreadable, not an ``.npz``
            archive, damaged (truncated or corrupted), of another format version, or
            its header or arrays are not those of a result (the message says which).
    """
    path = Path(path)
    header, arrays, signals = read_result_file(path)
    result = SimulationResult(
        **{name: arrays.get(name) for name in _ARRAYS}, status=header["status"], message=header["message"],
        meta=header["meta"], signals=signals,
    )
    result._count = len(result.t)
    return result


def pack_streamed(result: SimulationResult, path: Path, parts: Path) -> Path:
    """Pack a run streamed into ``parts`` (see ``simulate``'s ``stream_to``) into the file ``path``.

    Raises:
        OutputError: The file cannot be written; the message says that the parts stay.
    """
    result.meta.pop("stream_directory", None)
    try:
        return result.save(path)
    except OutputError as error:
        raise OutputError(error.path, f"{error}; the samples stay in {parts}{os.sep} as .npy files") from error


def pack_interrupted(result: SimulationResult, path: Path, parts: Path, t: float, error: BaseException) -> None:
    """Pack what a streamed run recorded before ``error`` as a result of status "interrupted".

    The parts are removed unless the file cannot be written; ``error`` gets a note
    (Python 3.11 on) saying where the samples are.
    """
    count = result._count
    note = "no sample was recorded"
    if count:
        reason = f"{type(error).__name__} at t = {t:.4f} s" + (f": {error}" if str(error) else "")
        try:
            saved = pack_streamed(result.finish("interrupted", reason), path, parts)
        except OutputError as failure:
            _add_note(error, f"the samples recorded before it could not be saved: {failure}")
            return
        note = f"the {count} samples recorded before it are saved in {saved} (status 'interrupted')"
    shutil.rmtree(parts, ignore_errors=True)
    _add_note(error, note)


def _add_note(error: BaseException, note: str) -> None:
    if hasattr(error, "add_note"):  # Python 3.11 on
        error.add_note(note)

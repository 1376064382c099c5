"""Reading a result file (``.npz``) and checking its layout before anything uses it.

A result file is a zip archive of ``.npy`` arrays: ``header`` (a JSON text with
exactly the keys ``format``, ``status``, ``message`` and ``meta``), the time series
``t``, ``q``, ``v``, ``x``, ``x_dot``, ``tau``, optionally ``x_desired``, ``energy``
and ``estimates``, and the controller signals ``signal_<name>``. Every array holds
real numbers and has one row per sample of ``t``. Whatever is wrong with a file
is raised as one :class:`~parallel_adaptive.simulation.results.ResultFileError` naming it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..exceptions import ParallelAdaptiveError

#: Version of the file layout that :meth:`SimulationResult.save` writes and :func:`load_result` reads.
FORMAT = 1
#: Values of ``SimulationResult.status``.
STATUSES = ("completed", "singularity", "assembly_failed", "diverged", "interrupted")


class ResultFileError(ParallelAdaptiveError):
    """A result file is missing, damaged, or is not a parallel_adaptive result.

    Attributes:
        path: The file.
        foreign: True for a readable ``.npz`` archive without a result header
            (another program's arrays), False otherwise.
    """

    def __init__(self, path: str | Path, message: str, foreign: bool = False):
        self.path = str(path)
        self.foreign = foreign
        super().__init__(f"{self.path}: {message}")

_REQUIRED = ("t", "q", "v", "x", "x_dot", "tau")
_OPTIONAL = ("x_desired", "energy", "estimates")
_ONE_DIMENSIONAL = ("t", "energy")
_SAME_COLUMNS_AS_X = ("x_dot", "x_desired")
_HEADER_TYPES = {"format": (int, "an integer"), "message": (str, "a string"), "meta": (dict, "a JSON object"),
                 "status": (str, "a string")}
_ZIP_STARTS = (b"PK\x03\x04", b"PK\x05\x06")


def _listing(names) -> str:
    return ", ".join(str(name) for name in names)


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _check_file(path: Path) -> None:
    """Refuse a missing file, a folder, an unreadable or empty file, or one that is not a zip archive."""
    try:
        if not path.exists():
            raise ResultFileError(path, "no such result file")
        if path.is_dir():
            raise ResultFileError(path, "is a folder, not a result file")
        with open(path, "rb") as stream:
            start = stream.read(4)
    except OSError as error:
        raise ResultFileError(path, f"cannot read the result file ({error.strerror or error})") from error
    if not start:
        raise ResultFileError(path, "not a parallel_adaptive result file: the file is empty")
    if start not in _ZIP_STARTS:
        raise ResultFileError(path, "not a parallel_adaptive result file: it is not an .npz archive")


def _read_archive(path: Path) -> tuple[object, dict]:
    """The header array and every other array of the archive."""
    try:
        with np.load(path, allow_pickle=False) as content:
            names = list(content.files)
            if "header" not in names:
                listed = _listing(sorted(names)) or "none"
                raise ResultFileError(path, f"not a parallel_adaptive result file: it has no header array "
                                      f"(arrays: {listed})", foreign=True)
            return content["header"], {name: content[name] for name in names if name != "header"}
    except ResultFileError:
        raise
    except Exception as error:  # zipfile, zlib, numpy.lib.format: any failure means a damaged archive
        if isinstance(error, ValueError) and "allow_pickle" in str(error):
            raise ResultFileError(path, "not a parallel_adaptive result file: it holds Python objects") from error
        detail = f"{type(error).__name__}: {error}" if str(error) else type(error).__name__
        raise ResultFileError(path, f"the archive is damaged (truncated or corrupted): {detail}") from error


def _check_header(path: Path, array) -> dict:
    if not (isinstance(array, np.ndarray) and array.shape == () and array.dtype.kind == "U"):
        raise ResultFileError(path, "its header is not a JSON text")
    try:
        header = json.loads(str(array))
    except ValueError as error:
        raise ResultFileError(path, f"its header is not valid JSON ({error})") from error
    if not isinstance(header, dict):
        raise ResultFileError(path, f"its header is a JSON {type(header).__name__}, not an object")
    version = header.get("format")
    if isinstance(version, int) and not isinstance(version, bool) and version != FORMAT:
        raise ResultFileError(path, f"format {version} is not supported; this version of parallel_adaptive "
                              f"reads format {FORMAT}")
    keys = _listing(sorted(_HEADER_TYPES))
    missing = sorted(set(_HEADER_TYPES) - set(header))
    if missing:
        raise ResultFileError(path, f"its header lacks {_listing(missing)}; a result header has {keys}")
    extra = sorted(set(header) - set(_HEADER_TYPES))
    if extra:
        raise ResultFileError(path, f"its header has unknown key(s) {_listing(extra)}; a result header has {keys}")
    for key, (kind, name) in _HEADER_TYPES.items():
        value = header[key]
        if not isinstance(value, kind) or isinstance(value, bool):
            raise ResultFileError(path, f"header key '{key}' must be {name}, got {_short(value)}")
    if header["status"] not in STATUSES:
        raise ResultFileError(path, f"header status {header['status']!r} is not one of {_listing(STATUSES)}")
    return header


def _check_arrays(path: Path, arrays: dict, meta: dict) -> dict:
    """The signals (``signal_`` prefix removed), once every array is checked."""
    signals = {name[7:]: value for name, value in arrays.items() if name.startswith("signal_") and len(name) > 7}
    unknown = sorted(set(arrays) - set(_REQUIRED) - set(_OPTIONAL) - {f"signal_{name}" for name in signals})
    if unknown:
        raise ResultFileError(path, f"unknown array(s) {_listing(unknown)}; a result has "
                              f"{_listing(_REQUIRED + _OPTIONAL)} and signal_<name>")
    missing = [name for name in _REQUIRED if name not in arrays]
    if missing:
        raise ResultFileError(path, f"it lacks the array(s) {_listing(missing)}")
    for name, value in arrays.items():
        if value.dtype.kind not in "fiu":
            raise ResultFileError(path, f"array '{name}' holds {value.dtype}, not real numbers")
        dimensions = 1 if name in _ONE_DIMENSIONAL else 2
        if value.ndim != dimensions:
            shape = "(samples,)" if dimensions == 1 else "(samples, columns)"
            raise ResultFileError(path, f"array '{name}' has shape {value.shape}, not {shape}")
    n = len(arrays["t"])
    for name, value in arrays.items():
        if len(value) != n:
            raise ResultFileError(path, f"array '{name}' has {len(value)} samples but t has {n}")
    columns = arrays["x"].shape[1]
    pose = meta.get("task_coordinates") == ["pose"]  # x: (p, quaternion) (7), x_dot: the twist (6)
    for name in _SAME_COLUMNS_AS_X:
        expected = 6 if pose and name == "x_dot" else columns
        if name in arrays and arrays[name].shape[1] != expected:
            raise ResultFileError(path, f"array '{name}' has {arrays[name].shape[1]} columns but x has {columns}")
    if pose and columns != 7:
        raise ResultFileError(path, f"array 'x' has {columns} columns but a pose task's has 7 (p, quaternion)")
    tau_key = "actuated_joints" if "actuated_joints" in meta else "active_joints"
    for key, name in ((tau_key, "tau"), ("task_coordinates", "x")):
        listed = meta.get(key)
        if key == "task_coordinates" and pose:
            continue
        if isinstance(listed, list) and len(listed) != arrays[name].shape[1]:
            raise ResultFileError(path, f"array '{name}' has {arrays[name].shape[1]} columns but meta "
                                  f"'{key}' lists {len(listed)}")
    t = arrays["t"]
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        bad = next(i for i in range(len(t)) if not math.isfinite(t[i]) or (i and not t[i] > t[i - 1]))
        raise ResultFileError(path, f"t is not finite and increasing (t[{bad}] = {float(t[bad])!r})")
    return signals


def read_result_file(path: Path) -> tuple[dict, dict, dict]:
    """``(header, arrays, signals)`` of a result file, every part checked.

    Raises:
        ResultFileError: Whatever is wrong with the file.
    """
    _check_file(path)
    header_array, arrays = _read_archive(path)
    header = _check_header(path, header_array)
    signals = _check_arrays(path, arrays, header["meta"])
    return header, {name: arrays[name] for name in arrays if not name.startswith("signal_")}, signals

"""Readers of the sidecar's values: numbers, angles, names, lists and mappings.

Each takes the value read from the YAML file, the sidecar's path and the value's key
path, and returns the value checked, or raises a
:class:`~parallel_adaptive.DescriptionError` that names the file, the key and what
was expected. The sidecar (:mod:`parallel_adaptive.description.sidecar`) and the scenarios
read every value through them.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ..exceptions import DescriptionError
from ..validation import is_number, is_positive_number

#: Axis names and their indices.
AXES = {"x": 0, "y": 1, "z": 2}


_ANGLE = re.compile(r"\s*([-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?)\s*(deg|rad)?\s*")


def parse_angle(value: Any, path: Path, key: str) -> float:
    """Read an angle: a number in radians, or a string such as ``"100 deg"``.

    Args:
        value: The value read from the sidecar.
        path: The sidecar, for messages.
        key: The value's key path, for messages.

    Returns:
        The angle [rad], finite.

    Raises:
        DescriptionError: The value is not a finite angle.
    """
    angle = None
    if isinstance(value, int | float) and not isinstance(value, bool):
        angle = float(value)
    elif isinstance(value, str):
        match = _ANGLE.fullmatch(value)
        if match:
            number = float(match.group(1))
            angle = math.radians(number) if match.group(2) == "deg" else number
    if angle is None or not math.isfinite(angle):
        raise DescriptionError(path, f'expected a finite angle such as 1.2 or "70 deg", got {value!r}', key)
    return angle


def number(value: Any, path: Path, key: str) -> float:
    """A finite number (not a bool)."""
    if not is_number(value):
        raise DescriptionError(path, f"expected a finite number, got {value!r}", key)
    return float(value)


def positive_number(value: Any, path: Path, key: str, what: str) -> float:
    """A finite number above zero, or a DescriptionError naming ``what`` it is."""
    if not is_positive_number(value):
        raise DescriptionError(path, f"{what} must be a positive number, got {value!r}", key)
    return float(value)


def number_list(value: Any, path: Path, key: str) -> tuple[float, ...]:
    """A non-empty list of finite numbers."""
    if not isinstance(value, list) or not value:
        raise DescriptionError(path, f"expected a non-empty list of numbers, got {value!r}", key)
    return tuple(number(x, path, f"{key}[{i}]") for i, x in enumerate(value))


def vector3(value: Any, path: Path, key: str,
            default: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> tuple[float, float, float]:
    """Three finite numbers (a position, an axis, angles); ``default`` when absent (None)."""
    if value is None:
        return tuple(default)
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise DescriptionError(path, f"expected a list of 3 numbers, got {value!r}", key)
    return tuple(number(x, path, f"{key}[{i}]") for i, x in enumerate(value))


def string(value: Any, path: Path, key: str) -> str:
    """A non-empty string."""
    if not isinstance(value, str) or not value:
        raise DescriptionError(path, f"expected a non-empty string, got {value!r}", key)
    return value



def string_list(value: Any, path: Path, key: str) -> tuple[str, ...]:
    """A non-empty list of non-empty strings (names)."""
    if not isinstance(value, list) or not value:
        raise DescriptionError(path, f"expected a non-empty list of names, got {value!r}", key)
    return tuple(string(x, path, f"{key}[{i}]") for i, x in enumerate(value))


def mapping(value: Any, path: Path, key: str | None, valid: Iterable[str] | None = None) -> dict[str, Any]:
    """A mapping (``None`` reads as empty) whose keys are all among ``valid``.

    Args:
        value: The value read from the sidecar.
        path: The sidecar, for messages.
        key: The value's key path (``None``: the whole file).
        valid: The keys allowed; ``None`` allows any key (a mapping of names).

    Raises:
        DescriptionError: The value is not a mapping, or a key is unknown (the message
            lists the valid keys and suggests the closest one).
    """
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise DescriptionError(path, f"expected a mapping, got {type(value).__name__}", key)
    if valid is not None:
        unknown = [k for k in value if k not in valid]
        if unknown:
            raise DescriptionError(path, unknown_keys(unknown, sorted(valid)), key)
    return value


def unknown_keys(unknown: list[Any], valid: list[str]) -> str:
    """The message for unknown keys: them, the valid keys, and the closest valid ones.

    For example ``unknown key(s) ['closure']; valid keys: closures, ...; did you mean
    'closures'?``.
    """
    message = f"unknown key(s) {sorted(str(k) for k in unknown)}; valid keys: {', '.join(valid)}"
    hints = []
    for name in unknown:
        close = difflib.get_close_matches(str(name), valid, n=1)
        if close:
            hints.append(f"'{close[0]}'" + (f" for {str(name)!r}" if len(unknown) > 1 else ""))
    return message + (f"; did you mean {', '.join(hints)}?" if hints else "")



def list_of(value: Any, path: Path, key: str, what: str) -> list[Any]:
    """A list (``None`` reads as empty); its items are read by the caller, ``what`` names them."""
    if value is None:
        return []
    if not isinstance(value, list):
        raise DescriptionError(path, f"expected a list of {what}, got {type(value).__name__}", key)
    return value


def existing_file(value: Any, base: Path, path: Path, key: str) -> Path:
    """The absolute path of an existing file, given relative to the folder ``base``."""
    name = string(value, path, key)
    file = (base / name).resolve()
    if not file.is_file():
        raise DescriptionError(path, f"file {name} does not exist (looked for {file.name} in {base.name}/)", key)
    return file


def axis_name(value: Any, path: Path, key: str, message: str) -> int:
    """The index (0, 1, 2) of an axis name ``x``, ``y`` or ``z``; ``message`` says what was expected."""
    if not isinstance(value, str) or value not in AXES:
        raise DescriptionError(path, f"{message}, got {value!r}", key)
    return AXES[value]

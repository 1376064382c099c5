"""Checks of the values that the API, the sidecar and the command line take.

One place for them, so that every entry point refuses a bad value the same way:
:func:`is_number` and :func:`is_positive_number` are the predicates that the
sidecar's readers and the campaign options use with their own error types, and
the ``check_*`` functions raise :class:`~parallel_adaptive.InvalidInputError`.
"""

from __future__ import annotations

import math

import numpy as np

from .exceptions import InvalidInputError


def short_repr(value, limit: int = 120) -> str:
    """``repr(value)``, cut to ``limit`` characters for an error message."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _numeric(value) -> bool:
    """Whether ``value`` holds integers or floats only (no strings, None, booleans)."""
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "iuf"
    try:
        return np.asarray(value).dtype.kind in "iuf"
    except (TypeError, ValueError):  # ragged sequences
        return False


def check_numbers(value, name: str, expected: str = "numbers") -> np.ndarray:
    """``value`` as a float array of any shape, or a clear error naming ``name``.

    Strings, None, booleans and ragged sequences are refused (NumPy would turn
    ``"1.5"`` and ``[True]`` into floats, ``None`` into NaN).
    """
    if not _numeric(value):
        raise InvalidInputError(f"{name} must be {expected}, got {short_repr(value)}")
    return np.asarray(value, dtype=float)


def check_vector(value, size: int, name: str) -> np.ndarray:
    """A finite float vector of the given size, or a clear error."""
    array = check_numbers(value, name, f"an array of {size} numbers")
    if array.shape != (size,):
        raise InvalidInputError(f"{name} must have shape ({size},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidInputError(f"{name} holds NaN or infinite values: {array}")
    return array


def is_number(value) -> bool:
    """Whether ``value`` is a finite real number: an int or a float, not a bool."""
    return not isinstance(value, bool) and isinstance(value, int | float | np.floating) and math.isfinite(value)


def is_positive_number(value) -> bool:
    """Whether ``value`` is a finite real number above zero (not a bool)."""
    return is_number(value) and value > 0


def check_finite_scalar(value, name: str) -> float:
    """A finite real number (not a bool), or a clear error."""
    if not is_number(value):
        raise InvalidInputError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def check_positive(value, name: str) -> float:
    """A finite real number above zero (not a bool), or a clear error."""
    if not is_positive_number(value):
        raise InvalidInputError(f"{name} must be a positive number, got {value!r}")
    return float(value)


def check_configuration(model, q) -> np.ndarray:
    """A configuration of ``model``'s tree (nq,), finite."""
    return check_vector(q, model.tree.nq, "q")

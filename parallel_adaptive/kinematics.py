"""Checks of the arguments that the closed-loop functions and the API take.

One place for them, so that every entry point refuses a bad value with the same
clear :class:`~parallel_adaptive.InvalidInputError`.
"""

from __future__ import annotations

import math

import numpy as np

from .exceptions import InvalidInputError


def check_vector(value, size: int, name: str) -> np.ndarray:
    """A finite float vector of the given size, or a clear error."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise InvalidInputError(f"{name} must be an array of {size} numbers, got {value!r}") from error
    if array.shape != (size,):
        raise InvalidInputError(f"{name} must have shape ({size},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidInputError(f"{name} holds NaN or infinite values: {array}")
    return array


def check_finite_scalar(value, name: str) -> float:
    """A finite real number (not a bool), or a clear error."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating) or not math.isfinite(value):
        raise InvalidInputError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def check_configuration(model, q) -> np.ndarray:
    """A configuration of ``model``'s tree (nq,), finite."""
    return check_vector(q, model.tree.nq, "q")

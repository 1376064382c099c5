"""Checks of the values that the API, the sidecar and the command line take.

One place for them, so that every entry point refuses a bad value the same way:
:func:`is_number` and :func:`is_positive_number` are the predicates that the
sidecar's readers and the campaign options use with their own error types, and
the ``check_*`` functions raise :class:`~parallel_adaptive.InvalidInputError`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Protocol, TypeGuard

import numpy as np

from .exceptions import InvalidInputError

if TYPE_CHECKING:
    import pinocchio as pin


class HasTree(Protocol):
    """A model with an open Pinocchio tree, as :func:`check_configuration` reads it.

    :class:`~parallel_adaptive.model.closed_loop.ClosedLoopModel` (so every
    :class:`~parallel_adaptive.ParallelRobot`) is one; the protocol keeps this
    foundation module free of imports from the layers above it.
    """

    @property
    def tree(self) -> pin.Model:
        """The open tree, all closures cut."""


def short_repr(value: object, limit: int = 120) -> str:
    """``repr(value)``, cut to ``limit`` characters for an error message.

    Args:
        value: Anything; its ``repr`` is taken.
        limit: Longest text returned, the ``"..."`` that marks a cut included.

    Returns:
        The representation, whole or cut.
    """
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _numeric(value: object) -> bool:
    """Whether ``value`` holds integers or floats only (no strings, None, booleans)."""
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "iuf"
    try:
        return np.asarray(value).dtype.kind in "iuf"
    except (TypeError, ValueError):  # ragged sequences
        return False


def check_numbers(value: object, name: str, expected: str = "numbers") -> np.ndarray:
    """``value`` as a float array of any shape, or a clear error naming ``name``.

    Strings, None, booleans and ragged sequences are refused (NumPy would turn
    ``"1.5"`` and ``[True]`` into floats, ``None`` into NaN). NaN and infinite
    entries pass: the callers that need finite values check them.

    Args:
        value: What the caller was given (a number, a sequence or an array).
        name: The argument's name, for the message.
        expected: What the argument should be, for the message.

    Returns:
        A float array of ``value``'s shape (a new one unless it already was float).

    Raises:
        InvalidInputError: ``value`` does not hold integers or floats only.
    """
    if not _numeric(value):
        raise InvalidInputError(f"{name} must be {expected}, got {short_repr(value)}")
    return np.asarray(value, dtype=float)


def check_vector(value: object, size: int, name: str) -> np.ndarray:
    """A finite float vector of the given size, or a clear error.

    Args:
        value: What the caller was given.
        size: The length required.
        name: The argument's name, for the message.

    Returns:
        The vector, shape ``(size,)``, dtype float.

    Raises:
        InvalidInputError: Not numbers, another shape, or NaN or infinite entries.
    """
    array = check_numbers(value, name, f"an array of {size} numbers")
    if array.shape != (size,):
        raise InvalidInputError(f"{name} must have shape ({size},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidInputError(f"{name} holds NaN or infinite values: {array}")
    return array


def is_number(value: object) -> TypeGuard[float | np.floating]:
    """Whether ``value`` is a finite real number: an int or a float, not a bool."""
    return not isinstance(value, bool) and isinstance(value, int | float | np.floating) and math.isfinite(value)


def is_positive_number(value: object) -> TypeGuard[float | np.floating]:
    """Whether ``value`` is a finite real number above zero (not a bool)."""
    return is_number(value) and value > 0


def check_finite_scalar(value: object, name: str) -> float:
    """A finite real number (not a bool), or a clear error.

    Args:
        value: What the caller was given.
        name: The argument's name, for the message.

    Returns:
        The number as a float.

    Raises:
        InvalidInputError: ``value`` is not a finite int or float.
    """
    if not is_number(value):
        raise InvalidInputError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def check_positive(value: object, name: str) -> float:
    """A finite real number above zero (not a bool), or a clear error.

    Args:
        value: What the caller was given.
        name: The argument's name, for the message.

    Returns:
        The number as a float.

    Raises:
        InvalidInputError: ``value`` is not a finite int or float above zero.
    """
    if not is_positive_number(value):
        raise InvalidInputError(f"{name} must be a positive number, got {value!r}")
    return float(value)


def check_configuration(model: HasTree, q: object) -> np.ndarray:
    """A configuration of ``model``'s tree (nq,), finite.

    Only the shape and finiteness are checked, not that the loops close.

    Args:
        model: The model whose ``tree.nq`` gives the size.
        q: The configuration given, in Pinocchio order.

    Returns:
        ``q`` as a float vector (nq,).

    Raises:
        InvalidInputError: Not numbers, another size, or NaN or infinite entries.
    """
    return check_vector(q, model.tree.nq, "q")

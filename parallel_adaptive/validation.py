"""Checks of the values that the API, the sidecar and the command line take.

One place for them, so that every entry point refuses a bad value the same way:
:func:`is_number` and :func:`is_positive_number` are the predicates that the
sidecar's readers and the campaign options use with their own error types, and
the ``check_*`` functions raise :class:`~parallel_adaptive.InvalidInputError`.
"""

from __future__ import annotations

import math
from typing import Protocol, TypeGuard

import numpy as np
import pinocchio as pin

from .exceptions import InvalidInputError

#: Largest deviation from unit norm of a configuration's quaternions (and the
#: ``(cos, sin)`` pairs of continuous joints) that :func:`check_configuration` accepts.
NORM_TOLERANCE = 1e-9

#: Largest entry of ``|RᵀR − I|``, and largest ``|det R − 1|``, of a rotation matrix
#: that :func:`check_placement` accepts (the entries are dimensionless: relative).
ROTATION_TOLERANCE = 1e-9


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
    """A configuration of ``model``'s tree (nq,), finite, on the configuration manifold.

    The shape, finiteness and the unit norm of the joints that live on a Lie group
    (a spherical or free-flyer joint's quaternion, a continuous or planar joint's
    ``(cos, sin)``; to :data:`NORM_TOLERANCE`) are checked, not that the loops close.
    The public functions that take a ``q`` call it; the per-step paths, which feed
    configurations they integrated on the manifold, skip it.

    Args:
        model: The model whose ``tree.nq`` gives the size.
        q: The configuration given, in Pinocchio order.

    Returns:
        ``q`` as a float vector (nq,).

    Raises:
        InvalidInputError: Not numbers, another size, NaN or infinite entries, or a
            quaternion (``(cos, sin)`` pair) whose norm is not 1.
    """
    tree = model.tree
    q = check_vector(q, tree.nq, "q")
    # Pinocchio compares the squared norm: |‖u‖² − 1| ≤ 2 ε is |‖u‖ − 1| ≤ ε to first order
    if tree.nq != tree.nv and not pin.isNormalized(tree, q, 2.0 * NORM_TOLERANCE):
        raise InvalidInputError(_unnormalized(tree, q))
    return q


def _unnormalized(tree: pin.Model, q: np.ndarray) -> str:
    """The message of a configuration whose Lie-group joints are not all of unit norm, naming them."""
    bad = []
    for joint in tree.joints[1:]:
        if joint.nq == joint.nv:
            continue
        part = slice(joint.idx_q, joint.idx_q + joint.nq)
        alone = pin.neutral(tree)
        alone[part] = q[part]
        if not pin.isNormalized(tree, alone, 2.0 * NORM_TOLERANCE):
            kind = joint.shortname()
            unit = ("quaternion (x, y, z, w)" if "Spherical" in kind or "FreeFlyer" in kind
                    else "(cos, sin)" if "Unbounded" in kind or "Planar" in kind else "Lie-group coordinates")
            values = ", ".join(f"{x:.6g}" for x in q[part])
            bad.append(f'"{tree.names[joint.id]}" ({kind}, q[{part.start}:{part.stop}] = [{values}]: its {unit} '
                       "must have norm 1)")
    return (
        f"q is off the configuration manifold at joint{'s' * (len(bad) != 1)} {'; '.join(bad)}, to "
        f"{NORM_TOLERANCE:.0e}; normalise it with pin.normalize(robot.model, q)"
    )


def check_placement(value: object, name: str, where: str = "") -> pin.SE3:
    """A pose target: a finite ``pin.SE3`` whose rotation is one (copied), or a clear error.

    ``pin.SE3(R, p)`` takes any matrix ``R``; a target built from a matrix that is
    not a rotation would be "reached" by a placement that is not one either. The
    rotation must be orthonormal with determinant +1, to :data:`ROTATION_TOLERANCE`.

    Args:
        value: The target given.
        name: Its name in the message (``"x"``, ``"start"``).
        where: What it is for, e.g. ``"the pose task of 'ur5'"``; may be empty.

    Returns:
        A copy of the placement.

    Raises:
        InvalidInputError: It is not a ``pin.SE3``, holds non-finite numbers, or its
            rotation is not a rotation matrix.
    """
    target = f"{name} for {where}" if where else name
    if not isinstance(value, pin.SE3):
        raise InvalidInputError(f"{target} must be a pin.SE3 placement (pin.SE3(R, p)), got {short_repr(value)}")
    rotation = value.rotation
    if not (np.all(np.isfinite(rotation)) and np.all(np.isfinite(value.translation))):
        raise InvalidInputError(f"{target} must be a finite pin.SE3, got {value}")
    defect = float(np.max(np.abs(rotation.T.dot(rotation) - np.eye(3))))
    determinant = float(np.linalg.det(rotation))
    if not (defect <= ROTATION_TOLERANCE and abs(determinant - 1.0) <= ROTATION_TOLERANCE):
        raise InvalidInputError(
            f"{target} must be a pin.SE3 whose rotation is a rotation matrix (orthonormal with determinant +1, "
            f"to {ROTATION_TOLERANCE:.0e}), got R = {np.round(rotation, 6).tolist()} with max |RᵀR − I| = "
            f"{defect:.3g} and det R = {determinant:.6g}; build R with pin.rpy.rpyToMatrix, pin.exp3 or "
            "pin.Quaternion(...).normalized().matrix()"
        )
    return pin.SE3(value)

"""The controller interface and the machinery the control laws share.

The interface (:class:`Controller`, :class:`ControlOutput`, :class:`MeasuredState`,
:class:`ControllerObject`) is in :mod:`~parallel_adaptive.controllers.interface`, the
checks of references, gains and controller objects in
:mod:`~parallel_adaptive.controllers.checks`; both can be imported from here too.
This module holds what the task-space laws compute alike: the pose error of a
measurement, the inverse of an estimated task Jacobian with its singularity guard,
and the box :class:`Projection` of parameter estimates.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .. import validation
from ..exceptions import InvalidInputError, SingularityError
from ..kinematics import pose
from ..kinematics.pose import PoseError
from ..linalg import inverse_with_bound
from .checks import (
    check_controller_object,
    check_gain,
    check_gain_matrix,
    check_output,
    check_reference,
    check_torques,
    controller_name,
)
from .interface import Controller, ControllerObject, ControlOutput, MeasuredState

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..references import ReferenceSample

__all__ = [
    "ControlOutput",
    "Controller",
    "ControllerObject",
    "MeasuredState",
    "Projection",
    "check_controller_object",
    "check_gain",
    "check_gain_matrix",
    "check_output",
    "check_reference",
    "check_torques",
    "controller_name",
    "inverse_task_jacobian",
    "pose_task_error",
    "solve_task_jacobian",
]


def pose_task_error(measurement: MeasuredState, sample: ReferenceSample) -> PoseError:
    """The pose error of a measurement (its ``x`` a 7-vector, ``x_dot`` the twist) against a pose sample.

    See :func:`parallel_adaptive.kinematics.pose.pose_error`.
    """
    return pose.pose_error(pose.vector_placement(measurement.x), measurement.x_dot, sample.position,
                           sample.velocity, sample.acceleration)


def inverse_task_jacobian(J: np.ndarray, tolerance: float, q: ArrayLike) -> np.ndarray:
    """``J⁻¹`` of a square task Jacobian, or ``J⁺ = Jᵀ(JJᵀ)⁻¹`` of a wide one, with a clear error near a singularity.

    The guard uses ``1/‖J⁻¹‖_F``, a lower bound of σ_min(J) within a factor √n of it
    (``‖·‖_2 ≤ ‖·‖_F ≤ √n ‖·‖_2``): one inversion instead of an SVD per step, and an
    error raised at the latest when σ_min falls below the tolerance. For a wide
    ``J`` (a redundant task), the bound is ``(1/‖(JJᵀ)⁻¹‖_F)^½ ≤ σ_min(J)``.

    Args:
        J: The (estimated) task Jacobian (m, n), m ≤ n.
        tolerance: The bound below which it counts as singular.
        q: The configuration, named in the error.

    Raises:
        SingularityError: The bound is below ``tolerance`` (kind ``"task"``).
    """
    if J.shape[0] < J.shape[1]:
        gram_inverse, bound = inverse_with_bound(J.dot(J.T))
        bound = math.sqrt(bound)
        inverse = None if gram_inverse is None else J.T.dot(gram_inverse)
    else:
        inverse, bound = inverse_with_bound(J)
    if bound < tolerance:
        raise task_singularity(bound, tolerance, q)
    return inverse


def task_singularity(bound: float, tolerance: float, q: ArrayLike) -> SingularityError:
    """The error of an estimated task Jacobian whose bound ``1/‖J⁻¹‖_F`` is below ``tolerance``, at ``q``."""
    return SingularityError(
        "task", bound, np.asarray(q, dtype=float), tolerance,
        reason=f"the estimated task Jacobian is singular: 1/|J^-1|_F = {bound:.3e} < {tolerance:.1e} "
        "(a lower bound of its sigma_min)",
    )


def solve_task_jacobian(J: np.ndarray, rhs: np.ndarray, tolerance: float, q: ArrayLike) -> np.ndarray:
    """``J⁻¹ rhs`` (or the least-squares solution) with a clear error near a singularity.

    Args:
        J: The task Jacobian (task_dim, n_active).
        rhs: The right-hand side (task_dim,).
        tolerance: σ_min(J) below which it counts as singular (an SVD).
        q: The configuration, named in the error.

    Raises:
        SingularityError: σ_min(J) is below ``tolerance`` (kind ``"task"``).
    """
    s = np.linalg.svd(J, compute_uv=False)
    sigma = float(s[-1]) if s.size else 0.0
    if sigma < tolerance:
        raise SingularityError("task", sigma, np.asarray(q, dtype=float), tolerance)
    if J.shape[0] == J.shape[1]:
        return np.linalg.solve(J, rhs)
    return np.linalg.lstsq(J, rhs, rcond=None)[0]


class Projection:
    """Box bounds on parameter estimates, applied after each integration step.

    Args:
        lower: Lower bounds (n,); -inf for none.
        upper: Upper bounds (n,); inf for none.

    Raises:
        InvalidInputError: Not two vectors of one length with ``lower <= upper``, or NaN bounds.
    """

    def __init__(self, lower: ArrayLike, upper: ArrayLike) -> None:
        self.lower = validation.check_numbers(lower, "projection lower bounds", "a vector of numbers")
        self.upper = validation.check_numbers(upper, "projection upper bounds", "a vector of numbers")
        if self.lower.ndim != 1 or self.lower.shape != self.upper.shape or np.any(self.lower > self.upper):
            raise InvalidInputError(
                f"projection bounds must be two vectors of the same length with lower <= upper, got shapes "
                f"{self.lower.shape} and {self.upper.shape}"
            )
        if np.any(np.isnan(self.lower)) or np.any(np.isnan(self.upper)):
            raise InvalidInputError("projection bounds hold NaN (use -inf or inf for an unbounded estimate)")

    @classmethod
    def around(cls, nominal: ArrayLike, relative: float, scale: float | None = None) -> Projection:
        """Bounds ``nominal ± relative · max(|nominal|, scale)``.

        ``scale`` is the typical size of the parameters (by default the median of the
        non-zero ``|nominal|``): a parameter whose nominal value is zero, such as a
        base-parameter combination that vanishes when two masses are equal, still
        gets a box of the group's size instead of none.
        """
        nominal = np.asarray(nominal, dtype=float)
        if scale is None:
            magnitudes = np.abs(nominal[nominal != 0.0])
            scale = float(np.median(magnitudes)) if magnitudes.size else 1.0
        width = relative * np.maximum(np.abs(nominal), scale)
        return cls(nominal - width, nominal + width)

    @classmethod
    def concatenate(cls, *projections: Projection) -> Projection:
        """One box for a state made of several parameter groups."""
        return cls(np.concatenate([p.lower for p in projections]), np.concatenate([p.upper for p in projections]))

    def apply(self, values: np.ndarray) -> np.ndarray:
        """``values`` clipped into the box, a new array."""
        return np.clip(values, self.lower, self.upper)

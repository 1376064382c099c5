"""Full-pose tasks: the error on SE(3) through the log map, and its exact rates.

A pose task's values are the end-effector's placement ``(p, R)``, a ``pin.SE3``;
its velocity is the frame's twist in world axes, ``(ṗ, ω)`` (Pinocchio's
LOCAL_WORLD_ALIGNED). A measurement holds the placement as the 7-vector
``(p, quaternion x, y, z, w)`` (:func:`placement_vector`, Pinocchio's XYZQUAT).

The error of a placement against a target ``(p_d, R_d)`` is, in world axes,

.. code-block:: text

    e = (p − p_d, e_R),   e_R = log3(R R_dᵀ)   (|e_R| < π)

and its rate is exact (``docs/kinematics.md``):

.. code-block:: text

    ė = B ẋ − ν_d,    B = blockdiag(I, W),  W = J_l⁻¹(e_R),
    ν_d = (ṗ_d, Wᵀ ω_d),

with ``J_l⁻¹`` the inverse of SO(3)'s left Jacobian (``Wᵀ = J_r⁻¹`` is Pinocchio's
``Jlog3``). The controllers use the error Jacobian ``J_e = B J_T`` and the exact
derivatives ``Ẇ`` (:func:`log_jacobian_rate`) and ``ν̇_d``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError

#: Below this angle [rad] the log-Jacobian coefficients use their Taylor series.
SERIES_ANGLE = 0.25


def placement_vector(placement: pin.SE3) -> np.ndarray:
    """The 7-vector ``(p, quaternion x, y, z, w)`` of a placement (Pinocchio's XYZQUAT)."""
    return np.asarray(pin.SE3ToXYZQUAT(placement), dtype=float)


def vector_placement(x: np.ndarray) -> pin.SE3:
    """The placement of a 7-vector ``(p, quaternion x, y, z, w)``; the quaternion is normalised."""
    x = np.asarray(x, dtype=float)
    quaternion = x[3:7]
    norm = math.sqrt(float(quaternion.dot(quaternion)))
    if not norm > 0:
        raise InvalidInputError(f"a pose vector (x, y, z, qx, qy, qz, qw) needs a non-zero quaternion, got {x}")
    return pin.XYZQUATToSE3(np.concatenate([x[:3], quaternion / norm]))


def _coefficients(angle: float) -> tuple[float, float]:
    """``c(θ) = 1/θ² − cot(θ/2)/(2θ)`` and ``c'(θ)/θ``, by series near 0."""
    if angle < SERIES_ANGLE:
        s = angle * angle
        c = 1.0 / 12.0 + s * (1.0 / 720.0 + s * (1.0 / 30240.0 + s / 1209600.0))
        d = 1.0 / 360.0 + s * (1.0 / 7560.0 + s * (1.0 / 201600.0 + s / 5987520.0))
        return c, d
    s = angle * angle
    cot = 1.0 / math.tan(0.5 * angle)
    c = 1.0 / s - cot / (2.0 * angle)
    # c'(θ)/θ = −2/θ⁴ + 1/(2θ²) + cot(θ/2)/(2θ³) + cos θ / (2θ² (1 − cos θ))
    cos = math.cos(angle)
    d = -2.0 / (s * s) + 0.5 / s + cot / (2.0 * s * angle) + cos / (2.0 * s * (1.0 - cos))
    return c, d


def log_jacobian(e: np.ndarray) -> np.ndarray:
    """``W = J_l⁻¹(e) = I − ½[e]× + c(|e|)[e]ײ`` (3, 3): ``d/dt log3(E) = W ω_E``.

    ``ω_E`` is the angular velocity of ``E = exp3(e)`` in world axes
    (``Ė = [ω_E]× E``); ``Wᵀ = J_r⁻¹(e)`` is Pinocchio's ``Jlog3(E)``.
    """
    c, _ = _coefficients(math.sqrt(float(e.dot(e))))
    S = pin.skew(e)
    return np.eye(3) - 0.5 * S + c * S.dot(S)


def log_jacobian_rate(e: np.ndarray, e_dot: np.ndarray) -> np.ndarray:
    """``Ẇ`` (3, 3), the time derivative of :func:`log_jacobian` along ``ė``.

    ``Ẇ = −½[ė]× + (c'(θ)/θ)(e·ė)[e]ײ + c(θ)([e]×[ė]× + [ė]×[e]×)``, θ = |e|.
    """
    c, d = _coefficients(math.sqrt(float(e.dot(e))))
    S, Sd = pin.skew(e), pin.skew(e_dot)
    return -0.5 * Sd + (d * float(e.dot(e_dot))) * S.dot(S) + c * (S.dot(Sd) + Sd.dot(S))


def placement_error(placement: pin.SE3, target: pin.SE3) -> np.ndarray:
    """``e = (p − p_d, log3(R R_dᵀ))`` (6,) [m, rad], world axes."""
    error = np.empty(6)
    error[:3] = placement.translation - target.translation
    error[3:] = pin.log3(placement.rotation.dot(target.rotation.T))
    return error


@dataclass(frozen=True)
class PoseError:
    """The pose error and what the controllers need of its rates.

    ``ė = B ẋ − ν_d`` with ``B = blockdiag(I, W)``; the error Jacobian is
    ``J_e = B J_T``.

    Attributes:
        error: ``e = (p − p_d, log3(R R_dᵀ))`` (6,) [m, rad].
        rate: ``ė`` (6,) [m/s, rad/s].
        weight: ``W = J_l⁻¹(e_R)`` (3, 3).
        weight_rate: ``Ẇ`` (3, 3).
        desired: ``ν_d = (ṗ_d, Wᵀ ω_d)`` (6,).
        desired_rate: ``ν̇_d = (p̈_d, Ẇᵀ ω_d + Wᵀ ω̇_d)`` (6,).
    """

    error: np.ndarray
    rate: np.ndarray
    weight: np.ndarray
    weight_rate: np.ndarray
    desired: np.ndarray
    desired_rate: np.ndarray

    def apply(self, rows: np.ndarray) -> np.ndarray:
        """``B rows``: the angular rows (3:6) of a (6,) or (6, n) array times ``W``, a new array."""
        out = np.array(rows, dtype=float)
        out[3:] = self.weight.dot(rows[3:])
        return out


def pose_error(placement: pin.SE3, twist: np.ndarray, target: pin.SE3, target_twist: np.ndarray,
               target_acceleration: np.ndarray) -> PoseError:
    """The error of a placement and twist against a target sample, with its exact rates.

    Args:
        placement: The frame's placement ``(p, R)``.
        twist: Its velocity ``(ṗ, ω)`` (6,), world axes.
        target: The target placement ``(p_d, R_d)``.
        target_twist: ``(ṗ_d, ω_d)`` (6,), world axes.
        target_acceleration: ``(p̈_d, ω̇_d)`` (6,), world axes.
    """
    error = placement_error(placement, target)
    e_R = error[3:]
    W = log_jacobian(e_R)
    omega_d = target_twist[3:]
    desired = np.empty(6)
    desired[:3] = target_twist[:3]
    desired[3:] = W.T.dot(omega_d)
    rate = np.empty(6)
    rate[:3] = twist[:3] - target_twist[:3]
    rate[3:] = W.dot(twist[3:]) - desired[3:]
    W_dot = log_jacobian_rate(e_R, rate[3:])
    desired_rate = np.empty(6)
    desired_rate[:3] = target_acceleration[:3]
    desired_rate[3:] = W_dot.T.dot(omega_d) + W.T.dot(target_acceleration[3:])
    return PoseError(error, rate, W, W_dot, desired, desired_rate)


def pose_errors(x: np.ndarray, x_desired: np.ndarray) -> np.ndarray:
    """Pose errors ``(p − p_d, log3(R R_dᵀ))`` (T, 6) of recorded 7-vectors (T, 7) against targets (T, 7)."""
    x, x_desired = np.atleast_2d(x), np.atleast_2d(x_desired)
    out = np.empty((len(x), 6))
    for i, (row, target) in enumerate(zip(x, x_desired, strict=True)):
        out[i] = placement_error(vector_placement(row), vector_placement(target))
    return out

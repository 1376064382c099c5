"""Independent SO(3)/SE(3) references for the pose-task tests: series and finite differences only.

Nothing here uses the package or Pinocchio's log-map Jacobians: the rotation of a
vector is the matrix exponential by its series, the left Jacobian is its series
``Σ [θ]×ᵏ / (k+1)!`` inverted numerically, angular velocities are finite
differences of rotation matrices.
"""

from __future__ import annotations

import math

import numpy as np


def skew(w: np.ndarray) -> np.ndarray:
    """``[w]×`` (3, 3)."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def exp_series(w: np.ndarray, terms: int = 40) -> np.ndarray:
    """``exp([w]×)`` by its power series."""
    S = skew(w)
    out, term = np.eye(3), np.eye(3)
    for k in range(1, terms):
        term = term @ S / k
        out = out + term
    return out


def log_angle_axis(R: np.ndarray) -> np.ndarray:
    """The rotation vector of R (angle below π), from the angle and the skew part."""
    cos = max(-1.0, min(1.0, 0.5 * (np.trace(R) - 1.0)))
    angle = math.acos(cos)
    vee = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-12:
        return vee
    return angle / math.sin(angle) * vee


def left_jacobian_inverse(e: np.ndarray, terms: int = 40) -> np.ndarray:
    """``J_l(e)⁻¹``, with ``J_l = Σ [e]×ᵏ / (k+1)!`` (so ``d exp(e) = [J_l ė]× exp(e)``)."""
    S = skew(e)
    out, term = np.eye(3), np.eye(3)
    for k in range(1, terms):
        term = term @ S
        out = out + term / math.factorial(k + 1)
    return np.linalg.inv(out)


def world_angular_velocity(R_minus: np.ndarray, R_plus: np.ndarray, h: float) -> np.ndarray:
    """``ω`` (world axes) at the middle of two rotations 2h apart: ``log(R₊ R₋ᵀ) / 2h``."""
    return log_angle_axis(R_plus @ R_minus.T) / (2.0 * h)

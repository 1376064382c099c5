"""Small dense linear algebra for the per-step path.

``np.linalg.inv`` spends several microseconds in Python checks before it reaches
LAPACK, which for the 2×2 to 12×12 matrices of a control step is most of its cost.
LAPACK's LU factorisation and inversion through SciPy's direct wrappers give the
same result at about a third of the time. Matrices up to 3×3 (the five-bar's
``A_p``, the task Jacobians of planar and spatial mechanisms with up to three
actuators) are inverted by their adjugate in Python scalars, in less than half the
time of the two LAPACK calls, with the norm bound and the sign of the determinant
from the same cofactors.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

_getrf, _getri, _gesv = lapack.dgetrf, lapack.dgetri, lapack.dgesv


def _lu_inverse(matrix: np.ndarray):
    """``(M⁻¹, LU factors, pivots)``; ``(None, None, None)`` if M is exactly singular."""
    lu, pivots, info = _getrf(matrix)
    if info != 0:
        return None, None, None
    result, info = _getri(lu, pivots)
    return (result, lu, pivots) if info == 0 else (None, None, None)


def _closed_form(matrix: np.ndarray) -> bool:
    """Square and at most 3 × 3: inverted by :func:`_adjugate_inverse`."""
    n, m = matrix.shape
    return n == m and n <= 3


def _adjugate_inverse(matrix: np.ndarray):
    """``(M⁻¹, 1/‖M⁻¹‖_F, det M)`` of a 1×1, 2×2 or 3×3 matrix from its cofactors.

    None when ``det M`` is zero or not finite: the caller then takes the LAPACK
    path, which decides those cases as it always has. Written out term by term:
    loops and comprehensions would cost more than the arithmetic.
    """
    n = matrix.shape[0]
    if n == 2:
        (a, b), (c, d) = matrix.tolist()
        det = a * d - b * c
        if det == 0.0 or not math.isfinite(det):
            return None
        r = 1.0 / det
        inverse = np.array(((d * r, -b * r), (-c * r, a * r)))
        square = a * a + b * b + c * c + d * d  # ‖adj M‖_F² = ‖M‖_F² for 2×2
    elif n == 3:
        (a, b, c), (d, e, f), (g, h, i) = matrix.tolist()
        c00, c01, c02 = e * i - f * h, f * g - d * i, d * h - e * g
        det = a * c00 + b * c01 + c * c02
        if det == 0.0 or not math.isfinite(det):
            return None
        c10, c11, c12 = c * h - b * i, a * i - c * g, b * g - a * h
        c20, c21, c22 = b * f - c * e, c * d - a * f, a * e - b * d
        r = 1.0 / det
        inverse = np.array(((c00 * r, c10 * r, c20 * r), (c01 * r, c11 * r, c21 * r), (c02 * r, c12 * r, c22 * r)))
        square = (c00 * c00 + c01 * c01 + c02 * c02 + c10 * c10 + c11 * c11 + c12 * c12
                  + c20 * c20 + c21 * c21 + c22 * c22)
    else:
        det = float(matrix[0, 0])
        if det == 0.0 or not math.isfinite(det):
            return None
        inverse, square = np.array(((1.0 / det,),)), 1.0
    if not 0.0 < square < math.inf:
        return None
    return inverse, abs(det) / math.sqrt(square), det


def inverse_bound_orientation(matrix: np.ndarray) -> tuple[np.ndarray | None, float, float]:
    """``(M⁻¹, 1/‖M⁻¹‖_F, sign det M)`` of a small square float matrix.

    ``(None, 0.0, 0.0)`` if M is exactly singular. See :func:`inverse_norm_bound`
    for what the bound says about σ_min.
    """
    if _closed_form(matrix):
        closed = _adjugate_inverse(matrix)
        if closed is not None:
            inverse, bound, det = closed
            return inverse, bound, 1.0 if det > 0.0 else -1.0
    inverse, orientation = _lapack_inverse_and_orientation(matrix)
    return inverse, inverse_norm_bound(inverse), orientation


def inverse_with_bound(matrix: np.ndarray) -> tuple[np.ndarray | None, float]:
    """``(M⁻¹, 1/‖M⁻¹‖_F)`` of a small square float matrix; ``(None, 0.0)`` if singular."""
    inverse, bound, _ = inverse_bound_orientation(matrix)
    return inverse, bound


def solve(matrix: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
    """``M⁻¹ rhs`` for a small square float matrix, or None if M is exactly singular."""
    _, _, solution, info = _gesv(matrix, rhs)
    return solution if info == 0 else None


def inverse_and_orientation(matrix: np.ndarray) -> tuple[np.ndarray | None, float]:
    """``(M⁻¹, sign det M)``; ``(None, 0.0)`` if M is exactly singular."""
    inverse, _, orientation = inverse_bound_orientation(matrix)
    return inverse, orientation


def _lapack_inverse_and_orientation(matrix: np.ndarray) -> tuple[np.ndarray | None, float]:
    result, lu, pivots = _lu_inverse(matrix)
    if result is None:
        return None, 0.0
    # sign det M = (−1)^(row swaps) · Π sign(U_ii); Python loops beat array calls at these sizes
    negative = sum(1 for d in lu.diagonal().tolist() if d < 0.0)
    negative += sum(1 for i, p in enumerate(pivots.tolist()) if i != p)
    return result, -1.0 if negative % 2 else 1.0


def inverse_norm_bound(inverse_matrix: np.ndarray | None) -> float:
    """``1/‖M⁻¹‖_F``: a lower bound of σ_min(M), within a factor √n of it (0 if singular)."""
    if inverse_matrix is None:
        return 0.0
    flat = inverse_matrix.ravel(order="K")  # a view of LAPACK's column-major result (vdot would copy it)
    square = float(flat.dot(flat))
    return 1.0 / math.sqrt(square) if 0.0 < square < math.inf else 0.0

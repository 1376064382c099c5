"""Small dense linear algebra for the per-step path.

``np.linalg.inv`` spends several microseconds in Python checks before it reaches
LAPACK, which for the 2×2 to 12×12 matrices of a control step is most of its cost.
LAPACK's LU factorisation and inversion through SciPy's direct wrappers give the
same result at about a third of the time.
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


def inverse_with_bound(matrix: np.ndarray) -> tuple[np.ndarray | None, float]:
    """``(M⁻¹, 1/‖M⁻¹‖_F)`` of a small square float matrix; ``(None, 0.0)`` if singular."""
    result = _lu_inverse(matrix)[0]
    return result, inverse_norm_bound(result)


def solve(matrix: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
    """``M⁻¹ rhs`` for a small square float matrix, or None if M is exactly singular."""
    _, _, solution, info = _gesv(matrix, rhs)
    return solution if info == 0 else None


def inverse_and_orientation(matrix: np.ndarray) -> tuple[np.ndarray | None, float]:
    """``(M⁻¹, sign det M)``; ``(None, 0.0)`` if M is exactly singular."""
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

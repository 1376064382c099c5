"""What a parametrization gives: its per-state evaluation and its construction report."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base_parameters import RankDecision


@dataclass
class ParametrizationEvaluation:
    """State-dependent quantities shared by the regressors of one control step.

    Attributes:
        q, v, v_active: The measured state.
        dependency: ``[P | Ṗ]`` of each sample model (K, nv, 2 n_active); ``P`` and
            ``Pdot`` are views of its halves.
        jacobian_bases: ``[J_i, J̇_i]`` for i = 0 … k (k+1, 2, task_dim, n_active), or
            None: ``jacobian_basis`` ``[J_0, …, J_k]`` and ``jacobian_rate_basis``
            (their time derivatives along the motion) are views of its halves.
    """

    q: np.ndarray
    v: np.ndarray
    v_active: np.ndarray
    dependency: np.ndarray
    jacobian_bases: np.ndarray | None

    @property
    def jacobian_basis(self) -> np.ndarray | None:
        """``[J_0, …, J_k]`` (k+1, task_dim, n_active), or None without an end-effector."""
        return None if self.jacobian_bases is None else self.jacobian_bases[:, 0]

    @property
    def jacobian_rate_basis(self) -> np.ndarray | None:
        """Their time derivatives along the measured motion, same shape."""
        return None if self.jacobian_bases is None else self.jacobian_bases[:, 1]

    @property
    def P(self) -> np.ndarray:
        """Dependency matrices of the sample models (K, nv, n_active)."""
        return self.dependency[:, :, : self.v_active.size]

    @property
    def Pdot(self) -> np.ndarray:
        """Their time variations along the measured motion (K, nv, n_active)."""
        return self.dependency[:, :, self.v_active.size:]


@dataclass(frozen=True)
class ParametrizationReport:
    """What the checks at construction found.

    Attributes:
        degree: Polynomial degree of the dynamics in the uncertain lengths.
        lifting_residual: Worst relative error of the lifted regressor on fresh samples.
        n_lifted: Number of lifted parameters before reduction.
        rank: Number of base parameters (numerical rank of the stacked regressor).
        rank_tolerance: Relative tolerance of that rank decision.
        rank_decision: The rows stacked and the gaps the decision cleared (its
            ``zero_columns`` and ``dependence``, each a :class:`~parallel_adaptive.identification.base_parameters.Gap`).
        reduction_residual: Relative error of expressing dependent columns by base ones.
        kinematic_residual: Worst relative error of the affine ``J_T`` model.
        kinematic_offset: Largest relative size of ``J_0`` (0 when ``J_T = Y7 θ7`` exactly).
        nonlinear_kinematic: Uncertain parameters that do not enter ``J_T`` affinely.
        kinematic_without_effect: Uncertain parameters that do not change ``J_T`` at
            measured joint values (``Y7`` cannot adapt them).
        pruned_monomials: Monomials whose coefficients are identically zero, left out
            of the lifting (one sample model fewer each), e.g. ``("1",)``.
        sample_models: Number of sample models (two torque-regressor calls each per step).
        row_monomials: Per row of ``Y1`` (active joint), the monomials with non-zero
            coefficients when the lifting solves one system per row, else None (every
            row uses every monomial).
        kinematics_mode: How the per-step kinematics is evaluated: ``"every sample"``,
            ``"affine anchors"`` or ``"affine anchors, shared A_p"``.
        kinematics_reason: Why: what the checks found, and which modes were tried.
        pruning_reason: Which monomials were left out of the lifting, or why none.
        row_supports_reason: Whether the lifting solves one system per row, and why.
    """

    degree: int
    lifting_residual: float
    n_lifted: int
    rank: int
    rank_tolerance: float
    reduction_residual: float
    kinematic_residual: float
    kinematic_offset: float
    nonlinear_kinematic: tuple[str, ...]
    kinematic_without_effect: tuple[str, ...] = ()
    pruned_monomials: tuple[str, ...] = ()
    sample_models: int = 0
    row_monomials: tuple[tuple[str, ...], ...] | None = None
    rank_decision: RankDecision | None = None
    kinematics_mode: str = ""
    kinematics_reason: str = ""
    pruning_reason: str = ""
    row_supports_reason: str = ""

"""Adaptive Jacobian tracking control of Cheah, Liu & Slotine (IJRR 2006): the paper's contrast.

The reference motion and the estimates are
:class:`~parallel_adaptive.controllers.adaptive_task.AdaptiveTaskController`'s; with
``K_v = 0`` and matched gains the law is the backstepping one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .adaptive_task import AdaptiveTaskController, parametrization_robot
from .checks import check_gain, check_gain_matrix
from .interface import ControlOutput, MeasuredState

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..identification.parametrization import LinearParametrization
    from ..references import ReferenceSample
    from .base import Projection


class AdaptiveJacobian(AdaptiveTaskController):
    """Adaptive Jacobian tracking control of Cheah, Liu & Slotine (IJRR 2006).

    .. code-block:: text

        q̇_r = Ĵ⁻¹ (ẋ_d − α Δx),   s = q̇_a − q̇_r
        τ = −Ĵᵀ (K_v Δẋ + K_p Δx) − K s + Y1(q, q̇, q̇_r, q̈_r) θ̂_d
        dθ̂_d/dt = −L_d Y1ᵀ s,      dθ̂_k/dt = L_k Y7ᵀ (K_v Δẋ + K_p Δx)

    With ``K_v = 0``, ``K_p = I``, ``α = k1``, ``K = k2``, ``L_d = I/β1``, ``L_k = I/β2``
    this is the backstepping law; the defaults below (``K_v = 0.5``) make it a
    genuine contrast, with the remaining gains matched to the paper's (all 1).

    Args:
        parametrization: Regressors and the nominal robot.
        alpha: Task-error gain of the reference velocity [1/s].
        kp: Task stiffness K_p (a scalar, a vector for the diagonal, or a matrix; positive definite).
        kv: Task damping K_v (the same forms; positive semi-definite, so it may be 0).
        k: Velocity-error gain K.
        ld: Adaptation gain of θ_d (a scalar; ``1/β1``).
        lk: Adaptation gain of θ_k (a scalar; ``1/β2``).
        theta1_0: As for :class:`AdaptiveBackstepping`.
        theta7_0: As for :class:`AdaptiveBackstepping`.
        projection: As for :class:`AdaptiveBackstepping`.
        jacobian_tolerance: As for :class:`AdaptiveBackstepping`.

    Raises:
        InvalidInputError: As for :class:`AdaptiveBackstepping`, or a gain matrix of
            the wrong shape or not positive (semi-)definite.
    """

    name = "adaptive-jacobian"

    def __init__(self, parametrization: LinearParametrization, alpha: float = 1.0, kp: float | ArrayLike = 1.0,
                 kv: float | ArrayLike = 0.5, k: float = 1.0, ld: float = 1.0, lk: float = 1.0,
                 theta1_0: ArrayLike | None = None, theta7_0: ArrayLike | None = None,
                 projection: float | Projection | None = None, jacobian_tolerance: float = 1e-6) -> None:
        m = parametrization_robot(parametrization, "AdaptiveJacobian").task_dim
        self.alpha = check_gain(alpha, "alpha")
        self.kp = check_gain_matrix(kp, m, "kp")
        self.kv = check_gain_matrix(kv, m, "kv", allow_zero=True)
        self.k = check_gain(k, "k")
        self.ld, self.lk = check_gain(ld, "ld"), check_gain(lk, "lk")
        super().__init__(parametrization, theta1_0, theta7_0, projection, jacobian_tolerance)

    def reset(self, robot, measurement, reference) -> None:
        """As for the base class, then the compiled law with these gains."""
        super().reset(robot, measurement, reference)
        self.compile_law()

    def law_gains(self) -> tuple:
        """``(α, K_p, K_v, k I, L_d I, L_k)``."""
        return self.alpha, self.kp, self.kv, self.k * np.eye(self.robot.n_active), self.ld * np.eye(self.n1), self.lk

    def theta7_rate(self, Y7t: np.ndarray, e: np.ndarray, e_dot: np.ndarray) -> np.ndarray:
        """``dθ̂_k/dt = L_k Y7ᵀ (K_v Δẋ + K_p Δx)``."""
        return self.lk * Y7t.dot(self.kv.dot(e_dot) + self.kp.dot(e))

    def compute(self, measurement: MeasuredState, sample: ReferenceSample | None) -> ControlOutput:
        """Torques and estimate rates of the adaptive Jacobian law at one measurement.

        ``sample`` is the reference at ``measurement.t`` (never None in a run, as
        for :class:`AdaptiveBackstepping`). The signals are recorded under the backstepping law's names: ``e``, ``rho``
        (here ``s``), ``qd_dot`` and ``qd_ddot`` (here ``q̇_r`` and ``q̈_r``).

        Raises:
            SingularityError: ``Ĵ_T`` is singular (below ``jacobian_tolerance``).
        """
        if self.law is not None:
            return self.compiled_output(measurement, sample)
        evaluation, e, e_dot, J_hat, Y7, qr_dot, qr_ddot, rate7 = self.reference_kinematics(measurement, sample,
                                                                                            self.alpha)
        s = evaluation.v_active - qr_dot
        Y1 = self.parametrization.dynamic_regressor(measurement.q, measurement.v, qr_dot, qr_ddot,
                                                    evaluation=evaluation, check=False)
        tau = -J_hat.T.dot(self.kv.dot(e_dot) + self.kp.dot(e)) - self.k * s + Y1.dot(self.theta1)
        rate1 = -self.ld * Y1.T.dot(s)
        return ControlOutput(
            tau=self.allocation.torques(measurement.q, tau), state_derivative=np.concatenate([rate1, rate7]),
            signals={"e": e, "rho": s, "qd_dot": qr_dot, "qd_ddot": qr_ddot},
        )

    def describe(self) -> dict[str, Any]:
        """The name, the gains (matrices as lists), the adaptation gains and whether the estimates are projected."""
        return {"name": self.name, "alpha": self.alpha, "kp": self.kp.tolist(), "kv": self.kv.tolist(),
                "k": self.k, "ld": self.ld, "lk": self.lk, "projection": self.projection is not None}

"""The adaptive backstepping controller of Zou & Schueller, eqs. (13)–(26).

Its raw gains are the paper's; its scale-free gains (:class:`~parallel_adaptive.Gains`)
are mapped through the model at the start of each run
(:mod:`~parallel_adaptive.controllers.gains`, docs/gains.md). The reference motion and
the estimates are :class:`~parallel_adaptive.controllers.adaptive_task.AdaptiveTaskController`'s.
"""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InvalidInputError, SamplingWarning, outside_stacklevel
from .adaptive_task import AdaptiveTaskController
from .checks import check_gain
from .gains import Gains, SamplingMargin, ScaledGains, raw_gains, sampling_margin, scale_gains
from .interface import ControlOutput, MeasuredState

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..identification.parametrization import LinearParametrization
    from ..kinematics.robot import ParallelRobot
    from ..references import Reference, ReferenceSample
    from .base import Projection


class AdaptiveBackstepping(AdaptiveTaskController):
    """The adaptive backstepping controller of Zou & Schueller, eqs. (13)–(26).

    .. code-block:: text

        e = x − x_d,   q̇_d = Ĵ_T⁻¹ (ẋ_d − k1 e),   ρ = q̇_a − q̇_d
        τ = Y1(q, q̇, q̇_d, q̈_d) θ̂1 − Ĵ_Tᵀ e − k2 ρ
        dθ̂1/dt = −(1/β1) Y1ᵀ ρ,     dθ̂7/dt = (1/β2) Y7ᵀ e

    With ``V = ½|e|² + ½ρᵀM1ρ + ½β1|θ̃1|² + ½β2|θ̃7|²``, ``V̇ = −k1|e|² − k2|ρ|²``.

    These are the paper's raw gains (all 1 by default). With scale-free ``gains``
    (:class:`~parallel_adaptive.Gains`) the law becomes ``τ = Y1 θ̂1 − Ĵ_Tᵀ P e − K2 ρ``,
    ``dθ̂1/dt = −Γ1 Y1ᵀ ρ``, ``dθ̂7/dt = Γ7 Y7ᵀ P e`` with constant matrices mapped
    through the model at the start of each run (:func:`~parallel_adaptive.controllers.gains.scale_gains`,
    docs/gains.md); ``V`` and ``V̇`` take the same weights.

    Args:
        parametrization: Regressors and the nominal robot (initial estimates).
        k1: Task-error gain (positive) [1/s]; 1 if None.
        k2: Velocity-error gain (positive); 1 if None.
        beta1: Adaptation weight of θ1 (positive; larger is slower); 1 if None.
        beta2: Adaptation weight of θ7 (positive; larger is slower); 1 if None.
        theta1_0: Initial dynamic estimates (n_dynamic,); the nominal robot's if None.
        theta7_0: Initial kinematic estimates (n_kinematic,) [m]; the nominal robot's if None.
        projection: Optional box bounds on the estimates: a relative width around
            the nominal values (e.g. ``0.5``) or a :class:`Projection`. Off by default.
        jacobian_tolerance: σ_min of ``Ĵ_T`` below which a SingularityError stops the run.
        gains: Scale-free gains (a :class:`~parallel_adaptive.Gains` or a mapping of its
            fields), instead of the raw ``k1``, ``k2``, ``beta1``, ``beta2``.

    Attributes:
        scaled: The law's matrices at the start of the last run
            (:class:`~parallel_adaptive.controllers.gains.ScaledGains`), None before one.

    Raises:
        InvalidInputError: Not a LinearParametrization, a robot without as many task
            coordinates as actuators, a gain that is not positive, raw and scale-free
            gains together, or initial estimates or a projection of the wrong size.
    """

    name = "backstepping"

    def __init__(self, parametrization: LinearParametrization, k1: float | None = None, k2: float | None = None,
                 beta1: float | None = None, beta2: float | None = None, theta1_0: ArrayLike | None = None,
                 theta7_0: ArrayLike | None = None, projection: float | Projection | None = None,
                 jacobian_tolerance: float = 1e-6, gains: Gains | dict | None = None) -> None:
        raw = {"k1": k1, "k2": k2, "beta1": beta1, "beta2": beta2}
        if gains is not None:
            given = [name for name, value in raw.items() if value is not None]
            if given:
                raise InvalidInputError(
                    f"give either the paper's raw gains (k1, k2, beta1, beta2) or scale-free gains, not both: "
                    f"got gains and {', '.join(given)}"
                )
            self.gains = Gains.from_mapping(gains)
            # the matrices are made at the start of a run (reset); until then no raw gains
            self.k1 = self.k2 = self.beta1 = self.beta2 = math.nan
        else:
            self.gains = None
            raw = {name: 1.0 if value is None else value for name, value in raw.items()}
            self.k1, self.k2 = check_gain(raw["k1"], "k1"), check_gain(raw["k2"], "k2")
            self.beta1, self.beta2 = check_gain(raw["beta1"], "beta1"), check_gain(raw["beta2"], "beta2")
        self.scaled: ScaledGains | None = None
        self._P = self._K2 = None
        self._gamma1, self._gamma7 = -1.0 / self.beta1, 1.0 / self.beta2
        super().__init__(parametrization, theta1_0, theta7_0, projection, jacobian_tolerance)

    def reset(self, robot: ParallelRobot, measurement: MeasuredState, reference: Reference | None) -> None:
        """As for the base class; scale-free gains are mapped through the model at the start (``measurement.q``).

        Raises:
            InvalidInputError: As for the base class, or a model at the start whose
                ``M̂1`` is not positive definite or whose ``Ĵ_T`` is singular.
        """
        super().reset(robot, measurement, reference)
        if self.gains is None:
            try:  # only for the sampling check: a model the check cannot linearize skips it
                self.scaled = raw_gains(self.k1, self.k2, self.beta1, self.beta2, self.parametrization,
                                        measurement.q, self.theta1_0, self.theta7_0)
            except InvalidInputError:
                self.scaled = None
        else:
            self.scaled = scaled = scale_gains(self.gains, self.parametrization, measurement.q, self.theta1_0,
                                               self.theta7_0)
            self.k1 = scaled.k1
            self._P, self._K2 = scaled.P, scaled.K2
            self._gamma1, self._gamma7 = -scaled.gamma1, scaled.gamma7
        self.compile_law()

    def law_gains(self) -> tuple:
        """``(k1, P, 0, K2, Γ1, Γ7)``; with the raw gains ``(k1, I, 0, k2 I, I/β1, 1/β2)``."""
        m, n = self.robot.task_dim, self.robot.n_active
        if self._P is None:
            return (self.k1, np.eye(m), np.zeros((m, m)), self.k2 * np.eye(n), np.eye(self.n1) / self.beta1,
                    self._gamma7)
        return self.k1, self._P, np.zeros((m, m)), self._K2, -self._gamma1, self._gamma7

    def check_period(self, period: float) -> SamplingMargin | None:
        """Warn when the control period puts the sampled loop near instability (docs/gains.md).

        Called by ``simulate`` after :meth:`reset`, with the run's control period [s].

        Returns:
            The margin (None before a reset).

        Warns:
            SamplingWarning: The period exceeds a quarter of the shortest period at which
                the loop, linearized at the start, is unstable; the message names the
                period (and, for the paper's gains, the scale-free gains) that would do.
        """
        if self.scaled is None:
            return None
        margin = sampling_margin(self.scaled, period)
        if margin.near:
            if self.gains is None:
                remedy = ("or use the scale-free gains (gains=Gains(), the default of the command line and the "
                          "scenarios)")
            else:
                limit = self.gains.bandwidth * margin.safe_period / period
                remedy = f"or lower the bandwidth to {limit:.3g} rad/s or less"
            warnings.warn(
                f"{self.name} on '{self.robot.name}': the control period {period:.3g} s is {margin.ratio:.2g} of the "
                f"shortest period at which its sampled loop is unstable ({margin.critical:.3g} s, linearized at the "
                f"start); sample at {1.0 / margin.safe_period:.3g} Hz or faster (control_period <= "
                f"{margin.safe_period:.3g} s), {remedy}",
                SamplingWarning, stacklevel=outside_stacklevel(),
            )
        return margin

    def _rate1(self, Y1t_rho: np.ndarray) -> np.ndarray:
        """dθ̂1/dt from ``Y1ᵀ ρ``: ``−Y1ᵀρ/β1``, or ``−Γ1 Y1ᵀ ρ`` with scale-free gains."""
        if self._P is None:
            return Y1t_rho * self._gamma1
        return self._gamma1.dot(Y1t_rho)

    def theta7_rate(self, Y7t: np.ndarray, e: np.ndarray, e_dot: np.ndarray) -> np.ndarray:
        """``dθ̂7/dt = Y7ᵀ e / β2``, or ``Γ7 Y7ᵀ P e`` with scale-free gains."""
        if self._P is None:
            return Y7t.dot(e) * self._gamma7
        return Y7t.dot(self._P.dot(e)) * self._gamma7

    def compute(self, measurement: MeasuredState, sample: ReferenceSample | None) -> ControlOutput:
        """Torques and estimate rates of the backstepping law at one measurement.

        ``sample`` is the reference at ``measurement.t``; it is never None in a run,
        since :meth:`reset` refuses a run without a reference. The signals recorded
        are ``e``, ``rho``, ``qd_dot`` and ``qd_ddot``.

        Raises:
            SingularityError: ``Ĵ_T`` is singular (below ``jacobian_tolerance``).
        """
        if self.law is not None:
            return self.compiled_output(measurement, sample)
        evaluation, e, e_dot, J_hat, Y7, qd_dot, qd_ddot, theta7_rate = self.reference_kinematics(measurement,
                                                                                                  sample, self.k1)
        rho = evaluation.v_active - qd_dot
        Y1 = self.parametrization.dynamic_regressor(measurement.q, measurement.v, qd_dot, qd_ddot,
                                                    evaluation=evaluation, check=False)
        if self._P is None:
            tau = Y1.dot(self.state[:self.n1]) - e.dot(J_hat) - self.k2 * rho
        else:
            tau = Y1.dot(self.state[:self.n1]) - self._P.dot(e).dot(J_hat) - self._K2.dot(rho)
        return ControlOutput(
            tau=self.allocation.torques(measurement.q, tau),
            state_derivative=np.concatenate([self._rate1(rho.dot(Y1)), theta7_rate]),
            signals={"e": e, "rho": rho, "qd_dot": qd_dot, "qd_ddot": qd_ddot},
        )

    def describe(self) -> dict[str, Any]:
        """The name, the gains, the adaptation weights and whether the estimates are projected.

        With scale-free gains, also ``gains`` (the four settings) and, after a reset,
        the matrices they gave: ``k1``, ``k2`` (K2), ``P``, ``beta1`` (the matrix ``Γ1⁻¹``),
        ``beta2`` (the diagonal of ``Γ7⁻¹``) and the energy scale ``energy``; these are the weights of V.
        """
        settings = {"name": self.name, "k1": self.k1, "k2": self.k2, "beta1": self.beta1, "beta2": self.beta2,
                    "projection": self.projection is not None}
        if self.gains is not None:
            settings["gains"] = self.gains.as_dict()
            if self._P is not None:
                settings.update(k2=self._K2.tolist(), P=self._P.tolist(), beta1=np.linalg.inv(-self._gamma1).tolist(),
                                beta2=(1.0 / self._gamma7).tolist(), energy=self.scaled.energy)
        return settings

"""Adaptive task-space controllers for uncertain kinematics and dynamics.

* :class:`AdaptiveBackstepping`: Zou & Schueller, eqs. (13)–(26).
* :class:`AdaptiveJacobian`: Cheah, Liu & Slotine (IJRR 2006), the paper's contrast.

Both use a :class:`~parallel_adaptive.LinearParametrization`: the estimated Jacobian
``Ĵ_T = J_0 + Σ θ̂7_i J_i``, ``Y7 = [J_i v_a]`` and the base-parameter Slotine–Li
regressor ``Y1``. The reference velocity ``q̇_r = Ĵ_T⁻¹(ẋ_d − α e)`` has the exact
derivative

    q̈_r = Ĵ_T⁻¹ (ẍ_d − α ė − (dĴ_T/dt) q̇_r),
    dĴ_T/dt = J̇_0 + Σ θ̂7_i J̇_i + Σ (dθ̂7_i/dt) J_i,

with ``J̇_i`` the time variations along the measured motion and ``dθ̂7/dt`` the
current adaptation rate, so no past samples are differentiated.

For a pose task (``task: [pose]``) the error is ``e = (p − p_d, log3(R R_dᵀ))``
with ``ė = B ẋ − ν_d`` (:mod:`~parallel_adaptive.kinematics.pose`); every law
above holds with ``Ĵ_T`` replaced by the error Jacobian ``Ĵ_e = B Ĵ_T``, ``Y7`` by
``B Y7``, ``ẋ_d`` by ``ν_d`` and ``ẍ_d`` by ``ν̇_d`` (with ``Ḃ`` in the derivative
of ``Ĵ_e``); ``docs/dynamics.md`` redoes the Lyapunov argument.
"""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InvalidInputError, SamplingWarning
from ..identification.parametrization import LinearParametrization
from ..validation import check_vector, short_repr
from .base import Projection, inverse_task_jacobian, pose_task_error
from .checks import check_gain, check_gain_matrix, check_reference
from .gains import Gains, SamplingMargin, ScaledGains, raw_gains, sampling_margin, scale_gains
from .interface import Controller, ControlOutput, MeasuredState
from .redundancy import Allocation, Posture, check_task_size, null_space_acceleration, null_space_velocity

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot
    from ..references import Reference, ReferenceSample


def _robot_of(parametrization: object, controller: str) -> ParallelRobot:
    """The model robot of a LinearParametrization, or a clear error for anything else."""
    if not isinstance(parametrization, LinearParametrization):
        raise InvalidInputError(
            f"{controller} needs a LinearParametrization(robot, uncertain, ...) of the model it controls, "
            f"got {short_repr(parametrization)}"
        )
    return parametrization.robot


class _AdaptiveTaskController(Controller):
    """Shared state handling, estimated Jacobian and exact reference acceleration."""

    def __init__(self, parametrization: LinearParametrization, theta1_0: ArrayLike | None = None,
                 theta7_0: ArrayLike | None = None, projection: float | Projection | None = None,
                 jacobian_tolerance: float = 1e-6) -> None:
        super().__init__()
        robot = _robot_of(parametrization, type(self).__name__)
        check_task_size(robot, type(self).__name__)
        self.parametrization = parametrization
        self.robot = robot
        #: a task smaller than the independent coordinates: the null space follows the posture
        self.redundant_task = robot.task_dim < robot.n_active
        self.posture = Posture(robot)
        self.allocation = Allocation(robot)
        nominal1 = parametrization.dynamic_parameters(robot)
        nominal7 = parametrization.kinematic_parameters(robot)
        self.theta1_0 = nominal1 if theta1_0 is None else check_vector(theta1_0, nominal1.size, "theta1_0").copy()
        self.theta7_0 = nominal7 if theta7_0 is None else check_vector(theta7_0, nominal7.size, "theta7_0").copy()
        self.n1 = self.theta1_0.size
        self.projection = self._projection(projection, nominal1, nominal7)
        if not (isinstance(jacobian_tolerance, int | float) and not isinstance(jacobian_tolerance, bool)
                and math.isfinite(jacobian_tolerance) and jacobian_tolerance > 0):
            raise InvalidInputError(f"jacobian_tolerance must be a positive number, got {jacobian_tolerance!r}")
        self.jacobian_tolerance = float(jacobian_tolerance)
        self.state = np.concatenate([self.theta1_0, self.theta7_0])
        self._weights = np.ones(1 + self.theta7_0.size)

    @staticmethod
    def _projection(projection, nominal1, nominal7):
        if projection is None:
            return None
        if isinstance(projection, int | float):
            check_gain(projection, "projection")
            # each group (dynamic, kinematic) with its own scale for zero nominal values
            return Projection.concatenate(Projection.around(nominal1, float(projection)),
                                          Projection.around(nominal7, float(projection)))
        if isinstance(projection, Projection):
            size = nominal1.size + nominal7.size
            if projection.lower.shape != (size,):
                raise InvalidInputError(
                    f"the projection must bound {size} estimates ({nominal1.size} dynamic, then {nominal7.size} "
                    f"kinematic), got bounds of shape {projection.lower.shape}"
                )
            return projection
        raise InvalidInputError(
            f"projection must be None, a relative width (e.g. 0.5) or a Projection, got {short_repr(projection)}"
        )

    @property
    def theta1(self) -> np.ndarray:
        """Dynamic parameter estimates θ̂1 (base parameters)."""
        return self.state[: self.n1]

    @property
    def theta7(self) -> np.ndarray:
        """Kinematic parameter estimates θ̂7."""
        return self.state[self.n1:]

    def reset(self, robot: ParallelRobot, measurement: MeasuredState, reference: Reference | None) -> None:
        """Check the plant and the reference, and restore the initial estimates.

        Raises:
            InvalidInputError: Another robot than the parametrization's, or no
                reference or one of the wrong size.
            UnreachableTargetError: A set point outside the workspace.
        """
        super().reset(robot, measurement, reference)
        if robot.description.path != self.robot.description.path or robot.nv != self.robot.nv:
            raise InvalidInputError(
                f"the controller was built for '{self.robot.name}' and cannot drive '{robot.name}'"
            )
        check_reference(robot, reference, measurement.q, self.name)
        self.state = np.concatenate([self.theta1_0, self.theta7_0])
        self.posture.reset(measurement.q)

    def advance(self, output: ControlOutput, period: float) -> None:
        """Integrate the estimates over one control period, then project them into the box if any."""
        super().advance(output, period)
        if self.projection is not None:
            self.state = self.projection.apply(self.state)

    def _theta7_rate(self, Y7t, e, e_dot):
        """dθ̂7/dt from ``Y7t`` (k, task_dim) and the task errors."""
        raise NotImplementedError

    def _kinematics(self, measurement: MeasuredState, sample: ReferenceSample, alpha: float):
        """Common part: e, ė, Ĵ_T, Y7, q̇_r, dθ̂7/dt, q̈_r, and the shared evaluation."""
        # simulate() measures assembled states; skip the public API's manifold check
        evaluation = self.parametrization.evaluate(measurement.q, measurement.v, check=False)
        bases = evaluation.jacobian_bases  # (k+1, 2, task, n_active): [J_i, J̇_i]
        weights = self._weights  # [1, θ̂7]
        weights[1:] = self.state[self.n1:]
        # Ĵ_T and J̇_0 + Σ θ̂7_i J̇_i in one product
        J_hat, J_hat_dot = weights.dot(bases.reshape(weights.size, -1)).reshape(bases.shape[1:])
        basis = bases[1:, 0]
        if self.robot.pose_task:
            return self._pose_kinematics(measurement, sample, alpha, evaluation, J_hat, J_hat_dot, basis)
        e = measurement.x - sample.position
        e_dot = measurement.x_dot - sample.velocity
        Y7t = basis.dot(evaluation.v_active)  # (k, task_dim): row i is J_i v_a, Y7 = Y7t.T
        J_hat_inv = inverse_task_jacobian(J_hat, self.jacobian_tolerance, measurement.q)
        u = sample.velocity - alpha * e
        qr_dot = J_hat_inv.dot(u)
        theta7_rate = self._theta7_rate(Y7t, e, e_dot)
        if self.redundant_task:
            # dĴ_T/dt = J̇_0 + Σ θ̂7_i J̇_i + Σ (dθ̂7_i/dt) J_i, with the null-space terms (module redundancy)
            rate = J_hat_dot + np.tensordot(theta7_rate, basis, 1)
            u_dot = sample.acceleration - alpha * e_dot
            return (evaluation, e, e_dot, J_hat, Y7t,
                    *self._redundant(measurement, alpha, J_hat, J_hat_inv, rate, u, u_dot), theta7_rate)
        # (dĴ_T/dt) q̇_r = (J̇_0 + Σ θ̂7_i J̇_i) q̇_r + Σ (dθ̂7_i/dt) J_i q̇_r
        J_hat_dot_qr = J_hat_dot.dot(qr_dot) + theta7_rate.dot(basis.dot(qr_dot))
        qr_ddot = J_hat_inv.dot(sample.acceleration - alpha * e_dot - J_hat_dot_qr)
        return evaluation, e, e_dot, J_hat, Y7t, qr_dot, qr_ddot, theta7_rate

    def _redundant(self, measurement, alpha, J, J_inv, J_dot, u, u_dot):
        """``q̇_r = Ĵ⁺u + Nζ`` and its exact rate, for a task smaller than the independent coordinates.

        ``J`` is the task's (or, for a pose, the error's) estimated Jacobian, ``J_dot``
        its full time derivative, ``u`` the task part of the reference velocity and
        ``u_dot`` its rate (:mod:`~parallel_adaptive.controllers.redundancy`).
        """
        zeta, zeta_dot = self.posture.velocity(measurement.q, measurement.v, alpha)
        qr_dot = J_inv.dot(u) + null_space_velocity(J_inv, J, zeta)
        qr_ddot = (J_inv.dot(u_dot - J_dot.dot(qr_dot))
                   + null_space_acceleration(J_inv, J, J_dot, u, zeta, zeta_dot))
        return qr_dot, qr_ddot


    def _pose_kinematics(self, measurement, sample, alpha, evaluation, J_hat, J_hat_dot, basis):
        """:meth:`_kinematics` of a pose task: ``Ĵ_T`` and ``Y7`` become ``B Ĵ_T`` and ``B Y7``.

        With the pose error ``ė = B ẋ − ν_d`` (:func:`~parallel_adaptive.kinematics.pose.pose_error`),
        ``q̇_r = Ĵ_e⁻¹(ν_d − α e)`` with ``Ĵ_e = B Ĵ_T``, and
        ``q̈_r = Ĵ_e⁻¹(ν̇_d − α ė − Ḃ Ĵ_T q̇_r − B (dĴ_T/dt) q̇_r)``.
        """
        error = pose_task_error(measurement, sample)
        e, e_dot, W = error.error, error.rate, error.weight
        J_e = error.apply(J_hat)
        Y7t = basis.dot(evaluation.v_active)  # rows J_i v_a; B applied to each
        Y7t[:, 3:] = Y7t[:, 3:].dot(W.T)
        J_e_inv = inverse_task_jacobian(J_e, self.jacobian_tolerance, measurement.q)
        qr_dot = J_e_inv.dot(error.desired - alpha * e)
        theta7_rate = self._theta7_rate(Y7t, e, e_dot)
        if self.redundant_task:
            # d(B Ĵ_T)/dt = Ḃ Ĵ_T + B (J̇_0 + Σ θ̂7_i J̇_i + Σ (dθ̂7_i/dt) J_i)
            rate = error.apply(J_hat_dot + np.tensordot(theta7_rate, basis, 1))
            rate[3:] += error.weight_rate.dot(J_hat[3:])
            return (evaluation, e, e_dot, J_e, Y7t,
                    *self._redundant(measurement, alpha, J_e, J_e_inv, rate, error.desired - alpha * e,
                                     error.desired_rate - alpha * e_dot),
                    theta7_rate)
        # d(B Ĵ_T)/dt q̇_r = Ḃ Ĵ_T q̇_r + B ((J̇_0 + Σ θ̂7_i J̇_i) q̇_r + Σ (dθ̂7_i/dt) J_i q̇_r)
        rate = J_hat_dot.dot(qr_dot) + theta7_rate.dot(basis.dot(qr_dot))
        rate[3:] = W.dot(rate[3:]) + error.weight_rate.dot(J_hat[3:].dot(qr_dot))
        qr_ddot = J_e_inv.dot(error.desired_rate - alpha * e_dot - rate)
        return evaluation, e, e_dot, J_e, Y7t, qr_dot, qr_ddot, theta7_rate


class AdaptiveBackstepping(_AdaptiveTaskController):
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
            return
        self.scaled = scaled = scale_gains(self.gains, self.parametrization, measurement.q, self.theta1_0,
                                           self.theta7_0)
        self.k1 = scaled.k1
        self._P, self._K2 = scaled.P, scaled.K2
        self._gamma1, self._gamma7 = -scaled.gamma1, scaled.gamma7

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
                SamplingWarning, stacklevel=3,
            )
        return margin

    def _rate1(self, Y1t_rho: np.ndarray) -> np.ndarray:
        """dθ̂1/dt from ``Y1ᵀ ρ``: ``−Y1ᵀρ/β1``, or ``−Γ1 Y1ᵀ ρ`` with scale-free gains."""
        if self._P is None:
            return Y1t_rho * self._gamma1
        return self._gamma1.dot(Y1t_rho)

    def _theta7_rate(self, Y7t, e, e_dot):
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
        evaluation, e, e_dot, J_hat, Y7, qd_dot, qd_ddot, theta7_rate = self._kinematics(measurement, sample, self.k1)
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


class AdaptiveJacobian(_AdaptiveTaskController):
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
        m = _robot_of(parametrization, "AdaptiveJacobian").task_dim
        self.alpha = check_gain(alpha, "alpha")
        self.kp = check_gain_matrix(kp, m, "kp")
        self.kv = check_gain_matrix(kv, m, "kv", allow_zero=True)
        self.k = check_gain(k, "k")
        self.ld, self.lk = check_gain(ld, "ld"), check_gain(lk, "lk")
        super().__init__(parametrization, theta1_0, theta7_0, projection, jacobian_tolerance)

    def _theta7_rate(self, Y7t, e, e_dot):
        return self.lk * Y7t.dot(self.kv.dot(e_dot) + self.kp.dot(e))

    def compute(self, measurement: MeasuredState, sample: ReferenceSample | None) -> ControlOutput:
        """Torques and estimate rates of the adaptive Jacobian law at one measurement.

        ``sample`` is the reference at ``measurement.t`` (never None in a run, as
        for :class:`AdaptiveBackstepping`). The signals are recorded under the backstepping law's names: ``e``, ``rho``
        (here ``s``), ``qd_dot`` and ``qd_ddot`` (here ``q̇_r`` and ``q̈_r``).

        Raises:
            SingularityError: ``Ĵ_T`` is singular (below ``jacobian_tolerance``).
        """
        evaluation, e, e_dot, J_hat, Y7, qr_dot, qr_ddot, rate7 = self._kinematics(measurement, sample, self.alpha)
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

"""Scale-free gains of the adaptive backstepping law, and the check of its sampled loop.

The paper's gains (``k1 = k2 = β1 = β2 = 1``) are numbers in SI units: on a robot of
a few grams ``k2 = 1`` is far too stiff for a 1 kHz loop, on a robot of a tonne it
barely acts. :class:`Gains` states the gains in terms that carry across robots
(a bandwidth ω [rad/s], a damping ratio ζ and two dimensionless adaptation rates),
and :func:`scale_gains` maps them through the controller's model at the start
configuration ``q0`` (its ``M̂1``, ``Ĵ_T`` and nominal parameters):

.. code-block:: text

    k1 = ζ ω,   K2 = ζ ω M̂1(q0),   P = ω² (1 − ζ²) Λ̂(q0),   Λ̂ = (Ĵ_T M̂1⁻¹ Ĵ_Tᵀ)⁻¹
    Γ1 = γ1 diag(θ̄1²) / E,   Γ7 = γ7 diag(θ̄7²) / E

in the law ``τ = Y1 θ̂1 − Ĵ_Tᵀ P e − K2 ρ``, ``dθ̂1/dt = −Γ1 Y1ᵀ ρ``,
``dθ̂7/dt = Γ7 Y7ᵀ P e``. Linearized at ``q0`` with an exact model, the closed
loop is then ``ÿ + 2ζω ẏ + ω² y = 0`` in every direction, whatever the robot's
masses, sizes, number of actuators or kind of actuator (revolute or prismatic).
``E`` is an energy scale of the model (:func:`scale_gains`). docs/gains.md gives the
derivation, the Lyapunov argument with the matrix gains and the criterion of
:func:`sampling_margin`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import validation
from ..exceptions import InvalidInputError

if TYPE_CHECKING:
    from ..identification.parametrization import LinearParametrization

#: Standard gravity [m/s²]: the characteristic acceleration of the adaptation's energy scale.
STANDARD_GRAVITY = 9.80665
#: The sampled loop counts as near instability when the control period exceeds this
#: fraction of the period at which its linearization becomes unstable.
SAMPLING_MARGIN = 0.25
#: Relative damping of the pseudo-inverse of the gravity regressor in Γ1.
GRAVITY_REGULARIZATION = 1e-6


@dataclass(frozen=True)
class Gains:
    """Scale-free gains of :class:`~parallel_adaptive.AdaptiveBackstepping`.

    Attributes:
        bandwidth: ω [rad/s], the natural frequency of the linearized closed loop.
        damping: ζ, its damping ratio, in (0, 1).
        adaptation: γ1, the rate of the dynamic estimates in units of ω
            (dimensionless; larger is faster).
        kinematic_adaptation: γ7, the same for the kinematic estimates.
    """

    bandwidth: float = 4.0
    damping: float = 0.7
    adaptation: float = 2.0
    kinematic_adaptation: float = 1.0

    def __post_init__(self) -> None:
        validation.check_positive(self.bandwidth, "gains: bandwidth [rad/s]")
        if not (validation.is_positive_number(self.damping) and self.damping < 1.0):
            raise InvalidInputError(f"gains: damping must be a number in (0, 1), got {self.damping!r}")
        validation.check_positive(self.adaptation, "gains: adaptation")
        validation.check_positive(self.kinematic_adaptation, "gains: kinematic_adaptation")
        for name in ("bandwidth", "damping", "adaptation", "kinematic_adaptation"):
            object.__setattr__(self, name, float(getattr(self, name)))

    def as_dict(self) -> dict[str, float]:
        """The four settings by name."""
        return {"bandwidth": self.bandwidth, "damping": self.damping, "adaptation": self.adaptation,
                "kinematic_adaptation": self.kinematic_adaptation}

    @classmethod
    def from_mapping(cls, values: Any, where: str = "gains") -> Gains:
        """Gains from a mapping of some of the four settings (the others keep their defaults).

        Raises:
            InvalidInputError: Not a mapping, an unknown key, or a value out of range.
        """
        if isinstance(values, Gains):
            return values
        if not isinstance(values, dict):
            raise InvalidInputError(f"{where} must be a mapping of bandwidth, damping, adaptation, "
                                    f"kinematic_adaptation, got {validation.short_repr(values)}")
        known = tuple(cls().as_dict())
        unknown = [key for key in values if key not in known]
        if unknown:
            raise InvalidInputError(f"{where}: unknown key(s) {unknown}; the scale-free gains are {', '.join(known)}")
        return cls(**values)


@dataclass(frozen=True)
class ScaledGains:
    """The matrices that :class:`Gains` (or the paper's raw gains) give on one robot at one configuration.

    Attributes:
        k1: Task-error gain [1/s].
        K2: Velocity-error gain (n_active, n_active), symmetric positive definite.
        P: Weight of the task error in the law and in V (task_dim, task_dim), symmetric
            positive definite; the identity for the paper's gains.
        gamma1: Adaptation gain Γ1 of θ1 (n_dynamic, n_dynamic), symmetric positive definite;
            ``I/β1`` for the paper's.
        gamma7: Adaptation gains of θ7, the diagonal of Γ7 (n_kinematic,); ``1/β2`` for the paper's.
        M1: The model's ``M̂1(q0)``.
        J: The model's ``Ĵ_T(q0)``.
        energy: The energy scale ``E`` (NaN for the paper's gains).
        gravity: The gravity regressor ``Y1(q0, 0, 0, 0)`` (n_active, n_dynamic), for the
            sampled loop's adaptation; None to leave the adaptation out.
    """

    k1: float
    K2: np.ndarray
    P: np.ndarray
    gamma1: np.ndarray
    gamma7: np.ndarray
    M1: np.ndarray
    J: np.ndarray
    energy: float = math.nan
    gravity: np.ndarray | None = None


def _magnitudes(values: np.ndarray) -> np.ndarray:
    """``|values|``, those below 1e-6 of the largest replaced by the median of the others (1 if all are zero)."""
    magnitude = np.abs(values)
    nonzero = magnitude > 1e-6 * (magnitude.max() if magnitude.size else 0.0)
    scale = float(np.median(magnitude[nonzero])) if np.any(nonzero) else 1.0
    return np.where(nonzero, magnitude, scale)


def model_at(parametrization: LinearParametrization, q: np.ndarray, theta1: np.ndarray,
             theta7: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[np.ndarray]]:
    """The controller's model at rest at ``q``: ``M̂1``, ``Ĵ_T``, the gravity regressor and the inertial ones.

    ``M̂1`` comes from the regressor with the estimates (``Y1(q, 0, 0, a) θ̂1 = M̂1 a + Ĝ1``),
    so it is the model the controller acts on, whatever its initial estimates.

    Returns:
        ``(M1, J, Y_gravity, Y_task)``: ``Y_task[j]`` is the inertial part of the
        regressor for the joint accelerations that accelerate the end-effector by
        1 g along task axis j (``Ĵ_T⁻¹ g u_j``).

    Raises:
        InvalidInputError: ``M̂1`` is not positive definite (initial estimates that are
            not a physical model), or ``Ĵ_T`` is singular at ``q``.
    """
    robot = parametrization.robot
    n = robot.n_active
    evaluation = parametrization.evaluate(q, np.zeros(robot.nv), check=False)
    bases = evaluation.jacobian_bases
    J = bases[0, 0] + np.einsum("i,imn->mn", theta7, bases[1:, 0])
    zero = np.zeros(n)

    def regressor(acceleration: np.ndarray) -> np.ndarray:
        return parametrization.dynamic_regressor(q, evaluation.v, zero, acceleration, evaluation=evaluation,
                                                 check=False)

    gravity = regressor(zero)
    M1 = np.column_stack([(regressor(np.eye(n)[j]) - gravity).dot(theta1) for j in range(n)])
    M1 = 0.5 * (M1 + M1.T)
    if np.linalg.eigvalsh(M1).min() <= 0.0:
        raise InvalidInputError(
            f"the model's inertia matrix M1 at the start of '{robot.name}' is not positive definite "
            f"(eigenvalues {np.linalg.eigvalsh(M1).tolist()}): the initial estimates theta1_0 are not a physical model"
        )
    sigma = np.linalg.svd(J, compute_uv=False)
    if sigma[-1] <= 1e-9 * max(sigma[0], 1e-300):
        raise InvalidInputError(f"the model's task Jacobian at the start of '{robot.name}' is singular "
                                f"(sigma_min = {sigma[-1]:.3e})")
    J_inv = np.linalg.pinv(J)  # J⁻¹, or the pseudo-inverse of a redundant task's
    task = [regressor(J_inv.dot(STANDARD_GRAVITY * np.eye(J.shape[0])[j])) - gravity for j in range(J.shape[0])]
    return M1, J, gravity, task


def scale_gains(gains: Gains, parametrization: LinearParametrization, q: np.ndarray, theta1: np.ndarray,
                theta7: np.ndarray) -> ScaledGains:
    """The law's matrices for scale-free ``gains`` on the controller's model at ``q``.

    With ``θ̄`` the magnitudes of the initial estimates (a zero one replaced by the
    median of the others), ``Ỹ = Y diag(θ̄1)`` the regressor in relative parameter
    errors, and ``W = Σ Ỹᵀ M̂1⁻¹ Ỹ`` over gravity and the inertial regressors of 1 g
    along each task axis (:func:`model_at`), the energy scale is
    ``E = ζ tr(W) / (n ω²)`` (n the actuators). Near a set point, the dynamic
    estimates then converge at a mean rate ``γ1 ω`` (docs/gains.md).

    Args:
        gains: The scale-free gains.
        parametrization: The controller's parametrization.
        q: The start configuration (nq,).
        theta1: Initial dynamic estimates (n_dynamic,).
        theta7: Initial kinematic estimates (n_kinematic,).

    Raises:
        InvalidInputError: See :func:`model_at`.
    """
    omega, zeta = gains.bandwidth, gains.damping
    M1, J, gravity, task = model_at(parametrization, q, theta1, theta7)
    n = M1.shape[0]
    # the task-space inertia (Ĵ M̂1⁻¹ Ĵᵀ)⁻¹: Ĵ⁻ᵀ M̂1 Ĵ⁻¹ for a square Ĵ, and for a redundant task
    # the stiffness ω²(1 − ζ²) along the task's directions
    Lambda = np.linalg.inv(J.dot(np.linalg.solve(M1, J.T)))
    scale1 = _magnitudes(theta1)
    # Z = M̂1^(-1/2) Y diag(θ̄1): the regressor in relative errors, torques in the M̂1⁻¹ metric
    eigenvalues, vectors = np.linalg.eigh(M1)
    root_inv = (vectors / np.sqrt(eigenvalues)).dot(vectors.T)
    Z_gravity = root_inv.dot(gravity * scale1)
    trace = float(np.sum(Z_gravity**2)) + sum(float(np.sum(root_inv.dot(Y * scale1) ** 2)) for Y in task)
    energy = zeta * trace / (n * omega**2)
    if not energy > 0.0:
        raise InvalidInputError(f"the model of '{parametrization.robot.name}' has no inertia or gravity the "
                                "dynamic estimates act on (zero energy scale)")
    relative = np.eye(theta1.size) * (gains.adaptation / energy)
    N = Z_gravity.dot(Z_gravity.T)
    if np.trace(N) > 0.0:
        # Z_g Γ̃ Z_gᵀ = κ I: a gravity-torque error decays at γ1 ω in every direction (docs/gains.md)
        kappa = gains.adaptation * omega**2 / zeta
        damped = np.linalg.inv(N + GRAVITY_REGULARIZATION * np.trace(N) / n * np.eye(n))
        pseudo = damped.dot(Z_gravity)  # (N + ε)⁻¹ Z_g
        relative = relative + kappa * pseudo.T.dot(pseudo)
    Gamma1 = scale1[:, None] * relative * scale1[None, :]
    return ScaledGains(
        k1=zeta * omega, K2=zeta * omega * M1, P=omega**2 * (1.0 - zeta**2) * 0.5 * (Lambda + Lambda.T),
        gamma1=0.5 * (Gamma1 + Gamma1.T),
        gamma7=gains.kinematic_adaptation * _magnitudes(theta7) ** 2 / energy,
        M1=M1, J=J, energy=energy, gravity=gravity,
    )


def raw_gains(k1: float, k2: float, beta1: float, beta2: float, parametrization: LinearParametrization,
              q: np.ndarray, theta1: np.ndarray, theta7: np.ndarray) -> ScaledGains:
    """The paper's scalar gains in the form of :class:`ScaledGains` (for the sampling check)."""
    M1, J, gravity, _ = model_at(parametrization, q, theta1, theta7)
    n, m = M1.shape[0], J.shape[0]
    return ScaledGains(k1=k1, K2=k2 * np.eye(n), P=np.eye(m), gamma1=np.eye(theta1.size) / beta1,
                       gamma7=np.full(theta7.size, 1.0 / beta2), M1=M1, J=J, gravity=gravity)


# -- the sampled loop -------------------------------------------------------------------
def sampled_loop(gains: ScaledGains, period: float) -> np.ndarray:
    """The one-period map of the loop linearized at rest, with the torque held (3n, 3n).

    In the active coordinates ``y`` (``e = Ĵ_T y``) and ``v``, with an exact model, the
    law held over a period is ``v̇ = −D v − S y − M̂1⁻¹ u`` with ``D = k1 I + M̂1⁻¹ K2``,
    ``S = M̂1⁻¹ (Ĵ_Tᵀ P Ĵ_T + k1 K2)`` and ``u = Y_g θ̃1`` the torque error of the
    estimates (``Y_g`` the gravity regressor). Over one period ``T`` the state moves by
    ``y⁺ = y + T v + ½T² v̇``, ``v⁺ = v + T v̇``, and the controller's explicit step of
    the estimates gives ``u⁺ = u + T Y_g Γ1 Y_gᵀ (v + k1 y)``. The kinematic estimates
    and the error of ``Ĵ_T`` enter only at second order at rest. Without
    ``gains.gravity`` the estimates are left out (2n, 2n).
    """
    M1_inv = np.linalg.inv(gains.M1)
    n = gains.M1.shape[0]
    identity = np.eye(n)
    D = gains.k1 * identity + M1_inv.dot(gains.K2)
    S = M1_inv.dot(gains.J.T.dot(gains.P).dot(gains.J) + gains.k1 * gains.K2)
    acceleration = -np.hstack([S, D])  # v̇ = −S y − D v (− M̂1⁻¹ u)
    if gains.gravity is not None:
        acceleration = np.hstack([acceleration, -M1_inv])
    size = acceleration.shape[1]
    step = np.eye(size)
    step[:n, n:2 * n] = period * identity
    step[:2 * n] += np.vstack([0.5 * period**2 * identity, period * identity]).dot(acceleration)
    if gains.gravity is not None:
        rate = gains.gravity.dot(np.asarray(gains.gamma1)).dot(gains.gravity.T)  # Y_g Γ1 Y_gᵀ (n, n)
        step[2 * n:, :n] += period * gains.k1 * rate
        step[2 * n:, n:2 * n] += period * rate
    return step


def _stable(gains: ScaledGains, period: float) -> bool:
    """Spectral radius of the period map at most 1 (up to 1e-9: estimates that hardly adapt are neutral)."""
    return float(np.max(np.abs(np.linalg.eigvals(sampled_loop(gains, period))))) <= 1.0 + 1e-9


def critical_period(gains: ScaledGains, longest: float = 10.0) -> float:
    """The shortest control period [s] at which the linearized sampled loop is unstable.

    ``inf`` if it is stable up to ``longest``. Found on a logarithmic grid, then by bisection
    to 0.1 %.
    """
    grid = np.geomspace(1e-9, longest, 200)
    previous = None
    for period in grid:
        if not _stable(gains, float(period)):
            if previous is None:
                return float(period)
            low, high = previous, float(period)
            while high - low > 1e-3 * low:
                middle = 0.5 * (low + high)
                low, high = (middle, high) if _stable(gains, middle) else (low, middle)
            return high
        previous = float(period)
    return math.inf


@dataclass(frozen=True)
class SamplingMargin:
    """How far a control period is from the instability of the linearized sampled loop.

    Attributes:
        period: The control period [s].
        critical: The shortest unstable period [s] (:func:`critical_period`).
        ratio: ``period / critical``.
        near: Whether ``ratio`` exceeds :data:`SAMPLING_MARGIN`.
        damping_number: ``T λ_max(D)`` (for the paper's gains ``T (k1 + k2/λ_min(M̂1))``),
            which must stay below 2.
    """

    period: float
    critical: float
    ratio: float
    near: bool
    damping_number: float

    @property
    def safe_period(self) -> float:
        """The longest control period [s] the criterion accepts."""
        return SAMPLING_MARGIN * self.critical


def sampling_margin(gains: ScaledGains, period: float) -> SamplingMargin:
    """The margin of the control period ``period`` [s] (see :class:`SamplingMargin`)."""
    critical = critical_period(gains)
    D = gains.k1 * np.eye(gains.M1.shape[0]) + np.linalg.solve(gains.M1, gains.K2)
    return SamplingMargin(period=period, critical=critical, ratio=period / critical,
                          near=period > SAMPLING_MARGIN * critical,
                          damping_number=period * float(np.max(np.linalg.eigvals(D).real)))

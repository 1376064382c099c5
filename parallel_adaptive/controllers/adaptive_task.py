"""The base of the adaptive task-space laws: estimates, estimated Jacobian, exact reference motion.

:class:`AdaptiveTaskController` holds the estimates ``[θ̂1, θ̂7]`` (with their optional
box), evaluates ``Ĵ_T = J_0 + Σ θ̂7_i J_i`` and ``Y7`` from the parametrization, and
computes the reference velocity ``q̇_r`` with its exact derivative ``q̈_r``
(:mod:`~parallel_adaptive.controllers.adaptive` gives the formulas), for a vector
task, a pose task and a redundant one. The laws are its subclasses,
:class:`~parallel_adaptive.controllers.backstepping.AdaptiveBackstepping` and
:class:`~parallel_adaptive.controllers.adaptive_jacobian.AdaptiveJacobian`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .. import native
from ..exceptions import InvalidInputError
from ..identification.parametrization import LinearParametrization
from ..validation import check_vector, short_repr
from .base import Projection, inverse_task_jacobian, pose_task_error
from .checks import check_gain, check_reference
from .compiled import CompiledLaw
from .interface import Controller, ControlOutput, MeasuredState
from .redundancy import Allocation, Posture, check_task_size, null_space_acceleration, null_space_velocity

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot
    from ..references import Reference, ReferenceSample


def parametrization_robot(parametrization: object, controller: str) -> ParallelRobot:
    """The model robot of a LinearParametrization, or a clear error for anything else.

    Args:
        parametrization: What the controller was given.
        controller: The controller's class name, for the message.

    Raises:
        InvalidInputError: ``parametrization`` is not a LinearParametrization.
    """
    if not isinstance(parametrization, LinearParametrization):
        raise InvalidInputError(
            f"{controller} needs a LinearParametrization(robot, uncertain, ...) of the model it controls, "
            f"got {short_repr(parametrization)}"
        )
    return parametrization.robot


class AdaptiveTaskController(CompiledLaw, Controller):
    """What the adaptive task-space laws share: the estimates, ``Ĵ_T`` and the exact reference motion.

    A law subclasses it, provides :meth:`theta7_rate` and its ``compute``, and calls
    :meth:`reference_kinematics` there. The arguments are those of
    :class:`~parallel_adaptive.controllers.backstepping.AdaptiveBackstepping`.

    Attributes:
        parametrization: The regressors and the nominal robot.
        robot: The nominal robot (the model the law controls).
        redundant_task: Whether the task is smaller than the independent coordinates
            (then the null space follows a posture).
        theta1_0: Initial dynamic estimates (n_dynamic,).
        theta7_0: Initial kinematic estimates (n_kinematic,) [m].
        n1: Number of dynamic estimates: ``state[:n1]`` is θ̂1, ``state[n1:]`` θ̂7.
        projection: The box of the estimates, or None.
        jacobian_tolerance: σ_min of ``Ĵ_T`` below which a SingularityError stops the run.
        law: The compiled law (:mod:`parallel_adaptive.native`, src/law.hpp) that ``compute``
            runs, made at each reset (:class:`~parallel_adaptive.controllers.compiled.CompiledLaw`).
    """

    per_step_methods = ("compute", "theta7_rate", "reference_kinematics", "_rate1", "_redundant", "_pose_kinematics")

    def __init__(self, parametrization: LinearParametrization, theta1_0: ArrayLike | None = None,
                 theta7_0: ArrayLike | None = None, projection: float | Projection | None = None,
                 jacobian_tolerance: float = 1e-6) -> None:
        super().__init__()
        robot = parametrization_robot(parametrization, type(self).__name__)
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
        self.law = None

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
        self.law = None  # the subclass's reset compiles the law with its gains

    def law_gains(self) -> tuple:
        """The compiled law's ``(α, K_p, K_v, K, Γ1, γ7)``; to be provided by subclasses (src/law.hpp)."""
        raise NotImplementedError

    def make_law(self):
        """The compiled adaptive law with this run's gains (src/law.hpp)."""
        alpha, Kp, Kv, K, Gamma1, gamma7 = self.law_gains()
        k = self.theta7_0.size
        return native.extension().AdaptiveLaw(
            self.parametrization.kernel, float(alpha), np.ascontiguousarray(Kp, dtype=float),
            np.ascontiguousarray(Kv, dtype=float), np.ascontiguousarray(K, dtype=float),
            np.ascontiguousarray(Gamma1, dtype=float), np.broadcast_to(np.asarray(gamma7, dtype=float), (k,)).copy(),
            self.jacobian_tolerance, bool(self.robot.pose_task),
            native.closed_loop_kernel(self.robot) if self.robot.redundantly_actuated else None,
        )

    def signal_sizes(self) -> list[tuple[str, int]]:
        """``e``, ``rho``, ``qd_dot``, ``qd_ddot``."""
        n = self.robot.n_active
        return [("e", self.robot.task_dim), ("rho", n), ("qd_dot", n), ("qd_ddot", n)]

    def advance(self, output: ControlOutput, period: float) -> None:
        """Integrate the estimates over one control period, then project them into the box if any."""
        super().advance(output, period)
        if self.projection is not None:
            self.state = self.projection.apply(self.state)

    def theta7_rate(self, Y7t: np.ndarray, e: np.ndarray, e_dot: np.ndarray) -> np.ndarray:
        """dθ̂7/dt, the law's adaptation of the kinematic estimates; to be provided by subclasses.

        Args:
            Y7t: ``Y7ᵀ`` (k, task_dim): row i is ``J_i v_a`` (for a pose task ``B J_i v_a``).
            e: The task error (task_dim,).
            e_dot: Its rate (task_dim,).

        Returns:
            The rate of θ̂7 (k,).
        """
        raise NotImplementedError

    def reference_kinematics(self, measurement: MeasuredState, sample: ReferenceSample, alpha: float) -> tuple:
        """What both laws compute alike: the errors, ``Ĵ_T``, ``Y7``, ``q̇_r``, its exact rate ``q̈_r`` and dθ̂7/dt.

        Args:
            measurement: The measurement (an assembled state).
            sample: The reference at ``measurement.t``.
            alpha: The task-error gain of ``q̇_r = Ĵ_T⁻¹(ẋ_d − α e)`` [1/s].

        Returns:
            ``(evaluation, e, ė, Ĵ_T, Y7ᵀ, q̇_r, q̈_r, dθ̂7/dt)``: the parametrization's
            evaluation of the state, then the arrays (for a pose task ``Ĵ_e = B Ĵ_T``
            and ``B Y7``).

        Raises:
            SingularityError: ``Ĵ_T`` is singular (below ``jacobian_tolerance``).
        """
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
        theta7_rate = self.theta7_rate(Y7t, e, e_dot)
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
        """:meth:`reference_kinematics` of a pose task: ``Ĵ_T`` and ``Y7`` become ``B Ĵ_T`` and ``B Y7``.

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
        theta7_rate = self.theta7_rate(Y7t, e, e_dot)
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

"""Baselines that use a fixed model: computed torque and PD plus gravity."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .. import native, validation
from ..exceptions import InvalidInputError
from ..kinematics import state as ks
from ..kinematics.robot import ParallelRobot
from .base import inverse_task_jacobian, pose_task_error, solve_task_jacobian
from .checks import check_gain, check_reference
from .compiled import CompiledLaw
from .interface import Controller, ControlOutput, MeasuredState
from .redundancy import Allocation, Posture, check_task_size, null_space_velocity

if TYPE_CHECKING:
    from ..references import Reference, ReferenceSample


class _ModelController(CompiledLaw, Controller):
    """Shared set-up of the fixed-model baselines: gains, a model, one evaluation per step."""

    #: the compiled law's kind (src/model_law.hpp)
    law_kind = -1
    per_step_methods = ("compute", "_kinematics", "_errors")

    def __init__(self, robot: ParallelRobot, kp: float, kd: float) -> None:
        super().__init__()
        if not isinstance(robot, ParallelRobot):
            raise InvalidInputError(
                f"{type(self).__name__} needs the ParallelRobot whose model it uses (load_robot(...)), "
                f"got {validation.short_repr(robot)}"
            )
        check_task_size(robot, type(self).__name__)
        self.kp, self.kd = check_gain(kp, "kp"), check_gain(kd, "kd")
        self.robot = robot
        self.data = robot.create_data()
        self.redundant_task = robot.task_dim < robot.n_active
        self.posture = Posture(robot)
        self.allocation = Allocation(robot)

    def reset(self, robot: ParallelRobot, measurement: MeasuredState, reference: Reference | None) -> None:
        """Check that the plant is the model's robot and the reference can be followed.

        Raises:
            InvalidInputError: Another robot, or no reference or one of the wrong size.
            UnreachableTargetError: A set point outside the workspace.
        """
        super().reset(robot, measurement, reference)
        if robot.description.path != self.robot.description.path or robot.nv != self.robot.nv:
            raise InvalidInputError(f"the controller was built for '{self.robot.name}', not '{robot.name}'")
        check_reference(robot, reference, measurement.q, self.name)
        self.posture.reset(measurement.q)
        self.compile_law()


    def make_law(self):
        """The compiled law of this baseline on its model (src/model_law.hpp)."""
        return native.extension().ModelLaw(native.closed_loop_kernel(self.robot), self.law_kind, float(self.kp),
                                           float(self.kd), bool(self.robot.pose_task))

    def signal_sizes(self) -> list[tuple[str, int]]:
        """``e``."""
        return [("e", self.robot.task_dim)]

    def _kinematics(self, measurement: MeasuredState):
        """``P``, ``Ṗ``, ``J_T`` and ``J̇_T v_a`` of the controller's model, in one pass."""
        P, Pdot, J_T, J_T_dot = ks.compute_state(self.robot, self.data, measurement.q, measurement.v, check=True)
        v_active = measurement.v[self.robot.idx_v_active]
        return P, Pdot, J_T, J_T_dot @ v_active, v_active

    def _errors(self, measurement: MeasuredState, sample: ReferenceSample):
        return measurement.x - sample.position, measurement.x_dot - sample.velocity

    def describe(self) -> dict[str, Any]:
        """The name and the gains ``kp``, ``kd``."""
        return {"name": self.name, "kp": self.kp, "kd": self.kd}


class ComputedTorque(_ModelController):
    """Exact-model task-space computed torque, no adaptation.

    ``v̇_a = J_T⁻¹ (ẍ_d − k_d ė − k_p e − J̇_T v_a)``, ``τ = M1 v̇_a + C1 v_a + G1``.
    For a pose task, ``e = (p − p_d, log3(R R_dᵀ))`` and
    ``v̇_a = J_e⁻¹ (ν̇_d − k_d ė − k_p e − Ḃ ẋ − B J̇_T v_a)`` with ``J_e = B J_T``
    (:mod:`~parallel_adaptive.kinematics.pose`), so that ``ë = −k_d ė − k_p e``. For a
    task smaller than the independent coordinates, ``J⁻¹`` is the pseudo-inverse and
    ``N (−k_d v_a − k_p (q_a − q_a*))`` is added, ``N`` the projector onto the null
    space of ``J`` and ``q_a*`` the start: the self-motion settles there.

    Args:
        robot: The model used (pass the true robot for an exact-model baseline).
        kp: Task stiffness [1/s²].
        kd: Task damping [1/s].

    Raises:
        InvalidInputError: Not a ParallelRobot, no end-effector, as many task
            coordinates as actuators missing, or gains that are not positive.
    """

    name = "computed-torque"
    law_kind = 0

    def __init__(self, robot: ParallelRobot, kp: float = 100.0, kd: float = 20.0) -> None:
        super().__init__(robot, kp, kd)

    def compute(self, measurement: MeasuredState, sample: ReferenceSample | None) -> ControlOutput:
        """Torques of the computed-torque law at one measurement (no state; signal ``"e"``).

        ``sample`` is the reference at ``measurement.t``; it is never None in a run,
        since :meth:`reset` refuses a run without a reference.

        Raises:
            SingularityError: The model's state is parallel-singular, or its task
                Jacobian is (σ_min below 1e-9).
        """
        if self.law is not None:
            return self.compiled_output(measurement, sample)
        P, Pdot, J_T, drift, v_active = self._kinematics(measurement)
        if self.robot.pose_task:
            # ë = Ḃ ẋ + B (J_T v̇_a + J̇_T v_a) − ν̇_d = −k_d ė − k_p e
            error = pose_task_error(measurement, sample)
            e, e_dot = error.error, error.rate
            drift = error.apply(drift)
            drift[3:] += error.weight_rate.dot(measurement.x_dot[3:])
            task_acceleration = error.desired_rate - self.kd * e_dot - self.kp * e
            J_T = error.apply(J_T)
        else:
            e, e_dot = self._errors(measurement, sample)
            task_acceleration = sample.acceleration - self.kd * e_dot - self.kp * e
        if self.redundant_task:  # J⁺(…) and the null space held near the start: N (−k_d v_a − k_p (q_a − q_a*))
            J_inv = inverse_task_jacobian(J_T, 1e-9, measurement.q)
            position, rate = self.posture.velocity(measurement.q, measurement.v, 1.0)
            a_active = (J_inv.dot(task_acceleration - drift)
                        + null_space_velocity(J_inv, J_T, self.kp * position + self.kd * rate))
        else:
            a_active = solve_task_jacobian(J_T, task_acceleration - drift, 1e-9, measurement.q)
        # τ = M1 v̇_a + C1 v_a + G1 = Pᵀ (M a + c + g) with a = P v̇_a + Ṗ v_a: one RNEA
        a = P @ a_active + Pdot @ v_active
        tau = P.T @ pin.rnea(self.robot.model, self.data.pin, measurement.q, measurement.v, a)
        return ControlOutput(tau=self.allocation.torques(measurement.q, tau, P), state_derivative=np.zeros(0),
                             signals={"e": e})


class PDGravity(_ModelController):
    """Task-space PD plus gravity compensation: ``τ = −J_Tᵀ (k_p e + k_d ė) + G1``.

    For a pose task, ``J_T`` is replaced by the error Jacobian ``J_e = B J_T``. A
    redundant task leaves the self-motion free (undamped); its energy, and so the
    motion, stays bounded.

    Args:
        robot: The model used for ``J_T`` and the gravity torques ``G1``.
        kp: Task stiffness [N/m, or N m/rad for an angle].
        kd: Task damping [N s/m].

    Raises:
        InvalidInputError: As for :class:`ComputedTorque`.
    """

    name = "pd-gravity"
    law_kind = 1

    def __init__(self, robot: ParallelRobot, kp: float = 50.0, kd: float = 5.0) -> None:
        super().__init__(robot, kp, kd)

    def compute(self, measurement: MeasuredState, sample: ReferenceSample | None) -> ControlOutput:
        """Torques of the PD plus gravity law at one measurement (no state; signal ``"e"``).

        ``sample`` is the reference at ``measurement.t`` (never None in a run).

        Raises:
            SingularityError: The model's state is parallel-singular.
        """
        if self.law is not None:
            return self.compiled_output(measurement, sample)
        P, _, J_T, _, _ = self._kinematics(measurement)
        if self.robot.pose_task:  # the error Jacobian B J_T, the gradient of ½|e|²
            error = pose_task_error(measurement, sample)
            e, e_dot, J_T = error.error, error.rate, error.apply(J_T)
        else:
            e, e_dot = self._errors(measurement, sample)
        gravity = P.T @ pin.computeGeneralizedGravity(self.robot.model, self.data.pin, measurement.q)
        tau = -J_T.T @ (self.kp * e + self.kd * e_dot) + gravity
        return ControlOutput(tau=self.allocation.torques(measurement.q, tau, P), state_derivative=np.zeros(0),
                             signals={"e": e})

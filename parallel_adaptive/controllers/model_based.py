"""Baselines that use a fixed model: computed torque and PD plus gravity."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .. import dynamics as dyn
from .. import kinematics as kin
from ..exceptions import InvalidInputError
from .base import Controller, ControlOutput, check_gain, check_reference, solve_task_jacobian


class _ModelController(Controller):
    def __init__(self, robot):
        super().__init__()
        if robot.ee_frame_id is None or robot.task_dim != robot.n_active:
            raise InvalidInputError(
                f"task-space control of '{robot.name}' needs an end-effector with as many task coordinates "
                f"({robot.task_dim}) as actuators ({robot.n_active})"
            )
        self.robot = robot
        self.data = robot.model.createData()

    def reset(self, robot, measurement, reference) -> None:
        super().reset(robot, measurement, reference)
        if robot.description.path != self.robot.description.path or robot.nv != self.robot.nv:
            raise InvalidInputError(f"the controller was built for '{self.robot.name}', not '{robot.name}'")
        check_reference(robot, reference, measurement.q, self.name)

    def _model(self, measurement):
        """Reduced dynamics, J_T and J̇_T v_a of the controller's model at the measured state."""
        robot, data = self.robot, self.data
        v_active = measurement.v[robot.idx_v_active]
        reduced = dyn.reduced_dynamics(robot, data, measurement.q, v_active)
        state = reduced.state
        frame, rows = robot.ee_frame_id, robot.task_rows
        # reduced_dynamics ran crba/Coriolis/gravity after the Jacobians; recompute them
        pin.computeJointJacobiansTimeVariation(robot.model, data, state.q, state.v)
        pin.updateFramePlacements(robot.model, data)
        Jx = pin.getFrameJacobian(robot.model, data, frame, kin.LWA)[rows]
        dJx = pin.getFrameJacobianTimeVariation(robot.model, data, frame, kin.LWA)[rows]
        J_T = Jx @ state.P
        drift = dJx @ state.v + Jx @ (state.Pdot @ v_active)
        return reduced, J_T, drift, v_active


class ComputedTorque(_ModelController):
    """Exact-model task-space computed torque, no adaptation.

    ``v̇_a = J_T⁻¹ (ẍ_d − k_d ė − k_p e − J̇_T v_a)``, ``τ = M1 v̇_a + C1 v_a + G1``.

    Args:
        robot: The model used (pass the true robot for an exact-model baseline).
        kp, kd: Task stiffness [1/s²] and damping [1/s].
    """

    name = "computed-torque"

    def __init__(self, robot, kp: float = 100.0, kd: float = 20.0):
        super().__init__(robot)
        self.kp, self.kd = check_gain(kp, "kp"), check_gain(kd, "kd")

    def compute(self, measurement, sample) -> ControlOutput:
        reduced, J_T, drift, v_active = self._model(measurement)
        e = measurement.x - sample.position
        e_dot = measurement.x_dot - sample.velocity
        task_acceleration = sample.acceleration - self.kd * e_dot - self.kp * e
        a_active = solve_task_jacobian(J_T, task_acceleration - drift, 1e-9, measurement.q)
        tau = reduced.M1 @ a_active + reduced.C1 @ v_active + reduced.G1
        return ControlOutput(tau=tau, state_derivative=np.zeros(0), signals={"e": e})

    def describe(self) -> dict:
        return {"name": self.name, "kp": self.kp, "kd": self.kd}


class PDGravity(_ModelController):
    """Task-space PD plus gravity compensation: ``τ = −J_Tᵀ (k_p e + k_d ė) + G1``."""

    name = "pd-gravity"

    def __init__(self, robot, kp: float = 50.0, kd: float = 5.0):
        super().__init__(robot)
        self.kp, self.kd = check_gain(kp, "kp"), check_gain(kd, "kd")

    def compute(self, measurement, sample) -> ControlOutput:
        reduced, J_T, _, _ = self._model(measurement)
        e = measurement.x - sample.position
        e_dot = measurement.x_dot - sample.velocity
        tau = -J_T.T @ (self.kp * e + self.kd * e_dot) + reduced.G1
        return ControlOutput(tau=tau, state_derivative=np.zeros(0), signals={"e": e})

    def describe(self) -> dict:
        return {"name": self.name, "kp": self.kp, "kd": self.kd}

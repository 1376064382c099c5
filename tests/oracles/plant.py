"""The default plant's RK4 step in Python: the oracle of the compiled step.

``ClosedLoopPlant.step_projected`` runs compiled (``parallel_adaptive.native``); this
is the same step written with Pinocchio's Python bindings and the package's Python
assembly: four ``constraintDynamics`` (or ABA) stages on the tree, the RK4 sums, then
Newton on the passive coordinates.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from parallel_adaptive.kinematics import assembly

RK4_WEIGHTS = np.array([1.0, 2.0, 2.0, 1.0])


def step_projected(plant, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``(q, v_a)`` after one RK4 step of ``plant`` (a ClosedLoopPlant) from (q, v) under actuator torques tau."""
    robot, tree = plant.robot, plant._tree
    model = robot.model
    tau_full = tree.torques(tau).copy()
    acceleration = tree.acceleration
    h = 0.5 * dt
    a1 = acceleration(q, v, tau_full).copy()
    v2 = v + h * a1
    a2 = acceleration(pin.integrate(model, q, h * v), v2, tau_full).copy()
    v3 = v + h * a2
    a3 = acceleration(pin.integrate(model, q, h * v2), v3, tau_full).copy()
    v4 = v + dt * a3
    a4 = acceleration(pin.integrate(model, q, dt * v3), v4, tau_full).copy()
    weights = (dt / 6.0) * RK4_WEIGHTS
    dq = weights.dot(np.array([v, v2, v3, v4]))
    velocity = v + weights.dot(np.array([a1, a2, a3, a4]))
    q_new = assembly.solve_passive(robot, plant.data, pin.integrate(model, q, dq), check_singularity=False)
    return q_new, velocity[robot.idx_v_active]

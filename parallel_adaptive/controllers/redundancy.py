r"""Redundancy in the task-space controllers: redundant tasks and redundant actuation.

**A task smaller than the independent coordinates** (m < n, e.g. a 6-D pose on a
7-joint arm). The reference velocity keeps the task part of the square case and
adds a motion of the null space of ``Ĵ``:

.. code-block:: text

    q̇_r = Ĵ⁺ u + N ζ,   u = ẋ_d − α e,   Ĵ⁺ = Ĵᵀ (ĴĴᵀ)⁻¹,   N = I − Ĵ⁺Ĵ
    ζ = −α (q_a − q_a*)                                   (posture: the start)
    q̈_r = Ĵ⁺ (u̇ − (dĴ/dt) q̇_r) + N (ζ̇ + (dĴ/dt)ᵀ (ĴĴᵀ)⁻¹ (u − Ĵ ζ))

``q̈_r`` is the exact time derivative of ``q̇_r`` along the motion (docs/redundancy.md
derives it). Since ``Ĵ q̇_r = u`` holds exactly, ``ė = Ĵ ρ − α e − Y7 θ̃7`` as in the
square case, so the Lyapunov function and its derivative are unchanged: the null
space term never enters them. It only chooses which of the joint motions that
track the task the reference asks for: with ``ρ → 0`` the self-motion follows
``N ζ``, a gradient descent of ``½|q_a − q_a*|²`` within the null space. The gain
of ``ζ`` is the task's ``α``, so that the sampled loop linearized at rest is the same
as for a square task (:func:`~parallel_adaptive.controllers.gains.sampled_loop`).

**More actuators than independent coordinates** (redundant actuation). The
controllers design the generalized force ``f`` on the independent coordinates and
distribute it by minimum norm, ``τ = W (WᵀW)⁻¹ f`` with ``W`` the actuation matrix
of the controller's model at the measured configuration
(:mod:`~parallel_adaptive.dynamics.actuation`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..dynamics.actuation import minimum_norm_torques
from ..exceptions import InvalidInputError
from ..kinematics import state as ks

if TYPE_CHECKING:
    from ..kinematics.robot import ParallelRobot


def check_task_size(robot: ParallelRobot, who: str) -> None:
    """An end-effector with at most as many task coordinates as independent coordinates.

    Raises:
        InvalidInputError: No end-effector, or more task coordinates than the
            mechanism's independent coordinates (they cannot all be followed).
    """
    if robot.ee_frame_id is None:
        raise InvalidInputError(f"{who}: robot '{robot.name}' has no end-effector to control")
    if robot.task_dim > robot.n_active:
        raise InvalidInputError(
            f"{who}: the task of '{robot.name}' has {robot.task_dim} coordinates ({', '.join(robot.task_coordinates)}) "
            f"but the mechanism only {robot.n_active} independent coordinates ({', '.join(robot.active_joints)}), "
            "so the task cannot be followed in every direction; control fewer task coordinates"
        )


def null_space_velocity(J_inv: np.ndarray, J: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """``N ζ = ζ − Ĵ⁺ (Ĵ ζ)``, the part of ``ζ`` that leaves the task still."""
    return zeta - J_inv.dot(J.dot(zeta))


def null_space_acceleration(J_inv: np.ndarray, J: np.ndarray, J_dot: np.ndarray, u: np.ndarray,
                            zeta: np.ndarray, zeta_dot: np.ndarray) -> np.ndarray:
    """``N (ζ̇ + J̇ᵀ (ĴĴᵀ)⁻¹ (u − Ĵ ζ))``: the null-space part of ``q̈_r``.

    ``(ĴĴᵀ)⁻¹ = Ĵ⁺ᵀ Ĵ⁺``, so no other inverse is needed.

    Args:
        J_inv: ``Ĵ⁺`` (n, m).
        J: ``Ĵ`` (m, n).
        J_dot: ``dĴ/dt`` along the motion (m, n), with the estimates' rates.
        u: The task part ``ẋ_d − α e`` (m,).
        zeta: The posture velocity ``ζ`` (n,).
        zeta_dot: Its rate (n,).
    """
    w = zeta_dot + J_dot.T.dot(J_inv.T.dot(J_inv.dot(u - J.dot(zeta))))
    return null_space_velocity(J_inv, J, w)


class Posture:
    """The posture term ``ζ = −α (q_a − q_a*)`` of a redundant task, ``q_a*`` the start's active coordinates."""

    def __init__(self, robot: ParallelRobot) -> None:
        self.idx_q = robot.idx_q_active
        self.idx_v = robot.idx_v_active
        self.target = np.zeros(robot.n_active)

    def reset(self, q: np.ndarray) -> None:
        """Hold the active coordinates of ``q`` (nq,) as the posture."""
        self.target = np.array(q[self.idx_q], dtype=float)

    def velocity(self, q: np.ndarray, v: np.ndarray, gain: float) -> tuple[np.ndarray, np.ndarray]:
        """``ζ`` and ``ζ̇ = −α v_a`` at the measured (q, v)."""
        return -gain * (q[self.idx_q] - self.target), -gain * v[self.idx_v]


class Allocation:
    """Minimum-norm actuator torques of a redundantly actuated mechanism, on the controller's model.

    ``torques(q, f)`` is ``f`` itself without redundant actuation; else the smallest
    torques whose generalized force is ``f``, with ``W`` from ``P`` of the model at ``q``
    (``P`` given when the controller already has it).
    """

    def __init__(self, robot: ParallelRobot) -> None:
        self.robot = robot
        self.data = robot.create_data() if robot.redundantly_actuated else None

    def torques(self, q: np.ndarray, force: np.ndarray, P: np.ndarray | None = None) -> np.ndarray:
        """Actuator torques (n_actuators,) exerting the generalized force ``force`` (n_active,) at ``q``."""
        if self.data is None:
            return force
        if P is None:
            P, _ = ks.compute_positions(self.robot, self.data, q, check=False)
        return minimum_norm_torques(self.robot, P, force)

    def __reduce__(self):
        return type(self), (self.robot,)

r"""Closed-loop dynamics in active coordinates, generic over any ParallelRobot.

With ``v = P v_a`` and ``a = P v̇_a + Ṗ v_a`` (design: paper eq. 12 and its
Property 2), the tree's ``M a + c(q, v) + g = τ + Aᵀλ`` projected by ``Pᵀ``
(``Pᵀ Aᵀ = 0``) gives

.. math::

    τ_a = M_1 v̇_a + C_1 v_a + G_1,\quad M_1 = PᵀMP,\quad C_1 = Pᵀ(MṖ + C P),\quad G_1 = Pᵀg

where ``C`` is Pinocchio's Christoffel-consistent Coriolis matrix, so that
``Ṁ1 − 2 C1`` is skew-symmetric. Everything here is a free function
``f(robot, data, ...)`` with ``data`` from ``robot.create_data()`` (a
:class:`~parallel_adaptive.model.closed_loop.ClosedLoopData`); :func:`closed_loop_state`
gives the kinematic quantities that every other function shares, once per state,
from :func:`parallel_adaptive.kinematics.state.compute_state`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..kinematics import state as ks
from ..model import closed_loop as cl
from ..validation import check_configuration, check_vector
from .actuation import generalized_forces

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot


@dataclass
class ClosedLoopState:
    """Kinematic quantities of one state (q, v_a), computed once and shared.

    Attributes:
        q: Full configuration (nq,).
        v: Full velocity ``P v_a`` (nv,).
        v_active: Active velocity (n_active,).
        P: Dependency matrix (nv, n_active).
        Pdot: Its time derivative along the motion (nv, n_active).
        sigma_bound: A lower bound of σ_min(A_p) (``1/‖A_p⁻¹‖_F``; σ_min itself
            when that bound is below the tolerance) if checked, else NaN.
    """

    q: np.ndarray
    v: np.ndarray
    v_active: np.ndarray
    P: np.ndarray
    Pdot: np.ndarray
    sigma_bound: float


def closed_loop_state(robot: ParallelRobot, data: cl.ClosedLoopData, q: ArrayLike, v_active: ArrayLike,
                      v: np.ndarray | None = None, check: bool = True) -> ClosedLoopState:
    """``P`` and ``Ṗ`` at (q, v_a), by :func:`~parallel_adaptive.kinematics.state.compute_state`.

    After this call ``data.pin`` holds the joint placements, joint Jacobians and their
    time variations at (q, v), ready for other Pinocchio calls.

    Args:
        robot: The model whose kinematics are evaluated.
        data: Its data (``robot.create_data()``), written into.
        q: Assembled configuration (nq,).
        v_active: Active velocity (n_active,).
        v: Full velocity to use for the time variations; ``P v_active`` when None.
            Pass the measured velocity to evaluate a model at a state it does not
            own (regressor lifting): one Pinocchio pass then gives everything.
        check: Validate inputs and check σ_min(A_p) (SingularityError). Internal
            fast paths whose state is already checked pass False (then ``q`` and
            ``v_active`` must already be float arrays).

    Raises:
        InvalidInputError: With ``check``, ``q`` or ``v_active`` has the wrong size or is not finite.
        SingularityError: With ``check``, the state is parallel-singular.
    """
    if check:
        q = check_configuration(robot, q)
        v_active = check_vector(v_active, robot.n_active, "v_active")
    data.sigma_bound = float("nan")
    if v is None:
        P, _ = ks.compute_positions(robot, data, q, check=check)
        v = P.dot(v_active)
        P, Pdot, _, _ = ks.compute_state(robot, data, q, v)
    else:
        P, Pdot, _, _ = ks.compute_state(robot, data, q, v, check=check)
    return ClosedLoopState(q=q, v=v, v_active=v_active, P=P, Pdot=Pdot, sigma_bound=data.sigma_bound)


@dataclass(frozen=True)
class ReducedDynamics:
    """Dynamics in active coordinates: ``τ_a = M1 v̇_a + C1 v_a + G1``.

    Attributes:
        M1: Inertia matrix (n_active, n_active) [kg m² or kg].
        C1: Coriolis matrix (n_active, n_active), with ``Ṁ1 = C1 + C1ᵀ``.
        G1: Gravity torques (n_active,) [N·m or N].
        state: The shared kinematic quantities.
    """

    M1: np.ndarray
    C1: np.ndarray
    G1: np.ndarray
    state: ClosedLoopState


def coriolis_matrix(robot: cl.ClosedLoopModel, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The tree's ``C(q, v)`` (nv, nv), with ``Ṁ = C + Cᵀ`` and ``C v = c``, for every joint type.

    Pinocchio's ``computeCoriolisMatrix`` where it is right; on a tree with a joint
    of :data:`~parallel_adaptive.model.closed_loop.PINOCCHIO_CORIOLIS_WRONG`, the polarization: column ``k`` is
    ``c(v/2 + e_k/2) − c(v/2 − e_k/2)`` (the gravity-free RNEA) plus ``M δ(v, e_k)``,
    the Lie-group correction of ball, planar and free-flyer joints
    (:class:`~parallel_adaptive.model.lie_groups.LieGroupCorrection`).
    """
    model = robot.tree
    if not robot.coriolis_by_polarization:
        return pin.computeCoriolisMatrix(model, data, q, v)
    twin, correction = robot.gravity_free_tree, robot.lie_group_correction
    zero = np.zeros(model.nv)
    C = np.empty((model.nv, model.nv))
    for k, e in enumerate(np.eye(model.nv)):
        C[:, k] = pin.rnea(twin, data, q, 0.5 * (v + e), zero) - pin.rnea(twin, data, q, 0.5 * (v - e), zero)
        if correction:
            C[:, k] += pin.rnea(twin, data, q, zero, correction.delta(v, e))  # M δ
    return C


def _mass_matrix(model, data, q) -> np.ndarray:
    M = pin.crba(model, data, q)
    return np.triu(M) + np.triu(M, 1).T


def reduced_dynamics(robot: ParallelRobot, data: cl.ClosedLoopData, q: ArrayLike,
                     v_active: ArrayLike) -> ReducedDynamics:
    """M1, C1 and G1 at (q, v_a), with the shared kinematic state.

    Args:
        robot: The model.
        data: Its data, written into.
        q: Assembled configuration (nq,).
        v_active: Active velocity (n_active,).
    """
    state = closed_loop_state(robot, data, q, v_active)
    model, data = robot.model, data.pin
    M = _mass_matrix(model, data, state.q)
    C = coriolis_matrix(robot, data, state.q, state.v)
    g = pin.computeGeneralizedGravity(model, data, state.q)
    P, Pdot = state.P, state.Pdot
    return ReducedDynamics(M1=P.T @ M @ P, C1=P.T @ (M @ Pdot + C @ P), G1=P.T @ g, state=state)


def inverse_dynamics(robot: ParallelRobot, data: cl.ClosedLoopData, q: ArrayLike, v_active: ArrayLike,
                     a_active: ArrayLike) -> np.ndarray:
    """Generalized forces ``τ_a`` (n_active,) that produce active acceleration ``a_active`` at (q, v_a).

    They are the actuator torques unless the mechanism is redundantly actuated; then
    :func:`~parallel_adaptive.dynamics.actuation.minimum_norm_torques` distributes them.

    ``τ_a = Pᵀ rnea(q, v, P v̇_a + Ṗ v_a)``: one RNEA call, no mass matrix.
    """
    a_active = check_vector(a_active, robot.n_active, "a_active")
    state = closed_loop_state(robot, data, q, v_active)
    a = state.P @ a_active + state.Pdot @ state.v_active
    return state.P.T @ pin.rnea(robot.model, data.pin, state.q, state.v, a)


def forward_dynamics(robot: ParallelRobot, data: cl.ClosedLoopData, q: ArrayLike, v_active: ArrayLike,
                     tau_active: ArrayLike, state: ClosedLoopState | None = None) -> np.ndarray:
    """Active acceleration ``v̇_a`` (n_active,) under actuator torques ``tau_active`` at (q, v_a).

    ``v̇_a = M1⁻¹ (Wᵀτ − Pᵀ(M Ṗ v_a + c + g))``, with the bias from one RNEA call;
    ``Wᵀτ`` is the generalized force of the torques (n_actuators,), ``τ`` itself
    unless the mechanism is redundantly actuated (:mod:`~parallel_adaptive.dynamics.actuation`).
    Pass ``state`` (from :func:`closed_loop_state` at the same (q, v_a)) to reuse
    its kinematics; ``q`` and ``v_active`` are then not read.
    """
    tau_active = check_vector(tau_active, robot.n_actuators, "tau_active")
    if state is None:
        state = closed_loop_state(robot, data, q, v_active)
    model, data = robot.model, data.pin
    P = state.P
    bias = P.T @ pin.rnea(model, data, state.q, state.v, state.Pdot @ state.v_active)
    M1 = P.T @ _mass_matrix(model, data, state.q) @ P
    return np.linalg.solve(M1, generalized_forces(robot, P, tau_active) - bias)


def mechanical_energy(robot: ParallelRobot, data: cl.ClosedLoopData, q: np.ndarray,
                      v: np.ndarray) -> tuple[float, float]:
    """Kinetic and potential energy [J] of the tree at (q, v): full q (nq,) and v (nv,), unchecked."""
    kinetic = pin.computeKineticEnergy(robot.model, data.pin, q, v)
    potential = pin.computePotentialEnergy(robot.model, data.pin, q)
    return float(kinetic), float(potential)

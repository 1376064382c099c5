"""Closed-loop dynamics of every robot in robots/, against independent oracles.

* ``M1`` is symmetric positive definite (a physical law: kinetic energy
  ``½ v_aᵀ M1 v_a`` is positive for any motion).
* ``Ṁ1 − 2 C1`` is skew-symmetric (paper Property 2), with ``Ṁ1`` a central finite
  difference of ``M1`` along the assembled motion ``q(t) = FK(q_a + t v_a)``.
* Inverse and forward dynamics invert each other.
* Forward dynamics agree with Pinocchio's constrained dynamics
  (``pin.constraintDynamics``: proximal solver of the tree's KKT system with the
  closures as rigid constraints), an algorithm that shares nothing with the
  reduction ``τ_a = Pᵀ(M a + c + g)`` besides the tree model; robots without
  closures are compared with ``pin.aba``. ``constraintDynamics`` knows the closures
  but not the locks of idle motions (a rod's spin between two ball joints); those
  robots are compared on a copy of the tree with an armature on the locked
  coordinates (:func:`oracle_model`).

States: :func:`conftest.assembled_configurations` (perturbed default
configuration, assembled by forward kinematics) with a seeded random ``v_a``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import assembled_configurations

import parallel_adaptive as pa
from parallel_adaptive.dynamics import reduced as dyn
from parallel_adaptive.dynamics.actuation import minimum_norm_torques
from parallel_adaptive.kinematics.idle import split_motions

N_STATES = 5
SEED = 31
H = 1e-6  # finite-difference step along the motion [s]
SKEW_TOLERANCE = 1e-6  # relative to |Ṁ1|
INVERSE_TOLERANCE = 1e-10  # relative to |τ|
CONSTRAINT_DYNAMICS_TOLERANCE = 1e-8  # relative to |ddq|


def random_states(robot, seed: int = SEED):
    """(q, v_a) pairs: assembled configurations and standard-normal active velocities."""
    rng = np.random.default_rng(seed)
    return [(q, rng.standard_normal(robot.n_active)) for q in assembled_configurations(robot, N_STATES, seed)]


def relative_error(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


# -- inertia matrix ---------------------------------------------------------------
def test_reduced_inertia_is_symmetric_positive_definite(robot):
    data = robot.create_data()
    for q, v_active in random_states(robot):
        M1 = dyn.reduced_dynamics(robot, data, q, v_active).M1
        assert M1.shape == (robot.n_active, robot.n_active)
        assert np.allclose(M1, M1.T, rtol=0.0, atol=1e-14 * np.abs(M1).max()), f"M1 not symmetric:\n{M1}"
        eigenvalues = np.linalg.eigvalsh(0.5 * (M1 + M1.T))
        assert eigenvalues.min() > 1e-9 * eigenvalues.max(), f"M1 not positive definite: eigenvalues {eigenvalues}"
        # the kinetic energy of the tree at v = P v_a is ½ v_aᵀ M1 v_a
        v = robot.velocity(q, v_active)
        kinetic = pin.computeKineticEnergy(robot.model, data.pin, q, v)
        assert abs(kinetic - 0.5 * v_active @ M1 @ v_active) <= 1e-12 * max(kinetic, 1e-300)


def test_property_2_reduced_inertia_rate_minus_twice_coriolis_is_skew(robot):
    data = robot.create_data()
    for q, v_active in random_states(robot):
        qa = q[robot.idx_q_active]
        q_plus = robot.forward_kinematics(qa + H * v_active, q)
        q_minus = robot.forward_kinematics(qa - H * v_active, q)
        M1_plus = dyn.reduced_dynamics(robot, data, q_plus, v_active).M1
        M1_minus = dyn.reduced_dynamics(robot, data, q_minus, v_active).M1
        M1_dot = (M1_plus - M1_minus) / (2.0 * H)
        C1 = dyn.reduced_dynamics(robot, data, q, v_active).C1
        N = M1_dot - 2.0 * C1
        scale = max(np.linalg.norm(M1_dot), np.linalg.norm(C1))
        asymmetry = float(np.linalg.norm(N + N.T))
        assert asymmetry <= SKEW_TOLERANCE * scale, (
            f"Ṁ1 - 2 C1 is not skew: |N + Nᵀ| = {asymmetry:.3e} > {SKEW_TOLERANCE:.0e} * {scale:.3g}\n"
            f"Ṁ1 (finite difference):\n{M1_dot}\nC1:\n{C1}"
        )
        # equivalently Ṁ1 = C1 + C1ᵀ
        assert np.linalg.norm(M1_dot - C1 - C1.T) <= SKEW_TOLERANCE * scale


# -- inverse and forward dynamics ------------------------------------------------------
def test_inverse_dynamics_inverts_forward_dynamics(robot):
    rng = np.random.default_rng(SEED + 1)
    data = robot.create_data()
    for q, v_active in random_states(robot):
        tau = rng.standard_normal(robot.n_active)  # generalized forces; the actuator torques exerting them:
        P = dyn.closed_loop_state(robot, data, q, v_active).P
        a_active = dyn.forward_dynamics(robot, data, q, v_active, minimum_norm_torques(robot, P, tau))
        tau_back = dyn.inverse_dynamics(robot, data, q, v_active, a_active)
        assert relative_error(tau_back, tau) <= INVERSE_TOLERANCE, (tau_back, tau)


def test_reduced_model_matches_inverse_dynamics(robot):
    """M1 a + C1 v_a + G1 from reduced_dynamics equals the RNEA-based inverse dynamics."""
    rng = np.random.default_rng(SEED + 2)
    data = robot.create_data()
    for q, v_active in random_states(robot):
        a_active = rng.standard_normal(robot.n_active)
        reduced = dyn.reduced_dynamics(robot, data, q, v_active)
        tau = reduced.M1 @ a_active + reduced.C1 @ v_active + reduced.G1
        assert relative_error(tau, dyn.inverse_dynamics(robot, data, q, v_active, a_active)) <= INVERSE_TOLERANCE


def oracle_model(robot, armature: float = 1.0) -> pin.Model:
    """The tree for ``constraintDynamics``: the robot's, with ``armature`` on its locked coordinates.

    The locked dynamics minimise Gauss's function ``½ (a − a₀)ᵀ M (a − a₀)`` over
    the accelerations that keep the closures and the locks; ``constraintDynamics``
    minimises it keeping the closures only. Every admissible acceleration of the
    latter is one of the former plus an idle motion ``k`` (the locked coordinates
    pin the idle motions down). Where the idle motions carry no inertia
    (``M k = 0``, no generalized force along them: a thin rod's spin), ``k`` changes
    nothing of Gauss's function but the armature's ``½ ε |k_L|²``, so the minimum
    is at ``k = 0``: the locked accelerations, for any ε > 0. Without the armature
    ``M`` is singular along the spins, and the spins' accelerations are arbitrary.
    The precondition ``M k = 0`` is checked by the test.
    """
    model = pin.Model(robot.model)
    model.armature[robot.idx_v_locked] = armature
    return model


def constraint_models(robot, model: pin.Model | None = None):
    """One pin.RigidConstraintModel per closure: CONTACT_3D for point closures,
    CONTACT_6D when rotation rows are constrained, LOCAL_WORLD_ALIGNED."""
    model = robot.model if model is None else model
    models = pin.StdVec_RigidConstraintModel()
    for closure in robot.closures:
        frame1, frame2 = (model.frames[i] for i in closure.frame_ids)
        kind = pin.ContactType.CONTACT_6D if closure.rotation_rows else pin.ContactType.CONTACT_3D
        models.append(
            pin.RigidConstraintModel(
                kind,
                model,
                frame1.parentJoint,
                frame1.placement,
                frame2.parentJoint,
                frame2.placement,
                pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
            )
        )
    return models


def test_forward_dynamics_matches_pinocchio_constraint_dynamics(robot):
    rng = np.random.default_rng(SEED + 3)
    model = oracle_model(robot)
    data = robot.create_data()
    oracle_data = model.createData()
    models = constraint_models(robot, model)
    datas = pin.StdVec_RigidConstraintData()
    for constraint in models:
        datas.append(constraint.createData())
    if robot.closures:
        pin.initConstraintDynamics(model, oracle_data, models, datas)
    for q, v_active in random_states(robot):
        tau_active = rng.standard_normal(robot.n_actuators)  # every actuator, the redundant ones too
        state = dyn.closed_loop_state(robot, data, q, v_active)
        a_active = dyn.forward_dynamics(robot, data, q, v_active, tau_active)
        if robot.idx_v_locked.size:  # the oracle's precondition: the idle motions carry no inertia
            idle_motions = split_motions(robot, robot.create_data(), q, hold_locked=False).idle
            assert idle_motions.shape[1] == robot.idx_v_locked.size
            M = pin.crba(robot.model, robot.model.createData(), q)
            M = np.triu(M) + np.triu(M, 1).T
            assert np.abs(M @ idle_motions).max() <= 1e-12 * np.abs(M).max()
        tau = np.zeros(model.nv)
        tau[robot.idx_v_actuated] = tau_active
        if robot.closures:
            # mu > 0: planar closures leave a zero z row in the 3D contacts
            settings = pin.ProximalSettings(1e-13, 1e-13, 1e-9, 50)
            ddq = pin.constraintDynamics(model, oracle_data, q, state.v, tau, models, datas, settings)
        else:
            ddq = pin.aba(model, oracle_data, q, state.v, tau)
        assert relative_error(a_active, ddq[robot.idx_v_active]) <= CONSTRAINT_DYNAMICS_TOLERANCE, (
            f"active accelerations: reduced {a_active} vs constraintDynamics {ddq[robot.idx_v_active]}"
        )
        a_full = state.P @ a_active + state.Pdot @ v_active
        assert relative_error(a_full, ddq) <= CONSTRAINT_DYNAMICS_TOLERANCE, (
            f"full accelerations: P a_a + Ṗ v_a = {a_full} vs constraintDynamics {ddq}"
        )


def test_gravity_torque_is_the_gradient_of_potential_energy(robot):
    """G1 = ∂U/∂q_a along the assembled motion (a physical law, by finite differences)."""
    rng = np.random.default_rng(SEED + 4)
    data = robot.create_data()
    for q, _ in random_states(robot):
        G1 = dyn.reduced_dynamics(robot, data, q, np.zeros(robot.n_active)).G1
        direction = rng.standard_normal(robot.n_active)
        qa = q[robot.idx_q_active]
        potential = []
        for sign in (1.0, -1.0):
            q_moved = robot.forward_kinematics(qa + sign * H * direction, q)
            potential.append(pin.computePotentialEnergy(robot.model, data.pin, q_moved))
        slope = (potential[0] - potential[1]) / (2.0 * H)
        assert abs(slope - G1 @ direction) <= 1e-6 * max(1.0, np.abs(G1).max() * np.abs(direction).max())


@pytest.mark.parametrize("robot_name", ["five_bar"])
def test_forward_dynamics_rejects_wrong_shapes(robot):
    data = robot.create_data()
    q = robot.default_configuration()
    with pytest.raises(pa.InvalidInputError, match=r"tau_active must have shape \(2,\)"):
        dyn.forward_dynamics(robot, data, q, np.zeros(2), np.zeros(3))
    with pytest.raises(pa.InvalidInputError, match=r"a_active must have shape \(2,\)"):
        dyn.inverse_dynamics(robot, data, q, np.zeros(2), np.zeros(1))
    with pytest.raises(pa.InvalidInputError, match="v_active holds NaN"):
        dyn.reduced_dynamics(robot, data, q, np.array([np.nan, 0.0]))

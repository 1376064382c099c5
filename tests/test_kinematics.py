"""Closed-loop kinematics of every robot in robots/, against finite differences.

Each derivative the library computes analytically is compared with a central
finite difference taken on the configuration manifold (``pin.integrate`` and
``pin.difference``), at random assembled configurations drawn by
:func:`conftest.assembled_configurations`. The tolerance is relative:
``|fd - analytic| <= 1e-6 * max(1, |analytic|)``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import (
    REVOLUTE_PERTURBATION,
    ROBOT_NAMES,
    _perturbation_amplitudes,
    assembled_configurations,
    shipped_robot,
)

H = 1e-6  # finite-difference step
FD_TOLERANCE = 1e-6  # relative
CLOSURE_TOLERANCE = 1e-12  # what forward and inverse kinematics promise [m, rad]
ANGLES = ("roll", "pitch", "yaw")


def assert_fd_close(fd: np.ndarray, analytic: np.ndarray, what: str) -> None:
    error = float(np.linalg.norm(fd - analytic))
    scale = max(1.0, float(np.linalg.norm(analytic)))
    assert error <= FD_TOLERANCE * scale, (
        f"{what}: |finite difference - analytic| = {error:.3e} > {FD_TOLERANCE:.0e} * {scale:.3g}\n"
        f"finite difference:\n{fd}\nanalytic:\n{analytic}"
    )


def task_value(robot, q: np.ndarray) -> np.ndarray | pin.SE3:
    """The task coordinates at q, or the end-effector's placement for a pose task."""
    return robot.end_effector_placement(q) if robot.pose_task else robot.end_effector(q)


def task_difference(robot, x_plus, x_minus) -> np.ndarray:
    """x_plus - x_minus, with angle coordinates wrapped to (-pi, pi].

    For a pose task, on SE(3) in the convention of J_T's twist (world axes): the
    difference of the origins, then ``log3(R_plus R_minusᵀ)``.
    """
    if robot.pose_task:
        return np.concatenate([x_plus.translation - x_minus.translation,
                               pin.log3(x_plus.rotation @ x_minus.rotation.T)])
    delta = np.asarray(x_plus, dtype=float) - np.asarray(x_minus, dtype=float)
    for i, name in enumerate(robot.task_coordinates):
        if name in ANGLES:
            delta[i] = math.remainder(delta[i], 2.0 * math.pi)
    return delta


def require_end_effector(robot) -> None:
    if robot.task_dim == 0:
        pytest.skip(f"{robot.name} has no end-effector in its sidecar")


def unit(rng: np.random.Generator, size: int) -> np.ndarray:
    vector = rng.standard_normal(size)
    return vector / np.linalg.norm(vector)


def assembled_motion(robot, q: np.ndarray, v_active: np.ndarray, t: float) -> np.ndarray:
    """q(t) on the assembled motion whose active coordinates are q_a + t v_active."""
    return robot.forward_kinematics(q[robot.idx_q_active] + t * v_active, q)


# -- assembly -------------------------------------------------------------------
def test_forward_kinematics_closes_the_loops(robot):
    for q in [robot.default_configuration(), *assembled_configurations(robot)]:
        residual = robot.constraint_residual(q)
        assert residual.shape == (robot.n_constraints,)
        assert np.max(np.abs(residual), initial=0.0) <= CLOSURE_TOLERANCE


def test_forward_kinematics_keeps_the_active_coordinates(robot):
    q0 = robot.default_configuration()
    for q in assembled_configurations(robot):
        qa = q[robot.idx_q_active]
        assert np.array_equal(robot.forward_kinematics(qa, q0)[robot.idx_q_active], qa)


def test_mobility_equals_number_of_actuators(robot):
    """The closures leave one motion per actuator, and one per locked idle motion (a rod's spin)."""
    for q in [robot.default_configuration(), *assembled_configurations(robot)]:
        A = robot.constraint_jacobian(q)
        assert A.shape == (robot.n_constraints, robot.model.nv)
        rank = np.linalg.matrix_rank(A) if A.size else 0
        assert robot.model.nv - rank == robot.n_active + robot.idx_v_locked.size


# -- constraint Jacobian and dependency matrix -------------------------------------
def test_constraint_jacobian_matches_finite_differences(robot):
    """A = d residual / dq, column by column along the tangent basis."""
    model = robot.model
    rng = np.random.default_rng(1)
    for q in assembled_configurations(robot):
        A = robot.constraint_jacobian(q)
        fd = np.zeros_like(A)
        for i in range(model.nv):
            dv = np.zeros(model.nv)
            dv[i] = H
            r_plus = robot.constraint_residual(pin.integrate(model, q, dv))
            r_minus = robot.constraint_residual(pin.integrate(model, q, -dv))
            fd[:, i] = (r_plus - r_minus) / (2.0 * H)
        assert_fd_close(fd, A, "A")
        dv = unit(rng, model.nv)
        r_plus = robot.constraint_residual(pin.integrate(model, q, H * dv))
        r_minus = robot.constraint_residual(pin.integrate(model, q, -H * dv))
        assert_fd_close((r_plus - r_minus) / (2.0 * H), A @ dv, "A dv (random direction)")


def test_dependency_matrix_is_in_the_kernel_of_the_constraints(robot):
    for q in assembled_configurations(robot):
        A = robot.constraint_jacobian(q)
        P = robot.dependency_matrix(q)
        assert P.shape == (robot.model.nv, robot.n_active)
        scale = max(1.0, np.linalg.norm(A) * np.linalg.norm(P))
        assert np.linalg.norm(A @ P) <= 1e-12 * scale
        assert np.array_equal(P[robot.idx_v_active], np.eye(robot.n_active))


def test_dependency_matrix_matches_finite_differences_of_forward_kinematics(robot):
    """P dq_a = dq / h when the active coordinates move by h dq_a and FK re-assembles."""
    model = robot.model
    for q in assembled_configurations(robot):
        qa = q[robot.idx_q_active]
        P = robot.dependency_matrix(q)
        fd = np.zeros_like(P)
        for i in range(robot.n_active):
            step = np.zeros(robot.n_active)
            step[i] = H
            q_plus = robot.forward_kinematics(qa + step, q)
            q_minus = robot.forward_kinematics(qa - step, q)
            fd[:, i] = pin.difference(model, q_minus, q_plus) / (2.0 * H)
        assert_fd_close(fd, P, "P")


def test_velocity_is_dependency_matrix_times_active_velocity(robot):
    rng = np.random.default_rng(2)
    for q in assembled_configurations(robot)[:3]:
        v_active = rng.standard_normal(robot.n_active)
        np.testing.assert_allclose(robot.velocity(q, v_active), robot.dependency_matrix(q) @ v_active, atol=1e-14)


def test_dependency_matrix_time_variation_matches_finite_differences(robot):
    """Ṗ w = (P(q(t+h)) - P(q(t-h))) / 2h @ w along q(t) = FK(q_a + t v_a)."""
    rng = np.random.default_rng(3)
    for q in assembled_configurations(robot):
        v_active = rng.standard_normal(robot.n_active)
        w = rng.standard_normal(robot.n_active)
        P_plus = robot.dependency_matrix(assembled_motion(robot, q, v_active, H))
        P_minus = robot.dependency_matrix(assembled_motion(robot, q, v_active, -H))
        fd = (P_plus - P_minus) / (2.0 * H) @ w
        analytic = robot.dependency_matrix_time_variation(q, v_active, w)
        assert analytic.shape == (robot.model.nv,)
        assert_fd_close(fd, analytic, "Ṗ w")


# -- task space ---------------------------------------------------------------------
def test_task_jacobian_matches_finite_differences_of_forward_kinematics(robot):
    require_end_effector(robot)
    for q in assembled_configurations(robot):
        qa = q[robot.idx_q_active]
        J = robot.task_jacobian(q)
        assert J.shape == (robot.task_dim, robot.n_active)
        fd = np.zeros_like(J)
        for i in range(robot.n_active):
            step = np.zeros(robot.n_active)
            step[i] = H
            x_plus = task_value(robot, robot.forward_kinematics(qa + step, q))
            x_minus = task_value(robot, robot.forward_kinematics(qa - step, q))
            fd[:, i] = task_difference(robot, x_plus, x_minus) / (2.0 * H)
        assert_fd_close(fd, J, "J_T")


def test_task_jacobian_time_variation_matches_finite_differences(robot):
    """J̇_T v_a = (J_T(q(t+h)) - J_T(q(t-h))) / 2h @ v_a along q(t) = FK(q_a + t v_a)."""
    require_end_effector(robot)
    rng = np.random.default_rng(4)
    for q in assembled_configurations(robot):
        v_active = rng.standard_normal(robot.n_active)
        J_plus = robot.task_jacobian(assembled_motion(robot, q, v_active, H))
        J_minus = robot.task_jacobian(assembled_motion(robot, q, v_active, -H))
        fd = (J_plus - J_minus) / (2.0 * H) @ v_active
        analytic = robot.task_jacobian_time_variation(q, v_active)
        assert analytic.shape == (robot.task_dim,)
        assert_fd_close(fd, analytic, "J̇_T v_a")


def test_task_acceleration_at_constant_active_velocity(robot):
    """ẍ = J̇_T v_a when q̈_a = 0: second differences of x(FK(q_a + t v_a)), no J_T involved.

    FK closes the loops to 1e-12 only, which a second difference divides by h²; so h
    is large and the O(h²) truncation is removed by Richardson extrapolation. The
    O(h⁴) left is largest on the Stewart platform, where a unit leg rate (1 m/s)
    turns the platform at several rad/s: 1 cm there leaves 3e-5 of it, 5 mm 2e-6.
    """
    require_end_effector(robot)
    rng = np.random.default_rng(5)
    prismatic = (_perturbation_amplitudes(robot) < REVOLUTE_PERTURBATION).any()
    h = 5e-3 if prismatic else 1e-2

    def second_difference(q, v_active, x0, step):
        x_plus = task_value(robot, assembled_motion(robot, q, v_active, step))
        x_minus = task_value(robot, assembled_motion(robot, q, v_active, -step))
        return (task_difference(robot, x_plus, x0) - task_difference(robot, x0, x_minus)) / step**2

    for q in assembled_configurations(robot):
        v_active = unit(rng, robot.n_active)
        x0 = task_value(robot, q)
        coarse = second_difference(q, v_active, x0, h)
        fine = second_difference(q, v_active, x0, h / 2.0)
        assert_fd_close((4.0 * fine - coarse) / 3.0, robot.task_jacobian_time_variation(q, v_active), "ẍ at q̈_a = 0")


def test_inverse_kinematics_round_trip(robot):
    """x = x(FK(q_a)); IK(x) lands on x with closed loops (and on q_a when the task is square)."""
    require_end_effector(robot)
    model = robot.model
    guess = robot.default_configuration()
    for q in assembled_configurations(robot):
        x = task_value(robot, q)
        q_ik = robot.inverse_kinematics(x, guess)
        assert np.max(np.abs(robot.constraint_residual(q_ik)), initial=0.0) <= CLOSURE_TOLERANCE
        x_ik = task_value(robot, q_ik)
        size = np.linalg.norm(x.translation if robot.pose_task else x)
        assert np.max(np.abs(task_difference(robot, x_ik, x))) <= CLOSURE_TOLERANCE * max(1.0, size)
        if robot.task_dim == robot.n_active:
            active = pin.difference(model, q, q_ik)[robot.idx_v_active]
            np.testing.assert_allclose(active, 0.0, atol=1e-9)


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_constraint_jacobian_split_is_the_active_and_passive_columns(name):
    robot = shipped_robot(name)
    q = robot.default_configuration()
    A = robot.constraint_jacobian(q)
    split = robot.constraint_jacobian_split(q)
    assert split.active.shape == (robot.n_constraints, robot.n_active)
    assert split.passive.shape == (robot.n_constraints, robot.idx_v_passive.size)
    assert np.array_equal(split.active, A[:, robot.idx_v_active])
    assert np.array_equal(split.passive, A[:, robot.idx_v_passive])
    if robot.n_constraints:  # A_d v_a + A_p v_p = 0 along P
        P = robot.dependency_matrix(q)
        assert np.abs(split.active + split.passive @ P[robot.idx_v_passive]).max() <= 1e-12

"""Closed-loop kinematics, the straightforward way: one frame Jacobian call per closure
frame, ``A_p⁺`` by SVD, ``Ṗ`` from ``A_p Ṗ_p = −Ȧ P``."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def closure_residual(robot, data, q) -> np.ndarray:
    """Closure errors at q, from placements fetched through the bindings (``actInv``)."""
    pin.framesForwardKinematics(robot.model, data, q)
    return placed_closure_residual(robot, data)


def placed_closure_residual(robot, data) -> np.ndarray:
    """Closure errors at the frame placements already in ``data``."""
    errors = []
    for closure in robot.closures:
        M1, M2 = data.oMf[closure.frame_ids[0]], data.oMf[closure.frame_ids[1]]
        rows = list((M1.translation - M2.translation)[list(closure.translation_rows)])
        if closure.rotation_rows:
            R = M2.actInv(M1).rotation  # R₂ᵀ R₁
            if closure.axis is None:
                error = pin.log3(R)
            else:
                a = np.eye(3)[closure.axis]
                error = np.cross(a, R @ a)
            rows += list(error[list(closure.rotation_rows)])
        errors.extend(rows)
    return np.array(errors)


def task_values(robot, data, q) -> np.ndarray:
    """Task coordinates of the end-effector at q (fetched placement; roll, pitch, yaw as atan2)."""
    pin.framesForwardKinematics(robot.model, data, q)
    M = data.oMf[robot.ee_frame_id]
    p, R = M.translation, M.rotation
    angles = {"roll": math.atan2(R[2, 1], R[1, 1]), "pitch": math.atan2(R[0, 2], R[0, 0]),
              "yaw": math.atan2(R[1, 0], R[0, 0])}
    return np.array([p["xyz".index(t)] if t in "xyz" else angles[t] for t in robot.task_coordinates])


def constraint_jacobian(robot, data, q) -> np.ndarray:
    """``A(q)``: per closure, the selected rows of ``J₁ − J₂`` (rotations in the second frame)."""
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    blocks = [np.zeros((0, robot.model.nv))]
    for closure in robot.closures:
        f1, f2 = closure.frame_ids
        J1 = pin.getFrameJacobian(robot.model, data, f1, LWA)
        J2 = pin.getFrameJacobian(robot.model, data, f2, LWA)
        blocks.append((J1[:3] - J2[:3])[list(closure.translation_rows)])
        if closure.rotation_rows:
            R2 = data.oMf[f2].rotation
            blocks.append((R2.T @ (J1[3:] - J2[3:]))[list(closure.rotation_rows)])
    return np.vstack(blocks)


def constraint_jacobian_rate(robot, data, q, v) -> np.ndarray:
    """``Ȧ(q, v)``: translation rows from the frames' Jacobian time variations; rotation
    rows, expressed in the second frame that rotates at ω₂: ``R₂ᵀ (ΔJ̇_ω − [ω₂]× ΔJ_ω)``."""
    pin.computeJointJacobiansTimeVariation(robot.model, data, q, v)
    pin.updateFramePlacements(robot.model, data)
    blocks = [np.zeros((0, robot.model.nv))]
    for closure in robot.closures:
        f1, f2 = closure.frame_ids
        dJ1 = pin.getFrameJacobianTimeVariation(robot.model, data, f1, LWA)
        dJ2 = pin.getFrameJacobianTimeVariation(robot.model, data, f2, LWA)
        blocks.append((dJ1[:3] - dJ2[:3])[list(closure.translation_rows)])
        if closure.rotation_rows:
            J1 = pin.getFrameJacobian(robot.model, data, f1, LWA)
            J2 = pin.getFrameJacobian(robot.model, data, f2, LWA)
            R2 = data.oMf[f2].rotation
            rate = R2.T @ ((dJ1[3:] - dJ2[3:]) - pin.skew(J2[3:] @ v) @ (J1[3:] - J2[3:]))
            blocks.append(rate[list(closure.rotation_rows)])
    return np.vstack(blocks)


def dependency(robot, data, q, v=None, v_active=None) -> tuple[np.ndarray, np.ndarray]:
    """``(P, Ṗ)`` at q along v (``P v_active`` when v is None), by SVD pseudo-inverse."""
    A = constraint_jacobian(robot, data, q)
    ia, ip = robot.idx_v_active, robot.idx_v_passive
    P = np.zeros((robot.model.nv, robot.n_active))
    P[ia, np.arange(robot.n_active)] = 1.0
    pinv = np.linalg.pinv(A[:, ip]) if ip.size else np.zeros((0, A.shape[0]))
    if ip.size:
        P[ip] = -pinv @ A[:, ia]
    if v is None:
        v = P @ v_active
    Pdot = np.zeros_like(P)
    if ip.size:
        Pdot[ip] = -pinv @ (constraint_jacobian_rate(robot, data, q, v) @ P)
    return P, Pdot


def task_jacobian(robot, data, q, v=None, v_active=None) -> tuple[np.ndarray, np.ndarray]:
    """``(J_T, J̇_T)`` at q along v: ``J_x P`` and ``J̇_x P + J_x Ṗ``."""
    P, Pdot = dependency(robot, data, q, v, v_active)
    v = P @ v_active if v is None else v
    pin.computeJointJacobiansTimeVariation(robot.model, data, q, v)
    rows = robot.task_rows
    Jx = pin.getFrameJacobian(robot.model, data, robot.ee_frame_id, LWA)[rows]
    dJx = pin.getFrameJacobianTimeVariation(robot.model, data, robot.ee_frame_id, LWA)[rows]
    return Jx @ P, dJx @ P + Jx @ Pdot

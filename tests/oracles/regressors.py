"""The Slotine–Li regressor by the textbook three-call polarization.

On a joint whose velocity is a twist in its own frame (ball, planar, free-flyer),
Pinocchio's ``C(q, v) w_r`` is the polarization plus ``M δ``, with
``δ_k = ½ Sᵀ (S v_k × S w_k)`` for joint ``k`` of motion subspace ``S``: here
written joint by joint with Pinocchio's motion cross product.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def slotine_li_regressor(model, data, q, v, w_r, a_r) -> np.ndarray:
    """``Y(q, 0, a_r) + ¼ [Y(q, v + w_r, 0) − Y(q, v − w_r, 0)]`` (nv, 10 n_bodies)."""
    zero = np.zeros(model.nv)
    a_r = np.array(a_r, dtype=float)
    for joint in list(model.joints)[1:]:
        if joint.shortname() in ("JointModelSpherical", "JointModelPlanar", "JointModelFreeFlyer"):
            joint_data = joint.createData()
            joint.calc(joint_data, pin.neutral(model))  # a constant motion subspace
            S = np.array(joint_data.S)
            rows = slice(joint.idx_v, joint.idx_v + joint.nv)
            cross = pin.Motion(S @ v[rows]).cross(pin.Motion(S @ w_r[rows])).vector
            a_r[rows] += 0.5 * S.T @ cross
    Y = pin.computeJointTorqueRegressor(model, data, q, zero, a_r).copy()
    Y += 0.25 * pin.computeJointTorqueRegressor(model, data, q, v + w_r, zero)
    Y -= 0.25 * pin.computeJointTorqueRegressor(model, data, q, v - w_r, zero)
    return Y

"""The Slotine–Li regressor by the textbook three-call polarization."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def slotine_li_regressor(model, data, q, v, w_r, a_r) -> np.ndarray:
    """``Y(q, 0, a_r) + ¼ [Y(q, v + w_r, 0) − Y(q, v − w_r, 0)]`` (nv, 10 n_bodies)."""
    zero = np.zeros(model.nv)
    Y = pin.computeJointTorqueRegressor(model, data, q, zero, a_r).copy()
    Y += 0.25 * pin.computeJointTorqueRegressor(model, data, q, v + w_r, zero)
    Y -= 0.25 * pin.computeJointTorqueRegressor(model, data, q, v - w_r, zero)
    return Y

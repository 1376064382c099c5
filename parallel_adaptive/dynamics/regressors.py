"""Exact numeric regressors from Pinocchio.

* :func:`slotine_li_regressor`: ``Y_SL(q, v, w_r, a_r)`` with
  ``Y_SL π = M a_r + C(q, v) w_r + g`` for the Christoffel ``C``, by polarization of
  ``pin.computeJointTorqueRegressor``:
  ``Y(q, 0, a_r) + ¼ [Y(q, v + w_r, 0) − Y(q, v − w_r, 0)]``, evaluated in two
  calls with a gravity-free twin of the model (:func:`polarized_regressor`, which
  the lifting's batched evaluation calls for each sample model too). The
  polarization gives Pinocchio's ``C`` for joints whose velocity is ``q̇``; a ball
  joint's velocity is its angular velocity, whose components do not commute, and
  :class:`LieGroupCorrection` adds the missing part to ``a_r``.
* :func:`dynamic_regressor`: its closed-loop projection
  ``Y1 = Pᵀ Y_SL(q, v, P w, P ẇ + Ṗ w)``, so that
  ``Y1 π = M1 ẇ + C1 w + G1`` (paper Property 3, with ``w = q̇_d``).

The lifted, base-parameter regressors the controllers use are built by
:class:`parallel_adaptive.LinearParametrization`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .. import validation
from ..model.closed_loop import ClosedLoopData
from ..model.lie_groups import LieGroupCorrection
from . import reduced as dyn

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot


def gravity_free(model: pin.Model) -> pin.Model:
    """A copy of ``model`` without gravity, for the second call of :func:`polarized_regressor`."""
    twin = pin.Model(model)
    twin.gravity = pin.Motion.Zero()
    return twin


def polarized_regressor(model: pin.Model, twin: pin.Model, data: pin.Data, q: np.ndarray, first: np.ndarray,
                        second: np.ndarray, a_r: np.ndarray, zero: np.ndarray,
                        out: np.ndarray | None = None) -> np.ndarray:
    """The Slotine–Li tree regressor (nv, 10 n_bodies) by polarization in two calls.

    ``Y(q, u, a)`` (Pinocchio's torque regressor) is affine in ``a`` and quadratic in
    ``u``: ``Y π = M a + c(u) + g`` with ``c(u) = C(q, u) u``, and ``C(q, v) w_r`` is
    the symmetric bilinear form of ``c`` for the Christoffel ``C``. With
    ``first = (v + w_r)/2`` and ``second = (v − w_r)/2``, and ``Y₀`` the regressor of
    the gravity-free ``twin``:

    .. code-block:: text

        Y(q, first, a_r) − Y₀(q, second, 0) = M a_r + ¼ [c(v + w_r) − c(v − w_r)] + g
                                            = M a_r + C(q, v) w_r + g

    (the textbook form takes three calls: ``Y(q, 0, a_r) + ¼ [Y(q, v + w_r, 0) −
    Y(q, v − w_r, 0)]``, the tests' oracle).

    Args:
        model: The tree (its gravity enters ``g``).
        twin: ``gravity_free(model)``, made once.
        data: A ``pin.Data`` of ``model`` (the twin shares it: scratch space).
        q: Configuration (nq,).
        first: ``(v + w_r) / 2`` (nv,).
        second: ``(v − w_r) / 2`` (nv,).
        a_r: Reference acceleration (nv,).
        zero: Zeros (nv,).
        out: Where to write the result, or None for a new array.
    """
    regressor = pin.computeJointTorqueRegressor
    return np.subtract(regressor(model, data, q, first, a_r), regressor(twin, data, q, second, zero), out=out)


def slotine_li_regressor(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, w_r: np.ndarray,
                         a_r: np.ndarray, twin: pin.Model | None = None,
                         correction: LieGroupCorrection | None = None) -> np.ndarray:
    """Tree regressor (nv, 10 n_bodies) of ``M a_r + C(q, v) w_r + g`` (:func:`polarized_regressor`).

    ``C`` is Pinocchio's (``pin.computeCoriolisMatrix``), on every joint type:
    :class:`LieGroupCorrection` completes the polarization on ball, planar and
    free-flyer joints.

    Args:
        model: The tree (its gravity enters ``g``).
        data: A ``pin.Data`` of ``model``, used as scratch space.
        q: Configuration (nq,).
        v: Velocity at which ``C`` is evaluated (nv,).
        w_r: Reference velocity (nv,).
        a_r: Reference acceleration (nv,).
        twin: ``gravity_free(model)`` if already made (else made here).
        correction: ``LieGroupCorrection(model)`` if already made (else made here).
    """
    twin = gravity_free(model) if twin is None else twin
    correction = LieGroupCorrection(model) if correction is None else correction
    return polarized_regressor(model, twin, data, q, 0.5 * (v + w_r), 0.5 * (v - w_r),
                               correction.corrected(v, w_r, a_r), np.zeros(model.nv))


def closed_loop_slotine_li(robot: ParallelRobot, data: ClosedLoopData, state: dyn.ClosedLoopState, w: np.ndarray,
                           w_dot: np.ndarray) -> np.ndarray:
    """``Pᵀ Y_SL(q, v, P w, P ẇ + Ṗ w)`` (n_active, 10 n_bodies) from an already evaluated state.

    ``w`` and ``w_dot`` (n_active,) are the reference velocity and acceleration, unchecked.
    """
    P = state.P
    return P.T @ slotine_li_regressor(robot.model, data.pin, state.q, state.v, P @ w, P @ w_dot + state.Pdot @ w,
                                      robot.gravity_free_tree, robot.lie_group_correction)


def dynamic_regressor(robot: ParallelRobot, data: ClosedLoopData, q: ArrayLike, v: ArrayLike, w: ArrayLike,
                      w_dot: ArrayLike) -> np.ndarray:
    """Closed-loop Slotine–Li regressor (n_active, 10 n_bodies) of the robot's own model.

    ``Y1 @ inertial_parameters(robot) = M1 ẇ + C1 w + G1`` at the measured state
    (q, v), for any reference velocity ``w`` and acceleration ``ẇ`` (n_active,).
    The full measured velocity ``v`` (nv,) gives ``C``; its active part is the state's.

    Raises:
        InvalidInputError: An argument has the wrong size or is not finite.
        SingularityError: The state is parallel-singular.
    """
    q = validation.check_configuration(robot, q)
    v = validation.check_vector(v, robot.nv, "v")
    w = validation.check_vector(w, robot.n_active, "w")
    w_dot = validation.check_vector(w_dot, robot.n_active, "w_dot")
    state = dyn.closed_loop_state(robot, data, q, v[robot.idx_v_active], v=v)
    return closed_loop_slotine_li(robot, data, state, w, w_dot)


def inertial_parameters(robot: ParallelRobot) -> np.ndarray:
    """Pinocchio's 10 dynamic parameters of every body, stacked (10 n_bodies,)."""
    return np.concatenate([robot.model.inertias[j].toDynamicParameters() for j in range(1, robot.model.njoints)])

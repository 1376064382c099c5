"""The closed-loop state of one configuration, written into a :class:`ClosedLoopData`.

The functions here take ``(model, data, ...)`` and write their results into ``data``;
each is the one implementation of its quantity:

* :func:`compute_state`: ``A``, ``Ȧ``, ``P``, ``Ṗ``, ``J_T``, ``J̇_T`` at (q, v) in
  one Pinocchio pass, each frame Jacobian (and its time variation) fetched once;
* :func:`compute_positions`: ``A``, ``P``, ``J_T`` (no rates);
* :func:`compute_velocity`: ``v = P v_a`` and ``ẋ = J_T v_a`` without forming them;
* :func:`compute_constraint_jacobian` and :func:`constraint_rows`: ``A`` alone;
* :func:`compute_placements`, then :func:`closure_residual` and :func:`task_values`;
* :func:`passive_sigma_min`, :func:`singularity_margins`.

Conventions (``docs/kinematics.md``): a closure's translation rows compare the two
frames' origins in the world frame, its rotation rows compare their orientations in
the second frame; ``A v = 0`` on the mechanism; ``P = [I; −A_p⁻¹ A_d]`` (rows in
Pinocchio order); ``A_p Ṗ_p = −Ȧ P``; ``J_T = J_x P`` with ``J_x`` the task rows of
the end-effector's LOCAL_WORLD_ALIGNED frame Jacobian.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import SingularityError
from ..linalg import inverse_bound_orientation
from ..model.closed_loop import LWA, TASK_ROWS, ClosedLoopData, ClosedLoopModel, Closure
from .pose import placement_vector


# -- passes ----------------------------------------------------------------------
def _frame_jacobians(model: ClosedLoopModel, data: ClosedLoopData, rate: bool):
    """Each frame's Jacobian (and time variation) once, and the rows ``X`` (and ``Ẋ``) from them.

    ``X`` holds the closure translation rows and the task rows, from the frame
    Jacobians by one constant matrix (``model.selection``).
    """
    tree, pdata, nv = model.tree, data.pin, model.nv
    J = np.array([pin.getFrameJacobian(tree, pdata, frame, LWA) for frame in model.frames]).reshape(-1, 6, nv)
    X = model.selection.dot(J.reshape(-1, nv))
    if not rate:
        return J, X, None, None
    dJ = np.array([pin.getFrameJacobianTimeVariation(tree, pdata, frame, LWA)
                   for frame in model.frames]).reshape(-1, 6, nv)
    return J, X, dJ, model.selection.dot(dJ.reshape(-1, nv))


def _closure_rows(model: ClosedLoopModel, data: ClosedLoopData, J, X, dJ=None, Xd=None, v=None):
    """``A`` (and ``Ȧ`` when the rates are given), translation and rotation rows.

    The rotation rows are ``R₂ᵀ(ω₁ − ω₂)``, their rates
    ``R₂ᵀ(ω̇₁ − ω̇₂ − [ω₂]× (ω₁ − ω₂))``.
    """
    m = model.n_constraints
    if not model.rotation_slots:
        return X[:m], None if Xd is None else Xd[:m]
    A, Adot = data.A_buffer, data.Adot_buffer
    A[model.translation_order] = X[: model.n_translation]
    if Xd is not None:
        Adot[model.translation_order] = Xd[: model.n_translation]
    for (row, rows, s1, s2), R2 in zip(model.rotation_slots, data.rotation_views, strict=True):
        R2t = R2.T
        dw = J[s1, 3:] - J[s2, 3:]
        A[row:row + rows.size] = R2t.dot(dw)[rows]
        if Xd is not None:
            rate = dJ[s1, 3:] - dJ[s2, 3:] - pin.skew(J[s2, 3:].dot(v)).dot(dw)
            Adot[row:row + rows.size] = R2t.dot(rate)[rows]
    return A, None if Xd is None else Adot


def _passive_inverse(model: ClosedLoopModel, data: ClosedLoopData, A, q, check: bool):
    """``A_p⁻¹`` (or ``A_p⁺``); with ``check``, the singularity test and the sign of det(A_p).

    The test is exact without an SVD per call: ``1/‖A_p⁻¹‖_F ≤ σ_min(A_p)``, so when
    that bound clears the tolerance so does σ_min; only below it is σ_min computed.
    """
    Ap = A.take(model.idx_v_passive, axis=1)  # a copy (A may be a buffer); take beats A[:, ip]
    if not check:
        return np.linalg.inv(Ap) if model.square else np.linalg.pinv(Ap)
    data.checked_passive = Ap
    inverse = None
    if model.square:
        inverse, bound, data.orientation = inverse_bound_orientation(Ap)
        data.sigma_bound = bound
        if bound >= model.singularity_tolerance:
            return inverse
    sigma_min = passive_sigma_min(model, data)
    data.sigma_bound = sigma_min
    if sigma_min < model.singularity_tolerance:
        raise SingularityError("parallel", sigma_min, np.array(q, dtype=float), model.singularity_tolerance)
    return inverse if inverse is not None else np.linalg.pinv(Ap)


def passive_sigma_min(model: ClosedLoopModel, data: ClosedLoopData) -> float:
    """σ_min(A_p) at the last checked evaluation (an SVD; NaN before one, inf without closures)."""
    if not model.n_constraints:
        return math.inf
    if data.checked_passive is None:
        return math.nan
    return _sigma_min(model, data.checked_passive)


def _sigma_min(model: ClosedLoopModel, Ap: np.ndarray) -> float:
    """σ_min of ``A_p`` (m, n_p) by SVD; 0 when it has fewer rows than columns."""
    sigma = np.linalg.svd(Ap, compute_uv=False)
    return float(sigma[-1]) if sigma.size == model.idx_v_passive.size else 0.0


def compute_state(model: ClosedLoopModel, data: ClosedLoopData, q: np.ndarray, v: np.ndarray,
                  check: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """``A``, ``Ȧ``, ``P``, ``Ṗ`` and, with a task, ``J_T``, ``J̇_T`` at the measured (q, v).

    One ``computeJointJacobiansTimeVariation`` pass; no frame-placement pass (each
    frame call places its frame in ``data.pin.oMf``).

    Args:
        model: The mechanism.
        data: Its data (``model.create_data()``), written into.
        q: Configuration (nq,), assembled.
        v: Full velocity (nv,) along which the rates are taken.
        check: Test σ_min(A_p) (SingularityError below tolerance) and record the sign of det(A_p).

    Returns:
        ``(P, Pdot, J_T, J_T_dot)``: (nv, n_active) twice, then (task_dim, n_active)
        twice or None without a task. Also stored in ``data``; fresh arrays (safe to keep).

    Raises:
        SingularityError: With ``check``, σ_min(A_p) is below the model's tolerance.
    """
    pin.computeJointJacobiansTimeVariation(model.tree, data.pin, q, v)
    J, X, dJ, Xd = _frame_jacobians(model, data, rate=True)
    P = data.P_identity.copy()
    Pdot = np.zeros((model.nv, model.n_active))
    A = Adot = X[:0]
    if model.n_constraints:
        A, Adot = _closure_rows(model, data, J, X, dJ, Xd, v)
        Ap_inv = _passive_inverse(model, data, A, q, check)
        ip = model.idx_v_passive
        P[ip] = -Ap_inv.dot(A.take(model.idx_v_active, axis=1))
        Pdot[ip] = -Ap_inv.dot(Adot.dot(P))
    data.A, data.Adot, data.P, data.Pdot = A, Adot, P, Pdot
    if not model.has_task:
        data.J_T = data.J_T_dot = None
        return P, Pdot, None, None
    Jx, dJx = X[model.n_translation:], Xd[model.n_translation:]
    data.J_T, data.J_T_dot = Jx.dot(P), dJx.dot(P) + Jx.dot(Pdot)
    return P, Pdot, data.J_T, data.J_T_dot


def _positions_pass(model: ClosedLoopModel, data: ClosedLoopData, q: np.ndarray, check: bool):
    """One Jacobian pass at q: the frame rows ``X``, ``A`` and ``A_p⁻¹``.

    ``A`` and ``A_p⁻¹`` are None without closures.
    """
    pin.computeJointJacobians(model.tree, data.pin, q)
    J, X, _, _ = _frame_jacobians(model, data, rate=False)
    if not model.n_constraints:  # data.A: the empty rows made with the data
        return X, None, None
    A, _ = _closure_rows(model, data, J, X)
    data.A = A
    return X, A, _passive_inverse(model, data, A, q, check)


def constraint_rows(model: ClosedLoopModel, data: ClosedLoopData) -> np.ndarray:
    """``A`` (n_constraints, nv) from the joint Jacobians already in ``data.pin``.

    Those come from ``pin.computeJointJacobians`` (or its time variation) at the
    current q. The result may be a buffer of ``data`` that the next evaluation
    overwrites.
    """
    if not model.n_constraints:
        return np.zeros((0, model.nv))
    tree, pdata = model.tree, data.pin
    J = np.array([pin.getFrameJacobian(tree, pdata, frame, LWA) for frame in model.closure_frames])
    A, _ = _closure_rows(model, data, J, model.closure_selection.dot(J.reshape(-1, model.nv)))
    return A


def compute_constraint_jacobian(model: ClosedLoopModel, data: ClosedLoopData, q: np.ndarray) -> np.ndarray:
    """``A(q)`` (n_constraints, nv), fresh; also at singular configurations."""
    pin.computeJointJacobians(model.tree, data.pin, q)
    data.A = constraint_rows(model, data).copy()
    return data.A


def compute_positions(model: ClosedLoopModel, data: ClosedLoopData, q: np.ndarray,
                      check: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """``A``, ``P`` and, with a task, ``J_T`` at q (no rates).

    Args:
        model: The mechanism.
        data: Its data, written into.
        q: Configuration (nq,), assembled.
        check: Test σ_min(A_p) (SingularityError below tolerance).

    Returns:
        ``(P, J_T)``: (nv, n_active) and (task_dim, n_active), also stored in
        ``data``; ``J_T`` is None without a task.
    """
    X, A, Ap_inv = _positions_pass(model, data, q, check)
    P = data.P_identity.copy()
    if A is not None:
        P[model.idx_v_passive] = -Ap_inv.dot(A.take(model.idx_v_active, axis=1))
    data.P = P
    data.J_T = X[model.n_translation:].dot(P) if model.has_task else None
    return P, data.J_T


def compute_velocity(model: ClosedLoopModel, data: ClosedLoopData, q: np.ndarray, v_active: np.ndarray,
                     check: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """``v = P v_a`` and, with a task, ``ẋ = J_T v_a``: what a measurement needs.

    The pass of :func:`compute_positions`, but ``P`` and ``J_T`` are not formed:
    ``v_p = −A_p⁻¹ (A v₀)`` with ``v₀`` the velocity with zero passive rates, and
    ``ẋ = J_x v``. The end-effector's placement is left in ``data.pin.oMf``, for
    :func:`task_values`.

    Args:
        model: The mechanism.
        data: Its data, written into.
        q: Configuration (nq,), assembled.
        v_active: Active velocity (n_active,).
        check: Test σ_min(A_p) (SingularityError below tolerance).

    Returns:
        ``(v, x_dot)``: (nv,) and (task_dim,), fresh; ``x_dot`` is None without a task.
    """
    X, A, Ap_inv = _positions_pass(model, data, q, check)
    v = np.zeros(model.nv)
    v[model.idx_v_active] = v_active
    if A is not None:
        v[model.idx_v_passive] = Ap_inv.dot(-A.dot(v))
    if not model.has_task:
        return v, None
    return v, X[model.n_translation:].dot(v)


def compute_placements(model: ClosedLoopModel, data: ClosedLoopData, q: np.ndarray) -> None:
    """Joint and frame placements at q, for :func:`closure_residual` and :func:`task_values`."""
    pin.framesForwardKinematics(model.tree, data.pin, q)


# -- residual and task values, from the views of the placements ----------------------
def closure_error(closure: Closure, t1: np.ndarray, t2: np.ndarray, R: np.ndarray | None) -> np.ndarray:
    """Closure errors of one closure from its frames' translations and ``R = R₂ᵀR₁``."""
    translation = (t1 - t2)[closure.translation_index]
    if not closure.rotation_rows:
        return translation
    if closure.axis is None:
        error = pin.log3(R)
    else:
        a = np.zeros(3)
        a[closure.axis] = 1.0
        error = np.cross(a, R.dot(a))
    error = error[closure.rotation_index]
    return np.concatenate([translation, error]) if closure.translation_rows else error


def closure_residual(model: ClosedLoopModel, data: ClosedLoopData) -> np.ndarray:
    """Closure errors (n_constraints,) at the placements of the last pass.

    Translations [m] in the world frame, rotations [rad] (see :func:`closure_error`).
    """
    errors = [closure_error(c, t1, t2, R2.T.dot(R1) if c.rotation_rows else None)
              for c, t1, t2, R1, R2 in data.closure_views]
    if len(errors) == 1:
        return errors[0]
    return np.concatenate(errors) if errors else np.zeros(0)


def task_from(model: ClosedLoopModel, translation: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Task coordinates from the end-effector's translation and rotation.

    For a pose task, the 7-vector ``(p, quaternion x, y, z, w)`` of the placement.
    """
    index = model.task_translation_index
    if index is not None:  # translations only
        return translation[index]
    if model.pose_task:
        return placement_vector(pin.SE3(R, translation))
    values = []
    for name in model.task_coordinates:
        if name in ("x", "y", "z"):
            values.append(translation[TASK_ROWS[name]])
        elif name == "roll":
            values.append(math.atan2(R[2, 1], R[1, 1]))
        elif name == "pitch":
            values.append(math.atan2(R[0, 2], R[0, 0]))
        else:
            values.append(math.atan2(R[1, 0], R[0, 0]))
    return np.array(values)


def task_values(model: ClosedLoopModel, data: ClosedLoopData) -> np.ndarray:
    """End-effector task coordinates (task_value_dim,) [m, rad] at the placements of the last pass."""
    views = data.task_views
    if views is None:
        model.require_end_effector()  # raises
    return task_from(model, *views)


def task_placement(model: ClosedLoopModel, data: ClosedLoopData) -> pin.SE3:
    """The end-effector's placement (a copy) at the placements of the last pass."""
    if data.task_views is None:
        model.require_end_effector()  # raises
    return pin.SE3(data.pin.oMf[model.ee_frame_id])


def task_error(model: ClosedLoopModel, x: np.ndarray, x_target: np.ndarray) -> np.ndarray:
    """``x − x_target``, angles wrapped to (−π, π]."""
    error = x - x_target
    for i, name in enumerate(model.task_coordinates):
        if name in ("roll", "pitch", "yaw"):
            error[i] = math.remainder(error[i], 2.0 * math.pi)
    return error


@dataclass(frozen=True)
class ConstraintJacobianSplit:
    """The constraint Jacobian split by columns: ``A = [A_d A_p]`` up to ordering.

    Attributes:
        active: ``A_d``, columns of the active velocities, ordered as ``active_joints``.
            Shape (n_constraints, n_active).
        passive: ``A_p``, columns of the passive velocities in Pinocchio order.
            Shape (n_constraints, n_passive_dofs).
    """

    active: np.ndarray
    passive: np.ndarray


@dataclass(frozen=True)
class SingularityMargins:
    """Distances to singularities at one configuration.

    Attributes:
        parallel: σ_min of ``A_p`` (type II, parallel singularity when 0). ``inf``
            for a mechanism without closures.
        task: σ_min of ``J_T`` (type I / serial singularity when 0); NaN without a
            task or at a parallel singularity.
    """

    parallel: float
    task: float


def singularity_margins(model: ClosedLoopModel, data: ClosedLoopData, q: np.ndarray) -> SingularityMargins:
    """σ_min of ``A_p`` and of ``J_T`` at q, by SVD (no error is raised near zero)."""
    pin.computeJointJacobians(model.tree, data.pin, q)
    J, X, _, _ = _frame_jacobians(model, data, rate=False)
    A = _closure_rows(model, data, J, X)[0] if model.n_constraints else None
    parallel = math.inf
    if A is not None and model.idx_v_passive.size:
        parallel = _sigma_min(model, A.take(model.idx_v_passive, axis=1))
    if not model.has_task or not parallel > 0:
        return SingularityMargins(parallel=parallel, task=math.nan)
    P = data.P_identity.copy()
    if A is not None:
        P[model.idx_v_passive] = -_passive_inverse(model, data, A, q, check=False).dot(
            A.take(model.idx_v_active, axis=1))
    J_T = X[model.n_translation:].dot(P)
    task = float(np.linalg.svd(J_T, compute_uv=False)[-1]) if J_T.size else math.nan
    return SingularityMargins(parallel=parallel, task=task)

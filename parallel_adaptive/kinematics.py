"""Closed-loop kinematics, generic over any :class:`~parallel_adaptive.ParallelRobot`.

Free functions in Pinocchio's style: ``f(robot, data, ...)``, where ``robot`` holds
the constants and ``data`` is a ``pin.Data`` of ``robot.model`` used as scratch.

Conventions (see ``docs/kinematics.md``):

* A closure's translation rows compare the two frames' origins in the world frame;
  its rotation rows compare their orientations in the second frame's local frame.
* ``A v = 0`` on the mechanism; ``A = [A_d A_p]`` by active / passive columns.
* ``P = [I; -A_p⁺ A_d]`` (rows in Pinocchio order), ``v = P v_a``.
* ``A_p (Ṗ w)_p = -Ȧ (P w)``, ``(Ṗ w)_a = 0``.
* ``J_T = J_x P`` with ``J_x`` the task rows of the end-effector's
  LOCAL_WORLD_ALIGNED frame Jacobian.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from . import linalg
from .exceptions import (
    ConvergenceError,
    InvalidInputError,
    ParallelAdaptiveError,
    SingularityError,
    UnreachableTargetError,
)

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: Closure residual that forward and inverse kinematics must reach.
FK_TOLERANCE = 1e-12
FK_MAX_ITERATIONS = 60


# -- input checks --------------------------------------------------------------
def short_repr(value, limit: int = 120) -> str:
    """``repr(value)``, cut to ``limit`` characters for an error message."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _numeric(value) -> bool:
    """Whether ``value`` holds integers or floats only (no strings, None, booleans)."""
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "iuf"
    try:
        return np.asarray(value).dtype.kind in "iuf"
    except (TypeError, ValueError):  # ragged sequences
        return False


def check_numbers(value, name: str, expected: str = "numbers") -> np.ndarray:
    """``value`` as a float array of any shape, or a clear error naming ``name``.

    Strings, None, booleans and ragged sequences are refused (NumPy would turn
    ``"1.5"`` and ``[True]`` into floats, ``None`` into NaN).
    """
    if not _numeric(value):
        raise InvalidInputError(f"{name} must be {expected}, got {short_repr(value)}")
    return np.asarray(value, dtype=float)


def check_vector(value, size: int, name: str) -> np.ndarray:
    """A finite float vector of the given size, or a clear error."""
    array = check_numbers(value, name, f"an array of {size} numbers")
    if array.shape != (size,):
        raise InvalidInputError(f"{name} must have shape ({size},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidInputError(f"{name} holds NaN or infinite values: {array}")
    return array


def check_finite_scalar(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating) or not math.isfinite(value):
        raise InvalidInputError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def check_configuration(robot, q) -> np.ndarray:
    return check_vector(q, robot.model.nq, "q")


class FrameSlots:
    """Frame ids in the order of first use: ``slots(frame)`` is the frame's index in
    ``slots.frames``, appended when new (one fetch per frame, shared by the rows)."""

    def __init__(self):
        self.frames: list[int] = []

    def __call__(self, frame: int) -> int:
        if frame not in self.frames:
            self.frames.append(frame)
        return self.frames.index(frame)


# -- shared evaluations -------------------------------------------------------
def _jacobians(robot, data, q) -> None:
    """Forward kinematics, frame placements and joint Jacobians at q."""
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)


def _frame_jacobian(robot, data, frame_id: int) -> np.ndarray:
    return pin.getFrameJacobian(robot.model, data, frame_id, LWA)


def _closure_rows(robot, data, closure, J1, J2) -> np.ndarray:
    """Rows of A for one closure, from the two frames' LWA Jacobians."""
    rows = []
    if closure.translation_rows:
        rows.append((J1[:3] - J2[:3])[list(closure.translation_rows)])
    if closure.rotation_rows:
        R2 = data.oMf[closure.frame_ids[1]].rotation
        rows.append((R2.T @ (J1[3:] - J2[3:]))[list(closure.rotation_rows)])
    return np.vstack(rows)


def _residual_rows(oMf, closure) -> np.ndarray:
    """Closure errors of one closure from the frame placements ``oMf``."""
    M1, M2 = oMf[closure.frame_ids[0]], oMf[closure.frame_ids[1]]
    R = M2.actInv(M1).rotation if closure.rotation_rows else None  # R₂ᵀ R₁
    return _closure_error(closure, M1.translation, M2.translation, R)


def _closure_error(closure, t1, t2, R) -> np.ndarray:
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


def constraint_residual(robot, data, q) -> np.ndarray:
    """Closure errors at q (n_constraints,)."""
    q = check_configuration(robot, q)
    pin.framesForwardKinematics(robot.model, data, q)
    return _residual_at_current(robot, data)


def _residual_at_current(robot, data) -> np.ndarray:
    closures = robot.closures
    if not closures:
        return np.zeros(0)
    oMf = data.oMf
    if len(closures) == 1:
        return _residual_rows(oMf, closures[0])
    return np.concatenate([_residual_rows(oMf, c) for c in closures])


def _constraint_jacobian_at_current(robot, data) -> np.ndarray:
    if not robot.closures:
        return np.zeros((0, robot.model.nv))
    blocks = []
    for closure in robot.closures:
        J1 = _frame_jacobian(robot, data, closure.frame_ids[0])
        J2 = _frame_jacobian(robot, data, closure.frame_ids[1])
        blocks.append(_closure_rows(robot, data, closure, J1, J2))
    return np.vstack(blocks)


def constraint_jacobian(robot, data, q) -> np.ndarray:
    """Constraint Jacobian A(q) (n_constraints, nv)."""
    q = check_configuration(robot, q)
    _jacobians(robot, data, q)
    return _constraint_jacobian_at_current(robot, data)


def constraint_jacobian_rate_at_current(robot, data, v) -> np.ndarray:
    """Ȧ(q, v) (n_constraints, nv), after the Jacobians and their time variation at (q, v).

    Translation rows: the difference of the frames' LOCAL_WORLD_ALIGNED Jacobian time
    variations. Rotation rows, expressed in the second frame that rotates at ω2:
    ``R2ᵀ (ΔJ̇_ω − [ω2]ₓ ΔJ_ω)``.
    """
    nv = robot.model.nv
    if not robot.closures:
        return np.zeros((0, nv))
    blocks = []
    for closure in robot.closures:
        f1, f2 = closure.frame_ids
        dJ1 = pin.getFrameJacobianTimeVariation(robot.model, data, f1, LWA)
        dJ2 = pin.getFrameJacobianTimeVariation(robot.model, data, f2, LWA)
        if closure.translation_rows:
            blocks.append((dJ1[:3] - dJ2[:3])[list(closure.translation_rows)])
        if closure.rotation_rows:
            J1, J2 = _frame_jacobian(robot, data, f1), _frame_jacobian(robot, data, f2)
            R2 = data.oMf[f2].rotation
            omega2 = J2[3:] @ v
            rate = R2.T @ ((dJ1[3:] - dJ2[3:]) - pin.skew(omega2) @ (J1[3:] - J2[3:]))
            blocks.append(rate[list(closure.rotation_rows)])
    return np.vstack(blocks)


def _constraint_drift_at_current(robot, data, v, u) -> np.ndarray:
    """Ȧ(q, v) u."""
    return constraint_jacobian_rate_at_current(robot, data, v) @ u


# -- dependency matrix ----------------------------------------------------------
class _PassiveSolve:
    """Solves with A_p: its pseudo-inverse and σ_min, computed once.

    With ``check`` (the default), an SVD gives σ_min and raises a SingularityError
    below ``robot.singularity_tolerance``. Without it, a square A_p is inverted
    directly (LU) and σ_min is not computed (NaN): the fast path for evaluations
    whose state has already been checked.
    """

    def __init__(self, robot, A: np.ndarray, q, check: bool = True):
        Ap = A[:, robot.idx_v_passive]
        if Ap.shape[1] == 0:
            self.sigma_min = math.inf
            self.pinv = np.zeros((0, A.shape[0]))
            return
        if not check and Ap.shape[0] == Ap.shape[1]:
            self.sigma_min = math.nan
            self.pinv = np.linalg.inv(Ap)
            return
        U, s, Vt = np.linalg.svd(Ap, full_matrices=False)
        self.sigma_min = float(s[-1]) if s.size == Ap.shape[1] else 0.0
        if self.sigma_min < robot.singularity_tolerance:
            raise SingularityError("parallel", self.sigma_min, np.array(q, dtype=float), robot.singularity_tolerance)
        self.pinv = (Vt.T / s) @ U.T  # A_p⁺ (n_p, m)


def _dependency_from(robot, A: np.ndarray, solve: _PassiveSolve) -> np.ndarray:
    nv, na = robot.model.nv, robot.n_active
    P = np.zeros((nv, na))
    P[robot.idx_v_active, np.arange(na)] = 1.0
    if robot.idx_v_passive.size:
        P[robot.idx_v_passive] = -solve.pinv @ A[:, robot.idx_v_active]
    return P


def dependency_matrix(robot, data, q) -> np.ndarray:
    """P(q) (nv, n_active). Raises SingularityError at a parallel singularity."""
    A = constraint_jacobian(robot, data, q)
    return _dependency_from(robot, A, _PassiveSolve(robot, A, q))


def dependency_matrix_time_variation(robot, data, q, v_active, w) -> np.ndarray:
    """Ṗ w (nv,) along the motion of active velocity v_active."""
    q = check_configuration(robot, q)
    v_active = check_vector(v_active, robot.n_active, "v_active")
    w = check_vector(w, robot.n_active, "w")
    solve, P, v = _motion(robot, data, q, v_active)
    return _dependency_rate(robot, data, solve, v, P @ w)


def _motion(robot, data, q, v_active):
    """A_p's solve, P and v = P v_a, with the Jacobians' time variations at (q, v) in data."""
    _jacobians(robot, data, q)
    A = _constraint_jacobian_at_current(robot, data)
    solve = _PassiveSolve(robot, A, q)
    P = _dependency_from(robot, A, solve)
    v = P @ v_active
    pin.computeJointJacobiansTimeVariation(robot.model, data, q, v)
    return solve, P, v


def _dependency_rate(robot, data, solve, v, u) -> np.ndarray:
    result = np.zeros(robot.model.nv)
    if robot.idx_v_passive.size:
        result[robot.idx_v_passive] = -solve.pinv @ _constraint_drift_at_current(robot, data, v, u)
    return result


# -- task space -------------------------------------------------------------------
def _require_end_effector(robot) -> None:
    if robot.ee_frame_id is None:
        raise ParallelAdaptiveError(
            f"robot '{robot.name}' has no end-effector; add 'end_effector: {{frame: ..., task: [...]}}' to its sidecar"
        )


def _task_values(robot, data) -> np.ndarray:
    M = data.oMf[robot.ee_frame_id]
    return _task_from(robot, M.translation, M.rotation)


def _task_from(robot, translation, R) -> np.ndarray:
    """Task coordinates from the end-effector's translation and rotation."""
    index = robot.task_translation_index
    if index is not None:  # translations only
        return translation[index]
    values = []
    for name in robot.task_coordinates:
        if name == "x":
            values.append(translation[0])
        elif name == "y":
            values.append(translation[1])
        elif name == "z":
            values.append(translation[2])
        elif name == "roll":
            values.append(math.atan2(R[2, 1], R[1, 1]))
        elif name == "pitch":
            values.append(math.atan2(R[0, 2], R[0, 0]))
        else:
            values.append(math.atan2(R[1, 0], R[0, 0]))
    return np.array(values)


class PlacementViews:
    """The closure residual and the task values of one ``pin.Data``, read from views.

    ``data.oMf[f].translation`` and ``.rotation`` are NumPy views of the Data's own
    memory, valid as long as the Data lives, but each fetch through the bindings
    costs about a microsecond. A loop that reads the same frames after every
    placement pass (the plant's projection, the measurement) fetches them once
    here. The views do not keep the Data alive; this object does.

    Args:
        robot: The robot whose frames are read.
        data: A ``pin.Data`` of ``robot.model``; read after each placement pass.
    """

    def __init__(self, robot, data):
        self.robot = robot
        self.data = data
        oMf = data.oMf
        self._closures = [(closure, *(oMf[f].translation for f in closure.frame_ids),
                           *(oMf[f].rotation for f in closure.frame_ids)) for closure in robot.closures]
        self._task = None
        if robot.ee_frame_id is not None:
            M = oMf[robot.ee_frame_id]
            self._task = (M.translation, M.rotation)

    def __reduce__(self):
        # a copy makes its views of the copied Data (NumPy would copy them detached)
        return type(self), (self.robot, self.data)

    def residual(self) -> np.ndarray:
        """Closure errors (n_constraints,) at the placements of the last pass."""
        errors = [_closure_error(closure, t1, t2, R2.T.dot(R1) if closure.rotation_rows else None)
                  for closure, t1, t2, R1, R2 in self._closures]
        if len(errors) == 1:
            return errors[0]
        return np.concatenate(errors) if errors else np.zeros(0)

    def task_values(self) -> np.ndarray:
        """End-effector task coordinates at the placements of the last pass."""
        if self._task is None:
            _require_end_effector(self.robot)
        return _task_from(self.robot, *self._task)


def _task_error(robot, x, x_target) -> np.ndarray:
    error = x - x_target
    for i, name in enumerate(robot.task_coordinates):
        if name in ("roll", "pitch", "yaw"):
            error[i] = math.remainder(error[i], 2.0 * math.pi)
    return error


def end_effector(robot, data, q) -> np.ndarray:
    """Task coordinates x(q) (task_dim,)."""
    _require_end_effector(robot)
    q = check_configuration(robot, q)
    pin.framesForwardKinematics(robot.model, data, q)
    return _task_values(robot, data)


def task_jacobian(robot, data, q) -> np.ndarray:
    """J_T(q) (task_dim, n_active)."""
    _require_end_effector(robot)
    q = check_configuration(robot, q)
    _jacobians(robot, data, q)
    A = _constraint_jacobian_at_current(robot, data)
    P = _dependency_from(robot, A, _PassiveSolve(robot, A, q))
    return _frame_jacobian(robot, data, robot.ee_frame_id)[robot.task_rows] @ P


def task_jacobian_time_variation(robot, data, q, v_active) -> np.ndarray:
    """J̇_T v_active (task_dim,)."""
    _require_end_effector(robot)
    q = check_configuration(robot, q)
    v_active = check_vector(v_active, robot.n_active, "v_active")
    solve, P, v = _motion(robot, data, q, v_active)
    Pdot_v = _dependency_rate(robot, data, solve, v, v)
    rows = robot.task_rows
    Jx = _frame_jacobian(robot, data, robot.ee_frame_id)[rows]
    dJx = pin.getFrameJacobianTimeVariation(robot.model, data, robot.ee_frame_id, LWA)[rows]
    return dJx @ v + Jx @ Pdot_v


def singularity_margins(robot, data, q):
    """σ_min of A_p and of J_T at q."""
    from .robot import SingularityMargins

    q = check_configuration(robot, q)
    _jacobians(robot, data, q)
    A = _constraint_jacobian_at_current(robot, data)
    Ap = A[:, robot.idx_v_passive]
    if Ap.shape[1] == 0:
        parallel = math.inf
    else:
        s = np.linalg.svd(Ap, compute_uv=False)
        parallel = float(s[-1]) if s.size == Ap.shape[1] else 0.0
    task = math.nan
    if robot.ee_frame_id is not None and parallel > 0:
        U, s, Vt = np.linalg.svd(Ap, full_matrices=False) if Ap.shape[1] else (None, None, None)
        P = np.zeros((robot.model.nv, robot.n_active))
        P[robot.idx_v_active, np.arange(robot.n_active)] = 1.0
        if Ap.shape[1]:
            P[robot.idx_v_passive] = -((Vt.T / s) @ U.T) @ A[:, robot.idx_v_active]
        JT = _frame_jacobian(robot, data, robot.ee_frame_id)[robot.task_rows] @ P
        task = float(np.linalg.svd(JT, compute_uv=False)[-1]) if JT.size else math.nan
    return SingularityMargins(parallel=parallel, task=task)


# -- forward and inverse kinematics ---------------------------------------------
def forward_kinematics(robot, data, q_active, q_guess, check_singularity: bool = True) -> np.ndarray:
    """Newton's method on the passive coordinates; see ParallelRobot.forward_kinematics.

    The residual alone is evaluated first and after each step (forward kinematics of
    frames); Jacobians only when a step is needed. ``check_singularity=False`` skips the
    final σ_min(A_p) check, for callers that check the returned state themselves.
    """
    q_active = check_vector(q_active, robot.n_active, "q_active")
    q = check_configuration(robot, q_guess).copy()
    q[robot.idx_q_active] = q_active
    return solve_passive(robot, data, q, check_singularity)


def _max_abs(r: np.ndarray) -> float:
    """``max |r_i|`` (0 if empty, NaN if any entry is not finite) of a short vector: a
    Python loop beats ``np.max(np.abs(r))`` at the sizes of closure residuals."""
    values = r.tolist()
    return max(map(abs, values), default=0.0) if all(map(math.isfinite, values)) else math.nan


def solve_passive(robot, data, q, check_singularity: bool = True, views: PlacementViews | None = None) -> np.ndarray:
    """The Newton iterations of :func:`forward_kinematics` on an already checked ``q``.

    ``q`` holds the active coordinates and the guess of the passive ones; it may be
    modified. For callers in a loop that own ``q`` (the plant's projection), which
    may pass the :class:`PlacementViews` of ``data`` to read the residual from.
    """
    model = robot.model
    passive = robot.idx_v_passive
    square = passive.size == robot.n_constraints
    residual = math.inf
    for iteration in range(FK_MAX_ITERATIONS):  # noqa: B007 (the count is reported after the loop)
        # the residual alone first: a warm start is often assembled already
        pin.framesForwardKinematics(model, data, q)
        r = views.residual() if views is not None else _residual_at_current(robot, data)
        residual = _max_abs(r)
        if residual <= FK_TOLERANCE:
            if check_singularity:
                _jacobians(robot, data, q)
                _PassiveSolve(robot, _constraint_jacobian_at_current(robot, data), q)  # raises at a singularity
            return q
        if not math.isfinite(residual):
            break
        # the frame Jacobian calls place their frames: no frame-placement pass
        pin.computeJointJacobians(model, data, q)
        Ap = _constraint_jacobian_at_current(robot, data).take(passive, axis=1)
        step = linalg.solve(Ap, -r) if square else None
        if step is None:
            step = np.linalg.lstsq(Ap, -r, rcond=None)[0]
        # damp large steps so that Newton stays in the basin of the guess
        largest = _max_abs(step)  # no passive joint: empty step
        if largest > 0.5:
            step *= 0.5 / largest
        dv = np.zeros(model.nv)
        dv[passive] = step
        q = pin.integrate(model, q, dv)
    iterations = iteration + 1
    q_active = q[robot.idx_q_active]
    where = f"after {iterations} iteration{'s' * (iterations != 1)} at q_active = {np.round(q_active, 6).tolist()}"
    if not math.isfinite(residual):
        message = (
            f"the closure residual became non-finite ({residual}) {where}; "
            "check that the lengths and placements of the model are finite"
        )
    else:
        message = (
            f"closure residual {residual:.3e} > {FK_TOLERANCE:.0e} {where}; "
            "the active coordinates may be outside the workspace, or the guess too far"
        )
    raise ConvergenceError(
        f"forward kinematics of '{robot.name}' did not converge: {message}", residual, iterations
    )


def inverse_kinematics(robot, data, x, q_guess) -> np.ndarray:
    """Newton's method on all coordinates, closures and task together."""
    _require_end_effector(robot)
    model = robot.model
    x = check_vector(x, robot.task_dim, "x")
    q = check_configuration(robot, q_guess).copy()
    rows = robot.task_rows
    residual = math.inf
    best = math.inf
    stalled = 0
    for iteration in range(FK_MAX_ITERATIONS * 2):  # noqa: B007 (the count is reported after the loop)
        _jacobians(robot, data, q)
        r = np.concatenate([_residual_at_current(robot, data), _task_error(robot, _task_values(robot, data), x)])
        residual = float(np.max(np.abs(r)))
        if residual <= FK_TOLERANCE:
            A = _constraint_jacobian_at_current(robot, data)
            _PassiveSolve(robot, A, q)
            return q
        if not math.isfinite(residual):
            break
        stalled = stalled + 1 if residual > 0.999 * best else 0
        best = min(best, residual)
        if stalled > 15:
            break
        J = np.vstack(
            [_constraint_jacobian_at_current(robot, data), _frame_jacobian(robot, data, robot.ee_frame_id)[rows]]
        )
        step = np.linalg.lstsq(J, -r, rcond=None)[0]
        largest = float(np.max(np.abs(step)))
        if largest > 0.3:
            step *= 0.3 / largest
        q = pin.integrate(model, q, step)
    if not math.isfinite(residual):
        reason = (
            f": the residual became non-finite ({residual}) after {iteration + 1} iteration"
            f"{'s' * (iteration != 0)}; check that the lengths and placements of the model are finite"
        )
    else:
        reason = (
            f" (residual {residual:.3e} > {FK_TOLERANCE:.0e}); it is likely outside the workspace of this "
            "assembly mode"
        )
    raise UnreachableTargetError(
        f"inverse kinematics of '{robot.name}': target x = {np.round(x, 6).tolist()} is not reached{reason}",
        residual,
        iteration + 1,
    )

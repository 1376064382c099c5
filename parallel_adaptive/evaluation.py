"""The per-step fast path: closed-loop kinematics of one state in one pass.

:class:`ClosedLoopEvaluator` binds a robot and a ``pin.Data`` and precomputes every
index it needs, so that one call gives ``P``, ``Ṗ`` and, if asked, the task
Jacobian and its time variation, with one Pinocchio kinematics pass and each frame
Jacobian (and its time variation) fetched once. It computes the same quantities as
:func:`parallel_adaptive.dynamics.closed_loop_state` (the straightforward path, kept
for comparison; the tests check that both agree to 1e-12).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from . import kinematics as kin
from .exceptions import SingularityError
from .linalg import inverse_bound_orientation

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class ClosedLoopEvaluator:
    """Fast evaluation of ``A``, ``Ȧ``, ``P``, ``Ṗ`` (and ``J_T``, ``J̇_T``) at (q, v).

    Args:
        robot: The robot whose model is evaluated.
        data: A ``pin.Data`` of ``robot.model`` reserved for this evaluator.
        task: Also compute ``J_T`` and ``J̇_T`` (robots with an end-effector).
    """

    def __init__(self, robot, data=None, task: bool = True):
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData() if data is None else data
        self.nv = robot.model.nv
        self.na = robot.n_active
        self.ia = robot.idx_v_active
        self.ip = robot.idx_v_passive
        self.tolerance = robot.singularity_tolerance
        self.m = robot.n_constraints
        self.square = self.ip.size == self.m
        self.task = task and robot.ee_frame_id is not None
        self.ee = robot.ee_frame_id
        self.task_rows = robot.task_rows
        self._positions_plan(robot)
        self._A = np.zeros((self.m, self.nv))
        self._Adot = np.zeros((self.m, self.nv))
        self._P = np.zeros((self.nv, self.na))
        self._P[self.ia, np.arange(self.na)] = 1.0
        #: sign of det(A_p) at the last checked evaluation
        self.orientation = 0.0
        self._checked = None  # A_p of the last checked evaluation
        self._make_views()

    def _make_views(self) -> None:
        """R₂ of the rotation closures, views of ``data.oMf`` made once (each fetch costs
        about 1 µs), and made again in a copy, whose views would otherwise stay with the
        original Data."""
        self._R2 = [self.data.oMf[self._frames[s2]].rotation for _, _, _, s2 in self._rotation_slots]

    def __setstate__(self, state) -> None:
        self.__dict__.update(state)
        self._make_views()

    def _positions_plan(self, robot) -> None:
        """Frames of the position-level pass (:meth:`_positions_pass`) and the map from their Jacobians to rows."""
        slot = kin.FrameSlots()
        frames = slot.frames

        translation, order, rotation_slots = [], [], []
        row = 0
        for closure in robot.closures:
            s1, s2 = slot(closure.frame_ids[0]), slot(closure.frame_ids[1])
            for r in closure.translation_rows:
                translation.append((s1, s2, r))
                order.append(row)
                row += 1
            if closure.rotation_rows:
                rotation_slots.append((row, np.array(closure.rotation_rows, dtype=int), s1, s2))
                row += len(closure.rotation_rows)
        task = list(robot.task_rows) if self.task else []
        ee = slot(robot.ee_frame_id) if task else None
        selection = np.zeros((len(translation) + len(task), len(frames), 6))
        for i, (s1, s2, r) in enumerate(translation):
            selection[i, s1, r] += 1.0
            selection[i, s2, r] -= 1.0
        for i, r in enumerate(task):
            selection[len(translation) + i, ee, r] = 1.0
        self._frames = frames
        self._selection = selection.reshape(len(selection), -1)
        self._n_translation = len(translation)  # the rows of X before the task rows
        self._translation_order = np.array(order, dtype=int)
        self._rotation_slots = rotation_slots

    def _frame_jacobians(self, rate: bool):
        """Each frame's Jacobian (and time variation) once, and the closure translation
        and task rows ``X`` (and ``Ẋ``) from them by one constant matrix."""
        model, data, nv = self.model, self.data, self.nv
        J = np.array([pin.getFrameJacobian(model, data, frame, _LWA) for frame in self._frames])
        X = self._selection.dot(J.reshape(-1, nv))
        if not rate:
            return J, X, None, None
        dJ = np.array([pin.getFrameJacobianTimeVariation(model, data, frame, _LWA) for frame in self._frames])
        return J, X, dJ, self._selection.dot(dJ.reshape(-1, nv))

    def _closure_rows(self, J, X, dJ=None, Xd=None, v=None):
        """``A`` (and ``Ȧ`` when the rates are given), with the rotation rows
        ``R₂ᵀ(ω₁ − ω₂)`` and rates ``R₂ᵀ(ω̇₁ − ω̇₂ − [ω₂]× (ω₁ − ω₂))`` of the closures
        that have them."""
        m = self.m
        if not self._rotation_slots:
            return X[:m], None if Xd is None else Xd[:m]
        A, Adot = self._A, self._Adot
        A[self._translation_order] = X[: self._n_translation]
        if Xd is not None:
            Adot[self._translation_order] = Xd[: self._n_translation]
        for (row, rows, s1, s2), R2 in zip(self._rotation_slots, self._R2, strict=True):
            R2t = R2.T
            dw = J[s1, 3:] - J[s2, 3:]
            A[row:row + rows.size] = R2t.dot(dw)[rows]
            if Xd is not None:
                rate = dJ[s1, 3:] - dJ[s2, 3:] - pin.skew(J[s2, 3:].dot(v)).dot(dw)
                Adot[row:row + rows.size] = R2t.dot(rate)[rows]
        return A, None if Xd is None else Adot

    def evaluate(self, q, v, check: bool = False):
        """``P``, ``Ṗ`` and, with ``task``, ``J_T`` and ``J̇_T`` at the measured (q, v).

        Args:
            q: Configuration (nq,).
            v: Full velocity (nv,) along which the time variations are taken.
            check: Compute σ_min(A_p) and raise SingularityError below tolerance.

        Returns:
            ``(P, Pdot, J_T, J_T_dot)``; the last two are None without ``task``.
            Arrays are fresh (safe to keep).
        """
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, v)
        # no frame-placement pass: each frame call places its frame (data.oMf)
        J, X, dJ, Xd = self._frame_jacobians(rate=True)
        P = self._P.copy()
        Pdot = np.zeros((self.nv, self.na))
        if self.m:
            A, Adot = self._closure_rows(J, X, dJ, Xd, v)
            Ap_inv = self._passive_inverse(A, q, check)
            P[self.ip] = -Ap_inv.dot(A.take(self.ia, axis=1))
            Pdot[self.ip] = -Ap_inv.dot(Adot.dot(P))
        if not self.task:
            return P, Pdot, None, None
        Jx, dJx = X[self._n_translation:], Xd[self._n_translation:]
        return P, Pdot, Jx.dot(P), dJx.dot(P) + Jx.dot(Pdot)

    def _positions_pass(self, q, check: bool):
        """One Jacobian pass at q: the frame rows ``X``, ``A`` and ``A_p⁻¹`` (the last
        two None without closures). Each frame's Jacobian is fetched once (the
        end-effector's may be a closure frame's), and one constant matrix gives the
        translation rows of the closures and the task rows from all of them."""
        pin.computeJointJacobians(self.model, self.data, q)
        J, X, _, _ = self._frame_jacobians(rate=False)
        if not self.m:
            return X, None, None
        A, _ = self._closure_rows(J, X)
        return X, A, self._passive_inverse(A, q, check)

    def evaluate_positions(self, q, check: bool = True):
        """``P`` and ``J_T`` only (no time variations)."""
        X, A, Ap_inv = self._positions_pass(q, check)
        P = self._P.copy()
        if A is not None:
            P[self.ip] = -Ap_inv.dot(A.take(self.ia, axis=1))
        if not self.task:
            return P, None
        return P, X[self._n_translation:].dot(P)

    def evaluate_velocity(self, q, v_active, check: bool = True):
        """``v = P v_a`` and, with ``task``, ``ẋ = J_T v_a``: what a measurement needs.

        The same pass as :meth:`evaluate_positions`, but ``P`` and ``J_T`` are not
        formed: ``v_p = −A_p⁻¹ (A v₀)`` with ``v₀`` the velocity with zero passive
        rates, and ``ẋ = Jx v``. The end-effector's placement is left in
        ``data.oMf`` (its Jacobian call places it).

        Returns:
            ``(v, x_dot)``, fresh; ``x_dot`` is None without ``task``.
        """
        X, A, Ap_inv = self._positions_pass(q, check)
        v = np.zeros(self.nv)
        v[self.ia] = v_active
        if A is not None:
            v[self.ip] = Ap_inv.dot(-A.dot(v))
        if not self.task:
            return v, None
        return v, X[self._n_translation:].dot(v)

    @property
    def sigma_min(self) -> float:
        """σ_min(A_p) at the last checked evaluation (computed when asked), NaN before one."""
        if self._checked is None:
            return float("nan")
        sigma = np.linalg.svd(self._checked, compute_uv=False)
        return float(sigma[-1]) if sigma.size == self.ip.size else 0.0

    def _passive_inverse(self, A, q, check: bool):
        """``A_p⁻¹`` (or ``A_p⁺``); with ``check``, the singularity test and the sign of det(A_p).

        The test is exact without an SVD per call: ``1/‖A_p⁻¹‖_F ≤ σ_min(A_p)``, so when
        that bound clears the tolerance so does σ_min; only below it is σ_min computed.
        """
        Ap = A.take(self.ip, axis=1)  # a copy (A is the evaluator's buffer); take beats A[:, ip]
        if not check:
            return np.linalg.inv(Ap) if self.square else np.linalg.pinv(Ap)
        self._checked = Ap
        inverse = None
        if self.square:
            inverse, bound, self.orientation = inverse_bound_orientation(Ap)
            if bound >= self.tolerance:
                return inverse
        sigma_min = self.sigma_min
        if sigma_min < self.tolerance:
            raise SingularityError("parallel", sigma_min, np.array(q, dtype=float), self.tolerance)
        return inverse if inverse is not None else np.linalg.pinv(Ap)

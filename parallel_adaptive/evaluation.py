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
from .linalg import inverse_and_orientation, inverse_norm_bound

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
        self.closures = []
        for closure in robot.closures:
            self.closures.append(
                (
                    closure.frame_ids[0],
                    closure.frame_ids[1],
                    np.array(closure.translation_rows, dtype=int),
                    np.array(closure.rotation_rows, dtype=int),
                )
            )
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

    def _positions_plan(self, robot) -> None:
        """Frames of :meth:`evaluate_positions` and the map from their Jacobians to rows."""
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
        self._n_translation = len(translation)
        # rows of X before the task rows: all of A when every closure row is a translation
        self._n_rows = len(translation)
        self._translation_order = np.array(order, dtype=int)
        self._rotation_slots = rotation_slots

    def _constraints(self, v):
        """A and Ȧ at the kinematics already in data (one fetch per frame)."""
        model, data = self.model, self.data
        A, Adot = self._A, self._Adot
        row = 0
        for f1, f2, trans, rot in self.closures:
            J1 = pin.getFrameJacobian(model, data, f1, _LWA)
            J2 = pin.getFrameJacobian(model, data, f2, _LWA)
            dJ1 = pin.getFrameJacobianTimeVariation(model, data, f1, _LWA)
            dJ2 = pin.getFrameJacobianTimeVariation(model, data, f2, _LWA)
            n = trans.size
            if n:
                A[row:row + n] = J1[trans] - J2[trans]
                Adot[row:row + n] = dJ1[trans] - dJ2[trans]
                row += n
            k = rot.size
            if k:
                R2t = data.oMf[f2].rotation.T
                dJw = J1[3:] - J2[3:]
                omega2 = J2[3:] @ v
                A[row:row + k] = (R2t @ dJw)[rot]
                Adot[row:row + k] = (R2t @ ((dJ1[3:] - dJ2[3:]) - pin.skew(omega2) @ dJw))[rot]
                row += k
        return A, Adot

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
        model, data = self.model, self.data
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        # no frame-placement pass: each frame call below places its frame (data.oMf)
        P = self._P.copy()
        Pdot = np.zeros((self.nv, self.na))
        if self.m:
            A, Adot = self._constraints(v)
            Ap_inv = self._passive_inverse(A, q, check)
            P[self.ip] = -Ap_inv @ A[:, self.ia]
            Pdot[self.ip] = -Ap_inv @ (Adot @ P)
        if not self.task:
            return P, Pdot, None, None
        Jx = pin.getFrameJacobian(model, data, self.ee, _LWA)[self.task_rows]
        dJx = pin.getFrameJacobianTimeVariation(model, data, self.ee, _LWA)[self.task_rows]
        return P, Pdot, Jx @ P, dJx @ P + Jx @ Pdot

    def evaluate_positions(self, q, check: bool = True):
        """``P`` and ``J_T`` only (no time variations): what a measurement needs.

        Each frame's Jacobian is fetched once (the end-effector's may be a closure
        frame's); one constant matrix gives the translation rows of the closures and
        the task rows from all of them.
        """
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        J = np.array([pin.getFrameJacobian(model, data, frame, _LWA) for frame in self._frames])
        X = self._selection @ J.reshape(-1, self.nv)  # (translation rows + task rows, nv)
        P = self._P.copy()
        if self.m:
            A = X[: self.m] if not self._rotation_slots else self._with_rotation_rows(X, J)
            P[self.ip] = -self._passive_inverse(A, q, check) @ A[:, self.ia]
        if not self.task:
            return P, None
        return P, X[self._n_rows:] @ P

    def _with_rotation_rows(self, X, J):
        """A with the rotation rows ``R₂ᵀ(ω₁ − ω₂)`` of the closures that have them."""
        A = self._A
        A[self._translation_order] = X[: self._n_translation]
        for row, rows, s1, s2 in self._rotation_slots:
            R2t = self.data.oMf[self._frames[s2]].rotation.T
            A[row:row + rows.size] = (R2t @ (J[s1, 3:] - J[s2, 3:]))[rows]
        return A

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
        Ap = A[:, self.ip]  # a copy: A is the evaluator's buffer
        if not check:
            return np.linalg.inv(Ap) if self.square else np.linalg.pinv(Ap)
        self._checked = Ap
        inverse = None
        if self.square:
            inverse, self.orientation = inverse_and_orientation(Ap)
            if inverse_norm_bound(inverse) >= self.tolerance:
                return inverse
        sigma_min = self.sigma_min
        if sigma_min < self.tolerance:
            raise SingularityError("parallel", sigma_min, np.array(q, dtype=float), self.tolerance)
        return inverse if inverse is not None else np.linalg.pinv(Ap)

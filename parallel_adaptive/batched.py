"""Lifting's per-step work, batched over the sample models.

The lifted regressor needs the closed-loop kinematics and the Slotine–Li regressor
of every sample model at the same measured state. Only the Pinocchio calls must be
made model by model; the linear algebra (``A_p⁻¹``, ``P``, ``Ṗ``, ``J_T``, ``J̇_T``,
the projection ``Pᵀ Y`` and the base-parameter map) is done for all samples at once
with stacked arrays, so that its Python overhead is paid once per step instead of
once per sample.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_C1 = 0.5 / np.sqrt(2.0)


def _index(rows):
    """A slice for contiguous rows (a view, no copy), else an index array."""
    rows = list(rows)
    if rows and rows == list(range(rows[0], rows[-1] + 1)):
        return slice(rows[0], rows[-1] + 1)
    return np.array(rows, dtype=int)


class SampleBatch:
    """Stacked evaluation of K sample models of one robot structure.

    Args:
        robots: The K sample robots (same structure, different lengths).
        datas: One ``pin.Data`` per sample robot, reserved for this batch.
        affine_pinv: (k+1, K) least-squares map from samples to ``[J_0 … J_k]``.
        base_maps: K matrices (10 n_bodies, r): the lifting and base selection
            (may be set later with :meth:`set_base_maps`).
    """

    def __init__(self, robots, datas, affine_pinv, base_maps):
        reference = robots[0]
        self.models = [r.model for r in robots]
        self.datas = list(datas)
        self.K = len(robots)
        self.nv = reference.model.nv
        self.na = reference.n_active
        self.ia = reference.idx_v_active
        self.ip = reference.idx_v_passive
        self.m = reference.n_constraints
        self.square = self.ip.size == self.m
        self.closures = [
            (c.frame_ids[0], c.frame_ids[1], _index(c.translation_rows), np.array(c.rotation_rows, dtype=int),
             len(c.translation_rows))
            for c in reference.closures
        ]
        self.ee = reference.ee_frame_id
        self.task_rows = _index(reference.task_rows)
        self.task_dim = reference.task_dim
        self.affine_pinv = affine_pinv
        self.G = None if base_maps is None else np.vstack(base_maps)  # (K·10 n_bodies, r)
        self._A = np.zeros((self.K, self.m, self.nv))
        self._Adot = np.zeros((self.K, self.m, self.nv))
        self._Jx = np.zeros((self.K, self.task_dim, self.nv))
        self._dJx = np.zeros((self.K, self.task_dim, self.nv))
        self._P0 = np.zeros((self.K, self.nv, self.na))
        self._P0[:, self.ia, np.arange(self.na)] = 1.0
        self._zero = np.zeros(self.nv)
        self.anchors = list(range(self.K))
        self.mix = None

    def set_base_maps(self, base_maps) -> None:
        self.G = np.vstack(base_maps)

    def use_affine_kinematics(self, points: np.ndarray) -> None:
        """Evaluate the kinematics of only k+1 anchor models.

        At measured (q, v) the frame Jacobians and their time variations are affine
        in the lengths (the rotations are measured; lengths only move joint
        origins), so ``A``, ``Ȧ`` and the end-effector rows of every sample follow
        from k+1 anchor samples: ``X_s = [1 ℓ_s] [1 ℓ_anchor]⁻¹ X_anchor``.

        Args:
            points: Sample lengths (K, k), in the order of the sample models.
        """
        k = points.shape[1]
        affine = np.hstack([np.ones((self.K, 1)), points])
        self.anchors = list(range(k + 1))
        self.mix = affine @ np.linalg.inv(affine[: k + 1])  # (K, k+1)

    def evaluate(self, q, v):
        """``P``, ``Ṗ`` (K, nv, na) and the task-Jacobian bases (k+1, task_dim, na)."""
        A, Adot, Jx, dJx = self._A, self._Adot, self._Jx, self._dJx
        rows = self.task_rows
        for s in self.anchors:
            model, data = self.models[s], self.datas[s]
            pin.computeJointJacobiansTimeVariation(model, data, q, v)
            pin.updateFramePlacements(model, data)
            row = 0
            for f1, f2, trans, rot, n in self.closures:
                J1 = pin.getFrameJacobian(model, data, f1, _LWA)
                J2 = pin.getFrameJacobian(model, data, f2, _LWA)
                dJ1 = pin.getFrameJacobianTimeVariation(model, data, f1, _LWA)
                dJ2 = pin.getFrameJacobianTimeVariation(model, data, f2, _LWA)
                if n:
                    A[s, row:row + n] = J1[trans] - J2[trans]
                    Adot[s, row:row + n] = dJ1[trans] - dJ2[trans]
                    row += n
                k = rot.size
                if k:
                    R2t = data.oMf[f2].rotation.T
                    dJw = J1[3:] - J2[3:]
                    A[s, row:row + k] = (R2t @ dJw)[rot]
                    Adot[s, row:row + k] = (R2t @ ((dJ1[3:] - dJ2[3:]) - pin.skew(J2[3:] @ v) @ dJw))[rot]
                    row += k
            if self.ee is not None:
                Jx[s] = pin.getFrameJacobian(model, data, self.ee, _LWA)[rows]
                dJx[s] = pin.getFrameJacobianTimeVariation(model, data, self.ee, _LWA)[rows]
        if self.mix is not None:
            n = len(self.anchors)
            A = (self.mix @ A[:n].reshape(n, -1)).reshape(A.shape)
            Adot = (self.mix @ Adot[:n].reshape(n, -1)).reshape(Adot.shape)
            if self.ee is not None:
                Jx = (self.mix @ Jx[:n].reshape(n, -1)).reshape(Jx.shape)
                dJx = (self.mix @ dJx[:n].reshape(n, -1)).reshape(dJx.shape)
        P = self._P0.copy()
        Pdot = np.zeros_like(P)
        if self.m:
            Ap = A[:, :, self.ip]
            Ap_inv = np.linalg.inv(Ap) if self.square else np.linalg.pinv(Ap)
            P[:, self.ip] = -Ap_inv @ A[:, :, self.ia]
            Pdot[:, self.ip] = -Ap_inv @ (Adot @ P)
        basis = rate_basis = None
        if self.ee is not None:
            shape = (self.affine_pinv.shape[0], self.task_dim, self.na)
            J_T = Jx @ P
            J_T_dot = dJx @ P + Jx @ Pdot
            basis = (self.affine_pinv @ J_T.reshape(self.K, -1)).reshape(shape)
            rate_basis = (self.affine_pinv @ J_T_dot.reshape(self.K, -1)).reshape(shape)
        return P, Pdot, basis, rate_basis

    def regressor(self, q, v, P, Pdot, w, w_dot) -> np.ndarray:
        """Base-parameter regressor ``Σ_s P_sᵀ Y_SL,s G_s`` (n_active, r)."""
        w_r = P @ w  # (K, nv)
        a_r = P @ w_dot + Pdot @ w
        Ys = self.tree_regressors(q, v, w_r, a_r)
        PtY = np.matmul(P.transpose(0, 2, 1), Ys)  # (K, na, 10 n_bodies)
        return PtY.transpose(1, 0, 2).reshape(self.na, -1) @ self.G

    def tree_regressors(self, q, v, w_r, a_r) -> np.ndarray:
        """Slotine–Li tree regressors of every sample model (K, nv, 10 n_bodies).

        The two-call polarization of :func:`parallel_adaptive.regressors.slotine_li_regressor`,
        with the call arguments of all samples formed at once.
        """
        first_velocity = _C1 * (v + w_r)  # (K, nv)
        first_acceleration = 0.5 * a_r
        second_velocity = 0.5 * (v - w_r)
        zero = self._zero
        first = second = None
        for s, (model, data) in enumerate(zip(self.models, self.datas, strict=True)):
            Ya = pin.computeJointTorqueRegressor(model, data, q, first_velocity[s], first_acceleration[s])
            if first is None:
                first = np.empty((self.K,) + Ya.shape)
                second = np.empty_like(first)
            first[s] = Ya
            second[s] = pin.computeJointTorqueRegressor(model, data, q, second_velocity[s], zero)
        return 2.0 * first - second

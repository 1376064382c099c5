"""Lifting's per-step work, batched over the sample models.

The lifted regressor needs the closed-loop kinematics and the Slotine–Li regressor
of every sample model at the same measured state. Only the Pinocchio calls are made
model by model; everything else is a few operations on stacked arrays, whatever the
number of samples, frames and closures:

1. **Frames.** One kinematics pass per evaluated model, then each needed frame's
   Jacobian and time variation written into one buffer. One constant matrix maps
   its rows to the closure rows ``A``, ``Ȧ`` and the end-effector rows of all models
   at once (rotation rows ``R₂ᵀ(ω₁ − ω₂)`` take a few more operations).
2. **Anchors.** At measured (q, v) these rows are affine in the lengths, so only
   k+1 anchor models are evaluated (the nominal, and one per length changed) and
   the K samples follow by mixing. A frame that an anchor's length does not move is
   fetched once.
3. **Shared passive block.** When the uncertain lengths do not enter ``A_p`` (for
   example proximal lengths, which only move the active columns), ``P_p`` and
   ``Ṗ_p`` of all anchors solve one block system ``[[A_p, 0], [Ȧ_p, A_p]]``, and
   every matrix of the step is gathered by constant index maps.
4. **Regressor.** ``Σ_s P_sᵀ Y_SL,s G_s`` with the Slotine–Li regressors of all
   samples by polarization (two Pinocchio calls each), the lifting and the
   base-parameter selection folded into one matrix ``G`` (one per row of the
   regressor when the lifting solves one Vandermonde system per row). The calls
   leave out the joints that support no body whose columns ``G`` uses.

Which of 1–3 a batch does is its :class:`~parallel_adaptive.identification.sample_batch_modes.KinematicsMode`,
given at construction (:mod:`~parallel_adaptive.identification.sample_batch_modes`, whose
names can be imported from here too): every sample evaluated, affine anchors, or
affine anchors with a shared ``A_p``.
Whether a mode is exact for a robot and its uncertain lengths is decided, and
reported, by the construction of the parametrization (:mod:`parallel_adaptive.identification.lifting_checks`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..dynamics.regressors import gravity_free, polarized_regressor
from ..linalg import solve
from ..model.lie_groups import LieGroupCorrection
from .sample_batch_maps import fetch_plan, regressor_trees, row_map, same_chain, shared_passive_maps, skew_rows
from .sample_batch_modes import EVERY_SAMPLE, Anchors, KinematicsMode

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot

__all__ = ["EVERY_SAMPLE", "Anchors", "KinematicsMode", "SampleBatch"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class SampleBatch:
    """Stacked evaluation of K sample models of one robot structure.

    Args:
        robots: The K sample robots (same structure, different lengths).
        datas: One ``pin.Data`` per sample robot, reserved for this batch.
        points: Their uncertain lengths (K, k); ``J_T`` is fitted affinely over them.
        mode: How the kinematics is evaluated (:class:`KinematicsMode`).
        base_maps: K matrices (10 n_bodies, r), or (n_active, 10 n_bodies, r) when
            every row of the regressor has its own: the lifting and base selection
            ``G_s`` of :meth:`regressor`. None for a batch that only evaluates the
            kinematics.

    Raises:
        ValueError: A shared passive block without closures or with a non-square ``A_p``.
    """

    def __init__(self, robots: Sequence[ParallelRobot], datas: Sequence[pin.Data], points: ArrayLike,
                 mode: KinematicsMode = EVERY_SAMPLE, base_maps: Sequence[np.ndarray] | None = None) -> None:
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
        self.ee = reference.ee_frame_id
        self.task_dim = reference.task_dim if self.ee is not None else 0
        if mode.shared_passive and not (self.m > 0 and self.square):
            raise ValueError("a shared passive block needs closures with a square A_p")
        self.mode = mode
        self.affine = np.hstack([np.ones((self.K, 1)), np.asarray(points, dtype=float)])
        self.affine_pinv = np.linalg.pinv(self.affine)  # (k+1, K): from samples to [J_0 … J_k]
        rows = row_map(reference)
        self.frames, self._D, self._pairs = list(rows.frames), rows.D, list(rows.pairs)
        self._n_translation, self._n_rotation = rows.n_translation, rows.n_rotation
        self._rotation_rows, self._world_rotation_rows = rows.rotation_rows, rows.world_rotation_rows
        self._closure_rows, self._task_rows_in_x = rows.closure_rows, rows.task_rows
        self._E = skew_rows()
        self._configure(rows)
        self._reference = np.zeros((2, 2 * self.na))  # [[w/2, 0], [ẇ, w]]
        self._PtY = self._Y = None
        if base_maps is not None:
            self._set_base_maps(base_maps)
        self._make_views()

    @property
    def regressor_models(self) -> list[pin.Model]:
        """The trees of the torque-regressor calls (joints that support no used body locked)."""
        return [model for model, _ in self._samples]

    def _configure(self, rows) -> None:
        """The evaluated models, the mixing and the fetch plan of the mode."""
        anchors = self.mode.anchors
        if anchors is None:
            pairs = list(zip(self.models, self.datas, strict=True))
            self.mix, self.basis_map = None, self.affine_pinv
        else:
            pairs = list(zip(anchors.models, anchors.datas, strict=True))
            inverse_anchors = np.linalg.inv(np.hstack([np.ones((len(pairs), 1)), anchors.lengths]))
            self.mix = self.affine @ inverse_anchors  # (K, k+1) from the anchors to the samples
            # J_T of the anchors (shared) or of every sample, mixed (not shared), to [J_0 … J_k]
            self.basis_map = inverse_anchors if self.mode.shared_passive else self.affine_pinv
        self.shared_passive = self.mode.shared_passive
        self._pairs_md = pairs
        plan = fetch_plan(rows, [model for model, _ in pairs], self.nv)
        self._fetch = [list(fetch) for fetch in plan.fetch]
        self._plan = [(model, data, fetch) for (model, data), fetch in zip(pairs, self._fetch, strict=True) if fetch]
        self._jacobians = [None] * plan.slots
        self._frame_gather = plan.frame_gather
        self._R2_sources, self._r2_slots = list(plan.r2_sources), list(plan.r2_slots)
        # [P | Ṗ] of every sample, active rows fixed: [I | 0]
        self._dependency = np.zeros((self.K, self.nv, 2 * self.na))
        self._dependency[:, self.ia, np.arange(self.na)] = 1.0
        self._shared = None
        if self.shared_passive:
            maps = shared_passive_maps(rows, len(pairs), self.mix, self.ia, self.ip, self.nv, self.task_dim)
            self._shared = maps
            self._frame_buffer = np.zeros(maps.frame_size + 1)  # X and a trailing zero
            self._solution = np.zeros(maps.solution_size + 2)  # W, a zero and a one
            self._solution[-1] = 1.0

    def _regressor_tree(self, samples, kept) -> None:
        """The models of the torque-regressor calls, with gravity-free twins.

        Twins without gravity: ``Y(q, (v + w)/2, a) − Y₀(q, (v − w)/2, 0) = M a + C(q, v) w + g``.
        A twin has the structure of its model and shares its Data (scratch space; the
        regressor is copied out by each call): fewer Data objects to keep in cache.
        ``kept`` is ``(q indices, v indices)`` of a smaller tree's joints in the full
        model's vectors, or None for the full tree.
        """
        self._samples = samples
        self._twins = []
        for model, data in samples:
            self._twins.append((gravity_free(model), data))
        self._kept = kept
        self._correction = LieGroupCorrection(samples[0][0])  # the samples share the tree's joints
        nv = samples[0][0].nv
        self._zero = np.zeros(nv)
        self._Y = np.empty((self.K, nv, 10 * (samples[0][0].njoints - 1)))

    def _set_base_maps(self, base_maps) -> None:
        """The K lifting and base-selection matrices ``G_s``.

        Most rows of ``G`` are zero (a body's columns enter only through the
        parameters that the base keeps), so only the tree-regressor columns that
        some sample's ``G_s`` uses are kept, right after the Pinocchio calls, and
        the calls leave out the joints that support no used body
        (:func:`~parallel_adaptive.identification.sample_batch_maps.regressor_trees`).
        """
        maps = np.array(base_maps)
        per_row = maps.ndim == 4
        blocks = maps.transpose(1, 0, 2, 3) if per_row else maps[None]  # (rows, K, 10 n_bodies, r)
        r = blocks.shape[-1]
        used = np.flatnonzero(np.any(blocks != 0.0, axis=(0, 1, 3)))
        gathered = blocks[:, :, used].reshape(blocks.shape[0], -1, r)  # (rows, K · used, r)
        reduced, kept, used = regressor_trees(self.models, used)
        if reduced is None:
            self._regressor_tree(list(zip(self.models, self.datas, strict=True)), None)
        else:
            self._regressor_tree([(model, model.createData()) for model in reduced], kept)
        self._columns_used = None if used.size == self._Y.shape[2] else used
        # column-major: BLAS multiplies the few regressor rows by it faster
        self._G = np.asfortranarray(gathered[0]) if not per_row else gathered
        self._per_row = per_row
        # Pᵀ Y of every sample, laid out (n_active, K, used) so that it flattens in place
        self._PtY = np.empty((self.na, self.K, used.size))

    def regressor_plan(self) -> dict[str, object]:
        """What the compiled regressor needs of this batch (:func:`parallel_adaptive.native.lifted_kernel`).

        Returns:
            ``trees`` (the models of the torque-regressor calls), ``kept_q``, ``kept_v``
            (their joints' indices in the full vectors, empty for the full tree),
            ``used`` (the regressor columns that ``G`` reads), ``G`` (one matrix
            (K · used, r), or one per row of the regressor) and ``basis_map`` (k+1, K),
            from the samples' ``J_T`` to the basis ``[J_0 … J_k]``. With a shared
            passive block, also ``anchors`` (the anchors' closed-loop models),
            ``mix`` (K, k+1), ``anchor_basis`` (k+1, k+1) from the anchors' ``J_T``
            to the basis, and ``moved``: for each anchor, the slots of the frames
            (``robot.frames``) its length moves.
        """
        kept_q, kept_v = ([], []) if self._kept is None else (self._kept[0].tolist(), self._kept[1].tolist())
        columns = self._Y.shape[2]
        used = list(range(columns)) if self._columns_used is None else self._columns_used.tolist()
        G = [np.ascontiguousarray(g) for g in self._G] if self._per_row else [np.ascontiguousarray(self._G)]
        plan = {"trees": self.regressor_models, "kept_q": kept_q, "kept_v": kept_v, "used": used, "G": G,
                "basis_map": np.ascontiguousarray(self.affine_pinv)}
        anchors = self.mode.anchors
        if self.shared_passive and anchors.robots:
            first = anchors.models[0]
            frames = [int(f) for f in anchors.robots[0].frames]
            plan.update(anchors=list(anchors.robots), mix=np.ascontiguousarray(self.mix),
                        anchor_basis=np.ascontiguousarray(self.basis_map),
                        moved=[[] if a == 0 else [s for s, f in enumerate(frames) if not same_chain(first, model, f)]
                               for a, model in enumerate(anchors.models)])
        return plan

    def _make_views(self) -> None:
        """The views that the per-step path writes through and reads back, made from their buffers.

        They are made at construction, and again in a copy: NumPy keeps no view
        relations across ``copy.deepcopy`` or pickle, and a view of a Data's
        placements would stay with the original Data.
        """
        if self._Y is not None:
            self._Y_rows = list(self._Y)  # one view per sample
            self._PtY_flat = self._PtY.reshape(self.na, -1)
        self._R2 = [self._pairs_md[a][1].oMf[frame].rotation for a, frame in self._R2_sources]
        if self._shared is not None:
            self._frame_rows_out = self._frame_buffer[:-1].reshape(self._D.shape[0], -1)
            self._mixed = self._solution[:-2].reshape(2 * self.ip.size, self.K * self.na)

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._make_views()

    # -- per step ------------------------------------------------------------------
    def _frame_rows(self, q, v):
        """Closure and end-effector rows of the evaluated models, values and rates.

        Returns ``X`` (rows, 2, n, nv): index 0 of the second axis is the value, 1
        its time variation. The closure rows are ``X[_closure_rows]`` (rotation rows
        ``ω₁ − ω₂`` when every rotation closure fixes all three rotations, else
        turned into ``R₂ᵀ(ω₁ − ω₂)``), the end-effector rows
        ``X[_task_rows_in_x]``. With a shared passive block, ``X`` is a view of a
        buffer that ends with a zero, read by :meth:`_shared_evaluation`.
        """
        get_J, get_dJ = pin.getFrameJacobian, pin.getFrameJacobianTimeVariation
        jacobians = self._jacobians  # the fetched ones: (model, frame), value then rate
        for model, data, fetch in self._plan:
            pin.computeJointJacobiansTimeVariation(model, data, q, v)
            for i, frame in fetch:  # each call places its frame (data.oMf) as well
                jacobians[i] = get_J(model, data, frame, _LWA)
                jacobians[i + 1] = get_dJ(model, data, frame, _LWA)
        n, F = len(self._pairs_md), len(self.frames)
        # the rows of all frames against all models (F·6, 2·n·nv), a frame that a
        # model's lengths do not move read from the first model's
        columns = np.array(jacobians).ravel()[self._frame_gather]
        if self._shared is None:
            X = self._D.dot(columns).reshape(-1, 2, n, self.nv)
        else:
            out = self._frame_rows_out
            np.dot(self._D, columns, out=out)
            X = out.reshape(-1, 2, n, self.nv)
        t, r = self._n_translation, self._n_rotation
        if not r or self._world_rotation_rows:
            return X
        buffer = columns.reshape(F, 6, 2, n, self.nv)
        # rotation rows R₂ᵀ(ω₁ − ω₂) and their rates R₂ᵀ(ω̇₁ − ω̇₂ − [ω₂]× (ω₁ − ω₂)),
        # written over the angular differences they come from
        C = len(self._pairs)
        # with anchors, lengths move no rotation: the rows are the nominal anchor's for
        # all of them (the construction checks the anchors against every sample)
        k = 1 if self.mix is not None else n
        R2t = np.array(self._R2[:k * C]).reshape(k, C, 3, 3).transpose(0, 1, 3, 2)
        dw = X[t:t + r, :, :k].reshape(C, 3, 2, k, self.nv).transpose(2, 3, 0, 1, 4)  # (2, k, C, 3, nv)
        omega2 = buffer[self._r2_slots, 3:, 0, :k].transpose(2, 0, 1, 3) @ v  # (k, C, 3)
        rates = dw[1] - (omega2 @ self._E).reshape(k, C, 3, 3) @ dw[0]
        rotation = R2t @ np.stack([dw[0], rates])  # (2, k, C, 3, nv)
        X[t:t + self._rotation_rows.size] = rotation.transpose(2, 3, 0, 1, 4).reshape(r, 2, k, self.nv)[
            self._rotation_rows]
        return X

    def closure_rows(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The closure rows ``A`` and ``Ȧ`` of the evaluated models (m, 2, n, nv) at the measured (q, v)."""
        return self._frame_rows(q, v)[self._closure_rows]

    def evaluate(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """``[P | Ṗ]`` of every sample (K, nv, 2 n_active) and the task-Jacobian bases.

        Args:
            q: The measured configuration (nq,), a float array (unchecked).
            v: The measured velocity (nv,), along which the rates are taken.

        Returns:
            ``(dependency, bases)``; ``bases`` stacks ``[J_i, J̇_i]`` for i = 0 … k
            (k+1, 2, task_dim, n_active), None without an end-effector. Arrays are
            fresh.
        """
        if self.shared_passive:
            return self._shared_evaluation(self._frame_rows(q, v))
        X = self._frame_rows(q, v)
        A, Jx = X[self._closure_rows], X[self._task_rows_in_x]
        na, n, K = self.na, len(self._pairs_md), self.K
        if self.mix is not None:  # the rows of every sample: (rows, 2, K, nv)
            A, Jx = (self._mixed(X, n) for X in (A, Jx))
        dependency = self._batched_dependency(A) if self.m else self._dependency.copy()
        evaluated, n = dependency, K
        if not self.task_dim:
            return dependency, None
        # [[Jx P, Jx Ṗ], [J̇x P, J̇x Ṗ]] of the evaluated models (or samples) in one product
        products = Jx.transpose(2, 1, 0, 3) @ evaluated[:, None]  # (n, 2, task, 2 na)
        stacked = products[..., :na]
        stacked[:, 1] += products[:, 0, :, na:]  # J̇_T = J̇x P + Jx Ṗ
        return dependency, self.basis_map.dot(stacked.reshape(n, -1)).reshape(-1, 2, self.task_dim, na)

    def _mixed(self, X, n):
        """Rows (rows, 2, n, nv) of the evaluated models mixed into every sample's."""
        mixed = self.mix.dot(X.transpose(2, 0, 1, 3).reshape(n, -1))
        return mixed.reshape(self.K, X.shape[0], 2, self.nv).transpose(1, 2, 0, 3)

    def _shared_evaluation(self, X):
        """``[P | Ṗ]`` of every sample and the task-Jacobian bases, one ``A_p`` for all.

        ``P_p = −A_p⁻¹ A_a`` and ``Ṗ_p = −A_p⁻¹ (Ȧ_a + Ȧ_p P_p)`` of every evaluated
        model are the solution ``Z = −[P_p; Ṗ_p]`` of one block system
        ``[[A_p, 0], [Ȧ_p, A_p]] Z = [A_a; Ȧ_a]``. Affine in the lengths, they are
        mixed into the samples' and scattered into ``[P | Ṗ]`` by index maps; the
        end-effector rows give ``[J_T; J̇_T] = [Jx_a; J̇x_a] − [[Jx_p, 0], [J̇x_p, Jx_p]] Z``.
        """
        maps = self._shared
        flat = self._frame_buffer  # X and a trailing zero
        block, rhs = flat[maps.block], flat[maps.rhs]
        Z = solve(block, rhs)
        if Z is None:  # a singular A_p: the least-squares solution, as pinv would give
            Z = np.linalg.lstsq(block, rhs, rcond=None)[0]
        np.dot(Z, maps.mix, out=self._mixed)
        dependency = self._solution[maps.dependency]
        if not self.task_dim:
            return dependency, None
        n = len(self._pairs_md)
        Zn = Z.reshape(Z.shape[0], n, self.na).transpose(1, 0, 2)  # (n, 2 n_p, na)
        jacobians = flat[maps.task_active] - flat[maps.task_block] @ Zn  # (n, 2 task, na): [J_T; J̇_T]
        return dependency, self.basis_map.dot(jacobians.reshape(n, -1)).reshape(-1, 2, self.task_dim, self.na)

    def _batched_dependency(self, A):
        """``[P | Ṗ]`` (K, nv, 2 na) from the rows (m, 2, K, nv) of every sample, one ``A_p⁻¹`` per sample."""
        na, ia, ip = self.na, self.ia, self.ip
        dependency = self._dependency.copy()  # (K, nv, 2 na)
        rows = A.transpose(1, 2, 0, 3)  # (2, K, m, nv)
        Ap = rows[0][:, :, ip]
        N = -(np.linalg.inv(Ap) if self.square else np.linalg.pinv(Ap))
        dependency[:, ip, :na] = N @ rows[0][:, :, ia]
        dependency[:, ip, na:] = N @ (rows[1] @ dependency[:, :, :na])
        return dependency

    def regressor(self, q: np.ndarray, v: np.ndarray, dependency: np.ndarray, w: np.ndarray,
                  w_dot: np.ndarray) -> np.ndarray:
        """Base-parameter regressor ``Σ_s P_sᵀ Y_SL,s G_s`` (n_active, r), a fresh array.

        Row by row, with each row's ``G_s``, when the rows have their own. Needs a
        batch made with ``base_maps``.

        Args:
            q: The measured configuration (nq,).
            v: The measured velocity (nv,).
            dependency: The samples' ``[P | Ṗ]`` (K, nv, 2 n_active) from :meth:`evaluate`.
            w: Reference velocity (n_active,), unchecked.
            w_dot: Reference acceleration (n_active,), unchecked.
        """
        na = self.na
        if self._kept is not None:  # the joints of the smaller regressor tree
            kept_q, kept_v = self._kept
            q, v, dependency = q.take(kept_q), v.take(kept_v), dependency.take(kept_v, axis=1)
        reference = self._reference
        reference[0, :na] = 0.5 * w
        reference[1, :na] = w_dot
        reference[1, na:] = w
        signals = reference.dot(dependency.transpose(0, 2, 1))  # (2, K, nv): w_r / 2 and a_r = P ẇ + Ṗ w
        Y = self._tree_regressors(q, 0.5 * v, signals[0], signals[1])
        if self._columns_used is not None:
            Y = Y.take(self._columns_used, axis=2)  # take beats Y[:, :, used]: 0.6 against 1.7 µs
        np.matmul(dependency[:, :, :na].transpose(0, 2, 1), Y, out=self._PtY.transpose(1, 0, 2))
        if self._per_row:  # row i with its own G: (na, 1, K · used) @ (na, K · used, r)
            return np.matmul(self._PtY_flat[:, None], self._G)[:, 0]
        return self._PtY_flat.dot(self._G)

    def _tree_regressors(self, q, half_v, half_w_r, a_r) -> np.ndarray:
        """Slotine–Li tree regressors of every sample model (K, nv, 10 n_bodies) of the regressor tree.

        They are written into a buffer that the next call overwrites.

        Polarization with a gravity-free twin of each model
        (:func:`~parallel_adaptive.dynamics.regressors.polarized_regressor`):
        ``Y(q, (v + w_r)/2, a_r) − Y₀(q, (v − w_r)/2, 0) = M a_r + C(q, v) w_r + g``,
        ``a_r`` completed on ball joints (:class:`~parallel_adaptive.model.lie_groups.LieGroupCorrection`).
        """
        zero = self._zero
        if self._correction:
            a_r = self._correction.corrected(2.0 * half_v, 2.0 * half_w_r, a_r)
        for (model, data), (twin, _), first, second, a, out in zip(
                self._samples, self._twins, half_v + half_w_r, half_v - half_w_r, a_r, self._Y_rows, strict=True):
            polarized_regressor(model, twin, data, q, first, second, a, zero, out)
        return self._Y

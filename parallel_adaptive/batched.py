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
   the K samples follow by mixing (:meth:`SampleBatch.use_affine_kinematics`). A
   frame that an anchor's length does not move is fetched once.
3. **Shared passive block.** When the uncertain lengths do not enter ``A_p`` (for
   example proximal lengths, which only move the active columns), ``P_p`` and
   ``Ṗ_p`` of all anchors solve one block system ``[[A_p, 0], [Ȧ_p, A_p]]``, and
   every matrix of the step is gathered by constant index maps.
4. **Regressor.** ``Σ_s P_sᵀ Y_SL,s G_s`` with the Slotine–Li regressors of all
   samples by polarization (two Pinocchio calls each), the lifting and the
   base-parameter selection folded into one matrix ``G`` (one per row of the
   regressor when the lifting solves one Vandermonde system per row). The calls
   leave out the joints that support no body whose columns ``G`` uses.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .closed_loop import FrameSlots
from .linalg import solve

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _skew_rows() -> np.ndarray:
    """E (3, 9) with ``(ω @ E).reshape(3, 3) = [ω]×``."""
    return np.array([pin.skew(axis).ravel() for axis in np.eye(3)])


def _same_chain(reference, model, frame: int) -> bool:
    """Whether ``frame`` sits where it does in ``reference``: the same placement of
    the frame and of every joint that supports it (so the same kinematics at any q)."""
    placement = model.frames[frame].placement
    if not np.array_equal(placement.homogeneous, reference.frames[frame].placement.homogeneous):
        return False
    return all(np.array_equal(model.jointPlacements[j].homogeneous, reference.jointPlacements[j].homogeneous)
               for j in model.supports[model.frames[frame].parentJoint])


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
        self.ee = reference.ee_frame_id
        self.task_dim = reference.task_dim if self.ee is not None else 0
        self.affine_pinv = affine_pinv
        self._PtY, self._R2_sources, self._gathers = None, [], None  # set by set_base_maps and _configure
        self._build_rows(reference)
        self._regressor_tree(list(zip(self.models, self.datas, strict=True)), None)
        self._reference = np.zeros((2, 2 * self.na))  # [[w/2, 0], [ẇ, w]]
        self.use_all_samples()
        if base_maps is not None:
            self.set_base_maps(base_maps)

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
            twin = pin.Model(model)
            twin.gravity = pin.Motion.Zero()
            self._twins.append((twin, data))
        self._kept = kept
        nv = samples[0][0].nv
        self._zero = np.zeros(nv)
        self._Y = np.empty((self.K, nv, 10 * (samples[0][0].njoints - 1)))
        self._make_views()

    def _prune_tree(self, used) -> np.ndarray:
        """Leave out of the torque-regressor calls the joints that support no used body.

        A body's regressor columns are non-zero only in the rows of the joints that
        support it, and depend only on their motion. So when no used column belongs to
        a joint's body or to a body below it (a massless end link, a cross of a
        universal joint whose parameters the base does not keep), the calls are made on
        a model with those joints locked (``pin.buildReducedModel``): fewer joints,
        the same used columns. Returns the used columns in the smaller tree's numbering.
        """
        model = self.models[0]
        bodies = {int(c) // 10 + 1 for c in used}
        needed = sorted({int(j) for b in bodies for j in model.supports[b]} - {0})
        locked = [j for j in range(1, model.njoints) if j not in set(needed)]
        if not locked or not needed:  # every joint needed, or no column used at all
            self._regressor_tree(list(zip(self.models, self.datas, strict=True)), None)
            return used
        samples = []
        for full in self.models:
            reduced = pin.buildReducedModel(full, locked, pin.neutral(full))
            samples.append((reduced, reduced.createData()))
        kept_q = np.concatenate([np.arange(model.idx_qs[j], model.idx_qs[j] + model.nqs[j]) for j in needed])
        kept_v = np.concatenate([np.arange(model.idx_vs[j], model.idx_vs[j] + model.nvs[j]) for j in needed])
        self._regressor_tree(samples, (kept_q, kept_v))
        position = {j: i for i, j in enumerate(needed)}  # body j's block in the smaller tree
        return np.array([10 * position[int(c) // 10 + 1] + int(c) % 10 for c in used])

    # -- configuration -------------------------------------------------------------
    def _build_rows(self, robot) -> None:
        """Frames to fetch and the constant map from their Jacobians to the rows."""
        slot = FrameSlots()
        frames = slot.frames

        translation, pairs, rotation_rows, order = [], [], [], []
        n_translation = sum(len(c.translation_rows) for c in robot.closures)
        for closure in robot.closures:
            s1, s2 = slot(closure.frame_ids[0]), slot(closure.frame_ids[1])
            for r in closure.translation_rows:
                order.append(len(translation))
                translation.append((s1, s2, r))
            if closure.rotation_rows:
                for r in closure.rotation_rows:
                    order.append(n_translation + len(rotation_rows))
                    rotation_rows.append(3 * len(pairs) + r)
                pairs.append((s1, s2))
        task_rows = list(robot.task_rows) if self.ee is not None else []
        ee = slot(self.ee) if self.ee is not None else None
        n_rotation = 3 * len(pairs)
        D = np.zeros((n_translation + n_rotation + len(task_rows), 6 * len(frames)))
        for i, (s1, s2, r) in enumerate(translation):
            D[i, 6 * s1 + r] += 1.0
            D[i, 6 * s2 + r] -= 1.0
        for c, (s1, s2) in enumerate(pairs):
            for r in range(3):
                D[n_translation + 3 * c + r, 6 * s1 + 3 + r] += 1.0
                D[n_translation + 3 * c + r, 6 * s2 + 3 + r] -= 1.0
        for i, r in enumerate(task_rows):
            D[n_translation + n_rotation + i, 6 * ee + r] = 1.0
        self.frames = frames
        self._D = D
        self._n_translation, self._n_rotation = n_translation, n_rotation
        self._pairs = pairs
        self._rotation_rows = np.array(rotation_rows, dtype=int)
        # Closures that fix all three rotations: their rows R₂ᵀ(ω₁ − ω₂) can be taken
        # as ω₁ − ω₂ (world frame, rates ω̇₁ − ω̇₂). P and Ṗ depend only on the null
        # space of A, and Ṗ_p = −A_p⁻¹ Ȧ P is unchanged when A becomes T A with an
        # invertible T(q): (T A)˙ P = T Ȧ P since A P = 0.
        self._world_rotation_rows = bool(pairs) and all(
            tuple(c.rotation_rows) == (0, 1, 2) for c in robot.closures if c.rotation_rows)
        # the rows of A and of the end-effector in the frame rows X of _frame_rows
        m = n_translation + len(rotation_rows)
        self._closure_rows = slice(0, m) if order == list(range(m)) else np.array(order, dtype=int)
        self._task_rows_in_x = slice(n_translation + n_rotation, None)
        self._E = _skew_rows()

    def set_base_maps(self, base_maps) -> None:
        """The K lifting and base-selection matrices ``G_s``.

        Each is (10 n_bodies, r), or (n_active, 10 n_bodies, r) when every row of
        the regressor has its own (then ``Y1[i] = Σ_s (P_sᵀ Y_SL,s)[i] G_s[i]``).
        Most rows of ``G`` are zero (a body's columns enter only through the
        parameters that the base keeps), so only the tree-regressor columns that
        some sample's ``G_s`` uses are kept, right after the Pinocchio calls, and
        the calls leave out the joints that support no used body
        (:meth:`_prune_tree`).
        """
        maps = np.array(base_maps)
        per_row = maps.ndim == 4
        blocks = maps.transpose(1, 0, 2, 3) if per_row else maps[None]  # (rows, K, 10 n_bodies, r)
        r = blocks.shape[-1]
        used = np.flatnonzero(np.any(blocks != 0.0, axis=(0, 1, 3)))
        gathered = blocks[:, :, used].reshape(blocks.shape[0], -1, r)  # (rows, K · used, r)
        used = self._prune_tree(used)
        self._columns_used = None if used.size == self._Y.shape[2] else used
        # column-major: BLAS multiplies the few regressor rows by it faster
        self._G = np.asfortranarray(gathered[0]) if not per_row else gathered
        self._per_row = per_row
        # Pᵀ Y of every sample, laid out (n_active, K, used) so that it flattens in place
        self._PtY = np.empty((self.na, self.K, used.size))
        self._make_views()

    def use_all_samples(self) -> None:
        """Evaluate the kinematics of every sample model (no anchors, no mixing)."""
        self._configure(list(range(self.K)), None, self.affine_pinv, shared_passive=False)

    def use_affine_kinematics(self, points: np.ndarray, shared_passive: bool = False, anchors=None) -> None:
        """Evaluate the kinematics of only k+1 anchor models.

        At measured (q, v) the frame Jacobians and their time variations are affine
        in the lengths (the rotations are measured; lengths only move joint
        origins), so ``A``, ``Ȧ`` and the end-effector rows of every sample follow
        from k+1 anchor models: ``X_s = [1 ℓ_s] [1 ℓ_anchor]⁻¹ X_anchor``. A frame
        that an anchor's lengths do not move (every placement on its chain is the
        first anchor's) is not fetched again: with anchors that each change one
        length, most frames are fetched once.

        Args:
            points: Sample lengths (K, k), in the order of the sample models.
            shared_passive: ``A_p`` and ``Ȧ_p`` do not depend on the lengths
                (checked by the caller): invert ``A_p`` once for all models, and mix
                ``[P | Ṗ]``, affine in the lengths as well, from the anchors'.
            anchors: ``(robots, datas, lengths)`` of k+1 anchor models with their
                own data; the first k+1 samples if None.
        """
        k = points.shape[1]
        affine = np.hstack([np.ones((self.K, 1)), points])
        if anchors is None:
            pairs, anchor_points = None, points[: k + 1]
        else:
            robots, datas, anchor_points = anchors
            pairs = [(r.model, d) for r, d in zip(robots, datas, strict=True)]
        inverse_anchors = np.linalg.inv(np.hstack([np.ones((k + 1, 1)), anchor_points]))
        shared = shared_passive and self.m > 0 and self.square
        # J_T of the anchors (shared) or of every sample, mixed (not shared) to [J_0 … J_k]
        basis_map = inverse_anchors if shared else self.affine_pinv
        self._configure(list(range(k + 1)), affine @ inverse_anchors, basis_map, shared, pairs)

    def _configure(self, evaluated, mix, basis_map, shared_passive: bool, pairs=None) -> None:
        self.anchors = evaluated
        self.mix = mix  # (K, n) from evaluated models to samples, None if all are evaluated
        self.basis_map = basis_map  # from the J_T of the evaluated models (or all samples) to [J_0 … J_k]
        self.shared_passive = shared_passive
        self._pairs_md = pairs if pairs is not None else [(self.models[s], self.datas[s]) for s in evaluated]
        # the frames each evaluated model fetches: those its lengths move (all for the first)
        first = self._pairs_md[0][0]
        n, F, nv = len(self._pairs_md), len(self.frames), self.nv
        self._fetch = []
        owner = np.zeros((n, F), dtype=int)  # which model's data holds the frame
        source = np.zeros((n, F), dtype=int)  # its slot in the list of fetched Jacobians
        slots = 0
        for a, (model, _) in enumerate(self._pairs_md):
            fetch = []
            for f, frame in enumerate(self.frames):
                if a and _same_chain(first, model, frame):
                    source[a, f], owner[a, f] = source[0, f], 0
                else:
                    fetch.append((slots, frame))
                    source[a, f], owner[a, f] = slots, a
                    slots += 2  # the Jacobian, then its time variation
            self._fetch.append(fetch)
        self._plan = [(model, data, fetch) for (model, data), fetch in zip(self._pairs_md, self._fetch, strict=True)
                      if fetch]
        self._jacobians = [None] * slots
        # one gather from the fetched (slots, 6, nv) to the frame rows' (F·6, 2·n·nv) layout
        f, row, t, a, col = np.ix_(range(F), range(6), range(2), range(n), range(nv))
        self._frame_gather = (((source[a, f] + t) * 6 + row) * nv + col).reshape(F * 6, -1)
        # R₂ of each rotation closure and evaluated model: (the model holding it, frame)
        self._R2_sources = [(int(owner[a, s2]), self.frames[s2]) for a in range(len(self._pairs_md))
                            for _, s2 in self._pairs]
        self._r2_slots = [s2 for _, s2 in self._pairs]
        # [P | Ṗ] of every sample, active rows fixed: [I | 0]
        self._dependency = np.zeros((self.K, self.nv, 2 * self.na))
        self._dependency[:, self.ia, np.arange(self.na)] = 1.0
        self._gathers = self._gather_plan(len(evaluated)) if shared_passive else None
        self._make_views()

    def _make_views(self) -> None:
        """The views that the per-step path writes through and reads back, made from
        their buffers: at construction and configuration, and again in a copy. NumPy
        keeps no view relations across ``copy.deepcopy`` or pickle, and a view of a
        Data's placements would stay with the original Data."""
        self._Y_rows = list(self._Y)  # one view per sample
        if self._PtY is not None:
            self._PtY_flat = self._PtY.reshape(self.na, -1)
        self._R2 = [self._pairs_md[a][1].oMf[frame].rotation for a, frame in self._R2_sources]
        plan = self._gathers
        if plan is not None:
            plan["frame_rows"] = plan["frame_buffer"][:-1].reshape(plan["frame_rows_shape"])
            plan["mixed"] = plan["solution"][:-2].reshape(plan["mixed_shape"])

    def __setstate__(self, state) -> None:
        self.__dict__.update(state)
        self._make_views()

    def _gather_plan(self, n: int):
        """Index maps of the shared-passive evaluation (see :meth:`_shared_evaluation`).

        Every matrix it needs is gathered in one ``take`` from the frame rows ``X``
        (rows, 2, n, nv), written by the kinematics into a buffer with one trailing
        zero, and the samples' ``[P | Ṗ]`` in one ``take`` from the mixed solution.
        """
        na, nv, K, m, task = self.na, self.nv, self.K, self.m, self.task_dim
        ia, ip, n_p = self.ia, self.ip, self.ip.size
        rows = self._D.shape[0]
        size = rows * 2 * n * nv
        X = np.arange(size).reshape(rows, 2, n, nv)
        zero = size  # the trailing zero of the buffer
        A = X[self._closure_rows]  # (m, 2, n, nv) indices of A and Ȧ
        J = X[self._task_rows_in_x]  # (task, 2, n, nv)
        # [[A_p, 0], [Ȧ_p, A_p]] of the first model, and [A_a; Ȧ_a] of every model
        block = np.full((2 * m, 2 * n_p), zero)
        block[:m, :n_p] = A[:, 0, 0][:, ip]
        block[m:, :n_p] = A[:, 1, 0][:, ip]
        block[m:, n_p:] = A[:, 0, 0][:, ip]
        rhs = A[:, :, :, ia].transpose(1, 0, 2, 3).reshape(2 * m, n * na)
        # the solution Z = −[P_p; Ṗ_p] (2 n_p, n na), mixed: W = Z (−mix ⊗ I) (2 n_p, K na)
        mix = -np.kron(self.mix.T, np.eye(na))
        solution = np.zeros(2 * n_p * K * na + 2)
        solution[-1] = 1.0
        W = np.arange(2 * n_p * K * na).reshape(2, n_p, K, na)
        dependency = np.full((K, nv, 2 * na), solution.size - 2)  # the zero
        dependency[:, ia, np.arange(na)] = solution.size - 1  # the one
        dependency[:, ip, :na] = W[0].transpose(1, 0, 2)
        dependency[:, ip, na:] = W[1].transpose(1, 0, 2)
        frame_buffer = np.zeros(size + 1)
        # frame_rows and mixed, views of frame_buffer and solution, are made by _make_views
        plan = {"frame_buffer": frame_buffer, "frame_rows_shape": (rows, size // rows),
                "block": block, "rhs": rhs, "mix": mix, "solution": solution,
                "mixed_shape": (2 * n_p, K * na), "dependency": dependency}
        if task:
            # [J_T; J̇_T] = [Jx_a; J̇x_a] − [[Jx_p, 0], [J̇x_p, Jx_p]] Z, model by model
            task_block = np.full((n, 2 * task, 2 * n_p), zero)
            task_block[:, :task, :n_p] = J[:, 0][..., ip].transpose(1, 0, 2)
            task_block[:, task:, :n_p] = J[:, 1][..., ip].transpose(1, 0, 2)
            task_block[:, task:, n_p:] = J[:, 0][..., ip].transpose(1, 0, 2)
            plan["task_block"] = task_block
            plan["task_active"] = J[..., ia].transpose(2, 1, 0, 3).reshape(n, 2 * task, na)
        return plan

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
        if self._gathers is None:
            X = self._D.dot(columns).reshape(-1, 2, n, self.nv)
        else:
            out = self._gathers["frame_rows"]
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

    def _rows(self, q, v):
        """``(A, Jx)``, each (rows, 2, n, nv), from :meth:`_frame_rows`."""
        X = self._frame_rows(q, v)
        return X[self._closure_rows], X[self._task_rows_in_x]

    def evaluate(self, q, v):
        """``[P | Ṗ]`` of every sample (K, nv, 2 n_active) and the task-Jacobian bases.

        Returns:
            ``(dependency, bases)``; ``bases`` stacks ``[J_i, J̇_i]`` for i = 0 … k
            (k+1, 2, task_dim, n_active), None without an end-effector. Arrays are
            fresh.
        """
        if self.shared_passive:
            return self._shared_evaluation(self._frame_rows(q, v))
        A, Jx = self._rows(q, v)
        na, n, K = self.na, len(self.anchors), self.K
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
        plan = self._gathers
        flat = plan["frame_buffer"]  # X and a trailing zero
        block, rhs = flat[plan["block"]], flat[plan["rhs"]]
        Z = solve(block, rhs)
        if Z is None:  # a singular A_p: the least-squares solution, as pinv would give
            Z = np.linalg.lstsq(block, rhs, rcond=None)[0]
        np.dot(Z, plan["mix"], out=plan["mixed"])
        dependency = plan["solution"][plan["dependency"]]
        if not self.task_dim:
            return dependency, None
        n = len(self.anchors)
        Zn = Z.reshape(Z.shape[0], n, self.na).transpose(1, 0, 2)  # (n, 2 n_p, na)
        jacobians = flat[plan["task_active"]] - flat[plan["task_block"]] @ Zn  # (n, 2 task, na): [J_T; J̇_T]
        return dependency, self.basis_map.dot(jacobians.reshape(n, -1)).reshape(-1, 2, self.task_dim, self.na)

    def _batched_dependency(self, A):
        """``[P | Ṗ]`` (K, nv, 2 na) from the rows (m, 2, K, nv) of every sample, one
        ``A_p⁻¹`` per sample."""
        na, ia, ip = self.na, self.ia, self.ip
        dependency = self._dependency.copy()  # (K, nv, 2 na)
        rows = A.transpose(1, 2, 0, 3)  # (2, K, m, nv)
        Ap = rows[0][:, :, ip]
        N = -(np.linalg.inv(Ap) if self.square else np.linalg.pinv(Ap))
        dependency[:, ip, :na] = N @ rows[0][:, :, ia]
        dependency[:, ip, na:] = N @ (rows[1] @ dependency[:, :, :na])
        return dependency

    def regressor(self, q, v, dependency, w, w_dot) -> np.ndarray:
        """Base-parameter regressor ``Σ_s P_sᵀ Y_SL,s G_s`` (n_active, r), row by row
        with each row's ``G_s`` when the rows have their own."""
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
        """Slotine–Li tree regressors of every sample model (K, nv, 10 n_bodies) of
        the regressor tree (:meth:`_prune_tree`), in a buffer that the next call
        overwrites.

        Polarization with a gravity-free twin of each model:
        ``Y(q, (v + w_r)/2, a_r) − Y₀(q, (v − w_r)/2, 0) = M a_r + C(q, v) w_r + g``.
        """
        regressor, zero = pin.computeJointTorqueRegressor, self._zero
        for (model, data), (twin, twin_data), first, second, a, out in zip(
                self._samples, self._twins, half_v + half_w_r, half_v - half_w_r, a_r, self._Y_rows, strict=True):
            np.subtract(regressor(model, data, q, first, a), regressor(twin, twin_data, q, second, zero), out=out)
        return self._Y

"""The constant maps of :class:`~parallel_adaptive.identification.sample_batch.SampleBatch`.

Built once per batch from the robot's structure and the evaluated models, they turn
the per-step work into a few array operations:

* :func:`row_map`: which frames to fetch, and the constant matrix ``D`` from their
  Jacobians to the closure rows ``A`` and the end-effector rows;
* :func:`fetch_plan`: which evaluated model fetches which frame (a frame that a
  model's lengths do not move is read from the first model's), and the gather
  from the fetched Jacobians to the frame rows of every model;
* :func:`shared_passive_maps`: the index maps of the evaluation with one ``A_p``
  for all anchors (the shared-passive mode of :class:`~parallel_adaptive.identification.sample_batch.SampleBatch`);
* :func:`regressor_trees`: the trees of the torque-regressor calls, without the
  joints that support no used body.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..model.closed_loop import ClosedLoopModel, FrameSlots


def skew_rows() -> np.ndarray:
    """E (3, 9) with ``(ω @ E).reshape(3, 3) = [ω]×``."""
    return np.array([pin.skew(axis).ravel() for axis in np.eye(3)])


def same_chain(reference: pin.Model, model: pin.Model, frame: int) -> bool:
    """Whether ``frame`` sits in ``model`` where it does in ``reference``.

    That is the same placement of the frame and of every joint that supports it,
    so the same kinematics at any q.
    """
    placement = model.frames[frame].placement
    if not np.array_equal(placement.homogeneous, reference.frames[frame].placement.homogeneous):
        return False
    return all(np.array_equal(model.jointPlacements[j].homogeneous, reference.jointPlacements[j].homogeneous)
               for j in model.supports[model.frames[frame].parentJoint])


@dataclass(frozen=True, eq=False)
class RowMap:
    """Frames to fetch and the constant map from their Jacobians to the rows.

    Attributes:
        frames: Frame ids, in the order of their slots.
        D: (rows, 6 · frames) from the stacked frame Jacobians to the frame rows
            ``X``: translation differences, angular differences, end-effector rows.
        n_translation: Translation rows of the closures.
        n_rotation: Angular-difference rows (3 per closure with rotation rows).
        pairs: The two frames' slots of each closure with rotation rows.
        rotation_rows: The constrained rotation rows among the angular differences.
        world_rotation_rows: Every rotation closure fixes all three rotations, so
            its rows can be taken as ``ω₁ − ω₂`` (world frame, rates ``ω̇₁ − ω̇₂``).
            ``P`` and ``Ṗ`` depend only on the null space of ``A``, and
            ``Ṗ_p = −A_p⁻¹ Ȧ P`` is unchanged when ``A`` becomes ``T A`` with an
            invertible ``T(q)``: ``(T A)˙ P = T Ȧ P`` since ``A P = 0``.
        closure_rows: The rows of ``A`` in ``X`` (a slice when in order).
        task_rows: The end-effector rows in ``X``.
    """

    frames: tuple[int, ...]
    D: np.ndarray
    n_translation: int
    n_rotation: int
    pairs: tuple[tuple[int, int], ...]
    rotation_rows: np.ndarray
    world_rotation_rows: bool
    closure_rows: slice | np.ndarray
    task_rows: slice


def row_map(robot: ClosedLoopModel) -> RowMap:
    """The :class:`RowMap` of a robot's closures and end-effector."""
    slot = FrameSlots()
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
    ee = robot.ee_frame_id
    task_rows = list(robot.task_rows) if ee is not None else []
    ee_slot = slot(ee) if ee is not None else None
    n_rotation = 3 * len(pairs)
    D = np.zeros((n_translation + n_rotation + len(task_rows), 6 * len(slot.frames)))
    for i, (s1, s2, r) in enumerate(translation):
        D[i, 6 * s1 + r] += 1.0
        D[i, 6 * s2 + r] -= 1.0
    for c, (s1, s2) in enumerate(pairs):
        for r in range(3):
            D[n_translation + 3 * c + r, 6 * s1 + 3 + r] += 1.0
            D[n_translation + 3 * c + r, 6 * s2 + 3 + r] -= 1.0
    for i, r in enumerate(task_rows):
        D[n_translation + n_rotation + i, 6 * ee_slot + r] = 1.0
    m = n_translation + len(rotation_rows)
    return RowMap(
        frames=tuple(slot.frames), D=D, n_translation=n_translation, n_rotation=n_rotation, pairs=tuple(pairs),
        rotation_rows=np.array(rotation_rows, dtype=int),
        world_rotation_rows=bool(pairs) and all(
            tuple(c.rotation_rows) == (0, 1, 2) for c in robot.closures if c.rotation_rows),
        closure_rows=slice(0, m) if order == list(range(m)) else np.array(order, dtype=int),
        task_rows=slice(n_translation + n_rotation, None),
    )


@dataclass(frozen=True, eq=False)
class FetchPlan:
    """Which evaluated model fetches which frame, and where the rows are read.

    Attributes:
        fetch: Per evaluated model, ``(slot, frame)`` of the frames it fetches (a
            slot holds the Jacobian, the next one its time variation).
        slots: Number of fetched Jacobians and time variations.
        frame_gather: (frames · 6, 2 · models · nv) indices into the fetched
            Jacobians, raveled: the rows of every frame against every model.
        r2_sources: ``(model, frame)`` holding ``R₂`` of each rotation closure, per
            evaluated model.
        r2_slots: The second frame's slot of each rotation closure.
    """

    fetch: tuple[tuple[tuple[int, int], ...], ...]
    slots: int
    frame_gather: np.ndarray
    r2_sources: tuple[tuple[int, int], ...]
    r2_slots: tuple[int, ...]


def fetch_plan(rows: RowMap, models: Sequence[pin.Model], nv: int) -> FetchPlan:
    """The frames each evaluated model fetches: all for the first, for the others those their lengths move.

    A frame is moved when it is not on the same chain as in the first model
    (:func:`same_chain`).

    Args:
        rows: The frames to fetch and their rows.
        models: The evaluated models (same structure, different lengths).
        nv: Size of their velocity vectors.
    """
    first = models[0]
    n, F = len(models), len(rows.frames)
    fetch = []
    owner = np.zeros((n, F), dtype=int)  # which model's data holds the frame
    source = np.zeros((n, F), dtype=int)  # its slot in the list of fetched Jacobians
    slots = 0
    for a, model in enumerate(models):
        fetched = []
        for f, frame in enumerate(rows.frames):
            if a and same_chain(first, model, frame):
                source[a, f], owner[a, f] = source[0, f], 0
            else:
                fetched.append((slots, frame))
                source[a, f], owner[a, f] = slots, a
                slots += 2  # the Jacobian, then its time variation
        fetch.append(tuple(fetched))
    # one gather from the fetched (slots, 6, nv) to the frame rows' (F·6, 2·n·nv) layout
    f, row, t, a, col = np.ix_(range(F), range(6), range(2), range(n), range(nv))
    frame_gather = (((source[a, f] + t) * 6 + row) * nv + col).reshape(F * 6, -1)
    r2_sources = tuple((int(owner[a, s2]), rows.frames[s2]) for a in range(n) for _, s2 in rows.pairs)
    return FetchPlan(tuple(fetch), slots, frame_gather, r2_sources, tuple(s2 for _, s2 in rows.pairs))


@dataclass(frozen=True, eq=False)
class SharedPassiveMaps:
    """Index maps of the shared-passive evaluation.

    Every matrix it needs is gathered in one ``take`` from the frame rows ``X``
    (rows, 2, n, nv), written by the kinematics into a buffer of ``frame_size``
    entries and one trailing zero, and the samples' ``[P | Ṗ]`` in one ``take``
    from the mixed solution (``solution_size`` entries, then a zero and a one).

    Attributes:
        frame_size: Entries of ``X``.
        block: Indices of ``[[A_p, 0], [Ȧ_p, A_p]]`` of the first model.
        rhs: Indices of ``[A_a; Ȧ_a]`` of every model, side by side.
        mix: ``−(mix ⊗ I)``: from ``Z = −[P_p; Ṗ_p]`` of the models to the samples'.
        solution_size: Entries of the mixed solution ``W`` (2 n_p, K na).
        dependency: Indices of the samples' ``[P | Ṗ]`` in the solution buffer.
        task_block: Indices of ``[[Jx_p, 0], [J̇x_p, Jx_p]]`` per model, or None.
        task_active: Indices of ``[Jx_a; J̇x_a]`` per model, or None.
    """

    frame_size: int
    block: np.ndarray
    rhs: np.ndarray
    mix: np.ndarray
    solution_size: int
    dependency: np.ndarray
    task_block: np.ndarray | None
    task_active: np.ndarray | None


def shared_passive_maps(rows: RowMap, n: int, mix: np.ndarray, ia: np.ndarray, ip: np.ndarray, nv: int,
                        task_dim: int) -> SharedPassiveMaps:
    """The :class:`SharedPassiveMaps` of ``n`` evaluated models mixed by ``mix`` (K, n)."""
    na, n_p, K = ia.size, ip.size, mix.shape[0]
    n_rows = rows.D.shape[0]
    size = n_rows * 2 * n * nv
    X = np.arange(size).reshape(n_rows, 2, n, nv)
    zero = size  # the trailing zero of the buffer
    A = X[rows.closure_rows]  # (m, 2, n, nv) indices of A and Ȧ
    m = A.shape[0]
    J = X[rows.task_rows]  # (task, 2, n, nv)
    block = np.full((2 * m, 2 * n_p), zero)
    block[:m, :n_p] = A[:, 0, 0][:, ip]
    block[m:, :n_p] = A[:, 1, 0][:, ip]
    block[m:, n_p:] = A[:, 0, 0][:, ip]
    rhs = A[:, :, :, ia].transpose(1, 0, 2, 3).reshape(2 * m, n * na)
    # the solution Z = −[P_p; Ṗ_p] (2 n_p, n na), mixed: W = Z (−mix ⊗ I) (2 n_p, K na)
    solution_size = 2 * n_p * K * na
    W = np.arange(solution_size).reshape(2, n_p, K, na)
    dependency = np.full((K, nv, 2 * na), solution_size)  # the zero
    dependency[:, ia, np.arange(na)] = solution_size + 1  # the one
    dependency[:, ip, :na] = W[0].transpose(1, 0, 2)
    dependency[:, ip, na:] = W[1].transpose(1, 0, 2)
    task_block = task_active = None
    if task_dim:
        # [J_T; J̇_T] = [Jx_a; J̇x_a] − [[Jx_p, 0], [J̇x_p, Jx_p]] Z, model by model
        task = task_dim
        task_block = np.full((n, 2 * task, 2 * n_p), zero)
        task_block[:, :task, :n_p] = J[:, 0][..., ip].transpose(1, 0, 2)
        task_block[:, task:, :n_p] = J[:, 1][..., ip].transpose(1, 0, 2)
        task_block[:, task:, n_p:] = J[:, 0][..., ip].transpose(1, 0, 2)
        task_active = J[..., ia].transpose(2, 1, 0, 3).reshape(n, 2 * task, na)
    return SharedPassiveMaps(size, block, rhs, -np.kron(mix.T, np.eye(na)), solution_size, dependency,
                             task_block, task_active)


def regressor_trees(models: Sequence[pin.Model], used: np.ndarray) -> tuple[
        list[pin.Model] | None, tuple[np.ndarray, np.ndarray] | None, np.ndarray]:
    """Leave out of the torque-regressor calls the joints that support no used body.

    A body's regressor columns are non-zero only in the rows of the joints that
    support it, and depend only on their motion. So when no used column belongs to
    a joint's body or to a body below it (a massless end link, a cross of a
    universal joint whose parameters the base does not keep), the calls are made on
    a model with those joints locked (``pin.buildReducedModel``): fewer joints,
    the same used columns.

    Args:
        models: The sample models (same structure).
        used: The tree-regressor columns used (10 per body, in joint order).

    Returns:
        ``(reduced, kept, used)``: the smaller trees of ``models`` (None when every
        joint is needed, or no column used at all), ``(q indices, v indices)`` of
        their joints in the full model's vectors (None with the full trees), and
        the used columns in the smaller tree's numbering.
    """
    model = models[0]
    bodies = {int(c) // 10 + 1 for c in used}
    needed = sorted({int(j) for b in bodies for j in model.supports[b]} - {0})
    locked = [j for j in range(1, model.njoints) if j not in set(needed)]
    if not locked or not needed:
        return None, None, used
    reduced = [pin.buildReducedModel(full, locked, pin.neutral(full)) for full in models]
    kept_q = np.concatenate([np.arange(model.idx_qs[j], model.idx_qs[j] + model.nqs[j]) for j in needed])
    kept_v = np.concatenate([np.arange(model.idx_vs[j], model.idx_vs[j] + model.nvs[j]) for j in needed])
    position = {j: i for i, j in enumerate(needed)}  # body j's block in the smaller tree
    return reduced, (kept_q, kept_v), np.array([10 * position[int(c) // 10 + 1] + int(c) % 10 for c in used])

"""Idle motions: what the closures allow with the actuators still, and that moves nothing that matters.

With the actuators held, the closures leave the motions ``K = null([A; S_a])``
(``S_a`` selects the actuated velocities). A well-actuated mechanism has none. An
*idle* motion is one of them that moves neither the end-effector (its 6-D twist) nor
the origin of any joint: the spin of a rod between two ball joints (or two revolute
triples) about the line through their centres, or two welded bodies turning
together about a common hinge axis. A motion of ``K`` that moves one of those is a
genuine lack of actuation. (A passive joint that carries no closure frame and no
end-effector, which would pass this test, is refused before:
:func:`dangling_joints`.)

Idle motions are *locked*: for each, one passive velocity coordinate is removed from
the passive set and held (its rate is zero, its value that of the configuration it
starts from). The coordinates are chosen by column-pivoted QR of the idle basis, so
that the locked coordinates pin every idle motion down and the other passive
coordinates still close the loops. Locking is an ideal constraint: it does no work,
so energy is conserved, and where the idle motion carries no inertia (a thin rod's
spin) it changes nothing of the dynamics. ``docs/kinematics.md`` ("Idle motions")
has the details.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg
import scipy.spatial

from ..model.closed_loop import LWA, ClosedLoopData, ClosedLoopModel
from . import state as ks

#: A motion of K is idle when it moves the end-effector and every joint origin by less
#: than this fraction of the robot's size per unit rate (joint rates normalized). Exact
#: idle motions score about 1e-15; a rod whose axis misses a ball centre by a CAD
#: export's error (about 1e-3) is still idle; a missing actuator scores 0.1 to 1.
IDLE_TOLERANCE = 1e-2


@dataclass(frozen=True)
class MotionSplit:
    """The motions left with the actuators still, at one configuration.

    Attributes:
        idle: Orthonormal basis (nv, n_idle) of the idle motions.
        free: Orthonormal basis (nv, n_free) of the others, which a missing
            actuator should drive.
    """

    idle: np.ndarray
    free: np.ndarray


def _null_space(matrix: np.ndarray, nv: int) -> np.ndarray:
    """Orthonormal basis of the null space (singular values below ``1e-9 × max(1, σ_max)``)."""
    if not matrix.shape[0]:
        return np.eye(nv)
    _, s, vt = np.linalg.svd(matrix)
    rank = int(np.sum(s > 1e-9 * max(1.0, s[0])))
    return vt[rank:].T.copy()


def robot_size(model: ClosedLoopModel, data: ClosedLoopData) -> float:
    """The largest distance [m] between two joint origins at the placements of the last pass (≥ 1 mm)."""
    origins = np.array([data.pin.oMi[j].translation for j in range(model.tree.njoints)])
    return max(1e-3, float(np.max(scipy.spatial.distance.pdist(origins)))) if len(origins) > 1 else 1.0


def split_motions(model: ClosedLoopModel, data: ClosedLoopData, q: np.ndarray,
                  tolerance: float = IDLE_TOLERANCE, hold_locked: bool = True) -> MotionSplit:
    """The idle and the free motions of the mechanism at ``q`` (assembled).

    Args:
        model: The mechanism.
        data: Its data.
        q: An assembled configuration (nq,).
        tolerance: See :data:`IDLE_TOLERANCE`.
        hold_locked: Hold the locked coordinates with the actuators (the motions
            still to lock); False: the idle motions that the locks hold.
    """
    nv = model.nv
    A = ks.compute_constraint_jacobian(model, data, q)
    held = np.concatenate([model.idx_v_active, model.idx_v_locked]) if hold_locked else model.idx_v_active
    S = np.zeros((held.size, nv))
    S[np.arange(held.size), held] = 1.0
    K = _null_space(np.vstack([A, S]), nv)
    if not K.shape[1]:
        return MotionSplit(K, K)
    tree, pdata = model.tree, data.pin
    pin.framesForwardKinematics(tree, pdata, q)  # the Jacobians are those of the pass above
    size = robot_size(model, data)
    rows = [pin.getJointJacobian(tree, pdata, j, LWA)[:3] / size for j in range(1, tree.njoints)]
    if model.has_task:
        J = pin.getFrameJacobian(tree, pdata, model.ee_frame_id, LWA)
        rows += [J[:3] / size, J[3:]]
    G = np.vstack(rows).dot(K) if rows else np.zeros((0, K.shape[1]))
    if not G.shape[0]:
        return MotionSplit(K, K[:, :0])
    _, s, vt = np.linalg.svd(G)
    s = np.concatenate([s, np.zeros(K.shape[1] - s.size)])
    moving = int(np.sum(s > tolerance))
    return MotionSplit(idle=K.dot(vt[moving:].T), free=K.dot(vt[:moving].T))


def _actuator_coupling(model: ClosedLoopModel, A: np.ndarray) -> np.ndarray:
    """``C = (I − A_p A_p⁺) A_d``: the constraints ``C v_a = 0`` the closures put on the actuated rates."""
    Ap = A.take(model.idx_v_passive, axis=1)
    Ad = A.take(model.idx_v_active, axis=1)
    return Ad - Ap.dot(np.linalg.lstsq(Ap, Ad, rcond=None)[0]) if Ap.size else Ad


def coupled_actuators(model: ClosedLoopModel, A: np.ndarray) -> list[str]:
    """Actuated joints that the closures couple: those in the constraint ``(I − A_p A_p⁺) A_d v_a = 0``.

    With the passive coordinates free, the closures leave the actuated rates that
    satisfy it; a non-zero column names a joint that cannot move on its own.
    """
    C = _actuator_coupling(model, A)
    scale = max(1.0, float(np.abs(A).max(initial=0.0)))
    return [name for name, column in zip(_active_names(model), C.T, strict=True)
            if np.abs(column).max() > 1e-9 * scale]


def redundant_choice(model: ClosedLoopModel, A: np.ndarray) -> list[str]:
    """Actuated joints that the others determine, as many as the closures' constraints on them.

    The columns that pivoted QR of ``C`` (:func:`coupled_actuators`) picks first: ``C``
    restricted to them is invertible, so their rates follow from the others'. Listed
    as ``redundant``, they leave the others independent.
    """
    C = _actuator_coupling(model, A)
    scale = max(1.0, float(np.abs(A).max(initial=0.0)))
    _, r, pivots = scipy.linalg.qr(C, pivoting=True, mode="economic")
    rank = int(np.sum(np.abs(np.diag(r)) > 1e-9 * scale)) if r.size else 0
    names = _active_names(model)
    return [names[i] for i in sorted(pivots[:rank].tolist())]


def _active_names(model: ClosedLoopModel) -> list[str]:
    tree = model.tree
    by_v = {tree.joints[j].idx_v: tree.names[j] for j in range(1, tree.njoints) if tree.joints[j].nv}
    return [by_v[int(i)] for i in model.idx_v_active]


def dangling_joints(model: ClosedLoopModel) -> list[str]:
    """Passive joints that carry no closure frame and no end-effector: nothing determines them."""
    tree = model.tree
    ends = {tree.frames[f].parentJoint for c in model.closures for f in c.frame_ids}
    if model.has_task:
        ends.add(tree.frames[model.ee_frame_id].parentJoint)
    passive = set(model.idx_v_passive.tolist())
    return [tree.names[j] for j in range(1, tree.njoints)
            if tree.joints[j].nv and tree.joints[j].idx_v in passive and not ends & set(tree.subtrees[j])]


def choose_locked(model: ClosedLoopModel, idle: np.ndarray) -> np.ndarray:
    """Passive velocity indices to lock, one per idle motion (pivoted QR of the idle basis).

    Each idle motion moves passive coordinates only (the actuators are still); the
    coordinates chosen are those whose rows of the basis are the best conditioned.
    """
    passive = model.idx_v_passive
    _, _, pivots = scipy.linalg.qr(idle[passive].T, pivoting=True, mode="economic")
    return np.sort(passive[pivots[: idle.shape[1]]])


def velocity_indices(tree: pin.Model, joints: list[str]) -> np.ndarray:
    """The velocity indices of the named joints, in order."""
    indices = []
    for name in joints:
        joint = tree.joints[tree.getJointId(name)]
        indices.extend(range(joint.idx_v, joint.idx_v + joint.nv))
    return np.array(indices, dtype=int)


def coordinate_names(tree: pin.Model, indices: np.ndarray) -> list[str]:
    """Names of velocity coordinates: the joint's name, with ``[k]`` for a joint of several."""
    names = []
    for index in indices:
        joint = next(j for j in range(1, tree.njoints)
                     if tree.joints[j].idx_v <= index < tree.joints[j].idx_v + tree.joints[j].nv)
        nv = tree.joints[joint].nv
        names.append(tree.names[joint] + (f"[{index - tree.joints[joint].idx_v}]" if nv > 1 else ""))
    return names


def moving_joints(tree: pin.Model, motions: np.ndarray, threshold: float = 1e-6) -> list[str]:
    """Names of the joints that the motions (nv, k) move, in Pinocchio order."""
    weight = np.abs(motions).max(axis=1) if motions.size else np.zeros(tree.nv)
    return [tree.names[j] for j in range(1, tree.njoints)
            if tree.joints[j].nv and weight[tree.joints[j].idx_v:tree.joints[j].idx_v + tree.joints[j].nv].max()
            > threshold]

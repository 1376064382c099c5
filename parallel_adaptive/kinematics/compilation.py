"""A description's names resolved on its Pinocchio tree: joints, closures, end-effector.

:class:`~parallel_adaptive.kinematics.robot.ParallelRobot` checks that every
actuated joint exists and has one coordinate and sorts the joints into actuated,
active and passive ones with the indices of their coordinates (:func:`joint_layout`),
compiles each :class:`~parallel_adaptive.description.specs.ClosureSpec` to a
:class:`~parallel_adaptive.model.closed_loop.Closure` (frame ids and rows) after
checking that it joins two different bodies (a loop may close onto an ancestor
body: the rows are the same difference of frame Jacobians), and finds the
end-effector frame (:func:`end_effector_frame`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..description.specs import ClosureSpec, RobotDescription
from ..description.urdf_checks import find_frame
from ..exceptions import DescriptionError, NameNotFoundError
from ..model.closed_loop import Closure
from ..model.units import Units, joint_kind

_ROW_INDEX = {"tx": 0, "ty": 1, "tz": 2, "rx": 3, "ry": 4, "rz": 5}


def check_actuated_joints(model: pin.Model, description: RobotDescription, joint_names: list[str]) -> None:
    """Every actuated joint exists and has one coordinate (revolute or prismatic).

    Args:
        model: The Pinocchio tree.
        description: The sidecar's content (its ``actuated`` joints).
        joint_names: Names of the tree's joints, for messages.

    Raises:
        NameNotFoundError: An actuated joint does not exist.
        DescriptionError: An actuated joint has more than one coordinate.
    """
    where = description.path.name
    for name in description.actuated:
        if not model.existJointName(name):
            raise NameNotFoundError("joint", name, joint_names, where)
        joint = model.joints[model.getJointId(name)]
        if joint.nv != 1 or joint.nq != 1:
            raise DescriptionError(
                description.path,
                f'actuated joint "{name}" has nq = {joint.nq}, nv = {joint.nv}; actuated joints must be '
                "revolute or prismatic, with one coordinate (nq = nv = 1; a continuous joint has nq = 2)",
                "actuated",
            )


def compile_closure(model: pin.Model, spec: ClosureSpec, path: Path) -> Closure:
    """A closure's frame ids and rows on the tree.

    Args:
        model: The Pinocchio tree.
        spec: The closure read from the sidecar.
        path: The sidecar, for messages.

    Raises:
        NameNotFoundError: A frame does not exist.
        DescriptionError: The two frames are on one body.
    """
    where = f"{path.name}, closure '{spec.name}'"
    ids = []
    for name in spec.frames:
        if not model.existFrame(name):
            raise NameNotFoundError("frame", name, [f.name for f in model.frames], where)
        ids.append(find_frame(model, name))
    j1, j2 = (model.frames[i].parentJoint for i in ids)
    if j1 == j2:
        raise DescriptionError(
            path,
            f"closure '{spec.name}' joins frames '{spec.frames[0]}' and '{spec.frames[1]}' of the same body "
            f"(both move with joint '{model.names[j1]}'), whose placement cannot change; a closure joins frames "
            "of two different bodies",
            "closures",
        )
    rows = [_ROW_INDEX[r] for r in spec.rows]
    return Closure(
        name=spec.name,
        frames=tuple(spec.frames),
        frame_ids=tuple(ids),
        translation_rows=tuple(r for r in rows if r < 3),
        rotation_rows=tuple(r - 3 for r in rows if r >= 3),
        kind=spec.kind,
        axis=spec.axis,
    )


@dataclass(frozen=True, eq=False)
class JointLayout:
    """Which joints of a tree are actuated, active and passive, and the indices of their coordinates.

    Attributes:
        actuated_joints: Every actuated joint, in the sidecar's order: the order of the torques.
        redundant_joints: The actuated joints the closures determine from the others
            (redundant actuation).
        active_joints: The other actuated joints, in the sidecar's order: the independent coordinates.
        passive_joints: The non-active joints with degrees of freedom, in Pinocchio order.
        idx_q_active: Configuration indices of the active joints (n_active,).
        idx_v_active: Their velocity indices (n_active,).
        idx_q_actuated: Configuration indices of the actuated joints, ordered as ``actuated_joints``.
        idx_v_actuated: Their velocity indices.
        idx_v_passive: Velocity indices of the passive degrees of freedom, in Pinocchio
            order, less the locked ones.
        units: Units of the task coordinates and of the actuators.
    """

    actuated_joints: tuple[str, ...]
    redundant_joints: tuple[str, ...]
    active_joints: tuple[str, ...]
    passive_joints: tuple[str, ...]
    idx_q_active: np.ndarray
    idx_v_active: np.ndarray
    idx_q_actuated: np.ndarray
    idx_v_actuated: np.ndarray
    idx_v_passive: np.ndarray
    units: Units


def joint_layout(model: pin.Model, description: RobotDescription, locked: np.ndarray) -> JointLayout:
    """The actuated, active and passive joints of the tree, checked, and their coordinates' indices.

    Args:
        model: The Pinocchio tree.
        description: The sidecar's content (its ``actuated``, ``redundant`` and ``task``).
        locked: Velocity indices held still (the locked idle motions): not passive.

    Raises:
        NameNotFoundError: An actuated joint does not exist.
        DescriptionError: An actuated joint has more than one coordinate.
    """
    joint_names = [model.names[j] for j in range(1, model.njoints)]
    check_actuated_joints(model, description, joint_names)
    actuated = tuple(description.actuated)
    redundant = tuple(description.redundant)
    active = tuple(n for n in actuated if n not in redundant)
    joints = {n: model.joints[model.getJointId(n)] for n in joint_names}
    passive_joints = tuple(n for n in joint_names if n not in active and joints[n].nv > 0)
    passive = []
    for n in passive_joints:
        passive.extend(range(joints[n].idx_v, joints[n].idx_v + joints[n].nv))
    held = set(locked.tolist())
    return JointLayout(
        actuated_joints=actuated, redundant_joints=redundant, active_joints=active, passive_joints=passive_joints,
        idx_q_active=np.array([joints[n].idx_q for n in active], dtype=int),
        idx_v_active=np.array([joints[n].idx_v for n in active], dtype=int),
        idx_q_actuated=np.array([joints[n].idx_q for n in actuated], dtype=int),
        idx_v_actuated=np.array([joints[n].idx_v for n in actuated], dtype=int),
        idx_v_passive=np.array([i for i in passive if i not in held], dtype=int),
        units=Units.of(description.task, actuated, [joint_kind(joints[n].shortname()) for n in actuated]),
    )


def end_effector_frame(model: pin.Model, description: RobotDescription) -> int | None:
    """The frame id of the sidecar's end-effector, or None without one.

    Raises:
        NameNotFoundError: The frame does not exist.
    """
    if description.end_effector is None:
        return None
    if not model.existFrame(description.end_effector):
        raise NameNotFoundError("frame", description.end_effector, [f.name for f in model.frames],
                                description.path.name)
    return find_frame(model, description.end_effector)

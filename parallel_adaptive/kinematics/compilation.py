"""A description's names resolved on its Pinocchio tree: actuated joints and closures.

:class:`~parallel_adaptive.kinematics.robot.ParallelRobot` checks that every
actuated joint exists and has one coordinate, and compiles each
:class:`~parallel_adaptive.description.specs.ClosureSpec` to a
:class:`~parallel_adaptive.model.closed_loop.Closure` (frame ids and rows) after
checking that it joins two different bodies (a loop may close onto an ancestor
body: the rows are the same difference of frame Jacobians).
"""

from __future__ import annotations

from pathlib import Path

import pinocchio as pin

from ..description.specs import ClosureSpec, RobotDescription
from ..description.urdf_checks import find_frame
from ..exceptions import DescriptionError, NameNotFoundError
from ..model.closed_loop import Closure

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

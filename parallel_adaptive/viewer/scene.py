"""What the viewer draws: a robot's shapes, each fixed to the joint that carries it.

Pure functions of a :class:`~parallel_adaptive.ParallelRobot`, with no server and no
meshcat: :func:`robot_parts` lists the shapes (the URDF's visuals from
:mod:`~parallel_adaptive.viewer.visuals`, whose meshes are confined to the robot's
folder), :func:`up_rotation` and :func:`view_direction` say how to look at them.
:mod:`parallel_adaptive.viewer.viewer` sends them to the browser.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .. import validation as kin
from ..description.urdf_checks import find_frame
from .visuals import EXAMPLE_ROBOT_DATA, resolve_mesh, urdf_visuals

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot

__all__ = [
    "ACTIVE_JOINT_COLOR",
    "CLOSURE_COLOR",
    "END_EFFECTOR_COLOR",
    "EXAMPLE_ROBOT_DATA",
    "JOINT_COLOR",
    "ROD_COLOR",
    "Part",
    "grid_cell",
    "points_of_interest",
    "resolve_mesh",
    "robot_parts",
    "robot_size",
    "translation",
    "up_rotation",
    "view_direction",
]

#: Colours, 0xRRGGBB.
ROD_COLOR = 0x3C6FC4
JOINT_COLOR = 0xE07020
ACTIVE_JOINT_COLOR = 0x303030
CLOSURE_COLOR = 0x2CA02C
END_EFFECTOR_COLOR = 0xD62728


@dataclass(frozen=True)
class Part:
    """One drawable shape, fixed to a joint.

    Attributes:
        name: Scene name, unique within the joint.
        joint: Index of the joint that carries it (0: the fixed base).
        placement: 4x4 pose of the shape in the joint frame; a cylinder's axis is local z.
        shape: "sphere", "cylinder", "box" or "mesh".
        size: Radius [m] (sphere), (length, radius) [m] (cylinder), side lengths [m]
            (box), scale (mesh).
        color: 0xRRGGBB.
        opacity: 1 for opaque.
        mesh: Mesh file path ("mesh" only).
    """

    name: str
    joint: int
    placement: np.ndarray
    shape: str
    size: tuple[float, ...]
    color: int
    opacity: float = 1.0
    mesh: str | None = None


def _rgb(rgba: Sequence[float] | np.ndarray) -> int:
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) + (g << 8) + b


def _segment(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Pose of a cylinder (axis local z) from start to end."""
    axis = end - start
    rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis / np.linalg.norm(axis)).matrix()
    return pin.SE3(rotation, 0.5 * (start + end)).homogeneous


def translation(point: ArrayLike) -> np.ndarray:
    """4x4 homogeneous transform of a pure translation.

    Args:
        point: The translation (3,) [m].
    """
    T = np.eye(4)
    T[:3, 3] = point
    return T


def points_of_interest(robot: ParallelRobot, data: pin.Data) -> np.ndarray:
    """World positions of every joint and frame at the configuration in ``data`` (n, 3).

    Args:
        robot: The robot (its tree, ``robot.model``).
        data: A data of ``robot.model`` after ``pin.forwardKinematics``; its frame
            placements are updated here.

    Returns:
        The joints' origins (the universe's first), then the frames' [m], shape
        (njoints + nframes, 3).
    """
    pin.updateFramePlacements(robot.model, data)
    points = [data.oMi[j].translation for j in range(robot.model.njoints)]
    points += [data.oMf[f].translation for f in range(len(robot.model.frames))]
    return np.array(points)


def robot_size(robot: ParallelRobot, q: ArrayLike) -> float:
    """Diagonal of the box holding all joints and frames at ``q`` [m] (at least 0.05).

    Markers and the camera distance are scaled by it.

    Args:
        robot: The robot.
        q: Full configuration (nq,), Pinocchio order.
    """
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    points = points_of_interest(robot, data)
    return max(float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))), 0.05)


def _visual_part(robot: ParallelRobot, geometry_object: pin.GeometryObject) -> Part | None:
    geometry = geometry_object.geometry
    kind = type(geometry).__name__
    placement = geometry_object.placement.homogeneous
    color, opacity = _rgb(geometry_object.meshColor), float(geometry_object.meshColor[3])
    common = dict(name=f"visual_{geometry_object.name}", joint=geometry_object.parentJoint, color=color,
                  opacity=opacity)
    mesh = geometry_object.meshPath
    if mesh and Path(mesh).suffix.lower() in (".stl", ".obj", ".dae") and Path(mesh).is_file():
        return Part(placement=placement, shape="mesh", size=tuple(geometry_object.meshScale), mesh=mesh, **common)
    if kind == "Sphere":
        return Part(placement=placement, shape="sphere", size=(geometry.radius,), **common)
    if kind in ("Cylinder", "Capsule"):
        return Part(placement=placement, shape="cylinder", size=(2.0 * geometry.halfLength, geometry.radius),
                    **common)
    if kind == "Box":
        return Part(placement=placement, shape="box", size=tuple(2.0 * geometry.halfSide), **common)
    return None


def robot_parts(robot: ParallelRobot, q: ArrayLike | None = None, visuals: bool = True) -> list[Part]:
    """Everything the viewer draws for a robot, each shape fixed to its joint.

    That is the URDF's visuals (but the rods'), the rods as cylinders between their
    end points in the model, a segment from each joint that carries nothing else
    to its children, a sphere per moving joint (larger at active ones), the two
    spheres of every closure and the end-effector's. Marker sizes scale with
    :func:`robot_size` at ``q``. When the URDF's visuals cannot be loaded (a
    missing or unreadable mesh), a ``UserWarning`` says so and only the model's
    shapes are drawn.

    Args:
        robot: The robot.
        q: Full configuration (nq,) used to size the markers (default configuration if None).
        visuals: Use the URDF's visual geometry (rods are always drawn from the model).

    Returns:
        The parts, in drawing order.

    Raises:
        InvalidInputError: ``q`` is not a configuration of the robot.
        DescriptionError: A visual mesh lies outside the robot's folder (see :func:`resolve_mesh`).
    """
    model = robot.model
    q = robot.default_configuration() if q is None else kin.check_configuration(robot, q)
    size = robot_size(robot, q)
    rods = {rod.link: rod for rod in robot.description.rods}
    parts: list[Part] = []
    geometry = urdf_visuals(robot) if visuals else None
    rod_style = {}
    for geometry_object in geometry.geometryObjects if geometry is not None else []:
        link = model.frames[geometry_object.parentFrame].name
        if link in rods:
            kind = type(geometry_object.geometry).__name__
            radius = geometry_object.geometry.radius if kind in ("Cylinder", "Capsule") else None
            rod_style[link] = (radius, _rgb(geometry_object.meshColor))
            continue
        part = _visual_part(robot, geometry_object)
        if part is not None:
            parts.append(part)
    for link, rod in rods.items():
        start, end = robot.blueprint.rod_points(model, rod)
        radius, color = rod_style.get(link, (None, ROD_COLOR))
        joint = model.frames[find_frame(model, link)].parentJoint
        parts.append(Part(f"rod_{link}", joint, _segment(start, end), "cylinder",
                          (float(np.linalg.norm(end - start)), radius or 0.017 * size), color))
    carried = {part.joint for part in parts}
    for j in range(1, model.njoints):
        if j in carried:
            continue
        ends = [model.jointPlacements[c].translation for c in range(j + 1, model.njoints) if model.parents[c] == j]
        ends += [f.placement.translation for f in model.frames if f.parentJoint == j and f.type != pin.FrameType.JOINT]
        seen = []
        for end in ends:
            if np.linalg.norm(end) > 1e-6 and not any(np.allclose(end, s, atol=1e-6) for s in seen):
                seen.append(end)
                parts.append(Part(f"segment_{len(seen)}", j, _segment(np.zeros(3), end), "cylinder",
                                  (float(np.linalg.norm(end)), 0.012 * size), ROD_COLOR))
    active = set(robot.actuated_joints)  # every motor, the redundant ones too
    for j in range(1, model.njoints):
        if model.joints[j].nv:
            is_active = model.names[j] in active
            parts.append(Part("joint", j, np.eye(4), "sphere", ((0.038 if is_active else 0.028) * size,),
                              ACTIVE_JOINT_COLOR if is_active else JOINT_COLOR))
    for closure in robot.closures:
        styles = zip(closure.frame_ids, (0.05, 0.016), (0.3, 1.0), strict=True)
        for index, (frame_id, radius, opacity) in enumerate(styles):
            frame = model.frames[frame_id]
            parts.append(Part(f"closure_{closure.name}_{index}", frame.parentJoint, frame.placement.homogeneous,
                              "sphere", (radius * size,), CLOSURE_COLOR, opacity))
    if robot.ee_frame_id is not None:
        frame = model.frames[robot.ee_frame_id]
        parts.append(Part("end_effector", frame.parentJoint, frame.placement.homogeneous, "sphere", (0.03 * size,),
                          END_EFFECTOR_COLOR))
    return parts


def up_rotation(robot: ParallelRobot) -> np.ndarray:
    """Rotation (3, 3) from the robot's world to the scene's, which turns gravity to -z.

    The identity without gravity.

    Args:
        robot: The robot (its model's gravity).
    """
    gravity = np.asarray(robot.model.gravity.linear, dtype=float)
    if np.linalg.norm(gravity) < 1e-12:
        return np.eye(3)
    return pin.Quaternion.FromTwoVectors(gravity / np.linalg.norm(gravity), np.array([0.0, 0.0, -1.0])).matrix()


def view_direction(points: np.ndarray) -> np.ndarray:
    """Unit vector from the target to the camera, in the scene frame (z up).

    A planar point set is seen face on, slightly from above; anything else from
    the front right, above.
    """
    centred = points - points.mean(axis=0)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    if len(s) == 3 and s[0] > 0 and s[2] < 0.05 * s[0]:
        normal = vt[2]
        if abs(normal[2]) > 0.9:  # lying flat: look from above, a little from the front
            return _unit(np.array([0.0, -0.35, 1.0]))
        if abs(normal[1]) > 1e-3:
            normal = -normal if normal[1] > 0 else normal
        elif normal[0] < 0:
            normal = -normal
        horizontal = _unit(np.array([normal[0], normal[1], 0.0]))
        return _unit(horizontal + np.array([0.0, 0.0, 0.25]))
    return _unit(np.array([0.8, -1.0, 0.6]))


def grid_cell(size: float) -> float:
    """A round grid spacing [m], about a tenth of the robot's size."""
    return 10.0 ** math.floor(math.log10(size / 2.0))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)

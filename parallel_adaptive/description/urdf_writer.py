"""Small helpers to write robot URDFs with yourdfpy from their parameters.

Each robot in robots/ has a ``generate.py`` that builds its URDF with these
helpers from the lengths and masses of its sidecar, so that the URDF's lengths and
rod inertias can never disagree with the sidecar.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
import yourdfpy

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


def transform(xyz: ArrayLike = (0.0, 0.0, 0.0), rpy: ArrayLike = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Homogeneous 4x4 transform of a URDF origin.

    Args:
        xyz: Translation (3,) [m].
        rpy: Roll, pitch and yaw (3,) [rad], URDF convention.
    """
    return pin.SE3(pin.rpy.rpyToMatrix(np.array(rpy, dtype=float)), np.array(xyz, dtype=float)).homogeneous


def _cylinder_origin(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Origin of a cylinder (axis along its local z) spanning start -> end."""
    axis = end - start
    z = axis / np.linalg.norm(axis)
    rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), z).matrix()
    return pin.SE3(rotation, 0.5 * (start + end)).homogeneous


def material(name: str, rgba: ArrayLike) -> yourdfpy.Material:
    """A named URDF material of colour ``rgba`` (4,), each component in [0, 1]."""
    return yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.array(rgba, dtype=float)))


def rod_link(name: str, mass: float, end: ArrayLike, start: ArrayLike = (0.0, 0.0, 0.0), radius: float = 0.006,
             color: str | None = "link") -> yourdfpy.Link:
    """A uniform slender rod from ``start`` to ``end`` (in the link frame) [m, kg].

    Its inertia is the slender rod's, ``m L² / 12 (I − u uᵀ)`` about the midpoint,
    the one :func:`~parallel_adaptive.description.blueprint.rod_inertia` gives.

    Args:
        name: Link name.
        mass: Mass [kg].
        end: End point (3,) [m].
        start: Start point (3,) [m].
        radius: Radius of the cylinder drawn [m] (visual only).
        color: Name of the material drawn, or None for none.
    """
    start, end = np.array(start, dtype=float), np.array(end, dtype=float)
    axis = end - start
    length = float(np.linalg.norm(axis))
    u = axis / length
    inertia = mass * length**2 / 12.0 * (np.eye(3) - np.outer(u, u))
    visual = yourdfpy.Visual(
        name=f"{name}_visual",
        origin=_cylinder_origin(start, end),
        geometry=yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=length)),
        material=yourdfpy.Material(name=color) if color else None,
    )
    return yourdfpy.Link(
        name=name,
        inertial=yourdfpy.Inertial(origin=transform(0.5 * (start + end)), mass=mass, inertia=inertia),
        visuals=[visual],
    )


def body_link(name: str, mass: float = 0.0, com: ArrayLike = (0.0, 0.0, 0.0), inertia: ArrayLike | None = None,
              sphere: float | None = None, color: str | None = "joint") -> yourdfpy.Link:
    """A link with a general inertia (or none) and an optional sphere visual.

    Args:
        name: Link name.
        mass: Mass [kg]; 0 writes no ``<inertial>``.
        com: Centre of mass in the link frame (3,) [m].
        inertia: Rotational inertia about the centre of mass (3, 3) [kg m²]; zero if None.
        sphere: Radius of a sphere drawn at the link's origin [m], or None for none.
        color: Name of the sphere's material, or None for none.
    """
    inertial = None
    if mass > 0.0:
        inertial = yourdfpy.Inertial(origin=transform(com), mass=mass,
                                     inertia=np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float))
    visuals = []
    if sphere:
        visuals.append(
            yourdfpy.Visual(name=f"{name}_visual", origin=transform(),
                            geometry=yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=sphere)),
                            material=yourdfpy.Material(name=color) if color else None)
        )
    return yourdfpy.Link(name=name, inertial=inertial, visuals=visuals)


def disc_link(name: str, mass: float, radius: float, thickness: float = 0.01) -> yourdfpy.Link:
    """A uniform disc of ``mass`` [kg], ``radius`` and ``thickness`` [m], centred on the link frame, axis z."""
    ixx = mass * (3.0 * radius**2 + thickness**2) / 12.0
    visual = yourdfpy.Visual(
        name=f"{name}_visual",
        origin=transform(),
        geometry=yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=thickness)),
        material=yourdfpy.Material(name="link"),
    )
    inertia = np.diag([ixx, ixx, mass * radius**2 / 2.0])
    return yourdfpy.Link(
        name=name, inertial=yourdfpy.Inertial(origin=transform(), mass=mass, inertia=inertia), visuals=[visual]
    )


def check_leg_mounts(legs: list[dict], radius: float, angles: Iterable[float]) -> None:
    """The sidecar's first legs are mounted on the base circle of ``radius`` [m] at ``angles`` [rad], axes radial.

    Raises:
        SystemExit: A leg's ``xyz`` or ``rpy`` is not that (a generator's check of its sidecar).
    """
    for leg, angle in zip(legs, angles, strict=False):
        xyz = np.array([radius * np.cos(angle), radius * np.sin(angle), 0.0])
        rpy = np.array([0.0, 0.0, angle])
        if not (np.allclose(leg["xyz"], xyz, atol=1e-12) and np.allclose(leg["rpy"], rpy, atol=1e-12)):
            raise SystemExit(f"{leg['prefix']} must be mounted at xyz {list(xyz)} rpy {list(rpy)}")


def joint(name: str, parent: str, child: str, xyz: ArrayLike = (0.0, 0.0, 0.0), rpy: ArrayLike = (0.0, 0.0, 0.0),
          axis: ArrayLike = (0.0, 0.0, 1.0), kind: str = "revolute") -> yourdfpy.Joint:
    """A revolute (default), continuous, prismatic or fixed joint.

    Revolute and prismatic joints get the ``<limit>`` URDF requires of them: ±2π,
    effort 10, velocity 20 (the package's models do not enforce joint limits).

    Args:
        name: Joint name.
        parent: Parent link.
        child: Child link.
        xyz: Origin's translation in the parent link (3,) [m].
        rpy: Origin's roll, pitch and yaw (3,) [rad].
        axis: Joint axis in the joint frame (3,); ignored for a fixed joint.
        kind: ``"revolute"``, ``"continuous"``, ``"prismatic"`` or ``"fixed"``.
    """
    limit = None
    if kind in ("revolute", "prismatic"):
        limit = yourdfpy.Limit(effort=10.0, velocity=20.0, lower=-2.0 * np.pi, upper=2.0 * np.pi)
    return yourdfpy.Joint(
        name=name, type=kind, parent=parent, child=child, origin=transform(xyz, rpy),
        axis=None if kind == "fixed" else np.array(axis, dtype=float), limit=limit,
    )


def write(name: str, links: Iterable[yourdfpy.Link], joints: Iterable[yourdfpy.Joint], path: str | Path,
          materials: Iterable[yourdfpy.Material] | None = None) -> Path:
    """Validate with yourdfpy and write the URDF file.

    Args:
        name: Robot name.
        links: The links.
        joints: The joints.
        path: The file written.
        materials: The materials; by default ``"link"`` (blue) and ``"joint"`` (orange).

    Returns:
        ``path`` as a Path.

    Raises:
        RuntimeError: yourdfpy finds the robot invalid.
    """
    materials = materials or [material("link", (0.25, 0.45, 0.75, 1.0)), material("joint", (0.85, 0.35, 0.2, 1.0))]
    robot = yourdfpy.Robot(name=name, links=list(links), joints=list(joints), materials=list(materials))
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)
    if not urdf.validate():
        raise RuntimeError(f"generated URDF {path} is invalid: {urdf.errors}")
    urdf.write_xml_file(str(path))
    return Path(path)

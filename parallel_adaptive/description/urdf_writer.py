"""Small helpers to write robot URDFs with yourdfpy from their parameters.

Each robot in robots/ has a ``generate.py`` that builds its URDF with these
helpers from the lengths and masses of its sidecar, so that the URDF's lengths and
rod inertias can never disagree with the sidecar.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy


def transform(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Homogeneous 4x4 transform of a URDF origin."""
    return pin.SE3(pin.rpy.rpyToMatrix(np.array(rpy, dtype=float)), np.array(xyz, dtype=float)).homogeneous


def _cylinder_origin(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Origin of a cylinder (axis along its local z) spanning start -> end."""
    axis = end - start
    z = axis / np.linalg.norm(axis)
    rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), z).matrix()
    return pin.SE3(rotation, 0.5 * (start + end)).homogeneous


def material(name: str, rgba) -> yourdfpy.Material:
    return yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.array(rgba, dtype=float)))


def rod_link(name: str, mass: float, end, start=(0.0, 0.0, 0.0), radius: float = 0.006,
             color: str | None = "link") -> yourdfpy.Link:
    """A uniform slender rod from ``start`` to ``end`` (in the link frame) [m, kg]."""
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


def body_link(name: str, mass: float = 0.0, com=(0.0, 0.0, 0.0), inertia=None, sphere: float | None = None,
              color: str | None = "joint") -> yourdfpy.Link:
    """A link with a general inertia (or none) and an optional sphere visual."""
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


def joint(name: str, parent: str, child: str, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0),
          kind: str = "revolute") -> yourdfpy.Joint:
    """A revolute (default), continuous, prismatic or fixed joint."""
    limit = None
    if kind in ("revolute", "prismatic"):
        limit = yourdfpy.Limit(effort=10.0, velocity=20.0, lower=-2.0 * np.pi, upper=2.0 * np.pi)
    return yourdfpy.Joint(
        name=name, type=kind, parent=parent, child=child, origin=transform(xyz, rpy),
        axis=None if kind == "fixed" else np.array(axis, dtype=float), limit=limit,
    )


def write(name: str, links, joints, path: Path, materials=None) -> Path:
    """Validate with yourdfpy and write the URDF file."""
    materials = materials or [material("link", (0.25, 0.45, 0.75, 1.0)), material("joint", (0.85, 0.35, 0.2, 1.0))]
    robot = yourdfpy.Robot(name=name, links=list(links), joints=list(joints), materials=list(materials))
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)
    if not urdf.validate():
        raise RuntimeError(f"generated URDF {path} is invalid: {urdf.errors}")
    urdf.write_xml_file(str(path))
    return Path(path)

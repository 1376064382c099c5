"""The meshcat objects of the scene's parts: geometry, material and the shape's own transform."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from .scene import Part


def meshcat_object(part: Part) -> tuple[object, np.ndarray]:
    """The meshcat geometry and material of a part, and the extra transform the shape needs."""
    import meshcat.geometry as mg

    material = mg.MeshPhongMaterial(color=part.color, opacity=part.opacity, transparent=part.opacity < 1.0)
    intrinsic = np.eye(4)
    if part.shape == "sphere":
        geometry = mg.Sphere(part.size[0])
    elif part.shape == "cylinder":
        geometry = mg.Cylinder(part.size[0], part.size[1])
        intrinsic = pin.SE3(pin.utils.rotate("x", math.pi / 2), np.zeros(3)).homogeneous  # meshcat: axis y
    elif part.shape == "box":
        geometry = mg.Box(list(part.size))
    else:
        suffix = Path(part.mesh).suffix.lower()
        loader = {".stl": mg.StlMeshGeometry, ".obj": mg.ObjMeshGeometry, ".dae": mg.DaeMeshGeometry}[suffix]
        geometry = loader.from_file(part.mesh)
        intrinsic = np.diag([*part.size, 1.0])
    return geometry, material, intrinsic

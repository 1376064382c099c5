"""The inertial model of a parametrization: the parameters ``π`` and their map to Pinocchio's.

``π`` is either one mass per uniform rod of the sidecar plus Pinocchio's 10
parameters per other massive body (``inertia="rods"``), or the 10 per body
(``inertia="general"``), in blocks (:class:`InertialUnit`, :func:`inertial_units`).
:func:`inertia_map` gives ``Φ(ℓ)``, the tree's dynamic parameters from ``π`` at a
robot's lengths (a rod's inertia moves with its end points), and
:func:`inertial_parameters` the ``π`` of a robot.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..description.blueprint import rod_inertia
from ..description.urdf_checks import find_frame

if TYPE_CHECKING:
    from ..description.sidecar import RodSpec
    from ..kinematics.robot import ParallelRobot

#: Pinocchio's 10 inertial parameters of a body, in its order.
_DYNAMIC_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


@dataclass(frozen=True)
class InertialUnit:
    """One block of inertial parameters ``π``.

    Attributes:
        kind: ``"rod"`` (one mass) or ``"body"`` (10 parameters of a joint's body).
        name: Link name (rod) or body name.
        joint: Joint id that carries it.
        rod: The rod spec for a rod, else None.
    """

    kind: str
    name: str
    joint: int
    rod: RodSpec | None = None

    @property
    def size(self) -> int:
        """Number of parameters: 1 for a rod (its mass), 10 for a body."""
        return 1 if self.kind == "rod" else 10

    @property
    def names(self) -> list[str]:
        """Their names: ``m[link]`` for a rod, Pinocchio's ``m``, ``mcx``, … ``Izz`` ``[body]`` for a body."""
        if self.kind == "rod":
            return [f"m[{self.name}]"]
        return [f"{n}[{self.name}]" for n in _DYNAMIC_NAMES]


def inertial_units(robot: ParallelRobot, inertia: str) -> tuple[InertialUnit, ...]:
    """The blocks of ``π`` for an inertial model, ``"rods"`` or ``"general"``.

    ``"rods"``: a mass per rod of the sidecar and 10 parameters per other massive
    body; ``"general"``: 10 parameters per body.
    """
    model = robot.model
    body_name = {}
    for frame in model.frames:
        if frame.type.name == "BODY" and frame.parentJoint not in body_name:
            body_name[frame.parentJoint] = frame.name
    if inertia == "general":
        return tuple(InertialUnit("body", body_name.get(j, model.names[j]), j) for j in range(1, model.njoints))
    rods = {rod.link: rod for rod in robot.description.rods}
    units = [InertialUnit("rod", rod.link, model.frames[find_frame(model, rod.link)].parentJoint, rod)
             for rod in robot.description.rods]
    others = sorted({joint for link, (joint, body) in robot.blueprint.link_inertias.items()
                     if link not in rods and body.mass > 0})
    units += [InertialUnit("body", body_name.get(j, model.names[j]), j) for j in others]
    return tuple(units)


def inertia_map(robot: ParallelRobot, units: Iterable[InertialUnit]) -> np.ndarray:
    """Φ (10 n_bodies, n_π): dynamic parameters of the tree from π, at the robot's lengths."""
    model = robot.model
    Phi = np.zeros((10 * (model.njoints - 1), sum(unit.size for unit in units)))
    column = 0
    for unit in units:
        rows = slice(10 * (unit.joint - 1), 10 * unit.joint)
        if unit.kind == "rod":
            start, end = robot.blueprint.rod_points(model, unit.rod)
            Phi[rows, column] = rod_inertia(1.0, start, end).toDynamicParameters()
        else:
            Phi[rows, column:column + 10] = np.eye(10)
        column += unit.size
    return Phi


def inertial_parameters(robot: ParallelRobot, units: Sequence[InertialUnit], inertia: str) -> np.ndarray:
    """``π`` of a robot (n_π,): its rods' masses, and the 10 parameters of its other bodies.

    With ``"rods"``, a body's parameters are less those of the rods it carries.
    """
    rod_dynamic = {}
    for unit in units:
        if unit.kind == "rod":
            start, end = robot.blueprint.rod_points(robot.model, unit.rod)
            inertia_of_rod = rod_inertia(robot.masses[unit.name], start, end).toDynamicParameters()
            rod_dynamic[unit.joint] = rod_dynamic.get(unit.joint, 0.0) + inertia_of_rod
    result = []
    for unit in units:
        if unit.kind == "rod":
            result.append(np.array([robot.masses[unit.name]]))
        else:
            parameters = robot.model.inertias[unit.joint].toDynamicParameters()
            if inertia == "rods":
                parameters = parameters - rod_dynamic.get(unit.joint, 0.0)
            result.append(parameters)
    return np.concatenate(result)

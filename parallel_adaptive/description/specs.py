"""The validated content of a sidecar: frozen dataclasses, one per kind of entry.

:func:`~parallel_adaptive.description.sidecar.load_description` returns a
:class:`RobotDescription`; its legs, frames, closures, parameter bindings, rods and
parameter sets are the specs below.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class LegSpec:
    """One URDF attached to the tree.

    Attributes:
        urdf: Path of the leg's URDF file.
        prefix: Prefix added to every link and joint name of the leg.
        parent: Link of the tree the leg is mounted on (``None``: the tree's root).
        xyz: Mount position in the parent link [m].
        rpy: Mount orientation in the parent link [rad].
        joint_type: ``fixed``, ``revolute`` or ``prismatic`` mount joint.
        joint_name: Name of the mount joint.
        axis: Axis of a moving mount joint, in the mount frame.
    """

    urdf: Path
    prefix: str
    parent: str | None
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    joint_type: str
    joint_name: str
    axis: tuple[float, float, float]


@dataclass(frozen=True)
class JointConversion:
    """A URDF joint turned into another Pinocchio joint when the tree is built.

    Attributes:
        joint: Name of the URDF joint.
        kind: One of :data:`~parallel_adaptive.description.mechanism_keys.JOINT_TYPES`.
        axes: For ``universal``: the indices (0, 1, 2) of its two axes in the joint's
            frame, the first one carried by the parent.
        required: The joint must exist. The example-parallel-robots convention's
            loader skips names that are not joints; read in that convention, such a
            name is skipped with a warning.
    """

    joint: str
    kind: str
    axes: tuple[int, int] | None = None
    required: bool = True


@dataclass(frozen=True)
class FrameSpec:
    """An operational frame added by the sidecar on top of the URDF's frames."""

    name: str
    parent: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]


@dataclass(frozen=True)
class ClosureSpec:
    """A loop closure: two frames that coincide in the listed directions.

    Attributes:
        name: Closure name.
        frames: The two frames (on different branches).
        kind: One of :data:`CLOSURE_TYPES`.
        rows: Constrained rows, from :data:`CLOSURE_ROWS`.
        axis: For ``revolute``: index (0, 1, 2) of the hinge axis in the second frame.
    """

    name: str
    frames: tuple[str, str]
    kind: str
    rows: tuple[str, ...]
    axis: int | None = None


@dataclass(frozen=True)
class ParameterBinding:
    """Binds a kinematic parameter to one placement component.

    The component ``axis`` of the translation of ``target``'s placement equals
    ``scale * value``. ``target`` is a joint (its placement in its parent joint) or a
    frame (its placement in its parent joint).
    """

    kind: str  # "joint" or "frame"
    target: str
    axis: int
    scale: float


@dataclass(frozen=True)
class RodSpec:
    """A link modelled as a uniform slender rod between two points on it."""

    link: str
    start: str
    end: str


@dataclass(frozen=True)
class ParameterSet:
    """Named values: kinematic lengths [m] and link masses [kg]."""

    lengths: dict[str, float]
    masses: dict[str, float]


@dataclass(frozen=True)
class RobotDescription:
    """Everything a sidecar says, validated for form (names are checked later)."""

    name: str
    path: Path
    urdf: Path | None
    legs: tuple[LegSpec, ...]
    gravity: tuple[float, float, float] | None
    actuated: tuple[str, ...]
    frames: tuple[FrameSpec, ...]
    closures: tuple[ClosureSpec, ...]
    end_effector: str | None
    task: tuple[str, ...]
    parameters: dict[str, tuple[ParameterBinding, ...]]
    rods: tuple[RodSpec, ...]
    parameter_sets: dict[str, ParameterSet]
    urdf_parameter_set: str | None
    initial_guess: dict[str, float]
    scenarios: dict[str, Any] = field(default_factory=dict)
    conversions: tuple[JointConversion, ...] = ()
    #: actuated joints whose motion the closures determine from the others (redundant
    #: actuation): they add torque, not coordinates
    redundant: tuple[str, ...] = ()
    #: True for the example-parallel-robots convention (``name_mot``, ``closed_loop``),
    #: which is read as its own loader would: where that loader is lenient, with warnings
    lenient: bool = False
    text: str = ""
    summary: str = ""  # the sidecar's `description`, on one line

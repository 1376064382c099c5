"""Units of a robot's quantities, per task coordinate and per actuator, and how they are printed.

Task coordinates x, y, z are lengths [m]; roll, pitch and yaw are angles [rad]. A
pose task's error ``(p − p_d, log3(R R_dᵀ))`` has three lengths, then three
angles. An actuator's coordinate, rate and effort follow its joint: a prismatic
joint's are in m, m/s and N, a revolute joint's in rad, rad/s and N·m.

Errors are printed with lengths in mm and angles in deg (:data:`ERROR_DISPLAY`),
and a length and an angle never share one norm: a task that holds both (a planar
x, y, yaw) has a position error and an angle error, reported apart.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from .closed_loop import POSE

#: Units of the task coordinates and of the actuators' coordinates.
LENGTH, ANGLE = "m", "rad"
#: Actuator kinds, from the joint type; ``UNKNOWN`` when a record does not say.
PRISMATIC, REVOLUTE, UNKNOWN = "prismatic", "revolute", "unknown"
#: (coordinate, rate, effort) unit of each actuator kind.
ACTUATOR_UNITS = {
    PRISMATIC: ("m", "m/s", "N"),
    REVOLUTE: ("rad", "rad/s", "N·m"),
    UNKNOWN: ("m or rad", "m/s or rad/s", "N or N·m"),
}
#: The word for an actuator's effort, by kind.
EFFORT_NAMES = {PRISMATIC: "force", REVOLUTE: "torque", UNKNOWN: "force/torque"}
#: Unit of each task coordinate name.
COORDINATE_UNITS = {"x": LENGTH, "y": LENGTH, "z": LENGTH, "roll": ANGLE, "pitch": ANGLE, "yaw": ANGLE}
#: Rows of a pose task's error: the position's p − p_d, then the rotation vector log3(R R_dᵀ).
POSE_ROWS = ("x", "y", "z", "rx", "ry", "rz")
POSE_ROW_UNITS = (LENGTH,) * 3 + (ANGLE,) * 3
#: How an error is printed: (display unit, factor from the SI unit), per SI unit.
ERROR_DISPLAY = {LENGTH: ("mm", 1e3), ANGLE: ("deg", 180.0 / math.pi)}


def joint_kind(shortname: str) -> str:
    """The actuator kind of a one-coordinate Pinocchio joint, from its ``shortname()``.

    ``JointModelPX``, ``JointModelPrismaticUnaligned``, ... are prismatic;
    ``JointModelRZ``, ``JointModelRevoluteUnaligned``, helical joints, ... revolute
    (their coordinate is an angle and their effort a torque).
    """
    name = shortname.removeprefix("JointModel")
    if name.startswith("Prismatic") or (len(name) == 2 and name[0] == "P"):
        return PRISMATIC
    if name.startswith(("Revolute", "Helical", "RUB")) or (len(name) == 2 and name[0] in "RH"):
        return REVOLUTE
    return UNKNOWN


def _joined(units: Sequence[str]) -> str:
    """One unit when all agree, else the distinct ones in order of appearance, comma-separated."""
    return ", ".join(dict.fromkeys(units))


@dataclass(frozen=True)
class Units:
    """Units of one robot's task error rows and actuators.

    Build one with :meth:`of`; a robot has its own as ``robot.units`` and a result
    records the actuator kinds in ``meta["actuator_types"]``.

    Attributes:
        task: Names of the rows of the task error (``POSE_ROWS`` for a pose task).
        task_units: Unit of each row, :data:`LENGTH` or :data:`ANGLE`.
        joints: Names of the actuated joints.
        actuators: Kind of each actuator (:data:`PRISMATIC`, :data:`REVOLUTE` or :data:`UNKNOWN`).
    """

    task: tuple[str, ...]
    task_units: tuple[str, ...]
    joints: tuple[str, ...]
    actuators: tuple[str, ...]

    @classmethod
    def of(cls, task_coordinates: Sequence[str], joints: Sequence[str],
           actuators: Sequence[str] | None = None) -> Units:
        """The units of a task (its coordinate names, or ``("pose",)``) and of actuators of the given kinds.

        A task coordinate of another name counts as a length; without ``actuators``
        every kind is :data:`UNKNOWN`.
        """
        task = tuple(task_coordinates)
        if task == (POSE,):
            rows, units = POSE_ROWS, POSE_ROW_UNITS
        else:
            rows, units = task, tuple(COORDINATE_UNITS.get(name, LENGTH) for name in task)
        kinds = tuple(actuators) if actuators is not None else (UNKNOWN,) * len(joints)
        kinds = tuple(kind if kind in ACTUATOR_UNITS else UNKNOWN for kind in kinds)
        if len(kinds) != len(joints):
            kinds = (UNKNOWN,) * len(joints)
        return cls(rows, units, tuple(joints), kinds)

    # -- the task ----------------------------------------------------------------
    @property
    def position_rows(self) -> tuple[int, ...]:
        """Rows of the task error that are lengths [m]."""
        return tuple(i for i, unit in enumerate(self.task_units) if unit == LENGTH)

    @property
    def angle_rows(self) -> tuple[int, ...]:
        """Rows of the task error that are angles [rad]."""
        return tuple(i for i, unit in enumerate(self.task_units) if unit == ANGLE)

    @property
    def mixed_task(self) -> bool:
        """Whether the task holds lengths and angles, so its error is reported as two norms."""
        return bool(self.position_rows) and bool(self.angle_rows)

    def coordinate_label(self, row: int) -> str:
        """``"name [unit]"`` of one task coordinate (row of the task error)."""
        return f"{self.task[row]} [{self.task_units[row]}]"

    # -- the actuators -------------------------------------------------------------
    def coordinate_unit(self, joint: int) -> str:
        """Unit of an actuator's coordinate: m or rad."""
        return ACTUATOR_UNITS[self.actuators[joint]][0]

    def rate_unit(self, joint: int) -> str:
        """Unit of an actuator's rate: m/s or rad/s."""
        return ACTUATOR_UNITS[self.actuators[joint]][1]

    def effort_unit(self, joint: int) -> str:
        """Unit of an actuator's effort: N or N·m."""
        return ACTUATOR_UNITS[self.actuators[joint]][2]

    @property
    def effort_units(self) -> tuple[str, ...]:
        """The effort unit of every actuator."""
        return tuple(self.effort_unit(j) for j in range(len(self.joints)))

    @property
    def rate_units(self) -> tuple[str, ...]:
        """The rate unit of every actuator."""
        return tuple(self.rate_unit(j) for j in range(len(self.joints)))

    @property
    def coordinate_units(self) -> tuple[str, ...]:
        """The coordinate unit of every actuator."""
        return tuple(self.coordinate_unit(j) for j in range(len(self.joints)))

    @property
    def effort_name(self) -> str:
        """``"torque"``, ``"force"``, or ``"force/torque"`` for a robot with both kinds of actuators."""
        names = dict.fromkeys(EFFORT_NAMES[kind] for kind in self.actuators)
        return names.popitem()[0] if len(names) == 1 else "force/torque"

    @property
    def effort_label(self) -> str:
        """The effort unit of every actuator when they agree, else the units that occur (``"N·m, N"``)."""
        return _joined(self.effort_units)

    @property
    def rate_label(self) -> str:
        """The rate unit of every actuator when they agree, else the units that occur."""
        return _joined(self.rate_units)

    @property
    def coordinate_label_of_actuators(self) -> str:
        """The coordinate unit of every actuator when they agree, else the units that occur."""
        return _joined(self.coordinate_units)

    def effort_groups(self) -> dict[str, tuple[int, ...]]:
        """``{effort unit: actuator indices}``, units in order of first appearance."""
        groups: dict[str, list[int]] = {}
        for j, unit in enumerate(self.effort_units):
            groups.setdefault(unit, []).append(j)
        return {unit: tuple(indices) for unit, indices in groups.items()}


def error_display(unit: str) -> tuple[str, float]:
    """How an error in ``unit`` (m or rad) is printed: (display unit, factor), e.g. ``("mm", 1e3)``."""
    return ERROR_DISPLAY[unit]

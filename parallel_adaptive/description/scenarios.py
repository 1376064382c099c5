"""Named control scenarios of a robot, read from its sidecar's ``scenarios`` key.

A scenario fixes everything a controller comparison needs: the reference, the start,
the duration, which lengths are uncertain, the inertial model and the parameter set
the controller's initial estimates come from. For example (the five-bar)::

    scenarios:
      default: setpoint
      adaptation: {uncertain: [l11, l21], inertia: rods, nominal: nominal}
      setpoint:
        reference: {type: setpoint, x: [0.1, 0.28]}
        start: {A: 100 deg, E: 60 deg}
        duration: 20.0
      circle:
        reference: {type: circle, center: [0.10, 0.25], radius: 0.05, omega: 1.0}
        start: reference          # at rest at the reference's t = 0 point
        duration: 20.0

A robot whose task is the full pose (``task: [pose]``) takes placements: a set
point ``{type: setpoint, xyz: [x, y, z], rpy: [roll, pitch, yaw]}`` (world axes,
URDF roll-pitch-yaw, angles in radians or strings such as ``"5 deg"``; ``rpy``
defaults to zero), and a ``pose_circle`` (:class:`~parallel_adaptive.references.PoseCircle`)
that starts at such a placement, its origin on a circle in the world ``plane``
while the frame turns at the constant world ``angular_velocity``::

    reference: {type: pose_circle, xyz: [0.0, 0.0, 0.55], rpy: [0, 0, 0], radius: 0.02,
                omega: 1.0, angular_velocity: [0.0, 0.02, 0.03], plane: xy}

A scenario may set the backstepping law's ``gains``: scale-free ones
(``{bandwidth: 4.0, damping: 0.7, adaptation: 2.0, kinematic_adaptation: 1.0}``, any
of them, the others the defaults of :class:`~parallel_adaptive.Gains`) or the
paper's raw ones (``{k1: 1, k2: 1, beta1: 1, beta2: 1}``, the others 1), not a mix;
without ``gains`` the command line and campaigns use the scale-free defaults.

``adaptation`` may also give ``mass_error`` (relative error applied to every link
mass of the nominal set, e.g. 0.1) and ``nominal`` may be ``"actual"`` for a study
whose only uncertainty is that error.

The form of every scenario (keys, types, numbers) is checked when the sidecar is
read (:func:`check_scenarios`, with the readers of
:mod:`~parallel_adaptive.description.scenario_keys`); the names it uses (joints,
parameters, parameter sets) and the reference's size when one is loaded
(:func:`load_scenario`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

import numpy as np
import pinocchio as pin

from ..exceptions import DescriptionError, InvalidInputError, NameNotFoundError
from ..references import Reference
from .scenario_keys import RAW_GAINS, RESERVED, read_adaptation, read_scenario

if TYPE_CHECKING:
    from pathlib import Path

    from numpy.typing import ArrayLike


class ScenarioDescription(Protocol):
    """What a scenario reads of a robot's description.

    :class:`~parallel_adaptive.description.sidecar.RobotDescription` is one. The
    sidecar's reader checks the scenarios with this module, so this module names
    the description by its shape instead of importing it (no import cycle).
    """

    @property
    def path(self) -> Path:
        """The sidecar, for messages."""

    @property
    def scenarios(self) -> dict[str, Any]:
        """The sidecar's ``scenarios`` mapping, checked for form."""

    @property
    def parameter_sets(self) -> Mapping[str, object]:
        """The sidecar's parameter sets, by name."""


#: A robot type that scenarios return robots of (``nominal_robot``).
RobotT = TypeVar("RobotT", bound="ScenarioRobot")


class ScenarioRobot(Protocol):
    """What a scenario reads of a robot: :class:`~parallel_adaptive.ParallelRobot` is one.

    The descriptions come before the robot in the package's layers, so scenarios
    name the robot by the members they use instead of importing it.
    """

    @property
    def description(self) -> ScenarioDescription:
        """The robot's validated sidecar."""

    @property
    def active_joints(self) -> tuple[str, ...]:
        """Actuated joint names, in the order of the active coordinates."""

    @property
    def task_dim(self) -> int:
        """Number of task coordinates."""

    @property
    def task_coordinates(self) -> tuple[str, ...]:
        """Names of the task coordinates, or ``("pose",)``."""

    @property
    def pose_task(self) -> bool:
        """Whether the task is the full pose (a placement)."""

    @property
    def parameters(self) -> dict[str, float]:
        """Kinematic parameter values [m], by name."""

    @property
    def masses(self) -> dict[str, float]:
        """Link masses [kg], by link name."""

    def forward_kinematics(self, q_active: ArrayLike, q_guess: ArrayLike | None = None) -> np.ndarray:
        """The assembled configuration (nq,) of active coordinates ``q_active`` (n_active,)."""

    def inverse_kinematics(self, x: ArrayLike | pin.SE3, q_guess: ArrayLike | None = None) -> np.ndarray:
        """An assembled configuration (nq,) that places the end-effector at ``x`` (task_dim,) or a placement."""

    def with_parameter_set(self: RobotT, name: str | None) -> RobotT:
        """The same robot with another of its sidecar's parameter sets."""

    def with_parameters(self: RobotT, lengths: dict[str, float] | None = None,
                        masses: dict[str, float] | None = None, **changes: float) -> RobotT:
        """A copy with some lengths [m] or link masses [kg] changed."""


@dataclass(frozen=True)
class Adaptation:
    """What the adaptive controllers are told is uncertain.

    Attributes:
        uncertain: Uncertain kinematic parameters (θ7).
        inertia: ``"rods"`` or ``"general"``.
        nominal: Parameter set of the controller's model and initial estimates.
        mass_error: Relative error applied to the nominal set's link masses.
    """

    uncertain: tuple[str, ...]
    inertia: str
    nominal: str
    mass_error: float


@dataclass(frozen=True)
class Scenario:
    """A reference, a start and a duration for one robot.

    Attributes:
        name: Scenario name.
        reference: ``SetPoint``, ``Circle`` or ``PoseCircle`` (a :class:`~parallel_adaptive.references.Reference`).
        start: Active coordinates by joint name, or None to start on the reference.
        duration: Simulated time [s].
        adaptation: The uncertainty model of the adaptive controllers.
        gains: The backstepping law's gains by name: fields of the scale-free
            :class:`~parallel_adaptive.Gains` (``bandwidth``, ...) or the paper's raw
            gains (``k1``, ...; see :attr:`raw_gains`), or None for the default scale-free gains.
    """

    name: str
    reference: Reference
    start: dict[str, float] | None
    duration: float
    adaptation: Adaptation
    gains: dict[str, float] | None = None

    @property
    def raw_gains(self) -> bool:
        """Whether ``gains`` are the paper's raw gains (k1, k2, beta1, beta2) rather than scale-free ones."""
        return bool(self.gains) and all(name in RAW_GAINS for name in self.gains)

    def initial_configuration(self, robot: ScenarioRobot) -> np.ndarray:
        """The full assembled configuration (nq,) the run starts from, at rest.

        Without a ``start``, inverse kinematics of the reference's position (or
        placement) at t = 0; else forward kinematics of the start's active coordinates. Both
        begin from the robot's default configuration, so keep its assembly mode.

        Args:
            robot: The robot that runs the scenario (usually the true one).

        Raises:
            InvalidInputError: The start gives no angle for some active joint.
            ConvergenceError: The start does not assemble.
            UnreachableTargetError: The reference's first point is out of reach.
            SingularityError: The configuration found is parallel-singular.
        """
        if self.start is None:
            x0 = self.reference.evaluate(0.0).position
            return robot.inverse_kinematics(x0)
        missing = [name for name in robot.active_joints if name not in self.start]
        if missing:
            raise InvalidInputError(f"scenario '{self.name}' gives no start angle for joint(s) {missing}")
        return robot.forward_kinematics(np.array([self.start[n] for n in robot.active_joints]))

    def nominal_robot(self, robot_actual: RobotT) -> RobotT:
        """The controller's model: the nominal set, with the scenario's mass error.

        Args:
            robot_actual: The true robot; its sidecar gives the nominal set.

        Returns:
            A new robot with the ``adaptation.nominal`` parameter set, every link
            mass scaled by ``1 + adaptation.mass_error``.
        """
        nominal = robot_actual.with_parameter_set(self.adaptation.nominal)
        if self.adaptation.mass_error:
            factor = 1.0 + self.adaptation.mass_error
            nominal = nominal.with_parameters(masses={k: v * factor for k, v in nominal.masses.items()})
        return nominal


def check_scenarios(scenarios: dict[str, Any], path: Path) -> dict[str, Any]:
    """Check the form of a sidecar's ``scenarios`` mapping.

    Args:
        scenarios: The mapping read from the sidecar.
        path: The sidecar, for messages.

    Returns:
        The mapping, unchanged.

    Raises:
        DescriptionError: A key is unknown, a value has the wrong type, a number is
            not finite or out of range, or ``default`` names no scenario.
    """
    names = [name for name in scenarios if name not in RESERVED]
    for name in names:
        read_scenario(scenarios[name], path, f"scenarios.{name}")
    read_adaptation(scenarios.get("adaptation"), path, "scenarios.adaptation")
    if "default" in scenarios and (not isinstance(scenarios["default"], str) or scenarios["default"] not in names):
        raise DescriptionError(
            path, f"{scenarios['default']!r} is not a scenario; scenarios are: {', '.join(names) or 'none'}",
            "scenarios.default",
        )
    return scenarios


def scenario_names(robot: ScenarioRobot) -> list[str]:
    """Names of the scenarios a robot's sidecar defines, in the sidecar's order."""
    return [name for name in robot.description.scenarios if name not in RESERVED]


def load_scenario(robot: ScenarioRobot, name: str | None = None) -> Scenario:
    """Read a scenario of the robot's sidecar, its names checked against the robot.

    Args:
        robot: The robot whose sidecar holds the scenario.
        name: The scenario's name; the sidecar's ``default`` (else its first
            scenario) if None.

    Returns:
        The scenario, with the sidecar-wide ``adaptation`` overridden by the
        scenario's own keys and the defaults filled in (``inertia: rods``,
        ``nominal: nominal``, no mass error).

    Raises:
        NameNotFoundError: No such scenario, or it names an unknown active joint,
            parameter or parameter set.
        DescriptionError: The reference's size is not the task's.
    """
    description = robot.description
    path = description.path
    scenarios = description.scenarios
    names = scenario_names(robot)
    if not names:
        raise NameNotFoundError("scenario", str(name), [], f"{path.name} (it has no 'scenarios' key)")
    if name is None:
        name = scenarios.get("default", names[0])
    if name not in names:
        raise NameNotFoundError("scenario", name, names, path.name)
    key = f"scenarios.{name}"
    reference, start, duration, overrides, gains = read_scenario(scenarios[name], path, key)
    pose = bool(getattr(reference, "pose", False))
    if pose != robot.pose_task:
        wanted = ("a placement: {type: setpoint, xyz: [...], rpy: [...]} or {type: pose_circle, ...}"
                  if robot.pose_task else f"task coordinates ({', '.join(robot.task_coordinates)}): "
                  "{type: setpoint, x: [...]} or {type: circle, ...}")
        raise DescriptionError(
            path, f"the reference is {'a placement' if pose else 'task coordinates'}, but the task of "
            f"'{robot.name}' is {'the full pose' if robot.pose_task else 'not a pose'}; give {wanted}",
            f"{key}.reference",
        )
    if reference.dim != robot.task_dim:
        raise DescriptionError(
            path, f"the reference has {reference.dim} coordinates, the task has {robot.task_dim}", f"{key}.reference"
        )
    for joint in start or {}:
        if joint not in robot.active_joints:
            raise NameNotFoundError("active joint", joint, robot.active_joints, f"{path.name}, {key}.start")
    spec = read_adaptation(scenarios.get("adaptation"), path, "scenarios.adaptation")
    spec.update(overrides)
    uncertain = spec.get("uncertain", ())
    for parameter in uncertain:
        if parameter not in robot.parameters:
            raise NameNotFoundError("parameter", parameter, robot.parameters, f"{path.name}, {key}.adaptation")
    nominal = spec.get("nominal", "nominal")
    if nominal not in description.parameter_sets:
        raise NameNotFoundError("parameter set", nominal, description.parameter_sets, f"{path.name}, adaptation")
    adaptation = Adaptation(
        uncertain=uncertain, inertia=spec.get("inertia", "rods"), nominal=nominal,
        mass_error=spec.get("mass_error", 0.0),
    )
    return Scenario(name=name, reference=reference, start=start, duration=duration, adaptation=adaptation,
                    gains=gains)

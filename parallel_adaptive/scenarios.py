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

``adaptation`` may also give ``mass_error`` (relative error applied to every link
mass of the nominal set, e.g. 0.1) and ``nominal`` may be ``"actual"`` for a study
whose only uncertainty is that error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .description import parse_angle
from .exceptions import DescriptionError, InvalidInputError, NameNotFoundError
from .references import Circle, SetPoint

_RESERVED = ("default", "adaptation")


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
        reference: ``SetPoint`` or ``Circle`` (anything with ``evaluate(t)``).
        start: Active coordinates by joint name, or None to start on the reference.
        duration: Simulated time [s].
        adaptation: The uncertainty model of the adaptive controllers.
    """

    name: str
    reference: object
    start: dict | None
    duration: float
    adaptation: Adaptation

    def initial_configuration(self, robot) -> np.ndarray:
        """The full assembled configuration the run starts from (at rest)."""
        if self.start is None:
            x0 = self.reference.evaluate(0.0).position
            return robot.inverse_kinematics(x0)
        missing = [name for name in robot.active_joints if name not in self.start]
        if missing:
            raise InvalidInputError(f"scenario '{self.name}' gives no start angle for joint(s) {missing}")
        return robot.forward_kinematics(np.array([self.start[n] for n in robot.active_joints]))

    def nominal_robot(self, robot_actual):
        """The controller's model: the nominal set, with the scenario's mass error."""
        from .robot import load_robot

        nominal = load_robot(robot_actual.description.path, parameters=self.adaptation.nominal)
        if self.adaptation.mass_error:
            factor = 1.0 + self.adaptation.mass_error
            nominal = nominal.with_parameters(masses={k: v * factor for k, v in nominal.masses.items()})
        return nominal


def _reference(item, path, key):
    if not isinstance(item, dict) or "type" not in item:
        raise DescriptionError(path, "a reference needs a 'type': setpoint or circle", key)
    kind = item["type"]
    try:
        if kind == "setpoint":
            return SetPoint(item["x"])
        if kind == "circle":
            return Circle(item["center"], item["radius"], item.get("omega", 1.0), item.get("phase", 0.0))
    except KeyError as error:
        raise DescriptionError(path, f"missing key {error}", key) from error
    except InvalidInputError as error:
        raise DescriptionError(path, str(error), key) from error
    raise DescriptionError(path, f"reference type must be setpoint or circle, got {kind!r}", key)


def scenario_names(robot) -> list[str]:
    """Names of the scenarios a robot's sidecar defines."""
    return [name for name in robot.description.scenarios if name not in _RESERVED]


def load_scenario(robot, name: str | None = None) -> Scenario:
    """Read a scenario of the robot's sidecar (its default one if name is None)."""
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
    item = scenarios[name]
    key = f"scenarios.{name}"
    if not isinstance(item, dict):
        raise DescriptionError(path, "a scenario is a mapping", key)
    reference = _reference(item.get("reference"), path, f"{key}.reference")
    if reference.dim != robot.task_dim:
        raise DescriptionError(
            path, f"the reference has {reference.dim} coordinates, the task has {robot.task_dim}", f"{key}.reference"
        )
    start = item.get("start", "reference")
    if start == "reference":
        start = None
    elif isinstance(start, dict):
        start = {joint: parse_angle(value, path, f"{key}.start.{joint}") for joint, value in start.items()}
    else:
        raise DescriptionError(path, "start is 'reference' or a mapping of active joints to angles", f"{key}.start")
    duration = item.get("duration", 20.0)
    if not isinstance(duration, int | float) or duration <= 0:
        raise DescriptionError(path, f"duration must be a positive number of seconds, got {duration!r}", key)
    spec = dict(scenarios.get("adaptation") or {})
    spec.update(item.get("adaptation") or {})
    uncertain = tuple(spec.get("uncertain", ()))
    for parameter in uncertain:
        if parameter not in robot.parameters:
            raise NameNotFoundError("parameter", parameter, robot.parameters, f"{path.name}, {key}.adaptation")
    nominal = spec.get("nominal", "nominal")
    if nominal not in description.parameter_sets:
        raise NameNotFoundError("parameter set", nominal, description.parameter_sets, f"{path.name}, adaptation")
    adaptation = Adaptation(
        uncertain=uncertain, inertia=spec.get("inertia", "rods"), nominal=nominal,
        mass_error=float(spec.get("mass_error", 0.0)),
    )
    return Scenario(name=name, reference=reference, start=start, duration=float(duration), adaptation=adaptation)

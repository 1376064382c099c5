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

The form of every scenario (keys, types, numbers) is checked when the sidecar is
read (:func:`check_scenarios`); the names it uses (joints, parameters, parameter
sets) and the reference's size when one is loaded (:func:`load_scenario`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import DescriptionError, InvalidInputError, NameNotFoundError
from ..references import Circle, SetPoint
from .values import mapping, number, number_list, parse_angle, positive_number, string

_RESERVED = ("default", "adaptation")
_SCENARIO_KEYS = ("reference", "start", "duration", "adaptation")
_ADAPTATION_KEYS = ("uncertain", "inertia", "nominal", "mass_error")
_REFERENCE_KEYS = {"setpoint": ("type", "x"), "circle": ("type", "center", "radius", "omega", "phase")}
_INERTIAS = ("rods", "general")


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
        nominal = robot_actual.with_parameter_set(self.adaptation.nominal)
        if self.adaptation.mass_error:
            factor = 1.0 + self.adaptation.mass_error
            nominal = nominal.with_parameters(masses={k: v * factor for k, v in nominal.masses.items()})
        return nominal


def _reference(item, path, key):
    """A SetPoint or Circle from a reference mapping, checked key by key."""
    if not isinstance(item, dict) or "type" not in item:
        raise DescriptionError(path, "a reference needs a 'type': setpoint or circle", key)
    kind = item["type"]
    if not isinstance(kind, str) or kind not in _REFERENCE_KEYS:
        raise DescriptionError(path, f"reference type must be setpoint or circle, got {kind!r}", f"{key}.type")
    mapping(item, path, key, _REFERENCE_KEYS[kind])
    required = "x" if kind == "setpoint" else "center"
    for name in (required, "radius") if kind == "circle" else (required,):
        if name not in item:
            raise DescriptionError(path, f"a {kind} reference needs '{name}'", key)
    if kind == "setpoint":
        return SetPoint(number_list(item["x"], path, f"{key}.x"))
    center = number_list(item["center"], path, f"{key}.center")
    if len(center) < 2:
        raise DescriptionError(path, f"a circle spans the first two task coordinates, got {list(center)}",
                               f"{key}.center")
    return Circle(
        center,
        positive_number(item["radius"], path, f"{key}.radius", "radius"),
        number(item.get("omega", 1.0), path, f"{key}.omega"),
        parse_angle(item.get("phase", 0.0), path, f"{key}.phase"),
    )


def _start(value, path, key) -> dict | None:
    """None for 'reference', else the active joint angles by name."""
    if value == "reference":
        return None
    if not isinstance(value, dict):
        raise DescriptionError(path, f"start is 'reference' or a mapping of active joints to angles, got {value!r}",
                               key)
    return {joint: parse_angle(angle, path, f"{key}.{joint}") for joint, angle in value.items()}


def _adaptation(value, path, key) -> dict:
    """The keys of an adaptation mapping, checked (the defaults are not filled in)."""
    spec = dict(mapping(value, path, key, _ADAPTATION_KEYS))
    if "uncertain" in spec:
        uncertain = spec["uncertain"]
        if not isinstance(uncertain, list):
            raise DescriptionError(path, f"expected a list of parameter names, got {uncertain!r}", f"{key}.uncertain")
        names = tuple(string(name, path, f"{key}.uncertain[{i}]") for i, name in enumerate(uncertain))
        if len(set(names)) != len(names):
            raise DescriptionError(path, f"parameters are listed twice: {list(names)}", f"{key}.uncertain")
        spec["uncertain"] = names
    if "inertia" in spec and spec["inertia"] not in _INERTIAS:
        raise DescriptionError(path, f"inertia must be rods or general, got {spec['inertia']!r}", f"{key}.inertia")
    if "nominal" in spec:
        string(spec["nominal"], path, f"{key}.nominal")
    if "mass_error" in spec:
        error = number(spec["mass_error"], path, f"{key}.mass_error")
        if error <= -1.0:
            raise DescriptionError(path, f"mass_error must be above -1 (masses stay positive), got {error}",
                                   f"{key}.mass_error")
        spec["mass_error"] = error
    return spec


def _scenario(item, path, key) -> tuple:
    """(reference, start, duration, adaptation keys) of one scenario mapping."""
    if not isinstance(item, dict):
        raise DescriptionError(path, "a scenario is a mapping", key)
    mapping(item, path, key, _SCENARIO_KEYS)
    reference = _reference(item.get("reference"), path, f"{key}.reference")
    start = _start(item.get("start", "reference"), path, f"{key}.start")
    duration = positive_number(item.get("duration", 20.0), path, f"{key}.duration", "duration [s]")
    return reference, start, duration, _adaptation(item.get("adaptation"), path, f"{key}.adaptation")


def check_scenarios(scenarios: dict, path) -> dict:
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
    names = [name for name in scenarios if name not in _RESERVED]
    for name in names:
        _scenario(scenarios[name], path, f"scenarios.{name}")
    _adaptation(scenarios.get("adaptation"), path, "scenarios.adaptation")
    if "default" in scenarios and (not isinstance(scenarios["default"], str) or scenarios["default"] not in names):
        raise DescriptionError(
            path, f"{scenarios['default']!r} is not a scenario; scenarios are: {', '.join(names) or 'none'}",
            "scenarios.default",
        )
    return scenarios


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
    key = f"scenarios.{name}"
    reference, start, duration, overrides = _scenario(scenarios[name], path, key)
    if reference.dim != robot.task_dim:
        raise DescriptionError(
            path, f"the reference has {reference.dim} coordinates, the task has {robot.task_dim}", f"{key}.reference"
        )
    for joint in start or {}:
        if joint not in robot.active_joints:
            raise NameNotFoundError("active joint", joint, robot.active_joints, f"{path.name}, {key}.start")
    spec = _adaptation(scenarios.get("adaptation"), path, "scenarios.adaptation")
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
    return Scenario(name=name, reference=reference, start=start, duration=duration, adaptation=adaptation)

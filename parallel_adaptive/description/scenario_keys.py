"""The readers of a scenario's keys: its reference, start, adaptation and gains, checked for form.

:func:`read_scenario` reads one scenario of a sidecar's ``scenarios`` mapping with
the readers of each key (:func:`read_reference`, :func:`read_start`,
:func:`read_adaptation`, :func:`read_gains`); the names it uses are checked against
the robot by :func:`~parallel_adaptive.description.scenarios.load_scenario`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import DescriptionError
from ..references import Circle, PoseCircle, Reference, SetPoint
from .values import mapping, number, number_list, parse_angle, positive_number, string, vector3

#: Keys of ``scenarios`` that are not scenarios.
RESERVED = ("default", "adaptation")
#: The keys of one scenario.
SCENARIO_KEYS = ("reference", "start", "duration", "adaptation", "gains")
#: The scale-free gains a scenario may set (fields of :class:`~parallel_adaptive.Gains`).
SCALE_FREE_GAINS = ("bandwidth", "damping", "adaptation", "kinematic_adaptation")
#: The paper's raw gains a scenario may set instead.
RAW_GAINS = ("k1", "k2", "beta1", "beta2")
#: The keys of an ``adaptation`` mapping.
ADAPTATION_KEYS = ("uncertain", "inertia", "nominal", "mass_error")
#: The keys of each type of reference.
REFERENCE_KEYS = {
    "setpoint": ("type", "x", "xyz", "rpy"),
    "circle": ("type", "center", "radius", "omega", "phase"),
    "pose_circle": ("type", "xyz", "rpy", "radius", "omega", "angular_velocity", "phase", "plane"),
}
#: The world planes of a pose circle: the axes they span.
PLANES = {"xy": (0, 1), "yz": (1, 2), "xz": (0, 2), "zx": (0, 2)}
#: The inertial models of the adaptive controllers.
INERTIAS = ("rods", "general")


def _placement(item, path, key) -> pin.SE3:
    """The placement of ``xyz`` [m] and ``rpy`` [rad] (URDF roll, pitch, yaw; zero by default)."""
    xyz = vector3(item["xyz"], path, f"{key}.xyz")
    rpy = item.get("rpy", [0.0, 0.0, 0.0])
    if not isinstance(rpy, list) or len(rpy) != 3:
        raise DescriptionError(path, f'rpy is a list of 3 angles such as [0, "5 deg", 0.1], got {rpy!r}', f"{key}.rpy")
    angles = [parse_angle(angle, path, f"{key}.rpy[{i}]") for i, angle in enumerate(rpy)]
    return pin.SE3(pin.rpy.rpyToMatrix(np.array(angles)), np.array(xyz))


def _setpoint(item, path, key) -> SetPoint:
    """A SetPoint of task coordinates (``x``) or of a placement (``xyz`` and ``rpy``)."""
    if "x" in item and ("xyz" in item or "rpy" in item):
        raise DescriptionError(path, "a set point gives x (task coordinates) or xyz and rpy (a placement, for a "
                               "pose task), not both", key)
    if "x" in item:
        return SetPoint(number_list(item["x"], path, f"{key}.x"))
    if "xyz" not in item:
        raise DescriptionError(path, "a setpoint reference needs 'x' (task coordinates), or 'xyz' and 'rpy' "
                               "(a placement, for a pose task)", key)
    return SetPoint(_placement(item, path, key))


def _pose_circle(item, path, key) -> PoseCircle:
    for name in ("xyz", "radius"):
        if name not in item:
            raise DescriptionError(path, f"a pose_circle reference needs '{name}'", key)
    radius = number(item["radius"], path, f"{key}.radius")
    if radius < 0.0:
        raise DescriptionError(path, f"radius must be a non-negative number, got {radius}", f"{key}.radius")
    plane = item.get("plane", "xy")
    if plane not in PLANES:
        raise DescriptionError(path, f"plane must be one of xy, yz, xz, zx, got {plane!r}", f"{key}.plane")
    return PoseCircle(
        _placement(item, path, key), radius, number(item.get("omega", 1.0), path, f"{key}.omega"),
        vector3(item.get("angular_velocity"), path, f"{key}.angular_velocity"),
        parse_angle(item.get("phase", 0.0), path, f"{key}.phase"), PLANES[plane],
    )


def read_reference(item: Any, path: Path, key: str) -> Reference:
    """A SetPoint, Circle or PoseCircle from a reference mapping, checked key by key.

    Args:
        item: The ``reference`` mapping.
        path: The sidecar, for messages.
        key: Where the mapping is in the sidecar, for messages.

    Raises:
        DescriptionError: No or an unknown ``type``, an unknown or missing key, or a malformed value.
    """
    types = ", ".join(REFERENCE_KEYS)
    if not isinstance(item, dict) or "type" not in item:
        raise DescriptionError(path, f"a reference needs a 'type': {types}", key)
    kind = item["type"]
    if not isinstance(kind, str) or kind not in REFERENCE_KEYS:
        raise DescriptionError(path, f"reference type must be one of {types}, got {kind!r}", f"{key}.type")
    mapping(item, path, key, REFERENCE_KEYS[kind])
    if kind == "setpoint":
        return _setpoint(item, path, key)
    if kind == "pose_circle":
        return _pose_circle(item, path, key)
    for name in ("center", "radius"):
        if name not in item:
            raise DescriptionError(path, f"a {kind} reference needs '{name}'", key)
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


def read_start(value: Any, path: Path, key: str) -> dict[str, float] | None:
    """None for 'reference', else the active joint angles by name [rad or m].

    Args:
        value: The ``start`` value: ``"reference"`` or a mapping of joints to angles.
        path: The sidecar, for messages.
        key: Where the value is in the sidecar, for messages.

    Raises:
        DescriptionError: Neither, or an angle that does not read.
    """
    if value == "reference":
        return None
    if not isinstance(value, dict):
        raise DescriptionError(path, f"start is 'reference' or a mapping of active joints to angles, got {value!r}",
                               key)
    return {joint: parse_angle(angle, path, f"{key}.{joint}") for joint, angle in value.items()}


def read_adaptation(value: Any, path: Path, key: str) -> dict[str, Any]:
    """The keys of an adaptation mapping, checked (the defaults are not filled in).

    Args:
        value: The ``adaptation`` mapping, or None.
        path: The sidecar, for messages.
        key: Where the mapping is in the sidecar, for messages.

    Raises:
        DescriptionError: An unknown key or a malformed value.
    """
    spec = dict(mapping(value, path, key, ADAPTATION_KEYS))
    if "uncertain" in spec:
        uncertain = spec["uncertain"]
        if not isinstance(uncertain, list):
            raise DescriptionError(path, f"expected a list of parameter names, got {uncertain!r}", f"{key}.uncertain")
        names = tuple(string(name, path, f"{key}.uncertain[{i}]") for i, name in enumerate(uncertain))
        if len(set(names)) != len(names):
            raise DescriptionError(path, f"parameters are listed twice: {list(names)}", f"{key}.uncertain")
        spec["uncertain"] = names
    if "inertia" in spec and spec["inertia"] not in INERTIAS:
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


def read_gains(value: Any, path: Path, key: str) -> dict[str, float] | None:
    """Scale-free gains, or the paper's raw gains, by name, from a scenario's ``gains`` mapping.

    Args:
        value: The ``gains`` mapping, or None for none.
        path: The sidecar, for messages.
        key: Where the mapping is in the sidecar, for messages.

    Raises:
        DescriptionError: Not a mapping, an unknown gain, a mix of both kinds, or a gain
            that is not a positive number (a damping ratio of 1 or more).
    """
    if value is None:
        return None
    if not isinstance(value, dict) or not value:
        raise DescriptionError(path, f"gains is a mapping of scale-free gains ({', '.join(SCALE_FREE_GAINS)}) or "
                               f"of the paper's raw gains ({', '.join(RAW_GAINS)}), got {value!r}", key)
    unknown = [name for name in value if name not in SCALE_FREE_GAINS + RAW_GAINS]
    if unknown:
        raise DescriptionError(path, f"unknown gain(s) {unknown}; scale-free gains are {', '.join(SCALE_FREE_GAINS)}, "
                               f"the paper's raw gains {', '.join(RAW_GAINS)}", key)
    raw = [name for name in value if name in RAW_GAINS]
    if raw and len(raw) != len(value):
        raise DescriptionError(path, f"gains are either scale-free ({', '.join(SCALE_FREE_GAINS)}) or the paper's "
                               f"raw gains ({', '.join(RAW_GAINS)}), not both: got {sorted(value)}", key)
    numbers = {name: positive_number(number, path, f"{key}.{name}", name) for name, number in value.items()}
    if numbers.get("damping", 0.0) >= 1.0:
        raise DescriptionError(path, f"damping is a damping ratio in (0, 1), got {numbers['damping']}",
                               f"{key}.damping")
    return numbers


def read_scenario(
    item: Any, path: Path, key: str,
) -> tuple[Reference, dict[str, float] | None, float, dict[str, Any], dict[str, float] | None]:
    """(reference, start, duration, adaptation keys, gains) of one scenario mapping.

    Args:
        item: The scenario's mapping.
        path: The sidecar, for messages.
        key: Where the mapping is in the sidecar, for messages.

    Raises:
        DescriptionError: Not a mapping, an unknown key, or a malformed value.
    """
    if not isinstance(item, dict):
        raise DescriptionError(path, "a scenario is a mapping", key)
    mapping(item, path, key, SCENARIO_KEYS)
    reference = read_reference(item.get("reference"), path, f"{key}.reference")
    start = read_start(item.get("start", "reference"), path, f"{key}.start")
    duration = positive_number(item.get("duration", 20.0), path, f"{key}.duration", "duration [s]")
    gains = read_gains(item.get("gains"), path, f"{key}.gains")
    return reference, start, duration, read_adaptation(item.get("adaptation"), path, f"{key}.adaptation"), gains

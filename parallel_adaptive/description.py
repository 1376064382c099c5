"""Robot descriptions: a URDF (or several leg URDFs) plus a YAML sidecar.

This module only reads and validates files. It turns a sidecar into a frozen
:class:`RobotDescription` and never touches Pinocchio; :mod:`parallel_adaptive.robot`
builds the model from it. The sidecar format is documented in
``docs/description_format.md``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .exceptions import DescriptionError
from .yaml_loader import read_yaml

#: Rows a closure can constrain: translations in the world frame, rotations in the
#: second frame's local frame.
CLOSURE_ROWS = ("tx", "ty", "tz", "rx", "ry", "rz")

#: Task coordinates of an end-effector frame: position components in the world frame,
#: and rotation angles about a fixed world axis (for ends that rotate about it only).
TASK_COORDINATES = ("x", "y", "z", "roll", "pitch", "yaw")

CLOSURE_TYPES = ("planar_point", "point", "revolute", "weld", "rows")

_AXES = {"x": 0, "y": 1, "z": 2}

_TOP_LEVEL_KEYS = {
    "name",
    "description",
    "urdf",
    "source",
    "legs",
    "gravity",
    "actuated",
    "frames",
    "closures",
    "end_effector",
    "parameters",
    "rods",
    "parameter_sets",
    "urdf_parameter_set",
    "initial_guess",
    "scenarios",
    # example-parallel-robots convention
    "closed_loop",
    "type",
    "name_mot",
}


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
    text: str = ""
    summary: str = ""  # the sidecar's `description`, on one line


def parse_angle(value: Any, path: Path, key: str) -> float:
    """Read an angle: a number in radians, or a string such as ``"100 deg"``."""
    if isinstance(value, bool):
        raise DescriptionError(path, f"expected an angle, got {value!r}", key)
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, str):
        match = re.fullmatch(r"\s*([-+0-9.eE]+)\s*(deg|rad)?\s*", value)
        if match:
            number = float(match.group(1))
            return math.radians(number) if match.group(2) == "deg" else number
    raise DescriptionError(path, f'expected an angle such as 1.2 or "70 deg", got {value!r}', key)


def _number(value: Any, path: Path, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise DescriptionError(path, f"expected a finite number, got {value!r}", key)
    return float(value)


def _vector3(value: Any, path: Path, key: str, default=(0.0, 0.0, 0.0)) -> tuple[float, float, float]:
    if value is None:
        return tuple(default)
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise DescriptionError(path, f"expected a list of 3 numbers, got {value!r}", key)
    return tuple(_number(x, path, f"{key}[{i}]") for i, x in enumerate(value))


def _string(value: Any, path: Path, key: str) -> str:
    if not isinstance(value, str) or not value:
        raise DescriptionError(path, f"expected a non-empty string, got {value!r}", key)
    return value


def _string_list(value: Any, path: Path, key: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not value:
        raise DescriptionError(path, f"expected a non-empty list of names, got {value!r}", key)
    return tuple(_string(x, path, f"{key}[{i}]") for i, x in enumerate(value))


def _mapping(value: Any, path: Path, key: str) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise DescriptionError(path, f"expected a mapping, got {type(value).__name__}", key)
    return value


def _file(value: Any, base: Path, path: Path, key: str) -> Path:
    name = _string(value, path, key)
    file = (base / name).resolve()
    if not file.is_file():
        raise DescriptionError(path, f"file {name} does not exist (looked for {file.name} in {base.name}/)", key)
    return file


def _closure(item: Any, index: int, path: Path) -> ClosureSpec:
    key = f"closures[{index}]"
    item = _mapping(item, path, key)
    unknown = set(item) - {"name", "frames", "type", "plane", "axis", "rows"}
    if unknown:
        raise DescriptionError(
            path, f"unknown key(s) {sorted(unknown)}; valid keys: axis, frames, name, plane, rows, type", key
        )
    frames = _string_list(item.get("frames"), path, f"{key}.frames")
    if len(frames) != 2:
        raise DescriptionError(path, f"a closure joins exactly 2 frames, got {len(frames)}", f"{key}.frames")
    if frames[0] == frames[1]:
        raise DescriptionError(path, f'a closure joins two different frames, got "{frames[0]}" twice', f"{key}.frames")
    kind = item.get("type", "point")
    if kind not in CLOSURE_TYPES:
        raise DescriptionError(
            path, f"unknown closure type {kind!r}; types are: {', '.join(CLOSURE_TYPES)}", f"{key}.type"
        )
    axis = None
    if kind == "planar_point":
        plane = item.get("plane", "xy")
        if plane not in ("xy", "yz", "xz", "zx"):
            raise DescriptionError(path, f"plane must be one of xy, yz, xz, zx, got {plane!r}", f"{key}.plane")
        rows = tuple("t" + c for c in sorted(plane))
    elif kind == "point":
        rows = ("tx", "ty", "tz")
    elif kind == "weld":
        rows = CLOSURE_ROWS
    elif kind == "revolute":
        name = item.get("axis", "z")
        if name not in _AXES:
            raise DescriptionError(
                path, f"the hinge axis must be x, y or z of the second frame, got {name!r}", f"{key}.axis"
            )
        axis = _AXES[name]
        rows = ("tx", "ty", "tz") + tuple("r" + c for c in "xyz" if c != name)
    else:
        rows = _string_list(item.get("rows"), path, f"{key}.rows")
        bad = [r for r in rows if r not in CLOSURE_ROWS]
        if bad or len(set(rows)) != len(rows):
            raise DescriptionError(
                path, f"rows must be distinct names among {', '.join(CLOSURE_ROWS)}, got {list(rows)}", f"{key}.rows"
            )
        rows = tuple(r for r in CLOSURE_ROWS if r in rows)
    name = item.get("name", f"closure{index}")
    return ClosureSpec(name=_string(name, path, f"{key}.name"), frames=frames, kind=kind, rows=rows, axis=axis)


def _binding(item: Any, path: Path, key: str) -> ParameterBinding:
    item = _mapping(item, path, key)
    unknown = set(item) - {"joint", "frame", "axis", "scale"}
    if unknown:
        raise DescriptionError(path, f"unknown key(s) {sorted(unknown)}; valid keys: axis, frame, joint, scale", key)
    if ("joint" in item) == ("frame" in item):
        raise DescriptionError(path, "a parameter binds exactly one of 'joint' or 'frame'", key)
    kind = "joint" if "joint" in item else "frame"
    axis = item.get("axis", "x")
    if axis not in _AXES:
        raise DescriptionError(path, f"axis must be x, y or z, got {axis!r}", f"{key}.axis")
    scale = _number(item.get("scale", 1.0), path, f"{key}.scale")
    if scale == 0.0:
        raise DescriptionError(path, "scale must be non-zero", f"{key}.scale")
    return ParameterBinding(kind=kind, target=_string(item[kind], path, f"{key}.{kind}"), axis=_AXES[axis], scale=scale)


def _parameter_set(item: Any, path: Path, key: str) -> ParameterSet:
    item = _mapping(item, path, key)
    unknown = set(item) - {"lengths", "masses"}
    if unknown:
        raise DescriptionError(path, f"unknown key(s) {sorted(unknown)}; valid keys: lengths, masses", key)
    lengths = {
        _string(k, path, f"{key}.lengths"): _number(v, path, f"{key}.lengths.{k}")
        for k, v in _mapping(item.get("lengths"), path, f"{key}.lengths").items()
    }
    masses = {
        _string(k, path, f"{key}.masses"): _number(v, path, f"{key}.masses.{k}")
        for k, v in _mapping(item.get("masses"), path, f"{key}.masses").items()
    }
    for name, mass in masses.items():
        if mass <= 0.0:
            raise DescriptionError(path, f"masses must be positive, got {mass}", f"{key}.masses.{name}")
    return ParameterSet(lengths=lengths, masses=masses)


def _read_yaml(path: Path) -> tuple[dict, str]:
    content, text = read_yaml(path)
    if not isinstance(content, dict):
        raise DescriptionError(path, "the sidecar must be a YAML mapping of keys to values")
    return content, text


def _example_robot_data_urdf(name: Any, path: Path) -> Path:
    name = _string(name, path, "source.example_robot_data")
    try:
        import example_robot_data
        from example_robot_data.robots_loader import ROBOTS
    except ImportError as error:  # pragma: no cover - it is a dependency
        raise DescriptionError(path, "example-robot-data is not installed", "source") from error
    if name not in ROBOTS:
        raise DescriptionError(
            path, f'example-robot-data has no robot "{name}"; robots are: {", ".join(sorted(ROBOTS))}', "source"
        )
    robot = example_robot_data.load(name)
    urdf = Path(robot.urdf) if isinstance(robot.urdf, str) else None
    if urdf is None or not urdf.is_file():
        raise DescriptionError(path, f'example-robot-data gives no URDF file for "{name}"', "source")
    return urdf


def load_description(path: str | Path) -> RobotDescription:
    """Read and validate a sidecar file.

    Args:
        path: Path of the YAML sidecar.

    Returns:
        The validated description.

    Raises:
        DescriptionError: The file is missing, malformed, or a key is wrong.
    """
    path = Path(path).resolve()
    if not path.is_file():
        raise DescriptionError(path, "the sidecar file does not exist")
    content, text = _read_yaml(path)
    base = path.parent
    unknown = set(content) - _TOP_LEVEL_KEYS
    if unknown:
        raise DescriptionError(
            path, f"unknown key(s) {sorted(unknown)}; valid keys: {', '.join(sorted(_TOP_LEVEL_KEYS))}"
        )
    gepetto = "closed_loop" in content or "name_mot" in content
    if gepetto:
        mixed = sorted({"actuated", "closures"} & set(content))
        if mixed:
            raise DescriptionError(
                path,
                f"{' and '.join(mixed)} cannot be given with closed_loop/name_mot (the example-parallel-robots "
                "convention); use one convention: actuated and closures, or name_mot, closed_loop and type",
                mixed[0],
            )
    elif "type" in content:
        raise DescriptionError(
            path,
            "type belongs to the example-parallel-robots convention (with closed_loop and name_mot); "
            "give each closure's type inside its item of closures",
            "type",
        )

    # --- the URDF tree
    urdf = None
    if "source" in content and "urdf" in content:
        raise DescriptionError(path, "give one of urdf and source, not both", "source")
    if "source" in content:
        source = _mapping(content["source"], path, "source")
        if set(source) != {"example_robot_data"}:
            raise DescriptionError(path, "source must be {example_robot_data: NAME}", "source")
        urdf = _example_robot_data_urdf(source["example_robot_data"], path)
    elif "urdf" in content:
        urdf = _file(content["urdf"], base, path, "urdf")
    elif gepetto and (base / "robot.urdf").is_file():
        urdf = (base / "robot.urdf").resolve()
    legs = []
    for index, item in enumerate(content.get("legs") or []):
        key = f"legs[{index}]"
        item = _mapping(item, path, key)
        allowed = {"urdf", "prefix", "parent", "xyz", "rpy", "joint", "joint_name", "axis"}
        if set(item) - allowed:
            raise DescriptionError(
                path, f"unknown key(s) {sorted(set(item) - allowed)}; valid keys: {', '.join(sorted(allowed))}", key
            )
        joint_type = item.get("joint", "fixed")
        if joint_type not in ("fixed", "revolute", "prismatic", "continuous"):
            raise DescriptionError(
                path, f"joint must be fixed, revolute, prismatic or continuous, got {joint_type!r}", f"{key}.joint"
            )
        prefix = item.get("prefix", f"leg{index + 1}_")
        legs.append(
            LegSpec(
                urdf=_file(item.get("urdf"), base, path, f"{key}.urdf"),
                prefix=_string(prefix, path, f"{key}.prefix"),
                parent=item.get("parent"),
                xyz=_vector3(item.get("xyz"), path, f"{key}.xyz"),
                rpy=_vector3(item.get("rpy"), path, f"{key}.rpy"),
                joint_type=joint_type,
                joint_name=_string(item.get("joint_name", f"{prefix}mount"), path, f"{key}.joint_name"),
                axis=_vector3(item.get("axis"), path, f"{key}.axis", default=(0.0, 0.0, 1.0)),
            )
        )
    if urdf is None and not legs:
        raise DescriptionError(path, "no robot tree: give 'urdf', 'source' or 'legs'")

    # --- actuation and closures
    if gepetto:
        actuated = _string_list(content.get("name_mot"), path, "name_mot")
        pairs = content.get("closed_loop") or []
        types = content.get("type") or []
        if not isinstance(pairs, list) or not isinstance(types, list) or len(pairs) != len(types):
            raise DescriptionError(path, "closed_loop and type must be lists of the same length", "closed_loop")
        closures = []
        for index, (pair, kind) in enumerate(zip(pairs, types, strict=True)):
            kind = str(kind).lower()
            if kind not in ("6d", "3d"):
                raise DescriptionError(path, f"closure types are 6d or 3d, got {kind!r}", f"type[{index}]")
            closures.append(
                _closure({"name": f"closed_loop{index}", "frames": pair, "type": "weld" if kind == "6d" else "point"},
                         index, path)
            )
    else:
        actuated = _string_list(content.get("actuated"), path, "actuated")
        items = content.get("closures") or []
        if not isinstance(items, list):
            raise DescriptionError(path, "expected a list of closures", "closures")
        closures = [_closure(item, index, path) for index, item in enumerate(items)]
    if len(set(actuated)) != len(actuated):
        raise DescriptionError(path, f"actuated joints are listed twice: {list(actuated)}", "actuated")
    names = [c.name for c in closures]
    if len(set(names)) != len(names):
        raise DescriptionError(path, f"closure names must be unique, got {names}", "closures")

    # --- end-effector
    end_effector, task = None, ()
    if content.get("end_effector") is not None:
        item = _mapping(content["end_effector"], path, "end_effector")
        if set(item) - {"frame", "task"}:
            raise DescriptionError(path, "valid keys: frame, task", "end_effector")
        end_effector = _string(item.get("frame"), path, "end_effector.frame")
        task = _string_list(item.get("task"), path, "end_effector.task")
        bad = [t for t in task if t not in TASK_COORDINATES]
        if bad or len(set(task)) != len(task):
            raise DescriptionError(
                path, f"task coordinates are distinct names among {', '.join(TASK_COORDINATES)}, got {list(task)}",
                "end_effector.task",
            )

    # --- extra frames
    frames = []
    for name, item in _mapping(content.get("frames"), path, "frames").items():
        key = f"frames.{name}"
        item = _mapping(item, path, key)
        if set(item) - {"parent", "xyz", "rpy"}:
            raise DescriptionError(path, "valid keys: parent, rpy, xyz", key)
        frames.append(
            FrameSpec(
                name=_string(name, path, key),
                parent=_string(item.get("parent"), path, f"{key}.parent"),
                xyz=_vector3(item.get("xyz"), path, f"{key}.xyz"),
                rpy=_vector3(item.get("rpy"), path, f"{key}.rpy"),
            )
        )

    # --- parameters, rods, sets
    parameters = {}
    for name, item in _mapping(content.get("parameters"), path, "parameters").items():
        key = f"parameters.{name}"
        items = item if isinstance(item, list) else [item]
        parameters[_string(name, path, key)] = tuple(_binding(x, path, key) for x in items)
    rods = []
    for link, item in _mapping(content.get("rods"), path, "rods").items():
        ends = _string_list(item, path, f"rods.{link}")
        if len(ends) != 2:
            raise DescriptionError(path, f"a rod runs between exactly 2 frames, got {list(ends)}", f"rods.{link}")
        rods.append(RodSpec(link=_string(link, path, "rods"), start=ends[0], end=ends[1]))
    sets = {
        _string(name, path, "parameter_sets"): _parameter_set(item, path, f"parameter_sets.{name}")
        for name, item in _mapping(content.get("parameter_sets"), path, "parameter_sets").items()
    }
    for set_name, values in sets.items():
        for name in values.lengths:
            if name not in parameters:
                raise DescriptionError(
                    path,
                    f'"{name}" is not a kinematic parameter; parameters are: {", ".join(sorted(parameters)) or "none"}',
                    f"parameter_sets.{set_name}.lengths",
                )
    urdf_set = content.get("urdf_parameter_set")
    if urdf_set is not None and urdf_set not in sets:
        raise DescriptionError(
            path, f"{urdf_set!r} is not a parameter set; sets are: {', '.join(sorted(sets))}", "urdf_parameter_set"
        )
    guess = {
        _string(k, path, "initial_guess"): parse_angle(v, path, f"initial_guess.{k}")
        for k, v in _mapping(content.get("initial_guess"), path, "initial_guess").items()
    }
    gravity = content.get("gravity")
    if gravity is not None:
        gravity = _vector3(gravity, path, "gravity")
    name = content.get("name", path.parent.name if path.stem in ("robot", "sidecar") else path.stem)
    return RobotDescription(
        name=_string(name, path, "name"),
        path=path,
        urdf=urdf,
        legs=tuple(legs),
        gravity=gravity,
        actuated=actuated,
        frames=tuple(frames),
        closures=tuple(closures),
        end_effector=end_effector,
        task=task,
        parameters=parameters,
        rods=tuple(rods),
        parameter_sets=sets,
        urdf_parameter_set=urdf_set,
        initial_guess=guess,
        scenarios=_mapping(content.get("scenarios"), path, "scenarios"),
        text=text,
        summary=" ".join(str(content.get("description") or "").split()),
    )


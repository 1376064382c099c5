"""Robot descriptions: a URDF (or several leg URDFs) plus a YAML sidecar.

This module only reads and validates files. It turns a sidecar into a frozen
:class:`RobotDescription` and never touches Pinocchio; :mod:`parallel_adaptive.kinematics.robot`
builds the model from it. The sidecar format is documented in
``docs/description_format.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..exceptions import DescriptionError
from ..native_output import call_quietly, one_line
from .values import (
    axis_name,
    existing_file,
    list_of,
    mapping,
    number,
    parse_angle,
    string,
    string_list,
    vector3,
)
from .yaml_loader import read_yaml

#: Rows a closure can constrain: translations in the world frame, rotations in the
#: second frame's local frame.
CLOSURE_ROWS = ("tx", "ty", "tz", "rx", "ry", "rz")

#: Task coordinates of an end-effector frame: position components in the world frame,
#: and rotation angles about a fixed world axis (for ends that rotate about it only).
TASK_COORDINATES = ("x", "y", "z", "roll", "pitch", "yaw")

CLOSURE_TYPES = ("planar_point", "point", "revolute", "weld", "rows")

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


# -- closures ----------------------------------------------------------------------------
def _closure_rows(item: dict, kind: str, path: Path, key: str) -> tuple[tuple[str, ...], int | None]:
    if kind == "planar_point":
        plane = item.get("plane", "xy")
        if plane not in ("xy", "yz", "xz", "zx"):
            raise DescriptionError(path, f"plane must be one of xy, yz, xz, zx, got {plane!r}", f"{key}.plane")
        return tuple("t" + c for c in sorted(plane)), None
    if kind == "point":
        return ("tx", "ty", "tz"), None
    if kind == "weld":
        return CLOSURE_ROWS, None
    if kind == "revolute":
        axis = axis_name(
            item.get("axis", "z"), path, f"{key}.axis", "the hinge axis must be x, y or z of the second frame"
        )
        name = "xyz"[axis]
        return ("tx", "ty", "tz") + tuple("r" + c for c in "xyz" if c != name), axis
    rows = string_list(item.get("rows"), path, f"{key}.rows")
    bad = [r for r in rows if r not in CLOSURE_ROWS]
    if bad or len(set(rows)) != len(rows):
        raise DescriptionError(
            path, f"rows must be distinct names among {', '.join(CLOSURE_ROWS)}, got {list(rows)}", f"{key}.rows"
        )
    return tuple(r for r in CLOSURE_ROWS if r in rows), None


def _closure(item: Any, index: int, path: Path) -> ClosureSpec:
    key = f"closures[{index}]"
    item = mapping(item, path, key, ("name", "frames", "type", "plane", "axis", "rows"))
    frames = string_list(item.get("frames"), path, f"{key}.frames")
    if len(frames) != 2:
        raise DescriptionError(path, f"a closure joins exactly 2 frames, got {len(frames)}", f"{key}.frames")
    if frames[0] == frames[1]:
        raise DescriptionError(path, f'a closure joins two different frames, got "{frames[0]}" twice', f"{key}.frames")
    kind = item.get("type", "point")
    if kind not in CLOSURE_TYPES:
        raise DescriptionError(
            path, f"unknown closure type {kind!r}; types are: {', '.join(CLOSURE_TYPES)}", f"{key}.type"
        )
    rows, axis = _closure_rows(item, kind, path, key)
    name = item.get("name", f"closure{index}")
    return ClosureSpec(name=string(name, path, f"{key}.name"), frames=frames, kind=kind, rows=rows, axis=axis)


def _gepetto_closures(content: dict, path: Path) -> list[ClosureSpec]:
    """The closures of the example-parallel-robots convention (closed_loop and type)."""
    pairs = content.get("closed_loop") or []
    types = content.get("type") or []
    if not isinstance(pairs, list) or not isinstance(types, list) or len(pairs) != len(types):
        raise DescriptionError(path, "closed_loop and type must be lists of the same length", "closed_loop")
    closures = []
    for index, (pair, kind) in enumerate(zip(pairs, types, strict=True)):
        kind = str(kind).lower()
        if kind not in ("6d", "3d"):
            raise DescriptionError(path, f"closure types are 6d or 3d, got {kind!r}", f"type[{index}]")
        spec = {"name": f"closed_loop{index}", "frames": pair, "type": "weld" if kind == "6d" else "point"}
        closures.append(_closure(spec, index, path))
    return closures


def _actuation(content: dict, path: Path, gepetto: bool) -> tuple[tuple[str, ...], tuple[ClosureSpec, ...]]:
    if gepetto:
        actuated = string_list(content.get("name_mot"), path, "name_mot")
        closures = _gepetto_closures(content, path)
    else:
        actuated = string_list(content.get("actuated"), path, "actuated")
        items = list_of(content.get("closures"), path, "closures", "closures")
        closures = [_closure(item, index, path) for index, item in enumerate(items)]
    if len(set(actuated)) != len(actuated):
        raise DescriptionError(path, f"actuated joints are listed twice: {list(actuated)}", "actuated")
    names = [c.name for c in closures]
    if len(set(names)) != len(names):
        raise DescriptionError(path, f"closure names must be unique, got {names}", "closures")
    return actuated, tuple(closures)


# -- parameters ----------------------------------------------------------------------------
def _binding(item: Any, path: Path, key: str) -> ParameterBinding:
    item = mapping(item, path, key, ("joint", "frame", "axis", "scale"))
    if ("joint" in item) == ("frame" in item):
        raise DescriptionError(path, "a parameter binds exactly one of 'joint' or 'frame'", key)
    kind = "joint" if "joint" in item else "frame"
    axis = axis_name(item.get("axis", "x"), path, f"{key}.axis", "axis must be x, y or z")
    scale = number(item.get("scale", 1.0), path, f"{key}.scale")
    if scale == 0.0:
        raise DescriptionError(path, "scale must be non-zero", f"{key}.scale")
    return ParameterBinding(kind=kind, target=string(item[kind], path, f"{key}.{kind}"), axis=axis, scale=scale)


def _parameters(value: Any, path: Path) -> dict[str, tuple[ParameterBinding, ...]]:
    parameters = {}
    for name, item in mapping(value, path, "parameters").items():
        key = f"parameters.{name}"
        items = item if isinstance(item, list) else [item]
        if not items:
            raise DescriptionError(path, "a parameter needs at least one binding", key)
        parameters[string(name, path, key)] = tuple(
            _binding(x, path, key if len(items) == 1 else f"{key}[{i}]") for i, x in enumerate(items)
        )
    return parameters


def _parameter_set(item: Any, path: Path, key: str) -> ParameterSet:
    item = mapping(item, path, key, ("lengths", "masses"))
    lengths = {
        string(k, path, f"{key}.lengths"): number(v, path, f"{key}.lengths.{k}")
        for k, v in mapping(item.get("lengths"), path, f"{key}.lengths").items()
    }
    masses = {
        string(k, path, f"{key}.masses"): number(v, path, f"{key}.masses.{k}")
        for k, v in mapping(item.get("masses"), path, f"{key}.masses").items()
    }
    for name, mass in masses.items():
        if mass <= 0.0:
            raise DescriptionError(path, f"masses must be positive, got {mass}", f"{key}.masses.{name}")
    return ParameterSet(lengths=lengths, masses=masses)


def _parameter_sets(content: dict, parameters: dict, path: Path) -> tuple[dict[str, ParameterSet], str | None]:
    sets = {
        string(name, path, "parameter_sets"): _parameter_set(item, path, f"parameter_sets.{name}")
        for name, item in mapping(content.get("parameter_sets"), path, "parameter_sets").items()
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
    if urdf_set is not None and (not isinstance(urdf_set, str) or urdf_set not in sets):
        raise DescriptionError(
            path, f"{urdf_set!r} is not a parameter set; sets are: {', '.join(sorted(sets))}", "urdf_parameter_set"
        )
    return sets, urdf_set


def _rods(value: Any, path: Path) -> tuple[RodSpec, ...]:
    rods = []
    for link, item in mapping(value, path, "rods").items():
        ends = string_list(item, path, f"rods.{link}")
        if len(ends) != 2:
            raise DescriptionError(path, f"a rod runs between exactly 2 frames, got {list(ends)}", f"rods.{link}")
        rods.append(RodSpec(link=string(link, path, "rods"), start=ends[0], end=ends[1]))
    return tuple(rods)


# -- frames, end-effector ------------------------------------------------------------------
def _frames(value: Any, path: Path) -> tuple[FrameSpec, ...]:
    frames = []
    for name, item in mapping(value, path, "frames").items():
        key = f"frames.{name}"
        item = mapping(item, path, key, ("parent", "xyz", "rpy"))
        frames.append(
            FrameSpec(
                name=string(name, path, key),
                parent=string(item.get("parent"), path, f"{key}.parent"),
                xyz=vector3(item.get("xyz"), path, f"{key}.xyz"),
                rpy=vector3(item.get("rpy"), path, f"{key}.rpy"),
            )
        )
    return tuple(frames)


def _end_effector(value: Any, path: Path) -> tuple[str | None, tuple[str, ...]]:
    if value is None:
        return None, ()
    item = mapping(value, path, "end_effector", ("frame", "task"))
    frame = string(item.get("frame"), path, "end_effector.frame")
    task = string_list(item.get("task"), path, "end_effector.task")
    bad = [t for t in task if t not in TASK_COORDINATES]
    if bad or len(set(task)) != len(task):
        raise DescriptionError(
            path, f"task coordinates are distinct names among {', '.join(TASK_COORDINATES)}, got {list(task)}",
            "end_effector.task",
        )
    return frame, task


# -- the tree ----------------------------------------------------------------------------
def _example_robot_data_urdf(name: Any, path: Path) -> Path:
    name = string(name, path, "source.example_robot_data")
    try:
        import example_robot_data
        from example_robot_data.robots_loader import ROBOTS
    except ImportError as error:  # pragma: no cover - it is a dependency
        raise DescriptionError(path, "example-robot-data is not installed", "source") from error
    if name not in ROBOTS:
        raise DescriptionError(
            path, f'example-robot-data has no robot "{name}"; robots are: {", ".join(sorted(ROBOTS))}', "source"
        )
    try:
        robot, _ = call_quietly(example_robot_data.load, name)
    except Exception as error:  # it builds Pinocchio models and may raise anything
        raise DescriptionError(
            path, f'example-robot-data cannot load "{name}" ({type(error).__name__}: {one_line(error)})', "source"
        ) from error
    urdf = Path(robot.urdf) if isinstance(robot.urdf, str) else None
    if urdf is None or not urdf.is_file():
        raise DescriptionError(path, f'example-robot-data gives no URDF file for "{name}"', "source")
    return urdf


_LEG_KEYS = ("urdf", "prefix", "parent", "xyz", "rpy", "joint", "joint_name", "axis")


def _leg(item: Any, index: int, base: Path, path: Path) -> LegSpec:
    key = f"legs[{index}]"
    item = mapping(item, path, key, _LEG_KEYS)
    joint_type = item.get("joint", "fixed")
    if joint_type not in ("fixed", "revolute", "prismatic", "continuous"):
        raise DescriptionError(
            path, f"joint must be fixed, revolute, prismatic or continuous, got {joint_type!r}", f"{key}.joint"
        )
    prefix = string(item.get("prefix", f"leg{index + 1}_"), path, f"{key}.prefix")
    parent = item.get("parent")
    axis = vector3(item.get("axis"), path, f"{key}.axis", default=(0.0, 0.0, 1.0))
    if joint_type != "fixed" and not any(axis):
        raise DescriptionError(path, f"the axis of a {joint_type} mount joint must be non-zero", f"{key}.axis")
    return LegSpec(
        urdf=existing_file(item.get("urdf"), base, path, f"{key}.urdf"),
        prefix=prefix,
        parent=None if parent is None else string(parent, path, f"{key}.parent"),
        xyz=vector3(item.get("xyz"), path, f"{key}.xyz"),
        rpy=vector3(item.get("rpy"), path, f"{key}.rpy"),
        joint_type=joint_type,
        joint_name=string(item.get("joint_name", f"{prefix}mount"), path, f"{key}.joint_name"),
        axis=axis,
    )


def _tree(content: dict, path: Path, gepetto: bool) -> tuple[Path | None, tuple[LegSpec, ...]]:
    """The main URDF (``urdf``, ``source`` or ``robot.urdf``) and the legs."""
    base = path.parent
    urdf = None
    if "source" in content and "urdf" in content:
        raise DescriptionError(path, "give one of urdf and source, not both", "source")
    if "source" in content:
        source = mapping(content["source"], path, "source", ("example_robot_data",))
        if "example_robot_data" not in source:
            raise DescriptionError(path, "source must be {example_robot_data: NAME}", "source")
        urdf = _example_robot_data_urdf(source["example_robot_data"], path)
    elif "urdf" in content:
        urdf = existing_file(content["urdf"], base, path, "urdf")
    elif gepetto and (base / "robot.urdf").is_file():
        urdf = (base / "robot.urdf").resolve()
    legs = tuple(_leg(item, i, base, path) for i, item in enumerate(list_of(content.get("legs"), path, "legs", "legs")))
    if urdf is None and not legs:
        raise DescriptionError(path, "no robot tree: give 'urdf', 'source' or 'legs'")
    return urdf, legs


def _convention(content: dict, path: Path) -> bool:
    """True for the example-parallel-robots convention; refuses a mix of the two."""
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
    return gepetto


def _scenarios(value: Any, path: Path) -> dict[str, Any]:
    from .scenarios import check_scenarios  # scenarios.py reads its values with this module's helpers

    return check_scenarios(mapping(value, path, "scenarios"), path)


def load_description(path: str | Path) -> RobotDescription:
    """Read and validate a sidecar file.

    Every mapping of the sidecar, at every level, is checked for unknown keys, and
    every value for its type (numbers finite, durations and masses positive, ...);
    names (joints, frames, links) are checked when the model is built.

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
    content, text = read_yaml(path)
    if not isinstance(content, dict):
        raise DescriptionError(path, "the sidecar must be a YAML mapping of keys to values")
    mapping(content, path, None, _TOP_LEVEL_KEYS)
    gepetto = _convention(content, path)
    urdf, legs = _tree(content, path, gepetto)
    actuated, closures = _actuation(content, path, gepetto)
    end_effector, task = _end_effector(content.get("end_effector"), path)
    parameters = _parameters(content.get("parameters"), path)
    sets, urdf_set = _parameter_sets(content, parameters, path)
    guess = {
        string(k, path, "initial_guess"): parse_angle(v, path, f"initial_guess.{k}")
        for k, v in mapping(content.get("initial_guess"), path, "initial_guess").items()
    }
    gravity = content.get("gravity")
    name = content.get("name", path.parent.name if path.stem in ("robot", "sidecar") else path.stem)
    return RobotDescription(
        name=string(name, path, "name"),
        path=path,
        urdf=urdf,
        legs=legs,
        gravity=None if gravity is None else vector3(gravity, path, "gravity"),
        actuated=actuated,
        frames=_frames(content.get("frames"), path),
        closures=closures,
        end_effector=end_effector,
        task=task,
        parameters=parameters,
        rods=_rods(content.get("rods"), path),
        parameter_sets=sets,
        urdf_parameter_set=urdf_set,
        initial_guess=guess,
        scenarios=_scenarios(content.get("scenarios"), path),
        text=text,
        summary=" ".join(str(content.get("description") or "").split()),
    )

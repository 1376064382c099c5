"""Readers of the sidecar's mechanism: the tree, its frames, the actuation and the closures.

The tree is a URDF (``urdf``, ``source``, or ``robot.urdf`` of the
example-parallel-robots convention) and its ``legs``; ``frames`` adds operational
frames, ``end_effector`` names the task; ``actuated`` (and ``redundant``, the
actuated joints of a redundantly actuated mechanism that the others determine) and ``closures`` (or
``name_mot``, ``closed_loop`` and ``type`` of the example-parallel-robots
convention) give the actuation and the loop closures. Each reader takes the
sidecar's content or value and its path, and raises a
:class:`~parallel_adaptive.DescriptionError` naming the key at fault.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..exceptions import DescriptionError
from ..native_output import call_quietly, one_line
from .specs import ClosureSpec, FrameSpec, JointConversion, LegSpec
from .values import (
    axis_name,
    existing_file,
    list_of,
    mapping,
    string,
    string_list,
    vector3,
)

#: Rows a closure can constrain: translations in the world frame, rotations in the
#: second frame's local frame.
CLOSURE_ROWS = ("tx", "ty", "tz", "rx", "ry", "rz")

#: Task coordinates of an end-effector frame: position components in the world frame,
#: and rotation angles about a fixed world axis (for ends that rotate about it only).
TASK_COORDINATES = ("x", "y", "z", "roll", "pitch", "yaw")

#: The task of a full pose (3-D position and orientation on SE(3)); given alone.
POSE_TASK = "pose"

CLOSURE_TYPES = ("planar_point", "point", "revolute", "weld", "rows")

#: The keys of a closure beyond name, frames and type, each with the one type that reads it.
CLOSURE_TYPE_KEYS = {"plane": "planar_point", "axis": "revolute", "rows": "rows"}

#: Pinocchio joints a URDF joint can be turned into (``joints``): a ball joint
#: (quaternion configuration, or ZYX Euler angles), a universal joint of two axes, a
#: joint locked at its neutral value, a 3-D translation, a planar joint and a free flyer.
JOINT_TYPES = ("spherical", "spherical_zyx", "universal", "fixed", "translation", "planar", "free_flyer")

#: The example-parallel-robots convention's ``joint_type`` values and theirs here.
_GEPETTO_JOINT_TYPES = {"SPHERICAL": "spherical", "FIXED": "fixed"}


# -- convention, closures, actuation -------------------------------------------------------
def read_convention(content: dict, path: Path) -> bool:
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
    for extra, owner in CLOSURE_TYPE_KEYS.items():
        if extra in item and kind != owner:
            own = [name for name, of in CLOSURE_TYPE_KEYS.items() if of == kind]
            takes = f"{own[0]} besides name, frames and type" if own else "name, frames and type only"
            default = "" if "type" in item else f" (without a type it is point: give type: {owner})"
            raise DescriptionError(
                path, f"{extra} is given for {owner} closures only, not {kind}; a {kind} closure takes "
                f"{takes}{default}", f"{key}.{extra}",
            )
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


def read_redundant(content: dict, actuated: tuple[str, ...], path: Path) -> tuple[str, ...]:
    """The ``redundant`` actuated joints: some of ``actuated``, not all, without repeats."""
    if content.get("redundant") is None:
        return ()
    redundant = string_list(content["redundant"], path, "redundant")
    unknown = [name for name in redundant if name not in actuated]
    if unknown:
        raise DescriptionError(
            path, f"redundant names actuated joints whose motion the closures determine, but {unknown} "
            f"{'is' if len(unknown) == 1 else 'are'} not actuated; the actuated joints are {list(actuated)}",
            "redundant",
        )
    if len(set(redundant)) != len(redundant):
        raise DescriptionError(path, f"redundant joints are listed twice: {list(redundant)}", "redundant")
    if redundant and len(redundant) == len(actuated):
        raise DescriptionError(path, "redundant lists every actuated joint; at least one must drive the mechanism",
                               "redundant")
    return tuple(redundant)


def read_actuation(content: dict, path: Path, gepetto: bool) -> tuple[tuple[str, ...], tuple[ClosureSpec, ...]]:
    """The actuated joints and the closures, each list without repeats."""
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


# -- joint conversions ----------------------------------------------------------------
def _universal_axes(value: Any, path: Path, key: str) -> tuple[int, int]:
    text = value if isinstance(value, str) else None
    if text is None or len(text) != 2 or any(c not in "xyz" for c in text) or text[0] == text[1]:
        raise DescriptionError(
            path, f"a universal joint's axes are two different axis names such as xy or zx, got {value!r}", key
        )
    return "xyz".index(text[0]), "xyz".index(text[1])


def _conversion(joint: str, value: Any, path: Path, key: str) -> JointConversion:
    """One conversion: a type name (``universal_xy`` names the axes), or ``{type, axes}``."""
    if isinstance(value, dict):
        item = mapping(value, path, key, ("type", "axes"))
        kind, axes = item.get("type"), item.get("axes")
    else:
        kind, axes = value, None
        if isinstance(kind, str) and kind.startswith("universal_"):
            kind, axes = "universal", kind[len("universal_"):]
    if kind not in JOINT_TYPES:
        raise DescriptionError(
            path, f"unknown joint type {kind!r}; types are: {', '.join(JOINT_TYPES)} (universal_xy names the "
            "axes of a universal joint)", key,
        )
    if kind == "universal":
        if axes is None:
            raise DescriptionError(path, "a universal joint needs its axes, e.g. universal_xy or "
                                   "{type: universal, axes: xy}", key)
        return JointConversion(joint, kind, _universal_axes(axes, path, f"{key}.axes"))
    if axes is not None:
        raise DescriptionError(path, f"axes are given for universal joints only, not {kind}", f"{key}.axes")
    return JointConversion(joint, kind)


def _gepetto_conversions(content: dict, path: Path) -> list[JointConversion]:
    """``joint_name`` and ``joint_type`` of the example-parallel-robots convention."""
    names = string_list(content.get("joint_name"), path, "joint_name")
    types = content.get("joint_type") or []
    if not isinstance(types, list) or len(types) != len(names):
        raise DescriptionError(path, "joint_name and joint_type must be lists of the same length", "joint_type")
    conversions = []
    for index, (name, kind) in enumerate(zip(names, types, strict=True)):
        key = f"joint_type[{index}]"
        text = kind.upper() if isinstance(kind, str) else kind
        if text in _GEPETTO_JOINT_TYPES:
            conversions.append(JointConversion(name, _GEPETTO_JOINT_TYPES[text], required=False))
        elif isinstance(text, str) and text.startswith("UJOINT_"):
            axes = _universal_axes(text[7:].lower(), path, key)
            conversions.append(JointConversion(name, "universal", axes, required=False))
        else:
            raise DescriptionError(
                path, f"joint types are SPHERICAL, FIXED or UJOINT_<two axes> such as UJOINT_XY, got {kind!r}", key
            )
    return conversions


def read_conversions(content: dict, path: Path) -> tuple[JointConversion, ...]:
    """The joint conversions: ``joints`` (a mapping), or ``joint_name``/``joint_type`` lists."""
    gepetto = "joint_name" in content or "joint_type" in content
    if gepetto and "joints" in content:
        raise DescriptionError(path, "give joints, or joint_name and joint_type, not both", "joints")
    if gepetto:
        conversions = _gepetto_conversions(content, path)
    else:
        conversions = [_conversion(string(name, path, "joints"), value, path, f"joints.{name}")
                       for name, value in mapping(content.get("joints"), path, "joints").items()]
    names = [c.joint for c in conversions]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise DescriptionError(path, f"joints are converted twice: {repeated}", "joint_name" if gepetto else "joints")
    return tuple(conversions)


# -- frames, end-effector ------------------------------------------------------------------
def read_frames(value: Any, path: Path) -> tuple[FrameSpec, ...]:
    """The operational frames of ``frames``."""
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


def read_end_effector(value: Any, path: Path) -> tuple[str | None, tuple[str, ...]]:
    """The end-effector frame and its task coordinates (``None, ()`` without one)."""
    if value is None:
        return None, ()
    item = mapping(value, path, "end_effector", ("frame", "task"))
    frame = string(item.get("frame"), path, "end_effector.frame")
    task = string_list(item.get("task"), path, "end_effector.task")
    if POSE_TASK in task:
        if len(task) != 1:
            raise DescriptionError(
                path, f"the task '{POSE_TASK}' (the full pose on SE(3)) is given alone, as task: [{POSE_TASK}]; "
                f"got {list(task)}", "end_effector.task",
            )
        return frame, task
    bad = [t for t in task if t not in TASK_COORDINATES]
    if bad or len(set(task)) != len(task):
        raise DescriptionError(
            path, f"task coordinates are distinct names among {', '.join(TASK_COORDINATES)}, or [{POSE_TASK}] "
            f"alone for the full pose, got {list(task)}",
            "end_effector.task",
        )
    return frame, task


# -- the tree ------------------------------------------------------------------------------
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


def _gepetto_urdf(folder: Path) -> Path | None:
    """``robot.urdf`` of the folder, else its only URDF file (None without one)."""
    if (folder / "robot.urdf").is_file():
        return (folder / "robot.urdf").resolve()
    urdfs = sorted(folder.glob("*.urdf"))
    return urdfs[0].resolve() if len(urdfs) == 1 else None


def read_tree(content: dict, path: Path, gepetto: bool) -> tuple[Path | None, tuple[LegSpec, ...]]:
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
    elif gepetto:
        urdf = _gepetto_urdf(base)
    legs = tuple(_leg(item, i, base, path) for i, item in enumerate(list_of(content.get("legs"), path, "legs", "legs")))
    if urdf is None and not legs:
        hint = " (or put robot.urdf beside the sidecar)" if gepetto else ""
        raise DescriptionError(path, f"no robot tree: give 'urdf', 'source' or 'legs'{hint}")
    return urdf, legs

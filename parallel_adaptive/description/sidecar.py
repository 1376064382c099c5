"""Robot descriptions: a URDF (or several leg URDFs) plus a YAML sidecar.

This module only reads and validates files. It turns a sidecar into a frozen
:class:`RobotDescription` and never touches Pinocchio; :mod:`parallel_adaptive.kinematics.robot`
builds the model from it. The sidecar format is documented in
``docs/description_format.md``. The specs live in
:mod:`~parallel_adaptive.description.specs`, the readers of the keys in
:mod:`~parallel_adaptive.description.mechanism_keys` and
:mod:`~parallel_adaptive.description.parameter_keys`; their public names are
importable from here too.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..exceptions import DescriptionError
from .mechanism_keys import (
    CLOSURE_ROWS,
    CLOSURE_TYPES,
    JOINT_TYPES,
    TASK_COORDINATES,
    read_actuation,
    read_convention,
    read_conversions,
    read_end_effector,
    read_frames,
    read_redundant,
    read_tree,
)
from .parameter_keys import read_parameter_sets, read_parameters, read_rods
from .scenarios import check_scenarios
from .specs import (
    ClosureSpec,
    FrameSpec,
    JointConversion,
    LegSpec,
    ParameterBinding,
    ParameterSet,
    RobotDescription,
    RodSpec,
)
from .values import mapping, parse_angle, string, vector3
from .yaml_loader import read_yaml

__all__ = [
    "CLOSURE_ROWS",
    "CLOSURE_TYPES",
    "JOINT_TYPES",
    "TASK_COORDINATES",
    "ClosureSpec",
    "FrameSpec",
    "JointConversion",
    "LegSpec",
    "ParameterBinding",
    "ParameterSet",
    "RobotDescription",
    "RodSpec",
    "load_description",
    "parse_angle",
]

_TOP_LEVEL_KEYS = {
    "name",
    "description",
    "urdf",
    "source",
    "legs",
    "gravity",
    "actuated",
    "redundant",
    "frames",
    "closures",
    "joints",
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
    "joint_name",
    "joint_type",
}


def _read_content(path: Path) -> tuple[dict, str]:
    """The sidecar's mapping and text, its top-level keys checked."""
    if not path.is_file():
        raise DescriptionError(path, "the sidecar file does not exist")
    content, text = read_yaml(path)
    if not isinstance(content, dict):
        raise DescriptionError(path, "the sidecar must be a YAML mapping of keys to values")
    mapping(content, path, None, _TOP_LEVEL_KEYS)
    return content, text


def _initial_guess(value: Any, path: Path) -> dict[str, float]:
    """The angles of ``initial_guess`` [rad], by joint name."""
    return {
        string(k, path, "initial_guess"): parse_angle(v, path, f"initial_guess.{k}")
        for k, v in mapping(value, path, "initial_guess").items()
    }


def _scenarios(value: Any, path: Path) -> dict[str, Any]:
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
    content, text = _read_content(path)
    gepetto = read_convention(content, path)
    urdf, legs = read_tree(content, path, gepetto)
    actuated, closures = read_actuation(content, path, gepetto)
    redundant = read_redundant(content, actuated, path)
    end_effector, task = read_end_effector(content.get("end_effector"), path)
    parameters = read_parameters(content.get("parameters"), path)
    sets, urdf_set = read_parameter_sets(content, parameters, path)
    guess = _initial_guess(content.get("initial_guess"), path)
    gravity = content.get("gravity")
    name = content.get("name", path.parent.name if path.stem in ("robot", "sidecar") else path.stem)
    return RobotDescription(
        name=string(name, path, "name"),
        path=path,
        urdf=urdf,
        legs=legs,
        gravity=None if gravity is None else vector3(gravity, path, "gravity"),
        actuated=actuated,
        frames=read_frames(content.get("frames"), path),
        closures=closures,
        end_effector=end_effector,
        task=task,
        parameters=parameters,
        rods=read_rods(content.get("rods"), path),
        parameter_sets=sets,
        urdf_parameter_set=urdf_set,
        initial_guess=guess,
        scenarios=_scenarios(content.get("scenarios"), path),
        conversions=read_conversions(content, path),
        redundant=redundant,
        lenient=gepetto,
        text=text,
        summary=" ".join(str(content.get("description") or "").split()),
    )

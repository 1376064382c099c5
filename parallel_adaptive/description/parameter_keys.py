"""Readers of the sidecar's parameters: kinematic lengths, parameter sets and rods.

``parameters`` binds each length to placement components, ``parameter_sets`` names
values of the lengths and link masses (``urdf_parameter_set`` the one the URDF was
written from), and ``rods`` gives the links modelled as uniform slender rods. Each
reader takes the sidecar's content or value and its path, and raises a
:class:`~parallel_adaptive.DescriptionError` naming the key at fault.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..exceptions import DescriptionError
from .specs import ParameterBinding, ParameterSet, RodSpec
from .values import axis_name, mapping, number, string, string_list


# -- parameters and sets -------------------------------------------------------------------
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


def read_parameters(value: Any, path: Path) -> dict[str, tuple[ParameterBinding, ...]]:
    """The kinematic parameters, each with its placement bindings."""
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


def read_parameter_sets(content: dict, parameters: dict, path: Path) -> tuple[dict[str, ParameterSet], str | None]:
    """The parameter sets, and the name of the one the URDF was written from (or None)."""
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


def read_rods(value: Any, path: Path) -> tuple[RodSpec, ...]:
    """The links modelled as rods, each between two frames."""
    rods = []
    for link, item in mapping(value, path, "rods").items():
        ends = string_list(item, path, f"rods.{link}")
        if len(ends) != 2:
            raise DescriptionError(path, f"a rod runs between exactly 2 frames, got {list(ends)}", f"rods.{link}")
        rods.append(RodSpec(link=string(link, path, "rods"), start=ends[0], end=ends[1]))
    return tuple(rods)


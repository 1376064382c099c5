"""Where the robots are and how their files are read.

:data:`ROBOTS_DIR` is the folder of the shipped robots, :func:`find_sidecar` resolves
a robot's name or path to its sidecar, :func:`load_blueprint` compiles a sidecar to a
:class:`~parallel_adaptive.description.blueprint.Blueprint` (cached until the file
changes), :func:`parameter_values` reads a parameter set of it and :func:`changed_parameters`
checks new values;
:func:`~parallel_adaptive.kinematics.robot.load_robot` puts them together.
"""

from __future__ import annotations

import importlib.util
import os
import warnings
from collections.abc import Mapping
from pathlib import Path

from ..description.blueprint import Blueprint
from ..description.sidecar import load_description
from ..exceptions import DescriptionError, InvalidInputError, NameNotFoundError, outside_stacklevel
from ..validation import check_finite_scalar


def _robots_dir() -> Path:
    """The shipped robots: robots/ of a source checkout, else the installed copy."""
    checkout = Path(__file__).resolve().parents[2] / "robots"
    if checkout.is_dir():
        return checkout
    spec = importlib.util.find_spec("parallel_adaptive_robots")
    if spec is not None and spec.submodule_search_locations:
        return Path(next(iter(spec.submodule_search_locations)))
    return checkout


#: Folder of the robots shipped with the project.
ROBOTS_DIR = _robots_dir()


def find_sidecar(name_or_path: str | Path) -> Path:
    """Resolve a robot name in robots/ or a path to a sidecar (or its folder).

    A plain name (no folder, no suffix) of a shipped robot is that robot, even where
    the current folder has an entry of that name (a campaign's output folder, say):
    give ``./name`` for the local one. Anything else is a path.

    Raises:
        InvalidInputError: Neither a string nor a path.
        NameNotFoundError: No shipped robot and no file of that name.
        DescriptionError: A folder without a single sidecar, or a URDF instead of its sidecar.
    """
    if not isinstance(name_or_path, (str, os.PathLike)) or str(name_or_path) == "":
        raise InvalidInputError(
            f"a robot is the name of a shipped robot or the path of a sidecar (a str or a path), got "
            f"{name_or_path!r}"
        )
    path = Path(name_or_path)
    text = str(name_or_path)
    plain = len(path.parts) == 1 and not path.suffix and text not in (".", "..") and "/" not in text
    if plain and (ROBOTS_DIR / text).is_dir():
        if path.exists():
            warnings.warn(
                f"'{text}' is a shipped robot and also an entry of the current folder; the shipped robot is "
                f"loaded (give ./{text} to load the local one)", UserWarning, stacklevel=outside_stacklevel(),
            )
        return find_sidecar(ROBOTS_DIR / text)
    if path.suffix.lower() == ".urdf":
        beside = sorted(path.parent.glob("*.yaml")) + sorted(path.parent.glob("*.yml")) if path.parent.is_dir() else []
        hint = f" ({', '.join(str(p) for p in beside)} beside it)" if beside else ""
        raise DescriptionError(path, f"a URDF was given: load_robot takes the YAML sidecar that names it{hint}, "
                                     "or a robot's name (docs/description_format.md)")
    if path.suffix in (".yaml", ".yml") or path.is_file():
        return path
    if path.is_dir():
        candidates = sorted(path.glob("*.yaml")) + sorted(path.glob("*.yml"))
        for c in candidates:
            if c.stem in (path.name, "robot", "sidecar"):
                return c
        if len(candidates) == 1:
            return candidates[0]
        raise DescriptionError(path, "the folder holds no single sidecar; name the YAML file")
    folder = ROBOTS_DIR / str(name_or_path)
    if folder.is_dir():
        return find_sidecar(folder)
    available = sorted(p.name for p in ROBOTS_DIR.iterdir() if p.is_dir()) if ROBOTS_DIR.is_dir() else []
    raise NameNotFoundError("robot", str(name_or_path), available, "robots/ (or give a path to a sidecar)")


_BLUEPRINTS: dict[Path, tuple[float, Blueprint]] = {}


def load_blueprint(path: Path) -> Blueprint:
    """The blueprint of a sidecar (a resolved path), compiled again when the file has changed."""
    mtime = path.stat().st_mtime if path.exists() else 0.0
    cached = _BLUEPRINTS.get(path)
    if cached is None or cached[0] != mtime:
        blueprint = Blueprint(load_description(path))
        _BLUEPRINTS[path] = (mtime, blueprint)
    else:
        blueprint = cached[1]
    return blueprint


def parameter_values(blueprint: Blueprint, parameters: str | None) -> tuple[dict[str, float], dict[str, float], str]:
    """The lengths [m] and link masses [kg] of a parameter set, and the set's name.

    Args:
        blueprint: The compiled sidecar.
        parameters: Name of the parameter set. When the sidecar defines no sets, or
            for ``None``, the URDF's own values (the set's name is then ``"urdf"``).

    Raises:
        NameNotFoundError: The sidecar has no such set, or the set gives the mass of
            a link whose mass cannot be set.
    """
    description = blueprint.description
    lengths = dict(blueprint.urdf_parameters)
    masses = {link: inertia.mass for link, (_, inertia) in blueprint.link_inertias.items()}
    if parameters is None or not description.parameter_sets:
        set_name = "urdf"
    else:
        if parameters not in description.parameter_sets:
            raise NameNotFoundError("parameter set", parameters, description.parameter_sets, description.path.name)
        values = description.parameter_sets[parameters]
        lengths.update(values.lengths)
        for link in values.masses:
            if link not in blueprint.massive_links:
                where = f"{description.path.name}, parameter_sets.{parameters}.masses"
                raise NameNotFoundError("link", link, blueprint.massive_links, where)
        masses.update(values.masses)
        set_name = parameters
    return lengths, masses, set_name


def changed_parameters(blueprint: Blueprint, robot: str, current_lengths: dict[str, float],
                       current_masses: dict[str, float], lengths: Mapping[str, float] | None,
                       masses: Mapping[str, float] | None,
                       changes: Mapping[str, float]) -> tuple[dict[str, float], dict[str, float]]:
    """The lengths [m] and link masses [kg] of a robot with some of them changed, checked.

    Args:
        blueprint: The robot's compiled sidecar (the links whose mass may be set).
        robot: The robot's name, for messages.
        current_lengths: Its kinematic parameter values, by name.
        current_masses: Its link masses, by link name.
        lengths: New kinematic parameter values by name, or None.
        masses: New link masses by link name, or None.
        changes: Either kind by name (a length when the name is a kinematic parameter).

    Returns:
        New dictionaries of every length and of every link mass.

    Raises:
        NameNotFoundError: A name is neither a kinematic parameter nor a link with a mass.
        InvalidInputError: A value is not a positive finite number.
    """
    new_lengths = dict(current_lengths)
    new_masses = dict(current_masses)
    links = blueprint.massive_links
    items = [(k, v, "length") for k, v in (lengths or {}).items()]
    items += [(k, v, "mass") for k, v in (masses or {}).items()]
    for key, value in changes.items():
        items.append((key, value, "length" if key in current_lengths else "mass"))
    for key, value, kind in items:
        check_finite_scalar(value, key)
        if kind == "length":
            if key not in current_lengths:
                raise NameNotFoundError("parameter", key, current_lengths, robot)
            new_lengths[key] = float(value)
        else:
            if key not in links:
                raise NameNotFoundError(
                    "parameter", key, sorted(current_lengths) + links, f"{robot} (lengths or link masses)"
                )
            if value <= 0:
                raise InvalidInputError(f"mass of link '{key}' must be positive, got {value}")
            new_masses[key] = float(value)
    return new_lengths, new_masses

"""The identity of a campaign's robot: its files, its resolved parameter values, the package version.

A campaign names its robot (``five_bar`` or a sidecar path), and every worker
loads it again from its files. Two invocations, or two workers, with the same name
may still load different robots (a mass edited in the sidecar, a regenerated URDF,
another package version), so a campaign also records what the name resolved to:

* ``files``: the SHA-256 of the sidecar and of every URDF file it pulls in
  (``urdf``, the legs' ``urdf``, example-robot-data's file), by their path
  relative to the sidecar's folder (absolute outside it);
* ``parameters``: every length and link mass of the URDF's own values (``urdf``)
  and of each parameter set, as :func:`~parallel_adaptive.load_robot` resolves them;
* ``package_version``;
* ``hash``: the SHA-256 of the three above.

:func:`differences` says what changed between two identities, item by item.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from .errors import RobotChangedError
from .syntax import format_number

#: Differences listed in a message; the rest are counted.
_SHOWN = 8
_KINDS = {"lengths": "length", "masses": "mass"}


def _file_name(path: Path, folder: Path) -> str:
    try:
        return path.relative_to(folder).as_posix()
    except ValueError:
        return str(path)


def robot_identity(robot: str) -> dict[str, Any]:
    """The identity of the robot that ``robot`` (a name in robots/ or a sidecar path) loads here.

    Args:
        robot: The campaign's robot, as the spec names it.

    Returns:
        ``{"hash", "package_version", "files", "parameters"}`` in plain JSON values.

    Raises:
        DescriptionError, NameNotFoundError: The robot cannot be loaded.
    """
    from ... import __version__
    from ...kinematics.robot import load_robot

    base = load_robot(robot, parameters=None)
    description = base.description
    paths = [description.path, *([description.urdf] if description.urdf else []),
             *(leg.urdf for leg in description.legs)]
    files = {}
    for path in paths:
        path = Path(path).resolve()
        files[_file_name(path, description.path.parent)] = hashlib.sha256(path.read_bytes()).hexdigest()
    parameters = {"urdf": {"lengths": dict(base.parameters), "masses": dict(base.masses)}}
    for name, values in description.parameter_sets.items():
        parameters[name] = {"lengths": {**base.parameters, **values.lengths},
                            "masses": {**base.masses, **values.masses}}
    identity = {"package_version": __version__, "files": files, "parameters": parameters}
    text = json.dumps(identity, sort_keys=True)
    return {"hash": hashlib.sha256(text.encode()).hexdigest(), **identity}


def _value(value: object) -> str:
    if value is None:
        return "none"
    return format_number(value) if isinstance(value, float) else str(value)


def _mapping(identity: dict[str, Any], key: str) -> dict[str, Any]:
    value = identity.get(key)
    return value if isinstance(value, dict) else {}


def differences(then: dict[str, Any], now: dict[str, Any]) -> dict[str, tuple[Any, Any]]:
    """What changed from the identity ``then`` to ``now``.

    When the hashes differ but no item does, the hashes themselves are the difference.

    Args:
        then: The identity recorded with the campaign.
        now: The identity of the robot as it loads now.

    Returns:
        ``{what: (now, then)}``, e.g. ``{"file five_bar.yaml": ("<sha256>", "<sha256>"),
        "set nominal: mass AB": (0.25, 0.2), "package version": ("0.2.0", "0.1.0")}``;
        a missing item is None. Empty when the hashes agree.
    """
    if then.get("hash") == now.get("hash"):
        return {}
    found = {}
    old_files, new_files = _mapping(then, "files"), _mapping(now, "files")
    for name in sorted(set(old_files) | set(new_files)):
        if old_files.get(name) != new_files.get(name):
            found[f"file {name}"] = (new_files.get(name), old_files.get(name))
    old_sets, new_sets = _mapping(then, "parameters"), _mapping(now, "parameters")
    for name in sorted(set(old_sets) | set(new_sets)):
        if name not in old_sets or name not in new_sets:
            found[f"parameter set {name}"] = (name in new_sets or None, name in old_sets or None)
            continue
        for kind in ("lengths", "masses"):
            old, new = _mapping(old_sets[name], kind), _mapping(new_sets[name], kind)
            for item in sorted(set(old) | set(new)):
                if old.get(item) != new.get(item):
                    found[f"set {name}: {_KINDS[kind]} {item}"] = (new.get(item), old.get(item))
    if then.get("package_version") != now.get("package_version"):
        found["package version"] = (now.get("package_version"), then.get("package_version"))
    return found or {"hash": (now.get("hash"), then.get("hash"))}


def describe(found: dict[str, tuple[Any, Any]]) -> str:
    """The differences of :func:`differences` in words, old -> new.

    A file is said to be added, changed or no longer used (its hash is not shown), a
    parameter set added or removed, and a value shown as ``then -> now``. The
    first eight differences are listed, the rest counted.

    Args:
        found: ``{what: (now, then)}``, as :func:`differences` returns.

    Returns:
        One line, the differences separated by semicolons.
    """
    words = []
    for what, (now, then) in found.items():
        if what.startswith("file "):
            words.append(f"{what[5:]} {'added' if then is None else 'no longer used' if now is None else 'changed'}")
        elif what.startswith("parameter set "):
            words.append(f"{what} {'added' if then is None else 'removed'}")
        else:
            words.append(f"{what} {_value(then)} -> {_value(now)}")
    more = len(words) - _SHOWN
    return "; ".join(words[:_SHOWN]) + (f"; and {more} more" if more > 0 else "")


def check_robot(robot: str, expected: dict[str, Any], what: str) -> None:
    """Refuse to go on when ``robot`` loads here as another robot than ``expected``.

    Args:
        robot: The campaign's robot (name or sidecar path).
        expected: The identity recorded with the campaign.
        what: What would be done, for the message (``"run 3 (backstepping)"``).

    Raises:
        RobotChangedError: The identities differ.
    """
    found = differences(expected, robot_identity(robot))
    if found:
        raise RobotChangedError(
            f"the robot {robot!r} loaded for {what} is not the campaign's ({describe(found)}); it was not done",
            found,
        )

"""The URDF's visual geometry, its meshes confined to the robot's folder.

:func:`urdf_visuals` builds Pinocchio's visual geometry model of a robot's composed
URDF after :func:`resolve_mesh` has resolved every mesh it names: from the URDF's
folder, from ``package://`` roots that stand for the robot's folder, or from
example-robot-data's installed models, and nowhere else.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ElementTree
from pathlib import Path
from typing import TYPE_CHECKING

import pinocchio as pin

from ..exceptions import DescriptionError, outside_stacklevel
from ..native_output import call_quietly, native_errors, one_line

if TYPE_CHECKING:
    from ..description.sidecar import RobotDescription
    from ..kinematics.robot import ParallelRobot

#: The package name under which example-robot-data's URDFs name their meshes.
EXAMPLE_ROBOT_DATA = "example-robot-data"


def example_robot_data_root() -> Path | None:
    """example-robot-data's installed package folder (``.../example-robot-data``), or None."""
    try:
        from example_robot_data.robots_loader import getModelPath

        root = Path(getModelPath("")).resolve().parent
    except (ImportError, OSError):  # pragma: no cover - it is a dependency
        return None
    return root if root.name == EXAMPLE_ROBOT_DATA else None


def _package_roots(folder: Path, name: str) -> list[Path]:
    """The folders ``package://name/`` may stand for.

    They are the robot's folder or the folder holding it when so named, and
    example-robot-data's installed models.
    """
    roots = [candidate for candidate in (folder, folder.parent) if candidate.name == name]
    if name == EXAMPLE_ROBOT_DATA and (root := example_robot_data_root()) is not None:
        roots.append(root)
    return roots


def _refuse_mesh(urdf: Path, link: str, filename: str, reason: str, folder: Path) -> DescriptionError:
    return DescriptionError(
        urdf, f"link '{link}': mesh '{filename}' {reason}; meshes are read only from the robot's folder "
        f"({folder}) and from package://{folder.name}/..., package://{folder.parent.name}/... (the folder holding "
        f"it) and package://{EXAMPLE_ROBOT_DATA}/...; copy the mesh into the robot's folder and name it by a "
        "path relative to the URDF",
    )


def resolve_mesh(filename: str, urdf: Path, link: str, folder: Path) -> Path:
    """The file a URDF's ``<mesh filename>`` names, confined to the robot's folder.

    A relative path is taken from the URDF's folder, ``file://`` and absolute paths
    as they are, ``package://name/rest`` from the known roots of ``name`` (see
    :func:`_package_roots`). Symbolic links are followed before the check.

    Args:
        filename: The mesh's ``filename`` attribute.
        urdf: The URDF file that names it.
        link: The link whose visual it is (for the message).
        folder: The robot's folder: the sidecar's directory.

    Returns:
        The resolved path (which may not exist).

    Raises:
        DescriptionError: The mesh lies outside the robot's folder and the known
            package roots, or names an unknown package or URL scheme.
    """
    folder = folder.resolve()
    urdf = Path(urdf).resolve()
    if filename.startswith("package://"):
        name, _, rest = filename[len("package://"):].partition("/")
        roots = _package_roots(folder, name)
        if not roots:
            raise _refuse_mesh(urdf, link, filename, f"names the package '{name}', which is not a known one", folder)
        inside = [path for root in roots if (path := (root / rest).resolve()).is_relative_to(root)]
        if not inside:
            reason = f"resolves to {(roots[0] / rest).resolve()}, outside the package folder {roots[0]}"
            raise _refuse_mesh(urdf, link, filename, reason, folder)
        return next((path for path in inside if path.is_file()), inside[0])
    path = filename[len("file://"):] if filename.startswith("file://") else filename
    if "://" in path:
        raise _refuse_mesh(urdf, link, filename, "is a URL, which the viewer does not fetch", folder)
    resolved = (urdf.parent / path).resolve()
    bases = [folder]
    if (root := example_robot_data_root()) is not None and urdf.is_relative_to(root):
        bases.append(root)  # a URDF shipped by example-robot-data may name its own meshes
    if not any(resolved.is_relative_to(base) for base in bases):
        raise _refuse_mesh(urdf, link, filename, f"resolves to {resolved}, outside the robot's folder", folder)
    return resolved


def _link_sources(description: RobotDescription) -> dict[str, Path]:
    """The URDF file each link of the composed tree comes from, by its name there."""
    files = [("", description.urdf)] if description.urdf is not None else []
    files += [(leg.prefix, leg.urdf) for leg in description.legs]
    sources: dict[str, Path] = {}
    for prefix, urdf in files:
        for link in ElementTree.parse(urdf).getroot().findall("link"):
            sources.setdefault(prefix + link.get("name", ""), Path(urdf))
    return sources


def _confined_urdf(robot: ParallelRobot, xml: str) -> tuple[str, list[str]]:
    """The composed URDF with every visual mesh named by its confined absolute path.

    Returns:
        The URDF, and the meshes that do not exist ("link: path").
    """
    description = robot.description
    folder = description.path.parent
    sources = _link_sources(description)
    tree = ElementTree.fromstring(xml)
    missing = []
    for link in tree.findall("link"):
        name = link.get("name", "")
        urdf = sources.get(name, description.urdf or description.path)
        for mesh in link.findall("visual/geometry/mesh"):
            path = resolve_mesh(mesh.get("filename", ""), urdf, name, folder)
            if not path.is_file():
                missing.append(f"{name}: {path}")
            mesh.set("filename", str(path))
    return ElementTree.tostring(tree, encoding="unicode"), missing


def urdf_visuals(robot: ParallelRobot) -> pin.GeometryModel | None:
    """The URDF's visual geometry model, or None when it cannot be built (a missing mesh...).

    The composed URDF is read with every mesh resolved and confined first
    (:func:`resolve_mesh`); when a mesh is missing or Pinocchio cannot read one, a
    ``UserWarning`` says why and None is returned.

    Args:
        robot: The robot (its description and tree).

    Raises:
        DescriptionError: A mesh lies outside the robot's folder (see :func:`resolve_mesh`).
    """
    from ..description.blueprint import compose_urdf

    xml, _ = compose_urdf(robot.description)
    xml, missing = _confined_urdf(robot, xml)
    if missing:
        warnings.warn(f"the URDF visuals of '{robot.name}' cannot be loaded (missing mesh file(s): "
                      f"{'; '.join(missing)}); drawing its joints and rods only", stacklevel=outside_stacklevel())
        return None
    try:
        geometry, output = call_quietly(pin.buildGeomFromUrdfString, robot.model, xml, pin.GeometryType.VISUAL,
                                        package_dirs=[])
    except Exception as error:  # Pinocchio raises RuntimeError or ValueError for unreadable meshes
        reason = "; ".join([_geometry_failure(error), *native_errors(getattr(error, "native_output", ""))])
        warnings.warn(f"the URDF visuals of '{robot.name}' cannot be loaded ({reason}); drawing its joints and rods "
                      "only", stacklevel=outside_stacklevel())
        return None
    errors = native_errors(output)
    if errors:
        warnings.warn(f"the URDF visuals of '{robot.name}' cannot be loaded (Pinocchio's URDF parser: "
                      f"{'; '.join(errors)}); drawing its joints and rods only", stacklevel=outside_stacklevel())
        return None
    return geometry


def _geometry_failure(error: Exception) -> str:
    """One line from Pinocchio's (or its mesh loader's) exception.

    That is the lines after its ``message:``, without the source location and the
    hint about mesh directories, which do not apply to meshes resolved here.
    """
    text = str(error)
    _, found, message = text.partition("message:")
    lines = [line.strip() for line in (message if found else text).splitlines()]
    kept = [line for line in lines if line and not line.startswith("Hint:")]
    return one_line("; ".join(kept)) or type(error).__name__

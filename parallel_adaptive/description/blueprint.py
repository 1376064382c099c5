"""From a description to a Pinocchio model: URDF checks, leg composition, parameters.

:class:`Blueprint` is what a sidecar compiles to before a parameter set is applied:
the composed Pinocchio tree (yourdfpy checks each URDF first), each link's own
inertia, the parameter bindings and the rods. :meth:`Blueprint.build` applies
lengths and masses and returns a model; :class:`~parallel_adaptive.ParallelRobot`
is built on top of it.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import warnings
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy

from ..exceptions import DescriptionError, NameNotFoundError
from ..native_output import call_quietly, native_errors, one_line
from .specs import RobotDescription, RodSpec

#: Relative tolerance of the inertia checks (positive semi-definite, triangle inequality).
INERTIA_TOLERANCE = 1e-9


def _quiet(function, *args, **kwargs):
    """Call yourdfpy, which prints to stdout on malformed XML, without the noise.

    NumPy's warnings on non-finite values are silenced too: the values are checked after.
    """
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return function(*args, **kwargs)


def check_urdf(path: Path) -> yourdfpy.URDF:
    """Parse and validate a URDF with yourdfpy before Pinocchio sees it."""
    try:  # yourdfpy recovers from broken XML and fails later with an unrelated message
        ElementTree.parse(path)
    except ElementTree.ParseError as error:
        raise DescriptionError(path, f"malformed URDF XML ({error})") from error
    try:
        urdf = _quiet(yourdfpy.URDF.load, str(path), build_scene_graph=False, load_meshes=False)
    except Exception as error:  # yourdfpy raises ValueError, KeyError, lxml errors...
        raise DescriptionError(path, f"malformed URDF ({type(error).__name__}: {error})") from error
    if not _quiet(urdf.validate):
        problems = "; ".join(str(e) for e in urdf.errors)
        raise DescriptionError(path, f"invalid URDF: {problems}")
    for link in urdf.robot.links:
        _check_inertial(link, path)
    for joint in urdf.robot.joints:
        _check_joint(joint, path)
    return urdf


def _check_inertial(link: yourdfpy.Link, path: Path) -> None:
    """A link's mass is finite and >= 0, its inertia that of a rigid body.

    Zero is a massless link (as one without ``<inertial>``), whose rotational
    inertia must then be zero too.
    """
    inertial = link.inertial
    if inertial is None:
        return
    where = f"link '{link.name}'"
    mass = inertial.mass
    if mass is None:
        raise DescriptionError(path, f"{where}: <inertial> has no <mass>")
    if not (math.isfinite(mass) and mass >= 0.0):
        raise DescriptionError(path, f"{where}: the mass must be a finite number >= 0 [kg], got {mass!r}")
    if inertial.origin is not None and not np.all(np.isfinite(inertial.origin)):
        raise DescriptionError(path, f"{where}: the <origin> of <inertial> must be finite")
    if inertial.inertia is None:
        return
    inertia = np.asarray(inertial.inertia, dtype=float)
    named = ", ".join(f"{n}={float(inertia[i, j]):.6g}" for n, (i, j) in zip(
        ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"), ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)), strict=True))
    if not np.all(np.isfinite(inertia)):
        raise DescriptionError(path, f"{where}: the inertia must be finite, got {named}")
    moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))  # ascending
    tolerance = INERTIA_TOLERANCE * float(np.max(np.abs(moments)))
    shown = "[" + ", ".join(f"{m:.6g}" for m in moments) + "]"
    if moments[0] < -tolerance:
        raise DescriptionError(
            path, f"{where}: the inertia is not positive semi-definite (principal moments {shown}; {named})"
        )
    if moments[0] + moments[1] < moments[2] - tolerance:
        raise DescriptionError(
            path, f"{where}: no rigid body has this inertia: its principal moments {shown} violate the triangle "
            f"inequality (the largest exceeds the sum of the other two; {named})",
        )
    if mass == 0.0 and moments[2] > 0.0:
        raise DescriptionError(
            path, f"{where}: the mass is 0 but the inertia is not ({named}); give the mass, or a zero inertia "
            "for a massless link",
        )


def _check_joint(joint: yourdfpy.Joint, path: Path) -> None:
    """A joint's origin is finite; a moving joint's axis is finite and non-zero."""
    where = f"joint '{joint.name}'"
    if joint.origin is not None and not np.all(np.isfinite(joint.origin)):
        raise DescriptionError(path, f"{where}: the <origin> must be finite")
    if joint.type == "fixed" or joint.axis is None:
        return
    axis = np.asarray(joint.axis, dtype=float)
    if axis.shape != (3,) or not np.all(np.isfinite(axis)) or not np.any(axis):
        raise DescriptionError(path, f"{where}: the <axis> must be 3 finite numbers, not all zero, got {axis.tolist()}")


def _urdf_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as error:
        raise DescriptionError(path, f"the URDF is not UTF-8 text (byte at offset {error.start})") from error


def _build_model(xml: str, path: Path) -> pin.Model:
    """Pinocchio's model of a URDF text; its parser's messages become one DescriptionError."""
    try:
        model, output = call_quietly(pin.buildModelFromXML, xml)
    except Exception as error:
        errors = native_errors(getattr(error, "native_output", ""))
        detail = f" ({'; '.join(errors)})" if errors else ""
        raise DescriptionError(path, f"Pinocchio cannot build the model: {one_line(error)}{detail}") from error
    errors = native_errors(output)
    if errors:
        raise DescriptionError(path, f"Pinocchio's URDF parser refused part of it: {'; '.join(errors)}")
    return model


def _frame_kind(frame: pin.Frame) -> str:
    if frame.type == pin.FrameType.BODY:
        return "link"
    if frame.type in (pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT):
        return "joint"
    return "frame"


def _check_frame_names(model: pin.Model, path: Path) -> None:
    """Links and joints have distinct names: each is a Pinocchio frame, in one namespace."""
    kinds: dict[str, list[str]] = {}
    for frame in model.frames:
        kinds.setdefault(frame.name, []).append(_frame_kind(frame))
    shared = {name: found for name, found in kinds.items() if len(found) > 1}
    if shared:
        listed = ", ".join(f'"{name}" ({" and ".join(found)})' for name, found in shared.items())
        raise DescriptionError(
            path, f"links and joints must have distinct names (each is a frame of the model, and frames share one "
            f"namespace); given more than once: {listed}; rename all but one",
        )


def _root_link(robot: yourdfpy.Robot) -> str:
    """The link no joint has as child (``URDF.base_link`` is None without a scene graph)."""
    children = {joint.child for joint in robot.joints}
    return next(link.name for link in robot.links if link.name not in children)


def compose_urdf(description: RobotDescription) -> tuple[str, list[yourdfpy.URDF]]:
    """One URDF XML string holding the main tree and every leg."""
    checked = []
    if description.urdf is not None:
        main = check_urdf(description.urdf)
        checked.append(main)
        if not description.legs:
            return _urdf_text(description.urdf), checked
        _build_model(_urdf_text(description.urdf), description.urdf)  # to name the file at fault
        robot = copy.deepcopy(main.robot)
        root = _root_link(main.robot)
    else:
        robot = yourdfpy.Robot(name=description.name, links=[yourdfpy.Link(name="base")])
        root = "base"
    parsed = set()
    for index, leg in enumerate(description.legs):
        urdf = check_urdf(leg.urdf)
        checked.append(urdf)
        if leg.urdf not in parsed:  # Pinocchio's parser on the file itself, to name the file at fault
            _build_model(_urdf_text(leg.urdf), leg.urdf)
            parsed.add(leg.urdf)
        part = copy.deepcopy(urdf.robot)
        for link in part.links:
            link.name = leg.prefix + link.name
        for joint in part.joints:
            joint.name = leg.prefix + joint.name
            joint.parent = leg.prefix + joint.parent
            joint.child = leg.prefix + joint.child
        parent = leg.parent or root
        if parent not in {link.name for link in robot.links}:
            raise NameNotFoundError("link", parent, [link.name for link in robot.links], f"legs[{index}].parent")
        origin = pin.SE3(pin.rpy.rpyToMatrix(np.array(leg.rpy)), np.array(leg.xyz)).homogeneous
        mount = yourdfpy.Joint(
            name=leg.joint_name,
            type=leg.joint_type,
            parent=parent,
            child=leg.prefix + _root_link(urdf.robot),
            origin=origin,
            axis=np.array(leg.axis) if leg.joint_type != "fixed" else None,
            limit=yourdfpy.Limit(effort=0.0, velocity=0.0, lower=-np.pi, upper=np.pi)
            if leg.joint_type != "fixed"
            else None,
        )
        robot.links.extend(part.links)
        robot.joints.append(mount)
        robot.joints.extend(part.joints)
        robot.materials.extend(m for m in part.materials if m.name not in {x.name for x in robot.materials})
    xml = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False).write_xml_string()
    if isinstance(xml, bytes):
        xml = xml.decode()
    return xml, checked


def _link_inertias(model: pin.Model, urdfs: list[yourdfpy.URDF], description: RobotDescription) -> dict:
    """Each link's own inertia, expressed in the frame of the joint that carries it."""
    inertial = {}
    for urdf, prefix in zip(
        urdfs, ([""] if description.urdf is not None else []) + [leg.prefix for leg in description.legs], strict=True
    ):
        for link in urdf.robot.links:
            if link.inertial is not None and link.inertial.mass:
                origin = link.inertial.origin if link.inertial.origin is not None else np.eye(4)
                placement = pin.SE3(origin[:3, :3], origin[:3, 3])
                local = pin.Inertia(
                    float(link.inertial.mass),
                    np.zeros(3),
                    np.asarray(link.inertial.inertia, dtype=float)
                    if link.inertial.inertia is not None
                    else np.zeros((3, 3)),
                )
                inertial[prefix + link.name] = placement.act(local)
    result = {}
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.name in inertial:
            result[frame.name] = (frame.parentJoint, frame.placement.act(inertial[frame.name]))
    return result


def rod_inertia(mass: float, start: np.ndarray, end: np.ndarray) -> pin.Inertia:
    """Inertia of a uniform slender rod of ``mass`` [kg] from ``start`` to ``end`` [m].

    The centre of mass is the midpoint; the rotational inertia about it is
    ``m L² / 12 (I − u uᵀ)`` with ``u`` the rod's unit direction (zero about the axis).
    """
    axis = end - start
    length = float(np.linalg.norm(axis))
    u = axis / length
    inertia = mass * length**2 / 12.0 * (np.eye(3) - np.outer(u, u))
    return pin.Inertia(mass, 0.5 * (start + end), inertia)


def _move_frame(model: pin.Model, frame_id: int, axis: int, value: float) -> None:
    """Set one translation component of a frame's placement, carrying its attached frames along.

    The frames attached through it (the link of a fixed joint, for instance) move
    with it.
    """
    frame = model.frames[frame_id]
    old = frame.placement.copy()
    new = old.copy()
    new.translation[axis] = value
    shift = new * old.inverse()
    moved = {frame_id}
    for index in range(frame_id, len(model.frames)):
        f = model.frames[index]
        if index == frame_id or (f.parentFrame in moved and f.parentJoint == frame.parentJoint):
            moved.add(index)
            f.placement = shift * f.placement
            model.frames[index] = f


class Blueprint:
    """What a description compiles to before any parameter set is applied.

    Args:
        description: The sidecar's validated content.

    Raises:
        DescriptionError: A URDF is malformed or refused by Pinocchio, names clash,
            or the URDF's lengths disagree with its ``urdf_parameter_set``.
        NameNotFoundError: A frame's parent, a leg's parent link or a parameter's
            target does not exist.

    Attributes:
        description: The description compiled.
        model: The composed tree with the URDF's values (not modified; :meth:`build`
            copies it).
        link_inertias: Each link's own inertia, by link name: ``(joint id, inertia in
            the joint's frame)``.
        link_names: Names of every link.
        massive_links: Links whose mass can be set: those with an inertia, and rods.
        urdf_parameters: The URDF's value of every kinematic parameter [m].
    """

    def __init__(self, description: RobotDescription) -> None:
        self.description = description
        xml, urdfs = compose_urdf(description)
        source = description.urdf if description.urdf is not None and not description.legs else description.path
        model = _build_model(xml, source)
        _check_frame_names(model, source)
        self.link_inertias = _link_inertias(model, urdfs, description)
        self.link_names = sorted({f.name for f in model.frames if f.type == pin.FrameType.BODY})
        #: Links whose mass can be set: those with an inertia in the URDF, and rods.
        self.massive_links = sorted(set(self.link_inertias) | {rod.link for rod in description.rods})
        if description.gravity is not None:
            model.gravity = pin.Motion(np.array(description.gravity), np.zeros(3))
        for spec in description.frames:
            if model.existFrame(spec.name):
                existing = _frame_kind(model.frames[model.getFrameId(spec.name)])
                raise DescriptionError(
                    description.path, f'the model has a {existing} named "{spec.name}" already; give the frame '
                    "another name", f"frames.{spec.name}",
                )
            if not model.existFrame(spec.parent):
                raise NameNotFoundError("frame", spec.parent, [f.name for f in model.frames], description.path.name)
            parent = model.frames[model.getFrameId(spec.parent)]
            local = pin.SE3(pin.rpy.rpyToMatrix(np.array(spec.rpy)), np.array(spec.xyz))
            model.addFrame(
                pin.Frame(spec.name, parent.parentJoint, model.getFrameId(spec.parent), parent.placement * local,
                          pin.FrameType.OP_FRAME)
            )
        self.model = model
        self.urdf_parameters = {name: self._read_parameter(name) for name in description.parameters}
        self._check_urdf_parameter_set()

    # -- parameter bindings -------------------------------------------------
    def _target(self, model: pin.Model, binding, name: str):
        """("joint", joint id) for a moving joint, ("frame", frame id) for a frame or fixed joint."""
        where = f"{self.description.path.name}, parameter '{name}'"
        if binding.kind == "joint":
            if model.existJointName(binding.target):
                return "joint", model.getJointId(binding.target)
            fixed = [f.name for f in model.frames if f.type == pin.FrameType.FIXED_JOINT]
            if binding.target in fixed:
                return "frame", model.getFrameId(binding.target, pin.FrameType.FIXED_JOINT)
            raise NameNotFoundError("joint", binding.target, list(model.names)[1:] + fixed, where)
        if not model.existFrame(binding.target):
            raise NameNotFoundError("frame", binding.target, [f.name for f in model.frames], where)
        return "frame", model.getFrameId(binding.target)

    def _read_parameter(self, name: str) -> float:
        values = []
        for binding in self.description.parameters[name]:
            kind, index = self._target(self.model, binding, name)
            placement = self.model.jointPlacements[index] if kind == "joint" else self.model.frames[index].placement
            values.append(placement.translation[binding.axis] / binding.scale)
        if max(values) - min(values) > 1e-9 * max(1.0, abs(values[0])):
            raise DescriptionError(
                self.description.path,
                f"the placements bound to '{name}' disagree in the URDF: {[float(v) for v in values]}",
                f"parameters.{name}",
            )
        return float(values[0])

    def _check_urdf_parameter_set(self) -> None:
        """The URDF's values of the parameters are those of ``urdf_parameter_set``."""
        description = self.description
        set_name = description.urdf_parameter_set
        if set_name is None:
            return
        for name, value in description.parameter_sets[set_name].lengths.items():
            in_urdf = self.urdf_parameters[name]
            if abs(in_urdf - value) > 1e-9 * max(1.0, abs(value)):
                generator = description.path.parent / "generate.py"
                fix = (
                    f"run {generator.parent.name}/generate.py to write the URDF from that set"
                    if generator.is_file()
                    else "write the URDF from that set, or correct the set"
                )
                raise DescriptionError(
                    description.path,
                    f"parameter '{name}' is {in_urdf:.12g} in the URDF but {value:.12g} in the set "
                    f"'{set_name}' the URDF was written from; {fix}",
                    "urdf_parameter_set",
                )

    def build(self, lengths: dict[str, float], masses: dict[str, float]) -> pin.Model:
        """A new model with the given lengths [m] and link masses [kg] applied.

        Each length sets the placements bound to it; rods get the inertia of a
        uniform rod between their (moved) end points, other links keep their
        inertia scaled to the new mass.

        Args:
            lengths: Kinematic parameter values by name (a subset may be given).
            masses: Link masses by link name; a link not given keeps the URDF's.

        Raises:
            NameNotFoundError: A rod's link or end frame does not exist.
            DescriptionError: A rod has a mass neither in the URDF nor in ``masses``.
        """
        model = pin.Model(self.model)
        for name, value in lengths.items():
            for binding in self.description.parameters[name]:
                kind, index = self._target(model, binding, name)
                if kind == "joint":
                    placement = model.jointPlacements[index].copy()
                    placement.translation[binding.axis] = binding.scale * value
                    model.jointPlacements[index] = placement
                else:
                    _move_frame(model, index, binding.axis, binding.scale * value)
        inertias = [pin.Inertia.Zero() for _ in range(model.njoints)]
        rods = {rod.link: rod for rod in self.description.rods}
        for link, (joint, inertia) in self.link_inertias.items():
            # a body behind a fixed joint moves with it when a length is changed
            body = model.getFrameId(link, pin.FrameType.BODY)
            inertia = (model.frames[body].placement * self.model.frames[body].placement.inverse()).act(inertia)
            mass = masses.get(link, inertia.mass)
            if link in rods:
                start, end = self.rod_points(model, rods[link])
                inertia = rod_inertia(mass, start, end)
            elif inertia.mass > 0:
                inertia = pin.Inertia(mass, inertia.lever, inertia.inertia * (mass / inertia.mass))
            inertias[joint] = inertias[joint] + inertia
        for link in rods:
            if link not in self.link_inertias:
                if link not in self.link_names:
                    raise NameNotFoundError("link", link, self.link_names, f"{self.description.path.name}, rods")
                if link not in masses:
                    raise DescriptionError(
                        self.description.path, f"rod '{link}' has no mass in the URDF nor in the parameter set", "rods"
                    )
                joint = model.frames[model.getFrameId(link)].parentJoint
                start, end = self.rod_points(model, rods[link])
                inertias[joint] = inertias[joint] + rod_inertia(masses[link], start, end)
        for joint in range(model.njoints):
            model.inertias[joint] = inertias[joint]
        return model

    def rod_points(self, model: pin.Model, rod: RodSpec) -> tuple[np.ndarray, np.ndarray]:
        """End points (3,), (3,) [m] of a rod in the frame of the joint that carries its link.

        Args:
            model: A model built by :meth:`build` (its lengths place the points).
            rod: The rod; each end is a frame on its link or a child joint's origin.

        Raises:
            NameNotFoundError: The link or an end frame does not exist.
            DescriptionError: An end is not a point of the link, or the rod has zero length.
        """
        where = f"{self.description.path.name}, rod '{rod.link}'"
        if not model.existFrame(rod.link):
            raise NameNotFoundError("link", rod.link, self.link_names, where)
        joint = model.frames[model.getFrameId(rod.link)].parentJoint
        points = []
        for name in (rod.start, rod.end):
            if not model.existFrame(name):
                raise NameNotFoundError("frame", name, [f.name for f in model.frames], where)
            frame = model.frames[model.getFrameId(name)]
            if frame.parentJoint == joint:
                points.append(frame.placement.translation.copy())
            elif model.parents[frame.parentJoint] == joint and np.allclose(frame.placement.translation, 0.0):
                points.append(model.jointPlacements[frame.parentJoint].translation.copy())
            else:
                raise DescriptionError(
                    self.description.path,
                    f"rod '{rod.link}' runs from '{rod.start}' to '{rod.end}', but '{name}' is not a point of "
                    f"link '{rod.link}' (give a frame on the link or the origin of a child joint)",
                    f"rods.{rod.link}",
                )
        if np.linalg.norm(points[1] - points[0]) < 1e-9:
            raise DescriptionError(self.description.path, f"rod '{rod.link}' has zero length", f"rods.{rod.link}")
        return points[0], points[1]

"""From a description to a Pinocchio model: leg composition, inertias, parameters.

:class:`Blueprint` is what a sidecar compiles to before a parameter set is applied:
the composed Pinocchio tree (each URDF checked first by
:mod:`~parallel_adaptive.description.urdf_checks`), each link's own inertia, the
parameter bindings and the rods. :meth:`Blueprint.build` applies
lengths and masses and returns a model; :class:`~parallel_adaptive.ParallelRobot`
is built on top of it.
"""

from __future__ import annotations

import copy

import numpy as np
import pinocchio as pin
import yourdfpy

from ..exceptions import DescriptionError, NameNotFoundError, ParallelAdaptiveError
from .conversions import convert_joints
from .notes import annotate, reading_notes
from .specs import RobotDescription, RodSpec
from .urdf_checks import (
    INERTIA_TOLERANCE,
    build_model,
    check_frame_names,
    check_urdf,
    find_frame,
    frame_kind,
    urdf_text,
)

__all__ = ["INERTIA_TOLERANCE", "Blueprint", "check_urdf", "compose_urdf", "rod_inertia"]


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
            return urdf_text(description.urdf), checked
        build_model(urdf_text(description.urdf), description.urdf)  # to name the file at fault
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
            build_model(urdf_text(leg.urdf), leg.urdf)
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


def _frames_moved_with(model: pin.Model, frame_id: int) -> tuple[int, ...]:
    """A frame and the frames attached through it on its joint (the link of a fixed joint, for instance)."""
    joint = model.frames[frame_id].parentJoint
    moved = [frame_id]
    for index in range(frame_id + 1, len(model.frames)):
        f = model.frames[index]
        if f.parentFrame in moved and f.parentJoint == joint:
            moved.append(index)
    return tuple(moved)


def _move_frame(model: pin.Model, frames: tuple[int, ...], axis: int, value: float) -> None:
    """Set one translation component of the placement of ``frames[0]``, carrying ``frames[1:]`` along.

    ``frames`` is :func:`_frames_moved_with` of the frame (of a model of the same structure).
    """
    old = model.frames[frames[0]].placement.copy()
    new = old.copy()
    new.translation[axis] = value
    shift = new * old.inverse()
    for index in frames:
        f = model.frames[index]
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
        notes: What the reading let pass that may explain why the robot does not
            assemble (skipped conversions, unlisted closure frames; see
            :mod:`~parallel_adaptive.description.notes`); :meth:`annotate` appends
            them to an error.
    """

    def __init__(self, description: RobotDescription) -> None:
        self.description = description
        xml, urdfs = compose_urdf(description)
        source = description.urdf if description.urdf is not None and not description.legs else description.path
        tree = build_model(xml, source)
        model = convert_joints(tree, description.conversions, description.path)
        check_frame_names(model, source)
        self.notes = reading_notes(tree, model, description)
        self.link_inertias = _link_inertias(model, urdfs, description)
        self.link_names = sorted({f.name for f in model.frames if f.type == pin.FrameType.BODY})
        #: Links whose mass can be set: those with an inertia in the URDF, and rods.
        self.massive_links = sorted(set(self.link_inertias) | {rod.link for rod in description.rods})
        if description.gravity is not None:
            model.gravity = pin.Motion(np.array(description.gravity), np.zeros(3))
        for spec in description.frames:
            if model.existFrame(spec.name):
                existing = frame_kind(model.frames[find_frame(model, spec.name)])
                raise DescriptionError(
                    description.path, f'the model has a {existing} named "{spec.name}" already; give the frame '
                    "another name", f"frames.{spec.name}",
                )
            if not model.existFrame(spec.parent):
                raise NameNotFoundError("frame", spec.parent, [f.name for f in model.frames], description.path.name)
            parent = model.frames[find_frame(model, spec.parent)]
            local = pin.SE3(pin.rpy.rpyToMatrix(np.array(spec.rpy)), np.array(spec.xyz))
            model.addFrame(
                pin.Frame(spec.name, parent.parentJoint, find_frame(model, spec.parent), parent.placement * local,
                          pin.FrameType.OP_FRAME)
            )
        self.model = model
        # what build looks up, by name, on the structure every built model shares
        self._frame_ids: dict[str, int] = {}
        for index, frame in enumerate(model.frames):
            self._frame_ids.setdefault(frame.name, index)
        self._targets: dict[str, tuple] = {}
        self.urdf_parameters = {name: self._read_parameter(name) for name in description.parameters}
        self._check_urdf_parameter_set()

    def annotate(self, error: ParallelAdaptiveError) -> ParallelAdaptiveError:
        """``error`` (a robot of this blueprint that does not assemble) with :attr:`notes` appended to its message.

        The error itself is returned, its message changed once; without notes it is
        unchanged.
        """
        return annotate(error, self.notes)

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
        return "frame", find_frame(model, binding.target)

    def _frame_id(self, model: pin.Model, name: str) -> int:
        """The id of frame ``name`` (:func:`~parallel_adaptive.description.urdf_checks.find_frame`), cached."""
        index = self._frame_ids.get(name)
        if index is not None and model.nframes == self.model.nframes and model.frames[index].name == name:
            return index
        return find_frame(model, name)

    def _bindings(self, name: str) -> tuple:
        """``(binding, kind, index, moved frames)`` of each placement bound to parameter ``name`` (cached)."""
        if name not in self._targets:
            targets = []
            for binding in self.description.parameters[name]:
                kind, index = self._target(self.model, binding, name)
                targets.append((binding, kind, index, _frames_moved_with(self.model, index) if kind == "frame" else ()))
            self._targets[name] = tuple(targets)
        return self._targets[name]

    def _read_parameter(self, name: str) -> float:
        values = []
        for binding, kind, index, _ in self._bindings(name):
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
            for binding, kind, index, frames in self._bindings(name):
                if kind == "joint":
                    placement = model.jointPlacements[index].copy()
                    placement.translation[binding.axis] = binding.scale * value
                    model.jointPlacements[index] = placement
                else:
                    _move_frame(model, frames, binding.axis, binding.scale * value)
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
                joint = model.frames[self._frame_id(model, link)].parentJoint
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
        joint = model.frames[self._frame_id(model, rod.link)].parentJoint
        points = []
        for name in (rod.start, rod.end):
            if not model.existFrame(name):
                raise NameNotFoundError("frame", name, [f.name for f in model.frames], where)
            frame = model.frames[self._frame_id(model, name)]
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

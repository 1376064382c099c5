"""Joint conversions: URDF joints turned into other Pinocchio joints.

URDF knows revolute, prismatic, continuous, planar, floating and fixed joints; a
parallel robot also needs ball and universal joints. The sidecar's ``joints`` key
(or the ``joint_name``/``joint_type`` lists of the example-parallel-robots
convention) names URDF joints to turn into one of
:data:`~parallel_adaptive.description.mechanism_keys.JOINT_TYPES`. The new joint
keeps the URDF joint's name, its placement in its parent and the bodies and frames
it carries; a ``fixed`` conversion locks the joint at its neutral value (Pinocchio's
``buildReducedModel``), its bodies then move with its parent.
"""

from __future__ import annotations

import difflib
import warnings
from pathlib import Path

import pinocchio as pin

from ..exceptions import DescriptionError, NameNotFoundError, outside_stacklevel
from .specs import JointConversion

_REVOLUTES = (pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ)


def joint_model(conversion: JointConversion) -> pin.JointModel:
    """The Pinocchio joint of a conversion other than ``fixed`` and ``universal`` (two revolutes)."""
    kind = conversion.kind
    if kind == "spherical":
        return pin.JointModelSpherical()
    if kind == "spherical_zyx":
        return pin.JointModelSphericalZYX()
    if kind == "translation":
        return pin.JointModelTranslation()
    if kind == "planar":
        return pin.JointModelPlanar()
    if kind == "free_flyer":
        return pin.JointModelFreeFlyer()
    raise ValueError(f"no Pinocchio joint for conversion {kind!r}")  # the reader admits no other


def closest(name: str, names: list[str]) -> str | None:
    """The name of ``names`` closest to ``name``, if one is close (difflib's matching)."""
    close = difflib.get_close_matches(name, names, n=1)
    return close[0] if close else None


def _existing(model: pin.Model, conversions: tuple[JointConversion, ...], path: Path) -> list[JointConversion]:
    """The conversions of joints of the tree; a missing required one raises, others warn.

    The skipped ones are noted by :func:`~parallel_adaptive.description.notes.reading_notes`
    too, for the errors of a robot that then does not assemble.
    """
    names = list(model.names)[1:]
    fixed = {f.name for f in model.frames if f.type == pin.FrameType.FIXED_JOINT}
    existing = []
    for conversion in conversions:
        if model.existJointName(conversion.joint):
            existing.append(conversion)
            continue
        if not conversion.required:
            close = closest(conversion.joint, names)
            hint = f" (did you mean '{close}'?)" if close else ""
            warnings.warn(f'{path.name}: joint_name lists "{conversion.joint}", which is not a moving joint of the '
                          f"URDF{hint}; it is skipped, as the example-parallel-robots loader does", UserWarning,
                          stacklevel=outside_stacklevel())
            continue
        if conversion.joint in fixed:
            raise DescriptionError(
                path, f'joint "{conversion.joint}" is a fixed joint of the URDF; only moving joints can be '
                f"converted (make it revolute in the URDF to turn it into a {conversion.kind} joint)", "joints",
            )
        raise NameNotFoundError("joint", conversion.joint, names, f"{path.name}, joints")
    return existing


def convert_joints(model: pin.Model, conversions: tuple[JointConversion, ...], path: Path) -> pin.Model:
    """A copy of ``model`` with the conversions applied (``model`` itself when there are none).

    A ``universal`` conversion of joint ``J`` about axes ``a`` then ``b`` makes two
    revolute joints at ``J``'s placement: ``J`` about ``a`` (massless), then ``J_b``
    about ``b``, which carries ``J``'s bodies, frames and children (the frame ``J``
    stays on the first). Pinocchio 4.1's ``JointModelUniversal`` has the same
    configuration space, but its Jacobian time variation and Coriolis matrix leave
    the joint's own bias out. Other conversions keep joint and frame ids; ``fixed``
    ones are removed by ``pin.buildReducedModel`` at the neutral configuration,
    which renumbers what follows them.

    Args:
        model: The tree built from the URDF.
        conversions: The sidecar's conversions.
        path: The sidecar, for messages.

    Raises:
        NameNotFoundError: A conversion names no joint of the tree.
        DescriptionError: It names a fixed joint.
    """
    conversions = _existing(model, conversions, path)
    if not conversions:
        return model
    by_name = {c.joint: c for c in conversions}
    new = pin.Model()
    new.name = model.name
    new.gravity = model.gravity
    carrier = {0: 0}  # old joint id -> new joint id that carries its bodies, frames and children
    first = {0: 0}  # old joint id -> new id of its first joint (its placement and name)
    for jid in range(1, model.njoints):
        name, joint = model.names[jid], model.joints[jid]
        conversion = by_name.get(name)
        parent = carrier[model.parents[jid]]
        if conversion is None or conversion.kind == "fixed":
            q, v = slice(joint.idx_q, joint.idx_q + joint.nq), slice(joint.idx_v, joint.idx_v + joint.nv)
            new_id = new.addJoint(parent, joint, model.jointPlacements[jid], name,
                                  model.effortLimit[v], model.velocityLimit[v],
                                  model.lowerPositionLimit[q], model.upperPositionLimit[q])
            new.armature[new.joints[new_id].idx_v:new.joints[new_id].idx_v + joint.nv] = model.armature[v]
            first[jid] = new_id
        elif conversion.kind == "universal":
            a, b = conversion.axes
            first[jid] = new.addJoint(parent, _REVOLUTES[a](), model.jointPlacements[jid], name)
            new_id = new.addJoint(first[jid], _REVOLUTES[b](), pin.SE3.Identity(), f"{name}_{'xyz'[b]}")
        else:
            new_id = first[jid] = new.addJoint(parent, joint_model(conversion), model.jointPlacements[jid], name)
        carrier[jid] = new_id
        new.inertias[new_id] = model.inertias[jid]
    frame_ids = {0: 0}
    for index, frame in list(enumerate(model.frames))[1:]:
        copy = pin.Frame(frame)
        own = frame.type == pin.FrameType.JOINT and frame.name == model.names[frame.parentJoint]
        copy.parentJoint = (first if own else carrier)[frame.parentJoint]
        copy.parentFrame = frame_ids.get(frame.parentFrame, 0)
        frame_ids[index] = new.addFrame(copy, False)
        if own and carrier[frame.parentJoint] != first[frame.parentJoint]:  # the second joint of a universal
            second = carrier[frame.parentJoint]
            new.addFrame(pin.Frame(new.names[second], second, frame_ids[index], pin.SE3.Identity(),
                                   pin.FrameType.JOINT), False)
    locked = [new.getJointId(c.joint) for c in conversions if c.kind == "fixed"]
    if locked:
        new = pin.buildReducedModel(new, locked, pin.neutral(new))
    return new

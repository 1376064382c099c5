"""The checks of a URDF before and as Pinocchio reads it.

yourdfpy parses and validates each file first (:func:`check_urdf`: well-formed XML,
rigid-body inertias, finite origins and non-zero axes); :func:`build_model` turns the
messages of Pinocchio's parser into one :class:`~parallel_adaptive.DescriptionError`;
:func:`check_frame_names` refuses a link and a joint of the same name.
"""

from __future__ import annotations

import contextlib
import io
import math
import re
import warnings
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy

from ..exceptions import DescriptionError
from ..native_output import call_quietly, native_errors, one_line

#: Relative tolerance of the inertia checks (positive semi-definite, triangle inequality).
INERTIA_TOLERANCE = 1e-9
#: Inertias [kg m²] below this are round-off, whatever their sign.
INERTIA_FLOOR = 1e-18


def _quiet(function, *args, **kwargs):
    """Call yourdfpy, which prints to stdout on malformed XML, without the noise.

    NumPy's warnings on non-finite values are silenced too: the values are checked after.
    """
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return function(*args, **kwargs)


#: What yourdfpy reports but the URDF specification allows: a joint ``<limit>``
#: without ``lower`` or ``upper``, which default to 0 (Pinocchio reads it so; the
#: package's models do not enforce joint limits).
_SPEC_DEFAULT = re.compile(r"Tag <limit> of joint is missing attribute '(lower|upper)'\.$")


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
        problems = [str(e) for e in urdf.errors if not _SPEC_DEFAULT.search(str(e))]
        if problems:
            raise DescriptionError(path, f"invalid URDF: {'; '.join(problems)}")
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
    # relative, with a floor far below any physical inertia (1 mg at 1 µm): round-off
    # in a file's zero inertia, such as 2e-35, is no negative moment
    tolerance = max(INERTIA_TOLERANCE * float(np.max(np.abs(moments))), INERTIA_FLOOR)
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


def urdf_text(path: Path) -> str:
    """The text of a URDF file, which must be UTF-8."""
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as error:
        raise DescriptionError(path, f"the URDF is not UTF-8 text (byte at offset {error.start})") from error


def build_model(xml: str, path: Path) -> pin.Model:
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


def frame_kind(frame: pin.Frame) -> str:
    """What a frame of the model is: ``link``, ``joint`` or ``frame``."""
    if frame.type == pin.FrameType.BODY:
        return "link"
    if frame.type in (pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT):
        return "joint"
    return "frame"


def find_frame(model: pin.Model, name: str) -> int:
    """The id of the frame called ``name`` (``model.existFrame(name)`` must hold).

    A link and the joint that carries it may share a name; they are then one
    place (:func:`check_frame_names`), and the first of them is returned, where
    ``model.getFrameId`` would refuse the ambiguity.
    """
    return next(index for index, frame in enumerate(model.frames) if frame.name == name)


def check_frame_names(model: pin.Model, path: Path) -> None:
    """A name given to a link and a joint names one place: the joint carries the link.

    URDF keeps links and joints in separate namespaces, Pinocchio makes both frames.
    A link named like the joint that carries it is the same frame (a link's frame is
    its parent joint's frame), so names resolve to either; a link and a joint of one
    name at different places are ambiguous, and refused.
    """
    found: dict[str, list[pin.Frame]] = {}
    for frame in model.frames:
        found.setdefault(frame.name, []).append(frame)
    ambiguous = {}
    for name, frames in found.items():
        first = frames[0]
        if any(f.parentJoint != first.parentJoint or not f.placement.isApprox(first.placement, 1e-12)
               for f in frames[1:]):
            ambiguous[name] = [frame_kind(f) for f in frames]
    if ambiguous:
        listed = ", ".join(f'"{name}" ({" and ".join(kinds)})' for name, kinds in ambiguous.items())
        raise DescriptionError(
            path, f"a link and a joint share a name but are at different places (each is a frame of the model, "
            f"and frames are found by name); given more than once: {listed}; rename all but one",
        )

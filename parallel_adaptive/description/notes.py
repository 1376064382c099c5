"""What a sidecar's reading let pass that may explain why its robot does not assemble.

The example-parallel-robots convention is read as its own loader would: a
``joint_name`` that is no moving joint of the URDF is skipped, closure frames that
``closed_loop`` does not list are left open. Each is legal, and warned about or
not, but it is often why the robot then fails its mobility or assembly check, in
a message about closures and actuators that no longer shows the cause.
:func:`reading_notes` lists these facts once, when the tree is built;
:func:`annotate` appends them to a :class:`~parallel_adaptive.MobilityError` or
:class:`~parallel_adaptive.ConvergenceError` of that robot. Nothing is corrected:
the names and types stay as the files give them.
"""

from __future__ import annotations

import difflib
import re
import warnings

import pinocchio as pin

from ..exceptions import ParallelAdaptiveError, outside_stacklevel
from .conversions import closest
from .specs import RobotDescription

#: A closure frame of the example-parallel-robots URDFs: ``<stem>_A<tail>`` or
#: ``<stem>_B<tail>`` (``closedloop1_A``, ``closedloop20_A_3D``, ``closedloop1_A_frame``).
_CLOSURE_FRAME = re.compile(r"(.+)_([AB])(_.+)?")
#: Joints named as ball joints: a word of the name close to "spherical" (``sherical_4bar``).
_BALL_WORD = "spherical"
#: Names listed in a note before "and N more".
_LISTED = 6


def _listing(names: list[str]) -> str:
    if len(names) <= _LISTED:
        return ", ".join(names)
    return f"{', '.join(names[:_LISTED])} and {len(names) - _LISTED} more"


def _coincide(a: pin.Frame, b: pin.Frame) -> bool:
    """Two frames of one joint at one placement (a link and the fixed joint that carries it)."""
    return a.parentJoint == b.parentJoint and a.placement.isApprox(b.placement, 1e-9)


def unlisted_closure_frames(model: pin.Model, description: RobotDescription) -> list[tuple[str, str]]:
    """The frame pairs ``<stem>_A<tail>``/``<stem>_B<tail>`` of the model that no closure uses.

    A pair is used when one of its frames, or a frame at the same place on the same
    joint, is a frame of a closure; of pairs at the same places, the first by name
    is given.
    """
    frames = {frame.name: frame for frame in model.frames}
    used = [frames[name] for closure in description.closures for name in closure.frames if name in frames]
    unlisted: list[tuple[str, str]] = []
    for name in sorted(frames):
        match = _CLOSURE_FRAME.fullmatch(name)
        if match is None or match.group(2) != "A":
            continue
        other = f"{match.group(1)}_B{match.group(3) or ''}"
        if other not in frames:
            continue
        a, b = frames[name], frames[other]
        if any(_coincide(a, frame) or _coincide(b, frame) for frame in used):
            continue
        if any(_coincide(a, frames[x]) and _coincide(b, frames[y]) for x, y in unlisted):
            continue
        unlisted.append((name, other))
    return unlisted


def _named_as_ball(name: str) -> bool:
    words = re.split(r"[\W_\d]+", name.lower())
    return any(difflib.SequenceMatcher(None, word, _BALL_WORD).ratio() >= 0.8 for word in words)


def reading_notes(tree: pin.Model, model: pin.Model, description: RobotDescription) -> tuple[str, ...]:
    """The notes of a sidecar's reading; warns of closure frames ``closed_loop`` does not list.

    Args:
        tree: The tree as the URDF gives it, before the joint conversions.
        model: The tree with the conversions applied.
        description: The sidecar's content.

    Returns:
        Skipped conversions (with the closest joint name); one-degree-of-freedom joints
        named as ball joints that no conversion converts; in the example-parallel-robots
        convention, closure frame pairs that ``closed_loop`` does not list.
    """
    names = list(tree.names)[1:]
    notes, suggested = [], set()
    for conversion in description.conversions:
        if conversion.required or tree.existJointName(conversion.joint):
            continue
        close = closest(conversion.joint, names)
        suggested.add(close)
        hint = f" (did you mean '{close}'?)" if close else ""
        notes.append(f"the {conversion.kind} conversion of '{conversion.joint}' was skipped: the URDF has no moving "
                     f"joint of that name{hint}")
    converted = {conversion.joint for conversion in description.conversions}
    balls = [name for name in names if tree.joints[tree.getJointId(name)].nv == 1 and name not in converted
             and name not in suggested and _named_as_ball(name)]
    if balls:
        key = "joint_name" if description.lenient else "joints"
        notes.append(f"joint(s) {_listing(balls)} of the URDF are named as ball joints but have one degree of "
                     f"freedom, and {key} does not convert them")
    if description.lenient:
        pairs = [f"{a}/{b}" for a, b in unlisted_closure_frames(model, description)]
        if pairs:
            warnings.warn(f"{description.path.name}: the URDF has closure frames {', '.join(pairs)} that "
                          "closed_loop does not list; their loop is left open (list them in closed_loop, with their "
                          "type, if they close a loop)", UserWarning, stacklevel=outside_stacklevel())
            notes.append(f"the URDF has closure frames {_listing(pairs)} that closed_loop does not list, so their "
                         "loop is left open")
    return tuple(notes)


def annotate(error: ParallelAdaptiveError, notes: tuple[str, ...]) -> ParallelAdaptiveError:
    """``error`` with the notes appended to its message (once); the error itself is returned."""
    text = "".join(f"; note: {note}" for note in notes)
    message = str(error.args[0]) if error.args else ""
    if text and not message.endswith(text):
        error.args = (message + text, *error.args[1:])
    return error

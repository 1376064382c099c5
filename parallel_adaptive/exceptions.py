"""Exceptions raised by parallel_adaptive.

Every error the library raises on purpose derives from
:class:`ParallelAdaptiveError`, so a caller can catch the whole family at once.
Subclasses carry the offending values as attributes.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np


_PACKAGE = os.path.dirname(os.path.abspath(__file__)) + os.sep


def outside_stacklevel() -> int:
    """The ``stacklevel`` of a ``warnings.warn`` in the calling function that names the caller's code.

    That is the first frame outside parallel_adaptive, however deep in the package
    the warning is raised (through ``load_robot``, ``with_parameters`` or ``simulate``);
    the outermost frame of the package when there is none (``python -m parallel_adaptive``).
    """
    frame, level = sys._getframe(1), 1
    while frame.f_back is not None and os.path.abspath(frame.f_code.co_filename).startswith(_PACKAGE):
        if frame.f_back.f_code.co_filename.startswith("<frozen"):  # runpy under python -m parallel_adaptive
            break
        frame, level = frame.f_back, level + 1
    return level


def _listing(names: Iterable[str]) -> str:
    return ", ".join(str(name) for name in names)


def _rebuilt(cls: type, args: tuple, state: dict) -> ParallelAdaptiveError:
    """An error of the family as it was pickled: its message and attributes, its constructor not run again."""
    error = cls.__new__(cls, *args)
    error.args = args
    error.__dict__.update(state)
    return error


class ParallelAdaptiveError(Exception):
    """Base class of every error raised by parallel_adaptive.

    The errors pickle with their message and attributes (a run's error raised in a
    campaign's worker process reaches the parent whole), although their constructors
    take other arguments than the message.
    """

    def __reduce__(self):
        return _rebuilt, (type(self), self.args, dict(self.__dict__))


class DescriptionError(ParallelAdaptiveError):
    """A robot description (URDF or sidecar) is missing or malformed.

    Attributes:
        path: File the problem was found in.
        key: Sidecar key (dotted path) the problem concerns, if any.
    """

    def __init__(self, path: str | os.PathLike[str], message: str, key: str | None = None) -> None:
        self.path = str(path)
        self.key = key
        where = f"{self.path}" + (f", key '{key}'" if key else "")
        super().__init__(f"{where}: {message}")


class NameNotFoundError(ParallelAdaptiveError, KeyError):
    """A joint, frame, link, parameter or robot name does not exist.

    Attributes:
        kind: What was looked up ("joint", "frame", "parameter", ...).
        name: The name that was not found.
        valid: The names that do exist.
    """

    def __init__(self, kind: str, name: str, valid: Iterable[str], where: str = "") -> None:
        self.kind = kind
        self.name = name
        self.valid = sorted(valid)
        place = f" in {where}" if where else ""
        message = f'{kind.capitalize()} "{name}" is not{place}; {kind}s are: {_listing(self.valid)}'
        super().__init__(message)

    def __str__(self) -> str:  # KeyError would quote the message otherwise
        return self.args[0]


class MobilityError(ParallelAdaptiveError):
    """The mechanism's mobility does not match its actuators.

    Attributes:
        mobility: ``nv`` minus the rank of the constraint Jacobian.
        n_actuated: Number of actuated joints.
        idle: Number of idle motions (they need no actuator).
        free_joints: Joints moved by the motions left free with the actuators still.
        coupled: Actuated joints that the closures couple (redundant actuation).
        redundant: Actuated joints the others determine, to declare as ``redundant``
            when the actuation is redundant on purpose.
    """

    def __init__(self, mobility: int, n_actuated: int, nv: int, rank: int, idle: int = 0,
                 free_joints: Iterable[str] = (), n_free: int = 0, coupled: Iterable[str] = (),
                 redundant: Iterable[str] = ()) -> None:
        self.mobility = mobility
        self.n_actuated = n_actuated
        self.idle = idle
        self.free_joints = tuple(free_joints)
        self.coupled = tuple(coupled)
        self.redundant = tuple(redundant)
        needed = n_actuated + n_free if n_free else mobility - idle
        message = (
            f"the mechanism has mobility {mobility} (nv = {nv} minus constraint rank {rank}) "
            f"but {n_actuated} actuated joint(s); list exactly {needed} actuated joint(s) or change the closures"
        )
        if n_free:
            message += (f": with the actuators still, {n_free} motion(s) remain free, moving joints "
                        f"{', '.join(self.free_joints)}; actuate {n_free} of them")
        coupled = tuple(coupled)
        if coupled:
            message += (f": the closures couple the actuated joints {', '.join(coupled)}, which cannot all move "
                        "independently")
            if self.redundant:
                message += (f"; if the mechanism is redundantly actuated, declare the actuated joints the others "
                            f"determine, e.g. redundant: [{', '.join(self.redundant)}]")
        if idle:
            message += (f" ({idle} idle motion(s), which move neither the end-effector nor a joint origin, "
                        "are locked and need no actuator)")
        super().__init__(message)


class InvalidInputError(ParallelAdaptiveError, ValueError):
    """An array argument has the wrong shape or holds NaN or infinite values."""


class ConvergenceError(ParallelAdaptiveError):
    """An iterative solver (forward or inverse kinematics) did not converge.

    Attributes:
        residual: Norm of the residual when the solver stopped.
        iterations: Iterations performed.
    """

    def __init__(self, message: str, residual: float, iterations: int) -> None:
        self.residual = residual
        self.iterations = iterations
        super().__init__(message)


class UnreachableTargetError(ConvergenceError):
    """An inverse-kinematics target lies outside the reachable workspace."""


class SingularityError(ParallelAdaptiveError):
    """A configuration is at (or too near) a singularity.

    Attributes:
        kind: "parallel" (A_p loses rank) or "task" (J_T loses rank).
        sigma_min: Smallest singular value found.
        q: The configuration, in Pinocchio order.
    """

    def __init__(self, kind: str, sigma_min: float, q: np.ndarray, tolerance: float,
                 reason: str | None = None) -> None:
        self.kind = kind
        self.sigma_min = float(sigma_min)
        self.q = q
        matrix = "A_p" if kind == "parallel" else "J_T"
        where = f"at q = {[round(float(x), 6) for x in q]}"
        if reason is None:
            reason = f"sigma_min({matrix}) = {sigma_min:.3e} < {tolerance:.1e}"
        super().__init__(f"{kind} singularity: {reason} {where}")


class ParametrizationError(ParallelAdaptiveError):
    """A parameter does not enter a model in the structure assumed for it."""


class ViewerError(ParallelAdaptiveError):
    """The viewer's web server could not start, or stopped answering.

    Attributes:
        host: Address the web server binds (or was to bind).
        port: Port asked for; None when the first free one was to be picked.
    """

    def __init__(self, message: str, host: str | None = None, port: int | None = None) -> None:
        self.host = host
        self.port = port
        super().__init__(message)


class SamplingWarning(UserWarning):
    """The control period puts a controller's sampled loop near instability (docs/gains.md)."""

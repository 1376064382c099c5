"""Task-space references: what the end-effector should do.

A reference is any object with ``evaluate(t) -> ReferenceSample`` giving the desired
task position, velocity and acceleration at time ``t`` [s] (the :class:`Reference`
protocol). :class:`SetPoint` and :class:`Circle` are the paper's two scenarios;
:class:`PoseCircle` is a full-pose trajectory (a circle of the origin while the
frame turns about a fixed axis), for a robot whose task is ``pose``.

For a pose task a sample's position is a ``pin.SE3`` and its velocity and
acceleration are the twist ``(ṗ, ω)`` and its rate ``(p̈, ω̇)`` (6,), world axes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
import pinocchio as pin

from .exceptions import InvalidInputError
from .validation import check_finite_scalar, check_numbers, check_placement, short_repr

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


@dataclass(frozen=True)
class ReferenceSample:
    """Desired task coordinates at one instant.

    Attributes:
        position: ``x_d`` (task_dim,) [m, rad], or the target placement (a ``pin.SE3``) of a pose task.
        velocity: ``ẋ_d`` (task_dim,) [m/s, rad/s]; for a pose, ``(ṗ_d, ω_d)`` (6,) in world axes.
        acceleration: ``ẍ_d`` (task_dim,) [m/s², rad/s²]; for a pose, ``(p̈_d, ω̇_d)`` (6,).
    """

    position: np.ndarray | pin.SE3
    velocity: np.ndarray
    acceleration: np.ndarray


class Reference(Protocol):
    """What a controller and ``simulate`` need of a reference: its sample at a time.

    A reference may also have ``dim``, its number of task coordinates, which the
    controllers check against the robot's task.
    """

    def evaluate(self, t: float) -> ReferenceSample:
        """The desired task position, velocity and acceleration at time ``t`` [s]."""


def _vector(value: object, name: str) -> np.ndarray:
    array = np.atleast_1d(check_numbers(value, name, "a vector of task coordinates (numbers)"))
    if array.ndim != 1 or array.size == 0 or not np.all(np.isfinite(array)):
        raise InvalidInputError(f"{name} must be a non-empty finite vector, got {short_repr(value)}")
    return array.copy()


def _axes(axes, size: int, what: str = "the centre's length") -> tuple[int, int]:
    """Two distinct task-coordinate indices below ``size``."""
    valid = (isinstance(axes, tuple | list) and len(axes) == 2
             and all(isinstance(a, int | np.integer) and not isinstance(a, bool) for a in axes))
    if not valid or not all(0 <= a < size for a in axes) or axes[0] == axes[1]:
        raise InvalidInputError(
            f"axes must be two distinct integer indices below {size} ({what}), got {short_repr(axes)}"
        )
    return int(axes[0]), int(axes[1])


class SetPoint:
    """A constant target ``x_d`` (zero velocity and acceleration).

    Args:
        x: The target task coordinates (task_dim,) [m, rad], or a ``pin.SE3``
            placement for a robot whose task is the full pose.

    Raises:
        InvalidInputError: ``x`` is not a non-empty finite vector, or a ``pin.SE3``
            whose rotation is not a rotation matrix (orthonormal, determinant +1).

    Attributes:
        target: The target, a float vector (task_dim,) or a ``pin.SE3`` (a copy).
        pose: Whether the target is a placement.
    """

    def __init__(self, x: ArrayLike | pin.SE3) -> None:
        self.pose = isinstance(x, pin.SE3)
        if self.pose:
            self.target = check_placement(x, "x", "a SetPoint")
            zero = np.zeros(6)
        else:
            self.target = _vector(x, "x")
            zero = np.zeros_like(self.target)
        self._sample = ReferenceSample(self.target, zero, zero)

    @property
    def dim(self) -> int:
        """Number of task coordinates (6 for a placement: the rows of its error)."""
        return 6 if self.pose else self.target.size

    def evaluate(self, t: float) -> ReferenceSample:
        """The target with zero velocity and acceleration, whatever ``t`` [s].

        The same (read-only by convention) sample is returned at every call.
        """
        return self._sample

    def __repr__(self) -> str:
        if self.pose:
            return (f"SetPoint(SE3(translation={self.target.translation.tolist()}, "
                    f"rotation vector={pin.log3(self.target.rotation).tolist()}))")
        return f"SetPoint({self.target.tolist()})"


class Circle:
    """A circle in the plane of the first two task coordinates.

    ``x_d(t) = center + radius (cos(ω t + phase), sin(ω t + phase), 0, ...)``; other
    task coordinates stay at the centre's values.

    Args:
        center: Centre (task_dim,) [m], at least two coordinates.
        radius: Radius [m], positive.
        omega: Angular rate [rad/s].
        phase: Angle at t = 0 [rad].
        axes: Indices of the two task coordinates that span the circle's plane.

    Raises:
        InvalidInputError: ``center`` is not a finite vector of at least 2 numbers, the
            radius is not positive, or ``axes`` are not two distinct indices into ``center``.
    """

    def __init__(self, center: ArrayLike, radius: float, omega: float = 1.0, phase: float = 0.0,
                 axes: tuple[int, int] | list[int] = (0, 1)) -> None:
        self.center = _vector(center, "center")
        if self.center.size < 2:
            raise InvalidInputError(
                f"center must have at least 2 task coordinates, the circle's plane, got {self.center.tolist()}; "
                "a task of one coordinate has no circle (use a SetPoint, or a reference of your own)"
            )
        self.radius = check_finite_scalar(radius, "radius")
        if self.radius <= 0:
            raise InvalidInputError(f"radius must be a positive number, got {radius!r}")
        self.omega = check_finite_scalar(omega, "omega")
        self.phase = check_finite_scalar(phase, "phase")
        self.axes = _axes(axes, self.center.size)

    @property
    def dim(self) -> int:
        """Number of task coordinates (the centre's length)."""
        return self.center.size

    def evaluate(self, t: float) -> ReferenceSample:
        """Position, velocity and acceleration on the circle at time ``t`` [s], fresh arrays."""
        angle = self.omega * t + self.phase
        c, s = math.cos(angle), math.sin(angle)
        r, w = self.radius, self.omega
        position = self.center.copy()
        velocity = np.zeros_like(position)
        acceleration = np.zeros_like(position)
        i, j = self.axes
        position[i] += r * c
        position[j] += r * s
        velocity[i], velocity[j] = -r * w * s, r * w * c
        acceleration[i], acceleration[j] = -r * w * w * c, -r * w * w * s
        return ReferenceSample(position, velocity, acceleration)

    def __repr__(self) -> str:
        return f"Circle(center={self.center.tolist()}, radius={self.radius}, omega={self.omega})"


class PoseCircle:
    """A full-pose trajectory: the origin on a circle while the frame turns about a fixed axis.

    .. code-block:: text

        p_d(t) = p_0 + radius (cos(ω t + phase) − cos(phase)) a + radius (sin(ω t + phase) − sin(phase)) b
        R_d(t) = exp3(Ω t) R_0

    with ``a``, ``b`` the world axes ``axes``: the circle passes through ``start``'s
    origin at t = 0, and the frame turns at the constant world angular velocity
    ``Ω`` (so ``ω_d = Ω``, ``ω̇_d = 0``).

    Args:
        start: The placement at t = 0 (a ``pin.SE3``).
        radius: Radius [m], positive (0 with ``angular_velocity`` for a pure rotation).
        omega: Angular rate on the circle [rad/s].
        angular_velocity: ``Ω`` (3,) [rad/s], world axes; zero keeps the orientation.
        phase: Angle on the circle at t = 0 [rad].
        axes: The two world axes (0, 1, 2) that span the circle's plane.

    Raises:
        InvalidInputError: ``start`` is not a finite ``pin.SE3`` whose rotation is a
            rotation matrix, or another argument is out of range.

    Attributes:
        pose: Always True: its samples are placements.
    """

    pose = True

    def __init__(self, start: pin.SE3, radius: float, omega: float = 1.0,
                 angular_velocity: ArrayLike = (0.0, 0.0, 0.0), phase: float = 0.0,
                 axes: tuple[int, int] | list[int] = (0, 1)) -> None:
        self.start = check_placement(start, "start", "a PoseCircle")
        self.radius = check_finite_scalar(radius, "radius")
        if self.radius < 0:
            raise InvalidInputError(f"radius must be a non-negative number, got {radius!r}")
        self.omega = check_finite_scalar(omega, "omega")
        self.phase = check_finite_scalar(phase, "phase")
        self.angular_velocity = np.array(check_numbers(angular_velocity, "angular_velocity", "3 numbers [rad/s]"),
                                         dtype=float)
        if self.angular_velocity.shape != (3,) or not np.all(np.isfinite(self.angular_velocity)):
            raise InvalidInputError(
                f"angular_velocity must be 3 finite numbers [rad/s], got {short_repr(angular_velocity)}"
            )
        self.axes = _axes(axes, 3, "world axes x, y, z")

    @property
    def dim(self) -> int:
        """Rows of the pose error: 6."""
        return 6

    def evaluate(self, t: float) -> ReferenceSample:
        """Placement, twist ``(ṗ, ω)`` and its rate at time ``t`` [s], world axes; fresh objects."""
        angle = self.omega * t + self.phase
        c, s = math.cos(angle), math.sin(angle)
        r, w = self.radius, self.omega
        i, j = self.axes
        position = self.start.translation.copy()
        position[i] += r * (c - math.cos(self.phase))
        position[j] += r * (s - math.sin(self.phase))
        velocity = np.zeros(6)
        acceleration = np.zeros(6)
        velocity[i], velocity[j] = -r * w * s, r * w * c
        acceleration[i], acceleration[j] = -r * w * w * c, -r * w * w * s
        velocity[3:] = self.angular_velocity
        rotation = pin.exp3(self.angular_velocity * t).dot(self.start.rotation)
        return ReferenceSample(pin.SE3(rotation, position), velocity, acceleration)

    def __repr__(self) -> str:
        return (f"PoseCircle(start translation={self.start.translation.tolist()}, radius={self.radius}, "
                f"omega={self.omega}, angular_velocity={self.angular_velocity.tolist()})")

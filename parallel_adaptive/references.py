"""Task-space references: what the end-effector should do.

A reference is any object with ``evaluate(t) -> ReferenceSample`` giving the desired
task position, velocity and acceleration at time ``t`` [s] (the :class:`Reference`
protocol). :class:`SetPoint` and :class:`Circle` are the paper's two scenarios.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from .exceptions import InvalidInputError
from .validation import check_finite_scalar, check_numbers, short_repr

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


@dataclass(frozen=True)
class ReferenceSample:
    """Desired task coordinates at one instant.

    Attributes:
        position: ``x_d`` (task_dim,) [m, rad].
        velocity: ``ẋ_d`` (task_dim,) [m/s, rad/s].
        acceleration: ``ẍ_d`` (task_dim,) [m/s², rad/s²].
    """

    position: np.ndarray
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


def _axes(axes, size: int) -> tuple[int, int]:
    """Two distinct task-coordinate indices below ``size``."""
    valid = (isinstance(axes, tuple | list) and len(axes) == 2
             and all(isinstance(a, int | np.integer) and not isinstance(a, bool) for a in axes))
    if not valid or not all(0 <= a < size for a in axes) or axes[0] == axes[1]:
        raise InvalidInputError(
            f"axes must be two distinct integer indices below {size} (the centre's length), got {short_repr(axes)}"
        )
    return int(axes[0]), int(axes[1])


class SetPoint:
    """A constant target ``x_d`` (zero velocity and acceleration).

    Args:
        x: The target task coordinates (task_dim,) [m, rad].

    Attributes:
        target: The target, a float vector (task_dim,).
    """

    def __init__(self, x: ArrayLike) -> None:
        self.target = _vector(x, "x")
        zero = np.zeros_like(self.target)
        self._sample = ReferenceSample(self.target, zero, zero)

    @property
    def dim(self) -> int:
        """Number of task coordinates."""
        return self.target.size

    def evaluate(self, t: float) -> ReferenceSample:
        """The target with zero velocity and acceleration, whatever ``t`` [s].

        The same (read-only by convention) sample is returned at every call.
        """
        return self._sample

    def __repr__(self) -> str:
        return f"SetPoint({self.target.tolist()})"


class Circle:
    """A circle in the plane of the first two task coordinates.

    ``x_d(t) = center + radius (cos(ω t + phase), sin(ω t + phase), 0, ...)``; other
    task coordinates stay at the centre's values.

    Args:
        center: Centre (task_dim,) [m].
        radius: Radius [m], positive.
        omega: Angular rate [rad/s].
        phase: Angle at t = 0 [rad].
        axes: Indices of the two task coordinates that span the circle's plane.
    """

    def __init__(self, center: ArrayLike, radius: float, omega: float = 1.0, phase: float = 0.0,
                 axes: tuple[int, int] | list[int] = (0, 1)) -> None:
        self.center = _vector(center, "center")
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

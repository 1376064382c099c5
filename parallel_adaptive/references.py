"""Task-space references: what the end-effector should do.

A reference is any object with ``evaluate(t) -> ReferenceSample`` giving the desired
task position, velocity and acceleration at time ``t`` [s]. :class:`SetPoint` and
:class:`Circle` are the paper's two scenarios.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .exceptions import InvalidInputError
from .validation import check_finite_scalar, check_numbers, short_repr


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


def _vector(value, name: str) -> np.ndarray:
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
    """A constant target ``x_d`` (zero velocity and acceleration)."""

    def __init__(self, x):
        self.target = _vector(x, "x")
        zero = np.zeros_like(self.target)
        self._sample = ReferenceSample(self.target, zero, zero)

    @property
    def dim(self) -> int:
        return self.target.size

    def evaluate(self, t: float) -> ReferenceSample:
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

    def __init__(self, center, radius: float, omega: float = 1.0, phase: float = 0.0, axes=(0, 1)):
        self.center = _vector(center, "center")
        self.radius = check_finite_scalar(radius, "radius")
        if self.radius <= 0:
            raise InvalidInputError(f"radius must be a positive number, got {radius!r}")
        self.omega = check_finite_scalar(omega, "omega")
        self.phase = check_finite_scalar(phase, "phase")
        self.axes = _axes(axes, self.center.size)

    @property
    def dim(self) -> int:
        return self.center.size

    def evaluate(self, t: float) -> ReferenceSample:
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

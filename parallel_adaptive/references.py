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
    array = np.atleast_1d(np.asarray(value, dtype=float))
    if array.ndim != 1 or not np.all(np.isfinite(array)):
        raise InvalidInputError(f"{name} must be a finite vector, got {value!r}")
    return array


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
        if not (isinstance(radius, int | float) and math.isfinite(radius) and radius > 0):
            raise InvalidInputError(f"radius must be a positive number, got {radius!r}")
        if not math.isfinite(omega) or not math.isfinite(phase):
            raise InvalidInputError("omega and phase must be finite")
        if len(axes) != 2 or not all(0 <= a < self.center.size for a in axes) or axes[0] == axes[1]:
            raise InvalidInputError(f"axes must be two distinct indices below {self.center.size}, got {axes}")
        self.radius = float(radius)
        self.omega = float(omega)
        self.phase = float(phase)
        self.axes = tuple(axes)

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

"""What a controller measures of the task velocity: ẋ itself, or ẋ estimated from the measured x.

By default a controller reads the plant's ``ẋ = J_T(q; θ) q̇_a`` exactly (ideal
differentiation). :class:`FilteredTaskVelocity` wraps any controller object and
hands it, instead, ``ẋ`` estimated from the samples of the measured ``x`` alone: a
backward difference through a first-order low-pass of time constant ``τ``,

.. code-block:: text

    d_k = (x_k − x_{k−1}) / (t_k − t_{k−1}),   ẋ̂_k = a ẋ̂_{k−1} + (1 − a) d_k,   a = exp(−(t_k − t_{k−1}) / τ)

(the exact discretization of ``τ ẋ̂' + ẋ̂ = d`` for a ``d`` held over the period;
``τ = 0`` is the bare difference). Its delay is about ``τ + T/2`` for a sampling
period ``T``. The filter starts at rest (``ẋ̂_0 = 0``), and sees the measured ``x``
with its noise, if any. Angles among the task coordinates are differenced modulo
2π. Everything else of the measurement (``q``, ``q̇``, ``x``) passes unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InvalidInputError
from .checks import check_controller_object, check_output
from .interface import ControllerObject, ControllerWrapper, ControlOutput, MeasuredState

if TYPE_CHECKING:
    from ..kinematics.robot import ParallelRobot
    from ..references import Reference, ReferenceSample

#: The measurement models of the task velocity, by name.
MEASUREMENTS = ("ideal", "filtered")
#: Default time constant of the filter [s].
DEFAULT_TIME_CONSTANT = 0.005


@dataclass
class FilteredMeasurement:
    """A measurement whose ``x_dot`` is the filter's estimate (the other fields as measured)."""

    t: float
    q: np.ndarray
    v: np.ndarray
    x: np.ndarray
    x_dot: np.ndarray
    extras: dict = field(default_factory=dict)


class FilteredTaskVelocity(ControllerWrapper):
    """A controller that sees ẋ estimated from the measured x (see the module) instead of the measured ẋ.

    Args:
        controller: The controller object that computes the torques.
        time_constant: The low-pass filter's time constant τ [s], ≥ 0 (0: the bare backward difference).

    Raises:
        InvalidInputError: Not a controller object, or a time constant that is not a finite number ≥ 0.
    """

    def __init__(self, controller: ControllerObject, time_constant: float = DEFAULT_TIME_CONSTANT) -> None:
        check_controller_object(controller, "FilteredTaskVelocity wraps a controller object; the controller")
        if (isinstance(time_constant, bool) or not isinstance(time_constant, int | float)
                or not math.isfinite(time_constant) or time_constant < 0):
            raise InvalidInputError(
                f"the filter's time constant must be a finite number of seconds >= 0, got {time_constant!r}"
            )
        self.controller = controller
        self.time_constant = float(time_constant)
        self._angles = np.zeros(0, dtype=int)
        self._last: tuple[float, np.ndarray] | None = None
        self._estimate = np.zeros(0)

    # -- what the wrapper changes -----------------------------------------------------
    def reset(self, robot: ParallelRobot, measurement: MeasuredState, reference: Reference | None) -> None:
        """Start the filter at rest on the first measurement, then reset the wrapped controller with it.

        Raises:
            InvalidInputError: The robot's task is the full pose (its placement is not differenced here).
        """
        if robot.pose_task:
            raise InvalidInputError(
                f"FilteredTaskVelocity differences task coordinates, but the task of '{robot.name}' is the full "
                "pose; use the ideal measurement for it"
            )
        self._angles = np.asarray(robot.units.angle_rows, dtype=int)
        self._last = None
        self._estimate = np.zeros(len(measurement.x))
        self.controller.reset(robot, self._filtered(measurement), reference)

    def _filtered(self, measurement: MeasuredState) -> FilteredMeasurement:
        """The measurement with ``x_dot`` replaced by the filter's estimate, updated at a new time."""
        t, x = float(measurement.t), np.array(measurement.x, dtype=float)
        if self._last is not None and t > self._last[0]:
            step = t - self._last[0]
            difference = x - self._last[1]
            if self._angles.size:
                difference[self._angles] = np.remainder(difference[self._angles] + math.pi, 2 * math.pi) - math.pi
            a = math.exp(-step / self.time_constant) if self.time_constant > 0 else 0.0
            self._estimate = a * self._estimate + (1.0 - a) * (difference / step)
        if self._last is None or t > self._last[0]:
            self._last = (t, x)
        return FilteredMeasurement(t, measurement.q, measurement.v, measurement.x, self._estimate.copy(),
                                   dict(getattr(measurement, "extras", {}) or {}))

    def compute(self, measurement: MeasuredState, sample: ReferenceSample | None) -> ControlOutput:
        """The wrapped controller's output on the filtered measurement; the estimate is recorded as ``x_dot_filtered``.

        Raises:
            InvalidInputError: Called before :meth:`reset`, or the wrapped controller's output is malformed.
        """
        if self._last is None:
            raise InvalidInputError("FilteredTaskVelocity.compute called before reset(); pass it to simulate()")
        seen = self._filtered(measurement)
        output = check_output(self.controller.compute(seen, sample), self.controller)
        signals = dict(output.signals)
        signals["x_dot_filtered"] = seen.x_dot
        return ControlOutput(tau=output.tau, state_derivative=output.state_derivative, signals=signals)

    def describe(self) -> dict[str, Any]:
        """The wrapped controller's settings with ``"measurement": {"x_dot": "filtered", "time_constant"}``."""
        settings = dict(self.controller.describe()) if hasattr(self.controller, "describe") else {"name": self.name}
        settings["measurement"] = {"x_dot": "filtered", "time_constant": self.time_constant}
        return settings

    def __repr__(self) -> str:
        return f"FilteredTaskVelocity({self.controller!r}, time_constant={self.time_constant})"

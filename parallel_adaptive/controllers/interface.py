"""The controller interface: what a controller reads, returns and is called with.

A controller maps a :class:`~parallel_adaptive.simulation.plant.Measurement` (read
through :class:`MeasuredState`) and a :class:`~parallel_adaptive.references.ReferenceSample`
to a :class:`ControlOutput`: active torques and the time derivative of its internal
state (the parameter estimates). :func:`~parallel_adaptive.simulate` samples it with
a zero-order hold and integrates the state over each control period with
:meth:`Controller.advance`; :class:`ControllerObject` is what it calls.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NoReturn, Protocol

import numpy as np

from ..exceptions import ParallelAdaptiveError

if TYPE_CHECKING:
    from ..kinematics.robot import ParallelRobot
    from ..references import Reference, ReferenceSample


class MeasuredState(Protocol):
    """What a controller reads of a measurement.

    :class:`~parallel_adaptive.simulation.plant.Measurement` is one; the
    simulation comes after the controllers in the package's layers, so they name
    it by its shape instead of importing it.
    """

    @property
    def t(self) -> float:
        """Time [s]."""

    @property
    def q(self) -> np.ndarray:
        """Full configuration (nq,), Pinocchio order."""

    @property
    def v(self) -> np.ndarray:
        """Full velocity (nv,)."""

    @property
    def x(self) -> np.ndarray:
        """End-effector task coordinates (task_value_dim,), empty without an end-effector.

        For a pose task, the placement as ``(p, quaternion x, y, z, w)`` (7,).
        """

    @property
    def x_dot(self) -> np.ndarray:
        """Their rates (task_dim,); for a pose task the twist ``(ṗ, ω)`` (6,), world axes."""


@dataclass
class ControlOutput:
    """One evaluation of a control law.

    Attributes:
        tau: Active torques (n_active,), ordered as ``robot.active_joints`` [N m].
        state_derivative: Time derivative of the controller state (n_state,).
        signals: Named intermediate signals to record (e.g. ``"rho"``).
    """

    tau: np.ndarray
    state_derivative: np.ndarray
    signals: dict[str, Any] = field(default_factory=dict)


class ControllerObject(Protocol):
    """What ``simulate`` calls on a controller object (:func:`check_controller_object` checks it).

    :class:`Controller` and its subclasses are such objects, and so is any object
    with these members.
    """

    state: np.ndarray

    def reset(self, robot: ParallelRobot, measurement: MeasuredState, reference: Reference | None) -> None:
        """Prepare a run: called once, before the first sample."""

    def compute(self, measurement: MeasuredState, sample: ReferenceSample | None) -> ControlOutput:
        """The torques and state derivative at one sampling instant."""

    def advance(self, output: ControlOutput, period: float) -> None:
        """Integrate the state over one control period [s]."""


class Controller:
    """Base class: no state, ``compute`` to be provided.

    Attributes:
        name: Short name used in results and tables.
        period: Default sampling period [s] (1 kHz).
        state: Internal state vector (parameter estimates), possibly empty.
        time: Time [s] the state was last advanced to.
    """

    name = "controller"
    period = 1e-3

    def __init__(self) -> None:
        self.state = np.zeros(0)
        self.time = 0.0

    def reset(self, robot: ParallelRobot, measurement: MeasuredState, reference: Reference | None) -> None:
        """Called by simulate() before the first sample: start the clock at the measurement's time.

        Subclasses check the robot and the reference here and restore their initial state.

        Args:
            robot: The robot the run drives (the plant).
            measurement: The first measurement.
            reference: The run's reference, or None without one.
        """
        self.time = measurement.t

    def compute(self, measurement: MeasuredState, sample: ReferenceSample | None) -> ControlOutput:
        """The torques and state derivative for one measurement; to be provided by subclasses.

        Args:
            measurement: What is measured at the sampling instant.
            sample: The reference at ``measurement.t``, or None without a reference.
        """
        raise NotImplementedError

    def advance(self, output: ControlOutput, period: float) -> None:
        """Integrate the state over one control period (zero-order hold)."""
        if self.state.size:
            self.state = self.state + period * output.state_derivative
        self.time += period

    def describe(self) -> dict[str, Any]:
        """The controller's name and settings (gains), as recorded in a result's metadata."""
        return {"name": self.name}

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> NoReturn:  # pragma: no cover - convenience
        """Refuse the call ``f(t, q, v)`` of a stateless controller function, with a clear error.

        Raises:
            ParallelAdaptiveError: Always; pass the controller object to ``simulate``.
        """
        raise ParallelAdaptiveError(f"{self.name} is a stateful controller; pass it to simulate()")


class ControllerWrapper:
    """A controller object that wraps another: name, period and state are the wrapped one's.

    :class:`~parallel_adaptive.controllers.faults.ActuatorFault` and
    :class:`~parallel_adaptive.controllers.measurement.FilteredTaskVelocity` change
    what the wrapped controller sees or what it delivers; everything else is
    delegated here. Subclasses set ``self.controller`` and provide ``reset`` and
    ``compute``.
    """

    controller: ControllerObject

    @property
    def name(self) -> str:
        """The wrapped controller's name."""
        return self.controller.name

    @property
    def period(self) -> float:
        """The wrapped controller's sampling period [s]."""
        return self.controller.period

    @property
    def state(self) -> np.ndarray:
        """The wrapped controller's state (a wrapper adds none)."""
        return self.controller.state

    @state.setter
    def state(self, value: np.ndarray) -> None:
        self.controller.state = value

    def check_period(self, period: float) -> object:
        """The wrapped controller's check of the control period, if it has one (see ``simulate``)."""
        check = getattr(self.controller, "check_period", None)
        return check(period) if callable(check) else None

    def advance(self, output: ControlOutput, period: float) -> None:
        """Advance the wrapped controller: the output's state derivative is its own."""
        self.controller.advance(output, period)

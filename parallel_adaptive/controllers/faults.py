"""Actuator faults: a controller whose actuators lose part of their torque at a given time.

:class:`ActuatorFault` wraps any controller object (``reset``/``compute``/``advance``)
and scales the torques it commands, from ``time`` on, by per-actuator gains::

    τ_delivered = g ⊙ τ_commanded   (t ≥ t_fault),   τ_delivered = τ_commanded   (t < t_fault)

The controller is not told: its state, estimates and signals are its own, only the
torque reaching the plant changes. ``simulate`` records the delivered torque and
applies its ``torque_limit`` to it, as a saturated amplifier after a weakened motor
would.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InvalidInputError, NameNotFoundError
from ..validation import check_numbers
from .checks import check_controller_object, check_output, check_torques
from .interface import ControllerObject, ControllerWrapper, ControlOutput, MeasuredState

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot
    from ..references import Reference, ReferenceSample


class ActuatorFault(ControllerWrapper):
    """A controller whose actuator torques drop to ``gains`` times the command at ``time``.

    Args:
        controller: The controller object that computes the commanded torques.
        time: Time the fault occurs [s] (non-negative).
        gains: Torque gains after the fault: a scalar for every actuator, a vector
            ordered as ``robot.actuated_joints``, or a mapping of some actuated joint
            names to gains (the others keep 1). Each is a finite number ≥ 0.

    Raises:
        InvalidInputError: Not a controller object, a negative or non-finite time, or
            gains that are not finite numbers ≥ 0 in one of the forms above.
    """

    def __init__(self, controller: ControllerObject, time: float,
                 gains: float | ArrayLike | Mapping[str, float] = 0.5) -> None:
        if not hasattr(controller, "compute"):
            raise InvalidInputError(
                f"ActuatorFault wraps a controller object with compute(), got {type(controller).__name__}"
            )
        check_controller_object(controller, "ActuatorFault wraps a controller object; the controller")
        if isinstance(time, bool) or not isinstance(time, int | float) or not math.isfinite(time) or time < 0:
            raise InvalidInputError(f"the fault time must be a non-negative number of seconds, got {time!r}")
        self.controller = controller
        self.time = float(time)
        if isinstance(gains, Mapping):
            self.gains = {_joint_name(joint): _single_gain(gain, joint) for joint, gain in gains.items()}
        else:
            self.gains = _check_gains(gains, "gains")
            if np.ndim(gains) > 1:
                raise InvalidInputError(
                    f"fault gains must be a scalar, one per actuated joint or a mapping of joint names to gains, "
                    f"got shape {np.shape(gains)}"
                )
            self.gains = self.gains.reshape(np.shape(gains))
        self._gain_vector = None
        self._joints = ()

    # -- what the wrapper changes -----------------------------------------------------
    def reset(self, robot: ParallelRobot, measurement: MeasuredState, reference: Reference | None) -> None:
        """Resolve the gains against the robot's active joints, then reset the wrapped controller.

        Raises:
            NameNotFoundError: A mapping of gains names a joint that is not actuated.
            InvalidInputError: A vector of gains is not one per actuated joint.
        """
        self._gain_vector = self._resolve(robot)
        self._joints = tuple(robot.actuated_joints)
        self.controller.reset(robot, measurement, reference)

    @property
    def gain_vector(self) -> np.ndarray | None:
        """The gains per actuated joint of this run (n_actuators,), None before a reset."""
        return self._gain_vector

    def compute(self, measurement: MeasuredState, sample: ReferenceSample | None) -> ControlOutput:
        """The wrapped controller's output, its torques scaled by the gains from the fault's time on.

        Raises:
            InvalidInputError: Called before :meth:`reset`, or the wrapped controller's
                output or torques are malformed.
        """
        output = check_output(self.controller.compute(measurement, sample), self.controller)
        if measurement.t < self.time:
            return output
        if self._gain_vector is None:
            raise InvalidInputError("ActuatorFault.compute called before reset(); pass it to simulate()")
        # non-finite torques pass: simulate() stops the run as diverged
        tau = self._gain_vector * check_torques(output.tau, self._joints, self.controller, measurement.t, finite=False)
        return ControlOutput(tau=tau, state_derivative=output.state_derivative, signals=output.signals)

    def describe(self) -> dict[str, Any]:
        """The wrapped controller's settings with ``"fault": {"time", "gains"}`` added, gains as given."""
        settings = dict(self.controller.describe()) if hasattr(self.controller, "describe") else {"name": self.name}
        gains = dict(self.gains) if isinstance(self.gains, Mapping) else self.gains.tolist()
        settings["fault"] = {"time": self.time, "gains": gains}  # as given: simulate records this before reset
        return settings

    def __repr__(self) -> str:
        return f"ActuatorFault({self.controller!r}, time={self.time}, gains={self.describe()['fault']['gains']})"

    # -- gains -------------------------------------------------------------------------
    def _resolve(self, robot: ParallelRobot) -> np.ndarray:
        """The gain of each actuated joint (n_actuators,)."""
        joints = list(robot.actuated_joints)
        if isinstance(self.gains, Mapping):
            vector = np.ones(len(joints))
            for joint, gain in self.gains.items():
                if joint not in joints:
                    raise NameNotFoundError("actuated joint", str(joint), joints, robot.name)
                vector[joints.index(joint)] = gain
            return vector
        if self.gains.ndim == 0:
            return np.full(len(joints), float(self.gains))
        if self.gains.shape != (len(joints),):
            raise InvalidInputError(
                f"fault gains must be a scalar or one per actuated joint ({', '.join(joints)}), "
                f"got shape {self.gains.shape}"
            )
        return self.gains.copy()


def _joint_name(joint) -> str:
    if not isinstance(joint, str):
        raise InvalidInputError(f"fault gains map actuated joint names to gains, got the key {joint!r}")
    return joint


def _single_gain(gain, joint: str) -> float:
    """The gain of one named joint: one number, finite and >= 0."""
    values = _check_gains(gain, f"gain of {joint}")
    if np.ndim(gain) != 0:
        raise InvalidInputError(f"fault gain of {joint} must be one number >= 0, got {gain!r}")
    return float(values[0])


def _check_gains(values, name: str) -> np.ndarray:
    """The gains as a flat float array, each finite and >= 0."""
    try:
        array = np.atleast_1d(check_numbers(values, name)).ravel()
    except InvalidInputError as error:
        raise InvalidInputError(f"fault {name} must be numbers >= 0, got {values!r}") from error
    if not (np.all(np.isfinite(array)) and np.all(array >= 0)):
        raise InvalidInputError(f"fault {name} must be finite numbers >= 0, got {array.tolist()}")
    return array

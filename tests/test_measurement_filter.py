"""FilteredTaskVelocity: ẋ from the measured x through a backward difference and a first-order low-pass.

* Closed forms: on a ramp x = c t sampled every T the estimate is c (1 − aᵏ) with
  a = exp(−T/τ); τ = 0 gives the bare difference, exact on the ramp; a yaw crossing
  ±π is differenced modulo 2π.
* In a run: the wrapped controller sees the estimate, the plant's ẋ is recorded
  unchanged, the estimate lags the true ẋ by about τ + T/2, and backstepping with it
  still settles the five-bar's set point.
* Bad inputs give clear errors.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import parallel_adaptive as pa
from parallel_adaptive.controllers import Controller, ControlOutput
from parallel_adaptive.controllers.measurement import FilteredMeasurement, FilteredTaskVelocity
from parallel_adaptive.description.scenarios import load_scenario


class _Spy(Controller):
    """Zero torques; keeps every x_dot it is shown."""

    name = "spy"

    def __init__(self, n):
        super().__init__()
        self.n, self.seen = n, []

    def compute(self, measurement, sample):
        self.seen.append(np.array(measurement.x_dot))
        return ControlOutput(tau=np.zeros(self.n), state_derivative=np.zeros(0))


class _Robot:
    """What the filter reads of a robot."""

    def __init__(self, angle_rows=(), pose=False):
        self.pose_task, self.name = pose, "toy"
        self.units = type("U", (), {"angle_rows": angle_rows})()


def _measure(t, x):
    return FilteredMeasurement(t, np.zeros(1), np.zeros(1), np.asarray(x, dtype=float), np.full(len(x), np.nan))


@pytest.mark.parametrize("tau", [0.0, 0.004])
def test_ramp_gives_the_first_order_step_response(tau):
    period, c = 1e-3, np.array([0.3, -2.0])
    spy = _Spy(2)
    wrapped = FilteredTaskVelocity(spy, tau)
    wrapped.reset(_Robot(), _measure(0.0, np.zeros(2)), None)
    for k in range(30):
        wrapped.compute(_measure(k * period, c * k * period), None)
    a = math.exp(-period / tau) if tau else 0.0
    for k, seen in enumerate(spy.seen):
        np.testing.assert_allclose(seen, c * (1.0 - a**k), rtol=1e-12, atol=1e-15)


def test_an_angle_is_differenced_modulo_two_pi():
    spy = _Spy(1)
    wrapped = FilteredTaskVelocity(spy, 0.0)
    start = [0.0, 0.0, math.pi - 0.001]
    wrapped.reset(_Robot(angle_rows=(2,)), _measure(0.0, start), None)
    wrapped.compute(_measure(0.0, start), None)
    wrapped.compute(_measure(1e-3, [1e-6, 0.0, -math.pi + 0.001]), None)  # yaw crosses π by +0.002 rad
    np.testing.assert_allclose(spy.seen[-1], [1e-3, 0.0, 2.0], rtol=1e-9)


@pytest.fixture(scope="module")
def filtered_run():
    truth = pa.load_robot("five_bar", "actual")
    scenario = load_scenario(truth, "setpoint")
    par = pa.LinearParametrization(scenario.nominal_robot(truth), ["l11", "l21"])
    controller = FilteredTaskVelocity(pa.AdaptiveBackstepping(par), time_constant=0.005)
    result = pa.simulate(truth, controller, scenario.reference, 6.0, q0=scenario.initial_configuration(truth),
                         progress=False)
    return result


def test_the_controller_sees_a_lagged_velocity_and_the_plant_keeps_its_own(filtered_run):
    result = filtered_run
    assert result.completed, result.message
    estimate = result.signals["x_dot_filtered"]
    assert np.array_equal(estimate[0], [0.0, 0.0]) and not np.allclose(result.x_dot[1:200], estimate[1:200])
    assert result.meta["controller_settings"]["measurement"] == {"x_dot": "filtered", "time_constant": 0.005}
    # after the start, the estimate is the true ẋ delayed by about τ + T/2 = 5.5 ms
    window = (result.t > 0.2) & (result.t < 3.0)
    errors = {}
    for delay in (0, 3, 5, 6, 8, 12):
        shifted = np.roll(result.x_dot, delay, axis=0)
        errors[delay] = np.abs(estimate[window] - shifted[window]).max()
    best = min(errors, key=errors.get)
    assert best in (5, 6), errors
    assert errors[best] < 0.1 * errors[0]


def test_backstepping_with_the_filtered_velocity_settles(filtered_run):
    error = np.linalg.norm(filtered_run.error, axis=1)
    assert error[0] > 0.03 and error[-1] < 1e-3


def test_bad_inputs_are_refused():
    spy = _Spy(2)
    with pytest.raises(pa.InvalidInputError, match=re.escape("the filter's time constant must be a finite number of "
                                                             "seconds >= 0, got -1.0")):
        FilteredTaskVelocity(spy, -1.0)
    with pytest.raises(pa.InvalidInputError, match="FilteredTaskVelocity wraps a controller object; the controller"):
        FilteredTaskVelocity(object())
    wrapped = FilteredTaskVelocity(spy)
    with pytest.raises(pa.InvalidInputError, match=re.escape("FilteredTaskVelocity.compute called before reset()")):
        wrapped.compute(_measure(0.0, [0.0, 0.0]), None)
    with pytest.raises(pa.InvalidInputError, match=re.escape("the task of 'toy' is the full pose; use the ideal")):
        wrapped.reset(_Robot(pose=True), _measure(0.0, [0.0, 0.0]), None)

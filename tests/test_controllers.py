"""Closed-loop behaviour of the controllers, against physical laws and oracles.

* Five-bar set point (scenario ``setpoint``: true plant ``actual``, estimates from
  ``nominal``, rods, uncertain l11 and l21, the paper's gains β1 = β2 = k1 = k2 = 1):
  the error falls below 1 mm, and the Lyapunov function of the paper
  ``V = ½|e|² + ½ρᵀM1ρ + ½β1|θ̃1|² + ½β2|θ̃7|²`` (θ̃ = truth − estimate, the truth
  from the parametrization applied to the true robot) never increases and
  loses exactly ``∫ (k1|e|² + k2|ρ|²) dt``. One 10 s run serves these tests.
* The contrast controller (adaptive Jacobian) converges as well.
* The exact ``q̈_d`` matches a central difference of ``q̇_d`` along a run sampled at
  10 kHz, so that the zero-order hold hardly matters.
* Computed torque with the exact model tracks the five-bar circle; its residual
  error is the zero-order hold's: first order in the control period, and the
  Richardson extrapolation to continuous control is below 1e-6 m.
* The default scenario of every robot that has one converges.
* Bad inputs give clear errors; a reference that leaves the workspace stops the
  run cleanly; parameter projection keeps the estimates in their box.

Runs use the default plant step dt = 1 ms with control at 1 kHz unless stated.
"""

from __future__ import annotations

import copy
import pickle
import re
from functools import cache

import numpy as np
import pytest
from conftest import ROBOT_NAMES, shipped_robot

from parallel_adaptive import (
    AdaptiveBackstepping,
    AdaptiveJacobian,
    Circle,
    ComputedTorque,
    InvalidInputError,
    LinearParametrization,
    PDGravity,
    SetPoint,
    UnreachableTargetError,
    simulate,
)
from parallel_adaptive.controllers import Projection
from parallel_adaptive.description.scenarios import load_scenario, scenario_names
from parallel_adaptive.dynamics.reduced import reduced_dynamics
from parallel_adaptive.simulation import ClosedLoopPlant

CONVERGED = 1e-3  # |e| that counts as converged [m] (m and rad mixed for the 3-RRR)
FIVE_BAR_DURATION = 10.0  # [s]; |e| < 1 mm from t ≈ 3.6 s on
#: Default-scenario runs: every robot reaches 1 mm at t ≈ 3.5-3.7 s with the paper's
#: gains; the five-bar reuses its 10 s run.
SCENARIO_DURATION = {"five_bar": FIVE_BAR_DURATION}
DEFAULT_SCENARIO_DURATION = 5.0  # [s]
#: Gains other than the paper's for a robot's default scenario. With the paper's the
#: Stewart platform (3.3 kg on six legs) is still 3.7 mm off at 7 s; with these |e|
#: (m and rad) stays below 1e-3 from t = 2.4 s on.
SCENARIO_GAINS = {"stewart": {"k1": 2.0, "k2": 20.0, "beta1": 0.1, "beta2": 1.0}}
SCENARIO_ROBOTS = [name for name in ROBOT_NAMES if scenario_names(shipped_robot(name))]


@cache
def parametrization(name: str, scenario: str | None = None) -> LinearParametrization:
    """The parametrization a scenario prescribes, built on its nominal robot."""
    actual = shipped_robot(name)
    chosen = load_scenario(actual, scenario)
    adaptation = chosen.adaptation
    return LinearParametrization(chosen.nominal_robot(actual), uncertain=list(adaptation.uncertain),
                                 inertia=adaptation.inertia)


@cache
def backstepping_run(name: str, duration: float, scenario: str | None = None, gains: tuple = ()):
    """Backstepping on a scenario of a robot; the true plant is ``actual``.

    The gains are the paper's unless ``gains`` gives (name, value) pairs.
    """
    actual = shipped_robot(name)
    chosen = load_scenario(actual, scenario)
    controller = AdaptiveBackstepping(parametrization(name, scenario),
                                      **({"k1": 1.0, "k2": 1.0, "beta1": 1.0, "beta2": 1.0} | dict(gains)))
    result = simulate(actual, controller, chosen.reference, duration, q0=chosen.initial_configuration(actual),
                      progress=False)
    return controller, result


def error_norm(result) -> np.ndarray:
    return np.linalg.norm(result.error, axis=1)


def settling_time(result, threshold: float = CONVERGED) -> float:
    """First time from which |e| stays below threshold (inf if it never does)."""
    above = np.flatnonzero(error_norm(result) >= threshold)
    if above.size == 0:
        return 0.0
    return float(result.t[above[-1] + 1]) if above[-1] + 1 < len(result) else np.inf


# -- five-bar set point: convergence and the Lyapunov function ----------------------
@pytest.fixture(scope="module")
def five_bar_run():
    return backstepping_run("five_bar", FIVE_BAR_DURATION, "setpoint")


@pytest.fixture(scope="module")
def lyapunov(five_bar_run):
    """V(t) at every recorded sample, and the dissipation k1|e|² + k2|ρ|² there."""
    controller, result = five_bar_run
    actual = shipped_robot("five_bar")
    par = controller.parametrization
    theta1 = par.dynamic_parameters(actual)
    theta7 = par.kinematic_parameters(actual)
    data = actual.create_data()
    e, rho = result.signals["e"], result.signals["rho"]
    V = np.empty(len(result))
    for i, q in enumerate(result.q):
        M1 = reduced_dynamics(actual, data, q, result.v[i, actual.idx_v_active]).M1
        error1 = theta1 - result.estimates[i, : par.n_dynamic]
        error7 = theta7 - result.estimates[i, par.n_dynamic:]
        V[i] = 0.5 * (e[i] @ e[i] + rho[i] @ M1 @ rho[i] + controller.beta1 * error1 @ error1
                      + controller.beta2 * error7 @ error7)
    dissipation = controller.k1 * np.sum(e * e, axis=1) + controller.k2 * np.sum(rho * rho, axis=1)
    return V, dissipation


def test_five_bar_set_point_reaches_one_millimetre(five_bar_run):
    _, result = five_bar_run
    assert result.completed, result.message
    assert error_norm(result)[0] > 0.03
    assert settling_time(result) < FIVE_BAR_DURATION
    assert error_norm(result)[-1] < CONVERGED


def test_five_bar_recorded_error_is_the_task_error(five_bar_run):
    _, result = five_bar_run
    np.testing.assert_allclose(result.signals["e"], result.error, atol=1e-15)


def test_lyapunov_function_never_increases(lyapunov):
    """V̇ = −k1|e|² − k2|ρ|² ≤ 0. The law is sampled at 1 kHz with a zero-order hold,
    which changes each decrement by a few percent of itself (not its sign); V is
    evaluated on states whose loops close to 1e-12, which perturbs it by ~1e-13 of
    V0. So a step may not raise V by more than 1e-9 V0."""
    V, _ = lyapunov
    assert np.max(np.diff(V)) <= 1e-9 * V[0]
    assert V[-1] < 0.5 * V[0]


def test_lyapunov_function_loses_the_dissipated_energy(lyapunov, five_bar_run):
    """V(0) − V(T) = ∫ (k1|e|² + k2|ρ|²) dt (trapezoid rule). Measured: 0.6 %
    apart, the zero-order hold's share; 2 % allowed."""
    V, dissipation = lyapunov
    _, result = five_bar_run
    dissipated = np.sum(0.5 * (dissipation[1:] + dissipation[:-1]) * np.diff(result.t))
    assert V[0] - V[-1] == pytest.approx(dissipated, rel=0.02)


def test_adaptive_jacobian_contrast_converges():
    """Cheah-Liu-Slotine with K_v = 0.5 and the other gains at 1 (the defaults) on the
    same set point: |e| < 1 mm from t ≈ 3.6 s on, like backstepping."""
    actual = shipped_robot("five_bar")
    scenario = load_scenario(actual, "setpoint")
    controller = AdaptiveJacobian(parametrization("five_bar", "setpoint"))
    result = simulate(actual, controller, scenario.reference, FIVE_BAR_DURATION,
                      q0=scenario.initial_configuration(actual), progress=False)
    assert result.completed, result.message
    assert settling_time(result) < FIVE_BAR_DURATION
    assert error_norm(result)[-1] < CONVERGED


# -- the exact reference acceleration ---------------------------------------------------
@pytest.mark.parametrize("scenario", ["setpoint", "circle"])
def test_reference_acceleration_is_the_derivative_of_the_reference_velocity(scenario):
    """q̈_d against a central difference of the recorded q̇_d, control and plant at
    10 kHz. Between samples the estimates move linearly (zero-order hold of their
    rates) and q̇_d depends on (q, θ̂7, t) only, so the difference is exact up to
    its O(h²) truncation and the O(h) kinks of θ̂7's path at the samples. Measured:
    7e-5 (set point) and 5e-6 (circle) of max |q̈_d|; 1e-3 allowed. Dropping the
    dθ̂7/dt term of q̈_d gives 2.6e-2 on the set point."""
    actual = shipped_robot("five_bar")
    chosen = load_scenario(actual, scenario)
    h = 1e-4
    controller = AdaptiveBackstepping(parametrization("five_bar", "setpoint"))
    result = simulate(actual, controller, chosen.reference, 0.2, dt=h, control_period=h,
                      q0=chosen.initial_configuration(actual), progress=False)
    assert result.completed, result.message
    qd_dot, qd_ddot = result.signals["qd_dot"], result.signals["qd_ddot"]
    difference = (qd_dot[2:] - qd_dot[:-2]) / (2.0 * h)
    assert np.max(np.abs(difference - qd_ddot[1:-1])) <= 1e-3 * np.max(np.abs(qd_ddot))


# -- computed torque with the exact model -------------------------------------------------
def test_computed_torque_tracks_the_circle_up_to_the_hold():
    """Exact model, kp = 100, kd = 20, starting on the circle with its velocity (no
    transient). In continuous time e'' + kd e' + kp e = 0 and e stays 0; what
    remains is the zero-order hold's error, first order in the control period h
    (2.5e-5 m at 1 kHz on this circle). Halving h must halve it, and the Richardson
    extrapolation 2 e(h/2) − e(h) to continuous control (measured 4e-8 m) must be
    below 1e-6 m."""
    actual = shipped_robot("five_bar")
    circle = load_scenario(actual, "circle")
    q0 = circle.initial_configuration(actual)
    v0 = np.linalg.solve(actual.task_jacobian(q0), circle.reference.evaluate(0.0).velocity)
    errors = {}
    for h in (1e-3, 5e-4):
        result = simulate(actual, ComputedTorque(actual, kp=100.0, kd=20.0), circle.reference, 1.0, dt=h,
                          control_period=h, q0=q0, v_active0=v0, record_every=round(1e-3 / h), progress=False)
        assert result.completed, result.message
        errors[h] = result.error
    coarse, fine = np.linalg.norm(errors[1e-3], axis=1), np.linalg.norm(errors[5e-4], axis=1)
    assert coarse.max() < 3e-5
    ratio = fine[100:] / coarse[100:]  # from t = 0.1 s, once the error has built up
    assert 0.45 < ratio.min() and ratio.max() < 0.55
    assert np.linalg.norm(2.0 * errors[5e-4] - errors[1e-3], axis=1).max() < 1e-6


# -- every robot's default scenario -------------------------------------------------------
# raw gains, within a factor 4 of the sampled loop's limit on some robots: the run converges, and the
# warning that says so is tested in test_gains.py
@pytest.mark.filterwarnings("ignore::parallel_adaptive.SamplingWarning")
@pytest.mark.parametrize("name", SCENARIO_ROBOTS)
def test_default_scenario_converges(name):
    """Backstepping with the paper's gains (β1 = β2 = k1 = k2 = 1), or those of
    SCENARIO_GAINS, reaches the default set point of each robot; measured settling
    to 1 mm at 3.5-3.7 s with the paper's gains, 2.4 s on the Stewart with its own."""
    duration = SCENARIO_DURATION.get(name, DEFAULT_SCENARIO_DURATION)
    scenario = load_scenario(shipped_robot(name)).name
    _, result = backstepping_run(name, duration, scenario, tuple(SCENARIO_GAINS.get(name, {}).items()))
    assert result.completed, result.message
    assert error_norm(result)[0] > 10 * CONVERGED
    assert settling_time(result) < duration
    assert np.all(np.isfinite(result.estimates))


# -- bad inputs ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "gains, message",
    [
        ({"k1": 0}, "gain k1 must be a positive number, got 0"),
        ({"beta1": -1}, "gain beta1 must be a positive number, got -1"),
        ({"k2": float("nan")}, "gain k2 must be a positive number, got nan"),
        ({"beta2": True}, "gain beta2 must be a positive number, got True"),
    ],
)
def test_non_positive_gains_are_refused(gains, message):
    with pytest.raises(InvalidInputError, match=f"^{message}$"):
        AdaptiveBackstepping(parametrization("five_bar", "setpoint"), **gains)


def test_non_positive_contrast_gains_are_refused():
    with pytest.raises(InvalidInputError, match="^gain alpha must be a positive number, got 0$"):
        AdaptiveJacobian(parametrization("five_bar", "setpoint"), alpha=0)
    with pytest.raises(InvalidInputError, match=r"^gain kv must be positive semi-definite, its eigenvalues are "):
        AdaptiveJacobian(parametrization("five_bar", "setpoint"), kv=-1.0)


def _controllers(actual):
    return [AdaptiveBackstepping(parametrization("five_bar", "setpoint")), ComputedTorque(actual)]


@pytest.mark.parametrize("which", [0, 1], ids=["backstepping", "computed-torque"])
def test_unreachable_set_point_is_refused_at_the_start(which):
    actual = shipped_robot("five_bar")
    controller = _controllers(actual)[which]
    with pytest.raises(UnreachableTargetError, match=(
        r"^set point \[0\.1, 0\.5\] is outside the workspace of 'five_bar' \(no assembled configuration reaches "
        r"it from the start\); choose a target inside it\. inverse kinematics of 'five_bar': "
    )):
        simulate(actual, controller, SetPoint([0.1, 0.5]), 1.0, progress=False)


def test_reference_of_the_wrong_dimension_is_refused():
    actual = shipped_robot("five_bar")
    with pytest.raises(InvalidInputError, match=r"^the reference has 3 coordinates, the task of 'five_bar' has 2 "
                                                r"\(x, y\)$"):
        simulate(actual, AdaptiveBackstepping(parametrization("five_bar", "setpoint")), SetPoint([0.1, 0.2, 0.0]),
                 1.0, progress=False)


def test_missing_reference_is_refused():
    actual = shipped_robot("five_bar")
    with pytest.raises(InvalidInputError, match=r"^backstepping needs a reference \(SetPoint, Circle, \.\.\.\)$"):
        simulate(actual, AdaptiveBackstepping(parametrization("five_bar", "setpoint")), None, 1.0, progress=False)


def test_reference_that_leaves_the_workspace_stops_the_run_cleanly():
    """The circle of radius 0.15 m about (0.1, 0.25) starts inside the true five-bar's
    workspace and leaves it at t ≈ 0.165 s, when |x_d| exceeds l11 + l12 = 0.37 m
    (the left arm stretched out). The run stops there with a status and a message,
    keeping every sample up to then."""
    actual = shipped_robot("five_bar")
    circle = Circle([0.1, 0.25], 0.15, omega=1.0)
    t = np.linspace(0.0, 1.0, 100_001)
    desired = np.array([circle.evaluate(s).position for s in t[::100]])
    reach = actual.parameters["l11"] + actual.parameters["l12"]
    exit_time = t[::100][np.argmax(np.linalg.norm(desired, axis=1) > reach)]
    assert 0.1 < exit_time < 0.2
    q0 = actual.inverse_kinematics(circle.evaluate(0.0).position)
    result = simulate(actual, AdaptiveBackstepping(parametrization("five_bar", "setpoint")), circle, 1.0, q0=q0,
                      progress=False)
    assert result.status in ("singularity", "assembly_failed")
    assert result.message.startswith("t = ")
    assert exit_time - 0.02 < result.t[-1] < exit_time + 0.1
    assert len(result) == round(result.t[-1] / 1e-3) + 1
    assert np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.tau))


@pytest.mark.parametrize("which", [0, 1], ids=["backstepping", "computed-torque"])
def test_controller_for_another_robot_is_refused(which):
    three_rrr = shipped_robot("three_rrr")
    controller = _controllers(shipped_robot("five_bar"))[which]
    with pytest.raises(InvalidInputError, match=r"^the controller was built for 'five_bar'.* 'three_rrr'$"):
        simulate(three_rrr, controller, SetPoint([0.0, 0.0, 0.0]), 0.01, progress=False)


def _setpoint_parametrization():
    return parametrization("five_bar", "setpoint")  # 12 base parameters, 2 lengths


@pytest.mark.parametrize("build, message", [
    (lambda: AdaptiveBackstepping("five_bar"),
     "AdaptiveBackstepping needs a LinearParametrization(robot, uncertain, ...) of the model it controls, got "
     "'five_bar'"),
    (lambda: AdaptiveJacobian(shipped_robot("five_bar")),
     "AdaptiveJacobian needs a LinearParametrization(robot, uncertain, ...) of the model it controls, got "
     "ParallelRobot('five_bar', parameters='actual', active=['A', 'E'], nv=4, closures=['C'], task=['x', 'y'])"),
    (lambda: AdaptiveBackstepping(_setpoint_parametrization(), theta1_0=["1"] * 12),
     "theta1_0 must be an array of 12 numbers, got ['1', '1', '1', '1', '1', '1', '1', '1', '1', '1', '1', '1']"),
    (lambda: AdaptiveBackstepping(_setpoint_parametrization(), theta7_0=[0.1]),
     "theta7_0 must have shape (2,), got shape (1,)"),
    (lambda: AdaptiveBackstepping(_setpoint_parametrization(), jacobian_tolerance="small"),
     "jacobian_tolerance must be a positive number, got 'small'"),
    (lambda: AdaptiveBackstepping(_setpoint_parametrization(), projection=Projection([0.0, 0.0], [1.0, 1.0])),
     "the projection must bound 14 estimates (12 dynamic, then 2 kinematic), got bounds of shape (2,)"),
    (lambda: AdaptiveBackstepping(_setpoint_parametrization(), projection="wide"),
     "projection must be None, a relative width (e.g. 0.5) or a Projection, got 'wide'"),
    (lambda: AdaptiveJacobian(_setpoint_parametrization(), kp="stiff"),
     "gain kp must be a finite scalar, a 2-vector or a 2x2 matrix, got 'stiff'"),
    (lambda: AdaptiveJacobian(_setpoint_parametrization(), kv=[[1.0, 0.0, 0.0]]),
     "gain kv must be a finite scalar, a 2-vector or a 2x2 matrix, got [[1.0, 0.0, 0.0]]"),
    (lambda: Projection(["0"], [1.0]), "projection lower bounds must be a vector of numbers, got ['0']"),
    (lambda: Projection([np.nan], [1.0]), "projection bounds hold NaN (use -inf or inf for an unbounded estimate)"),
    (lambda: ComputedTorque("five_bar"),
     "ComputedTorque needs the ParallelRobot whose model it uses (load_robot(...)), got 'five_bar'"),
    (lambda: PDGravity(shipped_robot("five_bar"), kd="5"), "gain kd must be a positive number, got '5'"),
])
def test_bad_controller_arguments_are_named(build, message):
    with pytest.raises(InvalidInputError, match=f"^{re.escape(message)}$"):
        build()


@pytest.mark.parametrize("build, message", [
    (lambda: SetPoint(["0.1", "0.2"]), "x must be a vector of task coordinates (numbers), got ['0.1', '0.2']"),
    (lambda: SetPoint(None), "x must be a vector of task coordinates (numbers), got None"),
    (lambda: SetPoint([]), "x must be a non-empty finite vector, got []"),
    (lambda: SetPoint([[0.1, 0.2]]), "x must be a non-empty finite vector, got [[0.1, 0.2]]"),
    (lambda: Circle([0.0, 0.2], radius="0.05"), "radius must be a finite number, got '0.05'"),
    (lambda: Circle([0.0, 0.2], radius=True), "radius must be a finite number, got True"),
    (lambda: Circle([0.0, 0.2], radius=0.05, omega="fast"), "omega must be a finite number, got 'fast'"),
    (lambda: Circle([0.0, 0.2], radius=0.05, phase=float("nan")), "phase must be a finite number, got nan"),
    (lambda: Circle([0.0, 0.2], radius=0.05, axes=(0, 0.5)),
     "axes must be two distinct integer indices below 2 (the centre's length), got (0, 0.5)"),
    (lambda: Circle([0.0, 0.2], radius=0.05, axes=1),
     "axes must be two distinct integer indices below 2 (the centre's length), got 1"),
])
def test_bad_reference_arguments_are_named(build, message):
    with pytest.raises(InvalidInputError, match=f"^{re.escape(message)}$"):
        build()


@pytest.mark.parametrize("kwargs, message", [
    (dict(gains=[[0.5, 0.5]]), "fault gains must be a scalar, one per actuated joint or a mapping of joint names to "
                               "gains, got shape (1, 2)"),
    (dict(gains={1: 0.5}), "fault gains map actuated joint names to gains, got the key 1"),
    (dict(gains={"A": [0.5, 0.5]}), "fault gain of A must be one number >= 0, got [0.5, 0.5]"),
    (dict(gains="half"), "fault gains must be numbers >= 0, got 'half'"),
    (dict(gains=["0.5", "0.5"]), "fault gains must be numbers >= 0, got ['0.5', '0.5']"),
    (dict(time="1"), "the fault time must be a non-negative number of seconds, got '1'"),
])
def test_bad_fault_arguments_are_named(kwargs, message):
    from parallel_adaptive.controllers.faults import ActuatorFault

    arguments = dict(time=0.0, gains=0.5)
    arguments.update(kwargs)
    with pytest.raises(InvalidInputError, match=f"^{re.escape(message)}$"):
        ActuatorFault(PDGravity(shipped_robot("five_bar")), **arguments)


# -- parameter projection -----------------------------------------------------------------
def test_projection_keeps_the_estimates_in_their_box():
    """A box that holds the truth and the start with a 5 % margin binds (the
    unconstrained law overshoots it within a second); the estimates never leave it
    and the set point is still reached, as projecting on a box that holds the truth
    keeps the Lyapunov argument."""
    actual = shipped_robot("five_bar")
    scenario = load_scenario(actual, "setpoint")
    par = parametrization("five_bar", "setpoint")
    truth = np.concatenate([par.dynamic_parameters(actual), par.kinematic_parameters(actual)])
    start = AdaptiveBackstepping(par).state
    box = Projection(np.minimum(truth, start) - 0.05 * np.abs(truth), np.maximum(truth, start) + 0.05 * np.abs(truth))
    controller = AdaptiveBackstepping(par, projection=box)
    lower, upper = controller.projection.lower, controller.projection.upper
    result = simulate(actual, controller, scenario.reference, 4.0, q0=scenario.initial_configuration(actual),
                      progress=False)
    assert result.completed, result.message
    estimates = np.vstack([result.estimates, controller.state])
    assert np.all((lower <= estimates) & (estimates <= upper))
    assert np.any((estimates == lower) | (estimates == upper))
    assert error_norm(result)[-1] < CONVERGED


def test_relative_projection_boxes_zero_nominal_parameters_at_their_group_scale():
    """Projection.around gives every parameter ±relative · max(|nominal|, scale), with
    scale the median non-zero |nominal|: a parameter whose nominal value is zero (a
    base-parameter combination that vanishes for equal masses) gets a box of its
    group's size, not a sliver. With projection = 0.3 the five-bar's true parameters
    lie inside the controller's box."""
    box = Projection.around(np.array([0.0, 0.08, 0.08, 0.008]), 0.5)
    assert np.allclose(box.upper - box.lower, [0.08, 0.08, 0.08, 0.08])
    assert np.allclose(Projection.around(np.array([0.0, 2.0]), 0.1, scale=1.0).upper, [0.1, 2.2])
    actual = shipped_robot("five_bar")
    par = parametrization("five_bar", "setpoint")
    controller = AdaptiveBackstepping(par, projection=0.3)
    truth = np.concatenate([par.dynamic_parameters(actual), par.kinematic_parameters(actual)])
    assert np.all((controller.projection.lower <= truth) & (truth <= controller.projection.upper))


def test_singular_estimated_jacobian_stops_the_run_with_its_reason():
    """With θ̂7 = 0 the estimated five-bar Jacobian Ĵ_T = Σ θ̂7_i J_i is zero: the
    first control sample raises, and simulate records the stop instead of crashing."""
    actual = shipped_robot("five_bar")
    scenario = load_scenario(actual, "setpoint")
    controller = AdaptiveBackstepping(parametrization("five_bar", "setpoint"), theta7_0=[0.0, 0.0])
    result = simulate(actual, controller, scenario.reference, 0.1, q0=scenario.initial_configuration(actual),
                      progress=False)
    assert result.status == "singularity"
    assert "task singularity: the estimated task Jacobian is singular" in result.message
    assert len(result) == 0 or np.all(np.isfinite(result.tau))


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
@pytest.mark.parametrize("name", SCENARIO_ROBOTS)
def test_copied_controllers_compute_what_the_originals_do(name, how):
    """A controller copied with copy.deepcopy or sent through pickle gives the original's
    torques at every state. NumPy keeps no view relations across a copy, and the views
    of a pin.Data's placements would stay with the original Data: the fast path's
    buffers and views must be made again for the copy."""
    actual = shipped_robot(name)
    chosen = load_scenario(actual)
    par = parametrization(name)
    plant = ClosedLoopPlant(actual)
    q0 = chosen.initial_configuration(actual)
    controllers = [AdaptiveBackstepping(par), AdaptiveJacobian(par), ComputedTorque(actual), PDGravity(actual)]
    start = plant.measure(0.0, q0, np.zeros(actual.n_active))
    for controller in controllers:
        controller.reset(actual, start, chosen.reference)
    copies = [copy.deepcopy(c) if how == "deepcopy" else pickle.loads(pickle.dumps(c)) for c in controllers]
    rng = np.random.default_rng(8)
    for k in range(3):
        q = actual.forward_kinematics(q0[actual.idx_q_active] + rng.uniform(-0.05, 0.05, actual.n_active), q0)
        measurement = plant.measure(0.01 * k, q, rng.normal(size=actual.n_active))
        sample = chosen.reference.evaluate(0.01 * k)
        for original, copied in zip(controllers, copies, strict=True):
            np.testing.assert_array_equal(copied.compute(measurement, sample).tau,
                                          original.compute(measurement, sample).tau, err_msg=original.name)

"""Redundancy: more actuators than degrees of freedom, and tasks smaller than them.

Redundant actuation, on robots/redundant_five_bar (the five-bar with a third actuated
leg F, which the closures determine):

* Internal forces, the torques in null(Wᵀ), move nothing: ``pin.constraintDynamics``
  (which knows nothing of W) gives the same acceleration with and without them.
  Minimum-norm torques exert the generalized force asked for and are orthogonal to
  every internal force. (That all three actuators' torques move the mechanism as
  ``constraintDynamics`` says is tested in test_dynamics.py for every robot.)
* The backstepping law tracks the circle, and its torques along the run are the
  minimum-norm ones of its model: they never fight each other.
* With exact kinematics (so an exact W) and uncertain masses, the Lyapunov function
  never increases.

Redundant tasks:

* On a 3-RRR with only (x, y) as task, the reference acceleration ``q̈_d`` of the
  backstepping law, null-space term included, matches differences of ``q̇_d``; the
  Lyapunov function never increases with uncertain lengths; the set point settles
  and the self-motion returns to the start posture.
* example-robot-data's Panda (7 joints, 6-D pose task; robots/panda) settles on its
  pose set point with the defaults (also in test_gains.py, with every robot).
* Bad input: a ``redundant`` joint that is not actuated, every joint redundant, or a
  task with more coordinates than the independent ones, each a clear error.
"""

from __future__ import annotations

import shutil

import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import ROBOTS_DIR, shipped_robot
from test_dynamics import constraint_models
from test_mechanisms import rssr_sidecar, write
from urdf_builder import rssr

import parallel_adaptive as pa
from parallel_adaptive import AdaptiveBackstepping, Circle, Gains, LinearParametrization, SetPoint, simulate
from parallel_adaptive.analysis.metrics import lyapunov
from parallel_adaptive.description.scenarios import load_scenario
from parallel_adaptive.dynamics import reduced as dyn
from parallel_adaptive.dynamics.actuation import actuation_matrix, minimum_norm_torques
from parallel_adaptive.kinematics import state as ks
from parallel_adaptive.simulation import ClosedLoopPlant

ROBOT = "redundant_five_bar"
UNCERTAIN = ["l1_1", "l1_2"]  # of the 3-RRR


def _internal_forces(robot, q) -> np.ndarray:
    """An orthonormal basis of null(Wᵀ) (n_actuators, k), W of ``robot`` at ``q``."""
    P, _ = ks.compute_positions(robot, robot.create_data(), q, check=True)
    W = actuation_matrix(robot, P)
    u, s, _ = np.linalg.svd(W)
    return u[:, np.sum(s > 1e-12 * s[0]):]


def _oracle_acceleration(robot, q, v, tau_actuated):
    """The tree's acceleration under the closures by ``pin.constraintDynamics``."""
    model, data = robot.model, robot.model.createData()
    models = constraint_models(robot)
    datas = pin.StdVec_RigidConstraintData()
    for constraint in models:
        datas.append(constraint.createData())
    pin.initConstraintDynamics(model, data, models, datas)
    tau = np.zeros(model.nv)
    tau[robot.idx_v_actuated] = tau_actuated
    return pin.constraintDynamics(model, data, q, v, tau, models, datas, pin.ProximalSettings(1e-13, 1e-13, 1e-9, 50))


# -- redundant actuation -------------------------------------------------------------------
def test_the_redundant_five_bar_has_two_coordinates_and_three_actuators():
    robot = shipped_robot(ROBOT)
    assert robot.active_joints == ("A", "E") and robot.redundant_joints == ("F",)
    assert robot.actuated_joints == ("A", "E", "F") and robot.n_active == 2 and robot.n_actuators == 3
    assert _internal_forces(robot, robot.default_configuration()).shape == (3, 1)


def test_internal_forces_move_nothing_and_minimum_norm_torques_avoid_them():
    """Measured: accelerations equal to 2e-14 relative; |τ·n| at most 3e-16 |τ|."""
    robot = shipped_robot(ROBOT)
    rng = np.random.default_rng(3)
    data = robot.create_data()
    q = robot.default_configuration()
    for _ in range(5):
        q = robot.forward_kinematics(q[robot.idx_q_active] + rng.uniform(-0.1, 0.1, 2), q)
        v = robot.velocity(q, rng.standard_normal(2))
        internal = _internal_forces(robot, q)[:, 0]
        tau = rng.standard_normal(3)
        plain = _oracle_acceleration(robot, q, v, tau)
        pushed = _oracle_acceleration(robot, q, v, tau + 5.0 * internal)
        np.testing.assert_allclose(pushed, plain, rtol=0.0, atol=1e-9 * np.abs(plain).max())
        force = rng.standard_normal(2)
        P = dyn.closed_loop_state(robot, data, q, v[robot.idx_v_active]).P
        smallest = minimum_norm_torques(robot, P, force)
        np.testing.assert_allclose(actuation_matrix(robot, P).T @ smallest, force, rtol=1e-12, atol=1e-14)
        assert abs(smallest @ internal) <= 1e-12 * np.linalg.norm(smallest)
        # any other torques exerting the same force are the minimum plus an internal force: larger
        assert np.linalg.norm(smallest + 0.1 * internal) > np.linalg.norm(smallest)


@pytest.fixture(scope="module")
def circle_run():
    robot = shipped_robot(ROBOT).with_parameter_set("actual")
    scenario = load_scenario(robot, "circle")
    nominal = scenario.nominal_robot(robot)
    parametrization = LinearParametrization(nominal, list(scenario.adaptation.uncertain),
                                            inertia=scenario.adaptation.inertia)
    controller = AdaptiveBackstepping(parametrization, gains=Gains())
    result = simulate(robot, controller, scenario.reference, 20.0, q0=scenario.initial_configuration(robot),
                      progress=False)
    return result, nominal


def test_backstepping_tracks_the_circle_with_three_actuators(circle_run):
    """Measured: rms |e| 5.0 mm over 20 s, 3.1 mm at the end (the five-bar's: 5.3 and 0.85 mm)."""
    result, _ = circle_run
    assert result.completed, result.message
    metrics = pa.compute_metrics(result)
    assert metrics.rms_error < 1e-2 and metrics.final_error < 1e-2
    assert np.all(np.isfinite(result.tau)) and np.all(metrics.rms_torque > 0.0)


def test_the_torques_along_the_run_never_fight_each_other(circle_run):
    """At every 100th sample, τ is orthogonal to the internal forces of the controller's model.
    Measured: |τ·n| / |τ| at most 3e-16."""
    result, nominal = circle_run
    for k in range(0, len(result.t), 100):
        internal = _internal_forces(nominal, result.q[k])
        assert np.abs(result.tau[k] @ internal).max() <= 1e-12 * np.linalg.norm(result.tau[k])


def test_lyapunov_function_never_increases_with_redundant_actuation():
    """Exact lengths (so the model's W is the plant's), masses 5-10 % off: V̇ = −k1 eᵀPe − ρᵀK2ρ.
    Measured: largest change between samples 20 ms apart −2e-6 V(0) (a fall); |e(3 s)| 2e-3 |e(0)|."""
    robot = shipped_robot(ROBOT)  # the actual set
    nominal = robot.with_parameters(masses=robot.with_parameter_set("nominal").masses)
    parametrization = LinearParametrization(nominal, [], inertia="rods")
    q0 = robot.default_configuration()
    target = robot.end_effector(q0) + np.array([0.02, -0.01])
    result = simulate(robot, AdaptiveBackstepping(parametrization, gains=Gains()), SetPoint(target), 3.0, q0=q0,
                      progress=False)
    assert result.completed, result.message
    V = lyapunov(result, robot, parametrization, samples=range(0, len(result.t), 20))
    assert np.max(np.diff(V)) <= 1e-6 * V[0]
    error = np.linalg.norm(result.error, axis=1)
    assert error[-1] < 0.01 * error[0]


# -- redundant tasks -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def planar_rrr(tmp_path_factory):
    """robots/three_rrr with only the platform's position (x, y) as task: 3 joints, 2 task coordinates."""
    folder = tmp_path_factory.mktemp("rrr_xy")
    for path in (ROBOTS_DIR / "three_rrr").iterdir():
        if path.is_file():
            shutil.copy(path, folder / path.name)
    sidecar = folder / "three_rrr.yaml"
    content = yaml.safe_load(sidecar.read_text())
    content["end_effector"]["task"] = ["x", "y"]
    content.pop("scenarios", None)
    sidecar.write_text(yaml.safe_dump(content, sort_keys=False))
    truth = pa.load_robot(sidecar, parameters="actual")
    nominal = pa.load_robot(sidecar, parameters="nominal")
    # the model: two lengths off (declared uncertain below) and every mass; the other lengths exact,
    # so that the model's only errors are those the law adapts
    return truth, truth.with_parameters(lengths={name: nominal.parameters[name] for name in UNCERTAIN},
                                        masses=nominal.masses)


def test_redundant_task_reference_acceleration_is_exact(planar_rrr):
    """q̈_d (null-space term and estimate rates included) against central differences of q̇_d,
    on a circle, two uncertain lengths adapting, control and plant at 10 kHz. Measured: 4e-6 of max |q̈_d|."""
    truth, nominal = planar_rrr
    parametrization = LinearParametrization(nominal, UNCERTAIN, inertia="rods")
    q0 = truth.default_configuration()
    centre = truth.end_effector(q0)
    h = 1e-4
    controller = AdaptiveBackstepping(parametrization, gains=Gains(bandwidth=8.0))
    result = simulate(truth, controller, Circle(centre + [0.0, 0.0], 0.02, omega=3.0), 0.1, dt=h,
                      control_period=h, q0=q0, progress=False)
    assert result.completed, result.message
    assert controller.redundant_task
    qd_dot, qd_ddot = result.signals["qd_dot"], result.signals["qd_ddot"]
    difference = np.abs((qd_dot[2:] - qd_dot[:-2]) / (2.0 * h) - qd_ddot[1:-1]) / np.max(np.abs(qd_ddot))
    assert np.max(difference[20:]) <= 1e-3


@pytest.mark.parametrize("law", [AdaptiveBackstepping, pa.AdaptiveJacobian])
def test_the_compiled_redundant_law_matches_the_python_law(planar_rrr, law):
    """The null-space reference motion of the compiled law against its Python code, at moving states, 1e-12."""
    truth, nominal = planar_rrr
    controller = law(LinearParametrization(nominal, UNCERTAIN, inertia="rods"))
    plant = ClosedLoopPlant(truth)
    q0 = truth.default_configuration()
    reference = Circle(truth.end_effector(q0), 0.02, omega=3.0)
    controller.reset(truth, plant.measure(0.0, q0, np.zeros(truth.n_active)), reference)
    compiled = controller.law
    assert compiled is not None
    rng = np.random.default_rng(5)
    for t in (0.1, 0.2, 0.3):
        q = truth.forward_kinematics(q0[truth.idx_q_active] + rng.uniform(-0.05, 0.05, truth.n_active), q0)
        measurement = plant.measure(t, q, rng.standard_normal(truth.n_active))
        controller.state = controller.state * (1.0 + 0.1 * rng.standard_normal(controller.state.size))
        controller.law = compiled
        fast = controller.compute(measurement, reference.evaluate(t))
        controller.law = None
        slow = controller.compute(measurement, reference.evaluate(t))
        for a, b in [(fast.tau, slow.tau), (fast.state_derivative, slow.state_derivative),
                     *((fast.signals[key], slow.signals[key]) for key in slow.signals)]:
            np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-12 * max(1.0, np.abs(b).max()))


def test_redundant_task_settles_keeps_v_falling_and_returns_to_the_posture(planar_rrr):
    """Set point 2 cm away, two lengths uncertain: V never increases (largest rise below 1e-6 V(0)),
    |e(10 s)| below 1 % of |e(0)|, and the null-space part of q_a − q_a(0) returns to zero.
    Measured: largest change −1e-12 V(0) (a fall); |e(10 s)| 2e-5 |e(0)|; null-space part 3e-5 of the
    joints' motion (0.13 rad)."""
    truth, nominal = planar_rrr
    parametrization = LinearParametrization(nominal, UNCERTAIN, inertia="rods")
    q0 = truth.default_configuration()
    target = truth.end_effector(q0) + np.array([0.015, -0.01])
    result = simulate(truth, AdaptiveBackstepping(parametrization, gains=Gains()), SetPoint(target), 10.0, q0=q0,
                      progress=False)
    assert result.completed, result.message
    error = np.linalg.norm(result.error, axis=1)
    assert error[-1] < 0.01 * error[0]
    V = lyapunov(result, truth, parametrization, samples=range(0, len(result.t), 20))
    assert np.max(np.diff(V)) <= 1e-6 * V[0]
    # at rest q̇_d = N̂ ζ = 0: the posture is kept along the null space of the controller's estimate Ĵ
    J = parametrization.task_jacobian(result.q[-1], result.estimates[-1, parametrization.n_dynamic:])
    null = np.eye(3) - np.linalg.pinv(J) @ J
    offset = result.q[-1, truth.idx_q_active] - q0[truth.idx_q_active]
    assert np.linalg.norm(offset) > 1e-2  # the joints moved ...
    assert np.linalg.norm(null @ offset) < 1e-3 * np.linalg.norm(offset)  # ... but not along the null space


def test_the_panda_settles_on_its_pose_set_point():
    """Measured: 7e-9 m and 3e-8 rad at 10 s, from 115 mm and 10°, with the defaults."""
    robot = shipped_robot("panda").with_parameter_set("actual")
    scenario = load_scenario(robot)
    assert robot.n_active == 7 and robot.task_dim == 6
    from parallel_adaptive.experiments.reproduce import make_controller

    controller, _ = make_controller("backstepping", robot, scenario)
    result = simulate(robot, controller, scenario.reference, 10.0, q0=scenario.initial_configuration(robot),
                      progress=False)
    assert result.completed, result.message
    metrics = pa.compute_metrics(result)
    assert metrics.final_error < 1e-5 and metrics.orientation_final_error < 1e-5


# -- bad input ------------------------------------------------------------------------------
@pytest.mark.parametrize("redundant, message", [
    (["pendulum"], r"redundant names actuated joints .* but \['pendulum'\] is not actuated; the actuated joints "
                   r"are \['crank', 'rocker'\]"),
    (["crank", "rocker"], "redundant lists every actuated joint; at least one must drive the mechanism"),
    (["rocker", "rocker"], r"redundant joints are listed twice"),
])
def test_bad_redundant_joints_are_refused(tmp_path, redundant, message):
    sidecar = rssr_sidecar()
    sidecar["actuated"] = ["crank", "rocker"]
    sidecar["redundant"] = redundant
    with pytest.raises(pa.DescriptionError, match=message):
        pa.load_robot(write(tmp_path, rssr(), sidecar))


def test_a_task_larger_than_the_independent_coordinates_is_refused(tmp_path):
    sidecar = rssr_sidecar()
    sidecar["actuated"], sidecar["redundant"] = ["crank", "rocker"], ["rocker"]
    sidecar["end_effector"]["task"] = ["x", "z"]
    robot = pa.load_robot(write(tmp_path, rssr(), sidecar))
    with pytest.raises(pa.InvalidInputError, match=r"the task of '.*' has 2 coordinates \(x, z\) but the mechanism "
                       r"only 1 independent coordinates \(crank\)"):
        pa.ComputedTorque(robot)

"""The compiled per-step path against the Python implementations, on every robot.

* The closed-loop kernel's ``A``, ``Ȧ``, ``P``, ``Ṗ``, ``J_T``, ``J̇_T``, σ bound and
  det(A_p) sign match :func:`parallel_adaptive.kinematics.state.compute_state`; its
  closure residual and Newton match the Python assembly (tests/oracles and
  :mod:`parallel_adaptive.kinematics.assembly`).
* The compiled RK4 step of the default plant matches the Python step
  (tests/oracles/plant.py) over 50 steps of a torque-driven motion, to 1e-12.
* A step that cannot re-assemble raises the Python side's ConvergenceError.
* The lifted kernel's ``[P | Ṗ]``, Jacobian basis and ``Y1`` match the Python
  SampleBatch (identification/sample_batch.py, with its anchors and shared ``A_p``,
  which the kernel then evaluates too), and its one-pass Slotine–Li regressor matches
  Pinocchio's two torque-regressor calls on a tree of every joint kind.
* The compiled adaptive laws match their Python per-step code (``compiled = False``)
  to 1e-12 on every robot (vector and pose tasks, a redundant task, redundant
  actuation), and a compiled whole run matches the Python loop (tests monkeypatch
  ``compiled_loop``) sample by sample, including where and why it stops.
"""

from __future__ import annotations

import copy as copy_module
import functools
import pickle
import warnings

import numpy as np
import pinocchio as pin
import pytest
from conftest import ROBOT_NAMES, assembled_configurations, shipped_robot
from oracles import kinematics as oracle_kinematics
from oracles.plant import step_projected as oracle_step

import parallel_adaptive as pa
from parallel_adaptive import native
from parallel_adaptive.controllers.faults import ActuatorFault
from parallel_adaptive.controllers.measurement import FilteredTaskVelocity
from parallel_adaptive.description.scenarios import load_scenario, scenario_names
from parallel_adaptive.experiments.reproduce import make_controller
from parallel_adaptive.kinematics import assembly
from parallel_adaptive.kinematics import state as ks
from parallel_adaptive.simulation.plant import ClosedLoopPlant

AGREEMENT = 1e-12
#: the robots with closures (the serial ones have no residual and no Newton)
CLOSED = [name for name in ROBOT_NAMES if shipped_robot(name).n_constraints]
#: the robots with scenarios (an adaptation: uncertain lengths and an inertia model)
SCENARIO_ROBOTS = [name for name in ROBOT_NAMES if scenario_names(shipped_robot(name))]


def _scale(a: np.ndarray) -> float:
    return max(1.0, float(np.abs(a).max(initial=0.0)))


def test_closed_loop_state_matches_the_python_one(robot):
    kernel = native.closed_loop_kernel(robot)
    data = robot.create_data()
    rng = np.random.default_rng(7)
    for q in assembled_configurations(robot, count=4):
        v = robot.velocity(q, rng.standard_normal(robot.n_active))
        P, Pdot, J_T, J_T_dot = ks.compute_state(robot, data, q, v, check=True)
        assert kernel.compute_state(q, v, True) == native.OK
        pairs = [(kernel.P, P), (kernel.Pdot, Pdot)]
        if J_T is not None:
            pairs += [(kernel.J_T, J_T), (kernel.J_T_dot, J_T_dot)]
        if robot.n_constraints:
            pairs += [(kernel.A, data.A), (kernel.Adot, data.Adot)]
            assert kernel.sigma_bound == pytest.approx(data.sigma_bound, rel=1e-10)
            if robot.square:
                assert kernel.orientation == data.orientation
        for compiled, python in pairs:
            np.testing.assert_allclose(compiled, python, rtol=0.0, atol=AGREEMENT * _scale(python))


@pytest.mark.parametrize("name", CLOSED)
def test_closure_residual_and_newton_match_the_python_assembly(name):
    robot = shipped_robot(name)
    kernel = native.closed_loop_kernel(robot)
    data = robot.model.createData()
    rng = np.random.default_rng(8)
    for q in assembled_configurations(robot, count=3):
        moved = pin.integrate(robot.model, q, 1e-3 * rng.standard_normal(robot.nv))
        expected = oracle_kinematics.closure_residual(robot, data, moved)
        np.testing.assert_allclose(kernel.closure_residual(moved), expected, rtol=0.0, atol=1e-15)
        status, solved, iterations, residual = kernel.solve_passive(moved)
        python = assembly.solve_passive(robot, robot.create_data(), moved.copy(), check_singularity=False)
        assert status == native.OK and residual <= assembly.FK_TOLERANCE and iterations >= 2
        assert np.abs(pin.difference(robot.model, solved, python)).max() <= 1e-11


def test_compiled_plant_step_matches_the_python_step(robot):
    """50 steps of 1 ms from random states under random torques. Measured: 1e-16 to 1e-14."""
    plant = ClosedLoopPlant(robot)
    assert plant.projected  # every shipped robot's default plant takes the projected step
    rng = np.random.default_rng(9)
    q = assembled_configurations(robot, count=1)[0]
    v_active = 0.2 * rng.standard_normal(robot.n_active)
    tau = 0.05 * rng.standard_normal(robot.n_actuators)
    for _ in range(50):
        v = robot.velocity(q, v_active)
        q_new, v_new = plant.step_projected(q, v_active, tau, 1e-3, v=v)
        q_ref, v_ref = oracle_step(plant, q, v, tau, 1e-3)
        assert np.abs(pin.difference(robot.model, q_new, q_ref)).max() <= AGREEMENT
        np.testing.assert_allclose(v_new, v_ref, rtol=0.0, atol=AGREEMENT * _scale(v_ref))
        q, v_active = q_new, v_new


def test_a_step_that_cannot_assemble_raises_the_convergence_error():
    robot = pa.load_robot("five_bar")
    plant = ClosedLoopPlant(robot)
    q = robot.default_configuration()
    with pytest.raises(pa.ConvergenceError, match=r"forward kinematics of 'five_bar' did not converge: closure "
                       r"residual .* after 60 iterations at q_active = "):
        plant.step_projected(q, np.array([400.0, -400.0]), np.zeros(2), 1e-2)


@functools.cache
def scenario_parametrization(name: str) -> pa.LinearParametrization:
    """The LinearParametrization of the default scenario of robots/<name> (its nominal robot)."""
    robot = shipped_robot(name)
    adaptation = load_scenario(robot).adaptation
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pa.LinearParametrization(load_scenario(robot).nominal_robot(robot), adaptation.uncertain,
                                        inertia=adaptation.inertia)


@pytest.mark.parametrize("name", SCENARIO_ROBOTS)
def test_lifted_kernel_matches_the_python_batch(name):
    """``[P | Ṗ]``, the Jacobian basis and ``Y1`` against SampleBatch (its own modes: anchors, shared ``A_p``)."""
    parametrization = scenario_parametrization(name)
    robot, batch = parametrization.robot, parametrization._batch
    # the kernel evaluates the batch's anchors when they share A_p, else every sample
    assert parametrization.kernel.n_anchors == (len(batch.mode.anchors.models) if batch.shared_passive else 0)
    rng = np.random.default_rng(3)
    for q in assembled_configurations(robot, count=3):
        v = robot.velocity(q, rng.standard_normal(robot.n_active))
        w, w_dot = rng.standard_normal(robot.n_active), rng.standard_normal(robot.n_active)
        evaluation = parametrization.evaluate(q, v)
        dependency, bases = batch.evaluate(q, v)
        Y = batch.regressor(q, v, dependency, w, w_dot)
        if parametrization.adapted_map is not None:
            Y = Y.dot(parametrization.adapted_map)
        pairs = [(evaluation.dependency, dependency),
                 (parametrization.dynamic_regressor(q, v, w, w_dot, evaluation=evaluation), Y)]
        if bases is not None:
            pairs.append((evaluation.jacobian_bases, bases))
        for compiled, python in pairs:
            np.testing.assert_allclose(compiled, python, rtol=0.0, atol=AGREEMENT * _scale(python))


@pytest.mark.parametrize("name", [name for name in SCENARIO_ROBOTS if name in ("five_bar", "delta", "stewart",
                                                                             "three_rrr", "redundant_five_bar")])
def test_the_anchors_differences_in_closed_form_match_their_own_joint_pass(name):
    """Both forms of the shared anchors against SampleBatch: the closed form, and each anchor's own pass."""
    parametrization = scenario_parametrization(name)
    robot, batch = parametrization.robot, parametrization._batch
    samples, plan = [s.robot for s in parametrization.lifting.samples], batch.regressor_plan()
    closed = native.lifted_kernel(samples, plan, parametrization.adapted_map)
    own = native.lifted_kernel(samples, plan, parametrization.adapted_map, closed_form=False)
    # the shipped robots' lengths translate placements: every anchor but the nominal one takes the closed form
    assert closed.n_anchors >= 2 and closed.n_closed_form == closed.n_anchors - 1 and own.n_closed_form == 0
    rng = np.random.default_rng(5)
    for q in assembled_configurations(robot, count=2):
        v = robot.velocity(q, rng.standard_normal(robot.n_active))
        w, w_dot = rng.standard_normal(robot.n_active), rng.standard_normal(robot.n_active)
        dependency, bases = batch.evaluate(q, v)
        Y = batch.regressor(q, v, dependency, w, w_dot)
        if parametrization.adapted_map is not None:
            Y = Y.dot(parametrization.adapted_map)
        for kernel in (closed, own):
            assert kernel.evaluate(q, v) == native.OK
            pairs = [(kernel.dependency(), dependency.reshape(kernel.dependency().shape)),
                     (kernel.regressor(w, w_dot), Y)]
            if bases is not None:
                pairs.append((kernel.bases(), bases.reshape(kernel.bases().shape)))
            for compiled, python in pairs:
                np.testing.assert_allclose(compiled, python, rtol=0.0, atol=AGREEMENT * _scale(python))


def _tree_of_every_joint_kind() -> pin.Model:
    """A tree with every Pinocchio joint (those whose motion subspace moves too), random bodies."""
    rng = np.random.default_rng(0)
    model = pin.Model()
    joints = [pin.JointModelRX(), pin.JointModelUniversal(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])),
              pin.JointModelSpherical(), pin.JointModelSphericalZYX(), pin.JointModelFreeFlyer(),
              pin.JointModelPlanar(), pin.JointModelTranslation(),
              pin.JointModelHelicalUnaligned(np.array([0.6, 0.0, 0.8]), 0.1),
              pin.JointModelRevoluteUnaligned(0.0, 0.6, 0.8), pin.JointModelPrismaticUnaligned(0.8, 0.6, 0.0),
              pin.JointModelRUBY(), pin.JointModelEllipsoid(0.1, 0.2, 0.3), pin.JointModelComposite(pin.JointModelRZ())]
    parents = [0, 1, 2, 1, 4, 0, 6, 7, 3, 9, 10, 11, 5]
    for k, (joint, parent) in enumerate(zip(joints, parents, strict=True)):
        placement = pin.SE3(pin.exp3(rng.standard_normal(3)), rng.standard_normal(3))
        index = model.addJoint(parent, joint, placement, f"joint_{k}")
        model.appendBodyToJoint(index, pin.Inertia.Random(), pin.SE3.Identity())
    return model


def test_the_one_pass_slotine_li_regressor_is_pinocchios_two_calls():
    """The kernel's one-pass regressor against polarization by Pinocchio's torque regressor, any joint.

    The kernel forms ``Pᵀ Y`` without ``Y``: with ``P = I`` that is ``Y`` itself, and with a
    random ``P`` the projection of Pinocchio's rows.
    """
    model = _tree_of_every_joint_kind()
    twin = pin.Model(model)
    twin.gravity.setZero()
    data, twin_data = model.createData(), twin.createData()
    rng = np.random.default_rng(1)
    one_pass = native.extension().slotine_li_regressor
    for _ in range(3):
        q = pin.integrate(model, pin.neutral(model), rng.standard_normal(model.nv))
        v, w_r, a_r = rng.standard_normal((3, model.nv))
        expected = pin.computeJointTorqueRegressor(model, data, q, (v + w_r) / 2, a_r).copy()
        expected -= pin.computeJointTorqueRegressor(twin, twin_data, q, (v - w_r) / 2, np.zeros(model.nv))
        used = sorted(rng.choice(expected.shape[1], 40, replace=False).tolist())
        projection = rng.standard_normal((model.nv, 3))
        for columns in (used, list(range(expected.shape[1]))):
            for P in (np.eye(model.nv), projection):
                np.testing.assert_allclose(one_pass(model.saveToString(), q, v, w_r, a_r, columns, P),
                                           P.T @ expected[:, columns], rtol=0.0,
                                           atol=AGREEMENT * _scale(P.T @ expected))
    with pytest.raises(ValueError, match="sorted"):
        one_pass(model.saveToString(), q, v, w_r, a_r, [3, 2], projection)
    with pytest.raises(ValueError, match="nv rows"):
        one_pass(model.saveToString(), q, v, w_r, a_r, used, projection[1:])


def test_the_regressor_follows_the_evaluation_it_is_given():
    """An evaluation of another state than the kernel's last one is evaluated again, not mixed up."""
    parametrization = scenario_parametrization("five_bar")
    robot = parametrization.robot
    first, second = assembled_configurations(robot, count=2)
    v = np.zeros(robot.nv)
    w = np.ones(robot.n_active)
    at_first = parametrization.evaluate(first, v)
    expected = parametrization.dynamic_regressor(first, v, w, w, evaluation=at_first).copy()
    parametrization.evaluate(second, v)
    np.testing.assert_array_equal(parametrization.dynamic_regressor(first, v, w, w, evaluation=at_first), expected)
    assert not np.allclose(parametrization.dynamic_regressor(second, v, w, w), expected)


def test_a_parametrization_copies_and_pickles_without_its_kernel():
    parametrization = scenario_parametrization("five_bar")
    robot = parametrization.robot
    q, v = robot.default_configuration(), np.zeros(robot.nv)
    w = np.ones(robot.n_active)
    expected = parametrization.dynamic_regressor(q, v, w, w)
    for copy in (copy_module.deepcopy(parametrization), pickle.loads(pickle.dumps(parametrization))):
        np.testing.assert_array_equal(copy.dynamic_regressor(q, v, w, w), expected)


#: the robots whose laws run compiled: all (vector and pose tasks, redundant tasks, redundant actuation)
COMPILED_LAWS = SCENARIO_ROBOTS
LAWS = ["backstepping", "adaptive-jacobian"]


def _scenario_controller(name: str, kind: str, **options):
    truth = shipped_robot(name)
    scenario = load_scenario(truth)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        controller, _ = make_controller(kind, truth, scenario, options)
    return truth, scenario, controller


@pytest.mark.parametrize("kind", [*LAWS, "computed-torque", "pd-gravity"])
@pytest.mark.parametrize("name", COMPILED_LAWS)
def test_the_compiled_law_matches_the_python_law(name, kind):
    """Torques, state rates and signals of one step, compiled and in Python, at moving states (and estimates)."""
    truth, scenario, controller = _scenario_controller(name, kind)
    plant = ClosedLoopPlant(truth)
    rng = np.random.default_rng(11)
    q0 = scenario.initial_configuration(truth)
    controller.reset(truth, plant.measure(0.0, q0, np.zeros(truth.n_active)), scenario.reference)
    assert controller.law is not None
    law = controller.law
    for q in assembled_configurations(truth, count=3):
        measurement = plant.measure(0.3, q, rng.standard_normal(truth.n_active))
        sample = scenario.reference.evaluate(0.3)
        controller.state = controller.state * (1.0 + 0.1 * rng.standard_normal(controller.state.size))
        controller.law = law
        compiled = controller.compute(measurement, sample)
        controller.law = None
        python = controller.compute(measurement, sample)
        pairs = [(compiled.tau, python.tau), (compiled.state_derivative, python.state_derivative)]
        pairs += [(compiled.signals[key], python.signals[key]) for key in python.signals]
        assert compiled.signals.keys() == python.signals.keys()
        for a, b in pairs:
            np.testing.assert_allclose(a, b, rtol=0.0, atol=AGREEMENT * _scale(b))


def _python_loop(monkeypatch):
    from parallel_adaptive.simulation import loop

    monkeypatch.setattr(loop, "compiled_loop", lambda *args: None)


def _both_runs(monkeypatch, name, kind, duration, options=None, fault=None, velocity_filter=None, **settings):
    results = []
    for compiled in (True, False):
        truth, scenario, controller = _scenario_controller(name, kind, **(options or {}))
        if velocity_filter is not None:
            controller = FilteredTaskVelocity(controller, velocity_filter)
        if fault is not None:
            controller = ActuatorFault(controller, *fault)
        with monkeypatch.context() as patch:
            if not compiled:
                _python_loop(patch)
            result = pa.simulate(truth, controller, scenario.reference, duration, 1e-3,
                                 q0=scenario.initial_configuration(truth), progress=False, **settings)
        results.append((result, controller))
    return results


@pytest.mark.parametrize(("name", "kind", "settings"), [
    ("five_bar", "backstepping", {}),
    ("five_bar", "adaptive-jacobian", {"record_every": 7, "control_period": 2e-3}),
    ("three_rrr", "backstepping", {"torque_limit": 0.05}),  # saturated: it loses the assembly mode at 0.235 s
    ("delta", "adaptive-jacobian", {}),
    ("stewart", "backstepping", {}),  # a pose task: x holds (p, quaternion)
    ("panda", "backstepping", {}),  # a redundant pose task
    ("redundant_five_bar", "backstepping", {}),  # three actuators, minimum-norm torques
    ("five_bar", "computed-torque", {}),
    ("stewart", "pd-gravity", {}),
    ("five_bar", "backstepping", {"sensor_noise": {"q": 1e-4, "v": 1e-3, "x": 1e-5, "x_dot": 1e-4}, "seed": 3}),
    ("stewart", "backstepping", {"sensor_noise": {"q": 1e-5, "x": 1e-6}, "seed": 1}),  # noise on a quaternion
    ("three_rrr", "adaptive-jacobian", {"fault": (0.2, 0.5)}),  # the torques halved from 0.2 s on
    ("five_bar", "backstepping", {"velocity_filter": 0.005, "fault": (0.1, 0.8),  # ẋ filtered from noisy x
                                  "sensor_noise": {"x": 1e-5}, "seed": 2}),
    ("three_rrr", "backstepping", {"velocity_filter": 0.0}),  # the bare difference, with the yaw angle
])
def test_a_compiled_run_matches_the_python_loop(monkeypatch, name, kind, settings):
    """The whole recorded run, its status and message, the signals, and the final estimates and time, to 1e-10."""
    (compiled, c_controller), (python, p_controller) = _both_runs(monkeypatch, name, kind, 0.4, **settings)
    assert compiled.status == python.status
    assert compiled.message == python.message
    for field in ("t", "q", "v", "x", "x_dot", "tau", "x_desired", "estimates"):
        a, b = getattr(compiled, field), getattr(python, field)
        if b is None:  # no estimates: a baseline
            assert a is None
            continue
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-10 * _scale(b), err_msg=field)
    assert compiled.signals.keys() == python.signals.keys()
    for key, value in python.signals.items():
        np.testing.assert_allclose(compiled.signals[key], value, rtol=0.0, atol=1e-10 * _scale(value), err_msg=key)
    np.testing.assert_allclose(c_controller.state, p_controller.state, rtol=0.0,
                               atol=1e-10 * _scale(p_controller.state) if p_controller.state.size else 0.0)
    while hasattr(c_controller, "controller"):  # the wrapped controllers keep the time
        c_controller, p_controller = c_controller.controller, p_controller.controller
    assert c_controller.time == pytest.approx(p_controller.time, abs=1e-12)


def test_a_compiled_result_takes_the_loops_records_as_its_arrays(monkeypatch, tmp_path):
    """They outlive the loop, are writable, pickle and save like a Python loop's; a loop runs once."""
    import gc

    from parallel_adaptive.simulation import compiled as compiled_module
    from parallel_adaptive.simulation import loop as loop_module

    calls = []

    def keep(*args):
        calls.append(args)
        return compiled_module.run_compiled(*args)

    monkeypatch.setattr(loop_module, "run_compiled", keep)
    (compiled, _), (python, _) = _both_runs(monkeypatch, "five_bar", "backstepping", 0.1)
    with pytest.raises(RuntimeError, match="runs once"):  # a second run would overwrite this result's arrays
        compiled_module.run_compiled(*calls[0])
    calls.clear()
    gc.collect()
    compiled.save(tmp_path / "run.npz")
    for result in (compiled, pickle.loads(pickle.dumps(compiled)), pa.load_result(tmp_path / "run.npz")):
        for field in ("t", "q", "x", "tau", "estimates"):
            np.testing.assert_allclose(getattr(result, field), getattr(python, field), rtol=0.0,
                                       atol=1e-10 * _scale(getattr(python, field)), err_msg=field)
        for key, value in python.signals.items():
            np.testing.assert_allclose(result.signals[key], value, rtol=0.0, atol=1e-10 * _scale(value))
    assert compiled.q.flags.writeable and compiled.signals["rho"].flags.writeable
    compiled.q[0] += 1.0
    np.testing.assert_allclose(compiled.q[0] - 1.0, python.q[0], rtol=0.0, atol=1e-10)


def test_a_compiled_run_stops_at_a_singular_estimate_like_the_python_loop(monkeypatch):
    """A tolerance on Ĵ's bound that the run crosses: the same status, message and samples kept."""
    options = {"jacobian_tolerance": 0.0}
    truth, scenario, controller = _scenario_controller("five_bar", "backstepping")
    bound = 1.0 / np.linalg.norm(np.linalg.inv(truth.task_jacobian(scenario.initial_configuration(truth))))
    options["jacobian_tolerance"] = 3.0 * bound  # far above the start's bound: the first sample stops the run
    (compiled, _), (python, _) = _both_runs(monkeypatch, "five_bar", "backstepping", 0.2, options)
    assert compiled.status == python.status == "singularity"
    assert compiled.message == python.message
    assert compiled.t.shape == python.t.shape


def test_a_compiled_run_calls_on_sample_like_the_python_loop(monkeypatch):
    """At every recorded sample, with the true measurement and the last control instant's reference sample;
    an exception it raises ends the run and reaches the caller."""
    calls = {True: [], False: []}
    for compiled in (True, False):
        truth, scenario, controller = _scenario_controller("five_bar", "backstepping")

        def on_sample(measurement, sample, out=calls[compiled]):
            out.append(np.concatenate([[measurement.t], measurement.q, measurement.x, sample.position]))

        with monkeypatch.context() as patch:
            if not compiled:
                _python_loop(patch)
            pa.simulate(truth, controller, scenario.reference, 0.05, 1e-3, q0=scenario.initial_configuration(truth),
                        progress=False, record_every=3, control_period=2e-3, on_sample=on_sample)
    assert len(calls[True]) == len(calls[False]) == 17
    np.testing.assert_allclose(np.array(calls[True]), np.array(calls[False]), rtol=0.0, atol=1e-12)

    class Stop(Exception):
        pass

    def stop(measurement, sample):
        if measurement.t > 0.02:
            raise Stop

    truth, scenario, controller = _scenario_controller("five_bar", "backstepping")
    with pytest.raises(Stop):
        pa.simulate(truth, controller, scenario.reference, 0.05, 1e-3, q0=scenario.initial_configuration(truth),
                    progress=False, on_sample=stop)



def test_ctrl_c_stops_a_compiled_run():
    """The loop checks for signals every thousand steps: an interrupt ends a long run at once."""
    import _thread
    import signal
    import threading

    truth, scenario, controller = _scenario_controller("five_bar", "backstepping")
    # Python's handler, whatever this process inherited (a background job starts with SIGINT ignored)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):  # 300 s of simulated time: far more than 0.3 s of computing
            pa.simulate(truth, controller, scenario.reference, 300.0, 1e-3, q0=scenario.initial_configuration(truth),
                        progress=False, record_every=1000)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert controller.law is not None

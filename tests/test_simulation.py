"""The closed-loop plant and simulate(), on the five-bar, against physical laws.

* Energy: with zero torque the mechanism is conservative, so the total mechanical
  energy (computed by Pinocchio from the recorded q, v) must stay constant up to the
  integrator's error, with gravity off and on.
* Closures: every recorded configuration closes the loops.
* Gravity compensation: torques equal to ``G1`` hold the robot still (the static
  balance of the reduced model), also with ``G1`` computed independently from the
  centre-of-mass Jacobian (virtual work).
* RK4 converges to scipy's adaptive DOP853 at fourth order in ``dt``.
* Runs that meet a singularity or a NaN stop cleanly and keep their samples;
  results survive a save/load round trip and are written atomically.

The free five-bar started from the default (upright, elbows out) configuration
reaches a parallel singularity within a second, so the long runs start in the
hanging-down assembly, a stable equilibrium under gravity.
"""

from __future__ import annotations

import dataclasses
import os
import re

import numpy as np
import pinocchio as pin
import pytest
from conftest import shipped_robot

from parallel_adaptive import InvalidInputError, OutputError, ResultFileError, SetPoint, load_result, simulate
from parallel_adaptive import files as files_module
from parallel_adaptive.controllers import Controller, ControlOutput
from parallel_adaptive.controllers.faults import ActuatorFault
from parallel_adaptive.dynamics import reduced as dyn
from parallel_adaptive.simulation import results as results_module
from parallel_adaptive.simulation.checks import check_run

DURATION = 5.0  # [s]
DT = 1e-3  # [s]
V_ACTIVE0 = np.array([0.5, -0.3])  # [rad/s]
ENERGY_TOLERANCE = 1e-6  # relative drift
CLOSURE_TOLERANCE = 1e-10  # [m]


def zero_torque(t, q, v):
    return np.zeros(2)


@pytest.fixture(scope="module")
def five_bar():
    return shipped_robot("five_bar")


@pytest.fixture(scope="module")
def hanging_q0(five_bar):
    """The hanging-down assembly: both proximal links below the base, elbows out."""
    return five_bar.forward_kinematics(np.radians([-100, -80]), q_guess=np.radians([-100, 70, -80, -70]))


@pytest.fixture(scope="module")
def free_run(five_bar, hanging_q0):
    robot = five_bar.with_gravity([0.0, 0.0, 0.0])
    result = simulate(
        robot,
        zero_torque,
        duration=DURATION,
        dt=DT,
        q0=hanging_q0,
        v_active0=V_ACTIVE0,
        record_energy=True,
        progress=False,
    )
    return robot, result


@pytest.fixture(scope="module")
def gravity_run(five_bar, hanging_q0):
    result = simulate(
        five_bar,
        zero_torque,
        duration=DURATION,
        dt=DT,
        q0=hanging_q0,
        v_active0=V_ACTIVE0,
        record_energy=True,
        progress=False,
    )
    return five_bar, result


def recorded_energies(robot, result) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic and potential energy recomputed by Pinocchio from the recorded q, v."""
    data = robot.model.createData()
    pairs = zip(result.q, result.v, strict=True)
    kinetic = np.array([pin.computeKineticEnergy(robot.model, data, q, v) for q, v in pairs])
    potential = np.array([pin.computePotentialEnergy(robot.model, data, q) for q in result.q])
    return kinetic, potential


# -- energy ------------------------------------------------------------------------
def test_energy_is_conserved_without_gravity(free_run):
    robot, result = free_run
    assert result.status == "completed", result.message
    assert len(result) == round(DURATION / DT) + 1
    assert result.t[-1] == pytest.approx(DURATION)
    kinetic, potential = recorded_energies(robot, result)
    assert np.allclose(result.energy, kinetic + potential, rtol=1e-12, atol=0.0)
    assert np.all(potential == 0.0)
    # normalisation: max|E - E0| / max|E|, E = T (gravity off) is positive
    energy = result.energy
    drift = np.abs(energy - energy[0]).max() / np.abs(energy).max()
    assert drift <= ENERGY_TOLERANCE, f"relative energy drift {drift:.3e} over {DURATION} s"
    # the run is not trivially still: the mechanism moves over a sizeable range
    qa = result.q[:, robot.idx_q_active]
    assert np.ptp(qa, axis=0).min() > 0.5


def test_energy_is_conserved_with_gravity(gravity_run):
    robot, result = gravity_run
    assert result.status == "completed", result.message
    kinetic, potential = recorded_energies(robot, result)
    energy = result.energy
    assert np.allclose(energy, kinetic + potential, rtol=1e-12, atol=1e-15)
    drift = np.abs(energy - energy[0])
    # normalisation 1 (as for gravity off): max|E - E0| / max|E|
    assert drift.max() / np.abs(energy).max() <= ENERGY_TOLERANCE
    # normalisation 2, stricter and independent of the potential's datum:
    # max|E - E0| / max T, the largest kinetic energy of the run
    assert drift.max() / kinetic.max() <= ENERGY_TOLERANCE, (
        f"energy drift {drift.max():.3e} J vs max kinetic energy {kinetic.max():.3e} J"
    )
    # energy flows between kinetic and potential: the check is not vacuous
    assert np.ptp(kinetic) > 0.5 * kinetic.max()


@pytest.mark.parametrize("which", ["free_run", "gravity_run"])
def test_closures_hold_at_every_sample(which, request):
    robot, result = request.getfixturevalue(which)
    worst = max(float(np.abs(robot.constraint_residual(q)).max()) for q in result.q)
    assert worst <= CLOSURE_TOLERANCE, f"closure residual {worst:.3e} m"


def test_hanging_assembly_is_a_stable_equilibrium(gravity_run, hanging_q0):
    """Under gravity the hanging run oscillates around, and stays near, its start."""
    robot, result = gravity_run
    qa = result.q[:, robot.idx_q_active]
    assert np.abs(qa - hanging_q0[robot.idx_q_active]).max() < 1.0


# -- gravity compensation ------------------------------------------------------------
def test_gravity_compensation_holds_the_robot(five_bar):
    robot = five_bar
    data = robot.create_data()
    zero = np.zeros(robot.n_active)

    def compensate(t, q, v):
        return dyn.reduced_dynamics(robot, data, q, zero).G1

    result = simulate(robot, compensate, duration=2.0, dt=DT, progress=False)
    assert result.status == "completed", result.message
    qa = result.q[:, robot.idx_q_active]
    assert np.abs(qa - qa[0]).max() < 1e-6
    assert np.allclose(qa[0], robot.default_configuration()[robot.idx_q_active], rtol=0.0, atol=1e-12)


def test_gravity_compensation_from_centre_of_mass_jacobian_holds_the_robot(five_bar):
    """Virtual work: G1 = -m_total (J_com P)ᵀ g, computed without RNEA or the library's G1."""
    robot = five_bar
    data = robot.create_data()
    model = robot.model
    total_mass = sum(inertia.mass for inertia in model.inertias)
    gravity = model.gravity.linear

    def compensate(t, q, v):
        J_com = pin.jacobianCenterOfMass(model, data.pin, q)
        return -total_mass * (J_com @ robot.dependency_matrix(q)).T @ gravity

    G1 = dyn.reduced_dynamics(robot, data, robot.default_configuration(), np.zeros(2)).G1
    assert np.allclose(compensate(0.0, robot.default_configuration(), None), G1, rtol=1e-12, atol=1e-14)
    result = simulate(robot, compensate, duration=2.0, dt=DT, progress=False)
    assert result.status == "completed", result.message
    qa = result.q[:, robot.idx_q_active]
    assert np.abs(qa - qa[0]).max() < 1e-6


def test_without_compensation_the_robot_falls(five_bar):
    """The compensation tests have teeth: zero torque moves the upright robot."""
    result = simulate(five_bar, zero_torque, duration=0.2, dt=DT, progress=False)
    qa = result.q[:, five_bar.idx_q_active]
    assert np.abs(qa[-1] - qa[0]).max() > 1e-2


# -- integrators ---------------------------------------------------------------------
def test_rk4_matches_solve_ivp_and_converges_at_fourth_order(five_bar, hanging_q0):
    kwargs = dict(duration=0.2, q0=hanging_q0, v_active0=V_ACTIVE0, progress=False)
    reference = simulate(five_bar, zero_torque, dt=DT, integrator="solve_ivp", **kwargs)
    rk4 = simulate(five_bar, zero_torque, dt=DT, **kwargs)
    assert reference.status == rk4.status == "completed"
    assert np.array_equal(reference.t, rk4.t)
    velocity_scale = max(1.0, float(np.abs(reference.v).max()))
    assert np.abs(rk4.q - reference.q).max() <= 1e-8
    assert np.abs(rk4.v - reference.v).max() <= 1e-8 * velocity_scale
    # order 4: halving dt divides the final-state error by about 16
    errors = []
    for dt in (4e-3, 2e-3):
        run = simulate(five_bar, zero_torque, dt=dt, **kwargs)
        errors.append(np.abs(run.v[-1] - reference.v[-1]).max())
    errors.append(np.abs(rk4.v[-1] - reference.v[-1]).max())
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(10.0 < r < 24.0 for r in ratios), f"errors {errors}, ratios {ratios}"


# -- runs that stop early -------------------------------------------------------------
def assert_consistent_lengths(result) -> None:
    n = len(result)
    for field in dataclasses.fields(result):
        value = getattr(result, field.name)
        if isinstance(value, np.ndarray):
            assert value.shape[0] == n, f"{field.name} has {value.shape[0]} samples, t has {n}"


def test_run_into_a_singularity_stops_cleanly(five_bar):
    robot = five_bar.with_gravity([0.0, 0.0, 0.0])
    duration = 2.0
    result = simulate(robot, zero_torque, duration=duration, dt=DT, v_active0=[1.0, -0.5], progress=False)
    assert result.status in ("singularity", "assembly_failed")
    assert not result.completed
    assert result.message
    assert_consistent_lengths(result)
    assert 1 < len(result) < round(duration / DT) + 1
    assert result.t[-1] < duration
    assert np.allclose(np.diff(result.t), DT)
    # every kept sample is a valid, assembled state
    assert np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.v))
    assert max(float(np.abs(robot.constraint_residual(q)).max()) for q in result.q) <= CLOSURE_TOLERANCE
    # and the run did approach a parallel singularity
    margins = [robot.singularity_margins(q).parallel for q in result.q]
    assert margins[-1] < 0.1 * margins[0]


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nan_torque_stops_the_run_as_diverged(five_bar, bad):
    def controller(t, q, v):
        return np.array([0.0, bad]) if t >= 0.05 - 1e-12 else np.zeros(2)

    result = simulate(five_bar, controller, duration=0.2, dt=DT, progress=False)
    assert result.status == "diverged"
    assert "non-finite torque" in result.message
    assert_consistent_lengths(result)
    assert len(result) == 51  # t = 0, 1 ms, ..., 50 ms
    assert result.t[-1] == pytest.approx(0.05)
    assert np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.tau[:-1]))
    assert not np.isfinite(result.tau[-1, 1])


# -- bad inputs --------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(dt=0.0), r"dt must be a positive number, got 0\.0"),
        (dict(dt=-1e-3), r"dt must be a positive number"),
        (dict(duration=0.0), r"duration must be a positive number, got 0\.0"),
        (dict(duration=-1.0), r"duration must be a positive number"),
        (dict(dt=float("nan")), r"dt must be a positive number"),
        (dict(control_period=1.5e-3), r"control_period \(0\.0015\) must be a positive multiple of dt \(0\.001\)"),
        (dict(control_period=0.0), r"control_period .* must be a positive multiple of dt"),
        (dict(integrator="euler"), r"integrator must be 'rk4', 'rk4-reduced' or 'solve_ivp', got 'euler'"),
        (dict(v_active0=[0.0, 0.0, 0.0]), r"v_active0 must have shape \(2,\)"),
        (dict(reference=object()), r"reference must have an evaluate\(t\) method returning a ReferenceSample, "
                                   r"got object"),
        (dict(duration=0.1, dt=1.0), r"^dt \(1\.0 s\) is longer than the duration \(0\.1 s\): the run would take no "
                                     r"step; give a dt of at most the duration$"),
        (dict(duration=0.0105), r"^duration \(0\.0105 s\) is not a whole number of steps dt \(0\.001 s\): 10\.5 steps; "
                                r"give a duration of 0\.01 s or 0\.011 s$"),
        (dict(duration=float("inf")), r"^duration must be a positive number, got inf$"),
        (dict(duration=True), r"^duration must be a positive number, got True$"),
        (dict(dt="1e-3"), r"^dt must be a positive number, got '1e-3'$"),
        (dict(control_period="5e-3"), r"^control_period must be None or a number of seconds, got '5e-3'$"),
        (dict(control_period=float("inf")), r"^control_period \(inf\) must be a positive multiple of dt"),
        (dict(torque_limit=[1.0, 2.0, 3.0]), r"^torque_limit must be a positive number, or 2 of them \(one per "
                                             r"actuated joint: A, E\), got shape \(3,\)$"),
        (dict(torque_limit="strong"), r"^torque_limit must be a positive number, or 2 of them .*, got 'strong'$"),
        (dict(torque_limit=[1.0, float("nan")]), r"^torque_limit must be .*, got \[1\.0, nan\]$"),
        (dict(torque_limit=0.0), r"^torque_limit must be .*, got \[0\.0, 0\.0\]$"),
        (dict(record_every=True), r"^record_every must be a positive integer, got True$"),
        (dict(progress="no"), r"^progress must be True or False, got 'no'$"),
        (dict(record_energy=1), r"^record_energy must be True or False, got 1$"),
        (dict(seed="7"), r"^seed must be None or a non-negative integer, got '7'$"),
        (dict(sensor_noise=0.1), r"^sensor_noise must be None or a dict mapping some of q, v, x, x_dot to standard "
                                 r"deviations, got 0\.1$"),
        (dict(sensor_noise={"q": True}), r"^sensor_noise\['q'\] must be a non-negative number, got True$"),
        (dict(stream_to=3), r"^stream_to must be None or a file path, got 3$"),
        (dict(on_sample="print"), r"^on_sample must be None or callable as on_sample\(measurement, reference_sample\), "
                                  r"got 'print'$"),
        (dict(q_active0=["a", "b"]), r"^q_active0 must be an array of 2 numbers, got \['a', 'b'\]$"),
        (dict(reference=SetPoint([0.1, 0.2, 0.3])),
         r"^the reference SetPoint\(\[0\.1, 0\.2, 0\.3\]\) gives the position array\(\[0\.1, 0\.2, 0\.3\]\) "
         r"at t = 0 s; it must be 2 finite task coordinates of 'five_bar' \(x, y\)$"),
    ],
)
def test_bad_inputs_raise_invalid_input(five_bar, kwargs, message):
    arguments = dict(duration=0.01, dt=DT, progress=False)
    arguments.update(kwargs)
    with pytest.raises(InvalidInputError, match=message):
        simulate(five_bar, zero_torque, **arguments)


def test_of_several_wrong_arguments_the_first_checked_is_named(five_bar, tmp_path):
    """The initial state is checked after the controller and before the reference, noise, limit and file."""
    folder = tmp_path / "run.npz"
    folder.mkdir()
    wrong = [(dict(integrator="euler"), InvalidInputError, r"^integrator "),
             (dict(control_period=-1.0), InvalidInputError, r"^control_period "),
             (dict(q_active0=["a", "b"]), InvalidInputError, r"^q_active0 "),
             (dict(reference=object()), InvalidInputError, r"^reference must have an evaluate"),
             (dict(sensor_noise={"q": -1}), InvalidInputError, r"^sensor_noise"),
             (dict(torque_limit=-1.0), InvalidInputError, r"^torque_limit "),
             (dict(stream_to=folder), OutputError, r"is a folder")]
    for i, (_, error, message) in enumerate(wrong):
        arguments = dict(duration=0.01, dt=DT, progress=False)
        for extra, _, _ in wrong[i:]:
            arguments.update(extra)
        with pytest.raises(error, match=message):
            simulate(five_bar, zero_torque, **arguments)


def test_the_settings_of_a_run_are_checked_once_and_frozen(five_bar):
    settings, plant = check_run(five_bar, zero_torque, SetPoint([0.1, 0.28]), 0.02, DT, None, None, None, "rk4",
                                5e-3, 2, None, False, None, 3.0, None, None, None)
    assert (settings.n_steps, settings.hold, settings.control_period, settings.record_every) == (20, 5, 5e-3, 2)
    assert not settings.stateful and not settings.progress and settings.noise is None and settings.parts is None
    assert np.array_equal(settings.limit, [3.0, 3.0]) and plant.robot is five_bar
    with pytest.raises(dataclasses.FrozenInstanceError):
        settings.n_steps = 3


EXPECTED_TORQUES = "it must return 2 finite torques, one per actuated joint (A, E)"


@pytest.mark.parametrize("returned, message", [
    (np.zeros(3), "returned torques of shape (3,) at t = 0 s (array([0., 0., 0.])); "),
    ("tau", "returned 'tau' at t = 0 s; "),
    (None, "returned None at t = 0 s; "),
    (["a", "b"], "returned ['a', 'b'] at t = 0 s; "),
    (["1.0", "2.0"], "returned ['1.0', '2.0'] at t = 0 s; "),
    ([True, False], "returned [True, False] at t = 0 s; "),
    (1.5, "returned torques of shape () at t = 0 s (1.5); "),
    ([[0.0, 0.0]], "returned torques of shape (1, 2) at t = 0 s ([[0.0, 0.0]]); "),
    (np.array([np.nan, 0.0]), "returned non-finite torques [nan, 0.0] at t = 0 s; "),
])
def test_a_controller_returning_anything_but_torques_is_named(five_bar, returned, message):
    def broken(t, q, v):
        return returned

    expected = f"the controller 'broken' {message}{EXPECTED_TORQUES}"
    with pytest.raises(InvalidInputError, match=f"^{re.escape(expected)}$"):
        simulate(five_bar, broken, duration=0.01, dt=DT, torque_limit=1.0, progress=False)


def test_a_later_output_of_the_wrong_kind_is_named_with_its_time(five_bar):
    def late(t, q, v):
        return np.zeros(2) if t < 0.005 - 1e-12 else [0.0, "x"]

    expected = f"the controller 'late' returned [0.0, 'x'] at t = 0.005 s; {EXPECTED_TORQUES}"
    with pytest.raises(InvalidInputError, match=f"^{re.escape(expected)}$"):
        simulate(five_bar, late, duration=0.01, dt=DT, progress=False)


def test_integer_torques_are_accepted(five_bar):
    result = simulate(five_bar, lambda t, q, v: [0, 0], duration=0.005, dt=DT, progress=False)
    assert result.completed and np.array_equal(result.tau, np.zeros((6, 2)))


class _Held(Controller):
    """A controller object with a given output and period, counting its samples."""

    name = "held"

    def __init__(self, output=None, period=1e-3, state_size=0):
        super().__init__()
        self.state = np.zeros(state_size)
        self.period = period
        self.output = output
        self.times = []

    def compute(self, measurement, sample):
        self.times.append(measurement.t)
        if self.output is not None:
            return self.output
        return ControlOutput(tau=np.zeros(2), state_derivative=np.zeros(self.state.size))


@pytest.mark.parametrize("controller, message", [
    (_Held(output="tau"), "the controller 'held' returned 'tau' from compute(); it must return a "
                          "ControlOutput(tau, state_derivative, signals)"),
    (_Held(output=ControlOutput(tau=["a", "b"], state_derivative=np.zeros(0))),
     f"the controller 'held' returned ['a', 'b'] at t = 0 s; {EXPECTED_TORQUES}"),
    (_Held(output=ControlOutput(tau=np.zeros(2), state_derivative=np.zeros(2)), state_size=3),
     "the controller 'held' returned the state derivative array([0., 0.]); it must be 3 finite numbers, one per "
     "entry of its state (state_derivative must have shape (3,), got shape (2,))"),
    (_Held(period=1.5e-3), "the period of the controller 'held' (0.0015 s) is not a whole number of steps dt "
                           "(0.001 s); pass control_period, a multiple of dt"),
    (_Held(period="fast"), "the controller 'held' has period 'fast'; it must be a positive number of seconds"),
    (ActuatorFault(_Held(output=ControlOutput(tau="x", state_derivative=np.zeros(0))), time=0.0),
     f"the controller 'held' returned 'x' at t = 0 s; {EXPECTED_TORQUES}"),
])
def test_a_controller_object_with_a_wrong_output_is_named(five_bar, controller, message):
    with pytest.raises(InvalidInputError, match=f"^{re.escape(message)}$"):
        simulate(five_bar, controller, duration=0.01, dt=DT, progress=False)


def test_an_object_without_the_controller_interface_is_refused(five_bar):
    class Partial:
        name = "partial"

        def compute(self, measurement, sample):
            return ControlOutput(np.zeros(2), np.zeros(0))

    with pytest.raises(InvalidInputError, match=r"^controller 'partial' lacks reset, advance\(\); a controller "):
        simulate(five_bar, Partial(), duration=0.01, dt=DT, progress=False)
    with pytest.raises(InvalidInputError, match=r"^robot must be a ParallelRobot \(load_robot\(\.\.\.\)\), got "):
        simulate("five_bar", zero_torque, duration=0.01, dt=DT, progress=False)


def test_a_controller_object_is_sampled_at_its_own_period(five_bar):
    """Without control_period, a controller object is sampled at its ``period`` (and at the end)."""
    every_five = _Held(period=5e-3)
    result = simulate(five_bar, every_five, duration=0.012, dt=DT, progress=False)
    assert np.allclose(every_five.times, [0.0, 0.005, 0.01, 0.012])
    assert result.meta["control_period"] == pytest.approx(5e-3)
    faster_than_the_plant = _Held(period=1e-4)
    result = simulate(five_bar, faster_than_the_plant, duration=0.003, dt=DT, progress=False)
    assert np.allclose(faster_than_the_plant.times, [0.0, 0.001, 0.002, 0.003])
    assert result.meta["control_period"] == DT


def test_control_period_holds_the_torque(five_bar):
    """With a 5 ms control period the controller is sampled every fifth step."""
    calls = []

    def controller(t, q, v):
        calls.append(t)
        return np.zeros(2)

    simulate(five_bar, controller, duration=0.02, dt=DT, control_period=5e-3, progress=False)
    assert np.allclose(calls, [0.0, 0.005, 0.01, 0.015, 0.02])


# -- result files ----------------------------------------------------------------------
def assert_results_equal(loaded, original) -> None:
    for field in dataclasses.fields(original):
        if field.name.startswith("_"):
            continue
        a, b = getattr(loaded, field.name), getattr(original, field.name)
        if isinstance(b, np.ndarray) or isinstance(a, np.ndarray):
            assert a is not None and b is not None, field.name
            assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True), field.name
        elif isinstance(b, dict) and any(isinstance(x, np.ndarray) for x in b.values()):
            assert set(a) == set(b), field.name
            for key in b:
                assert np.array_equal(a[key], b[key], equal_nan=True), f"{field.name}[{key}]"
        else:
            assert a == b, f"{field.name}: {a!r} != {b!r}"


@pytest.fixture(scope="module")
def short_result(five_bar):
    return simulate(
        five_bar, zero_torque, reference=SetPoint([0.1, 0.28]), duration=0.03, dt=DT, record_energy=True, progress=False
    )


def test_save_load_round_trip(short_result, tmp_path):
    path = short_result.save(tmp_path / "run.npz")
    assert path == tmp_path / "run.npz"
    loaded = load_result(path)
    assert_results_equal(loaded, short_result)
    assert loaded.status == "completed" and loaded.message == ""
    assert loaded.meta["robot"] == "five_bar" and loaded.meta["dt"] == DT
    assert len(loaded) == len(short_result)
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]
    assert not [name for name in os.listdir(tmp_path) if name.endswith(".part")]


def test_save_adds_the_suffix(short_result, tmp_path):
    path = short_result.save(tmp_path / "sub" / "run")
    assert path == tmp_path / "sub" / "run.npz" and path.is_file()


def test_stopped_run_round_trip_keeps_status_and_message(five_bar, tmp_path):
    def controller(t, q, v):
        return np.full(2, np.nan) if t > 0.005 else np.zeros(2)

    result = simulate(five_bar, controller, duration=0.02, dt=DT, progress=False)
    assert result.status == "diverged"
    loaded = load_result(result.save(tmp_path / "stopped.npz"))
    assert_results_equal(loaded, result)
    assert loaded.status == "diverged" and loaded.message == result.message


def test_save_writes_a_temporary_file_then_renames_it(short_result, tmp_path, monkeypatch):
    renames = []
    real_replace = os.replace

    def spy(source, destination):
        renames.append((str(source), str(destination)))
        real_replace(source, destination)

    monkeypatch.setattr(files_module.os, "replace", spy)
    path = short_result.save(tmp_path / "run.npz")
    assert len(renames) == 1
    source, destination = renames[0]
    assert destination == str(path)
    assert os.path.dirname(source) == str(tmp_path) and source.endswith(".part")
    assert not os.path.exists(source)


def test_failed_save_leaves_the_previous_file_and_no_part_file(short_result, tmp_path, monkeypatch):
    path = short_result.save(tmp_path / "run.npz")
    before = path.read_bytes()

    def broken(stream, **arrays):
        stream.write(b"half a file")
        raise OSError("disk full")

    monkeypatch.setattr(results_module.np, "savez_compressed", broken)
    with pytest.raises(OSError, match="disk full"):
        short_result.save(path)
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["run.npz"]


def test_load_result_rejects_files_that_are_not_results(tmp_path):
    with pytest.raises(ResultFileError, match="no such result file"):
        load_result(tmp_path / "missing.npz")
    text = tmp_path / "notes.npz"
    text.write_text("not an archive")
    with pytest.raises(ResultFileError, match="not a parallel_adaptive result file"):
        load_result(text)
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, t=np.zeros(3))
    with pytest.raises(ResultFileError, match="not a parallel_adaptive result file"):
        load_result(foreign)


def test_stream_to_writes_the_run_as_it_goes_and_matches_in_memory(five_bar, tmp_path):
    hanging = five_bar.forward_kinematics(np.radians([-100, -80]), q_guess=np.radians([-100, 70, -80, -70]))
    kwargs = dict(duration=0.2, dt=DT, q0=hanging, v_active0=[0.5, -0.3], progress=False, record_every=2)
    in_memory = simulate(five_bar, zero_torque, **kwargs)
    streamed = simulate(five_bar, zero_torque, stream_to=tmp_path / "run", **kwargs)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]  # the parts folder is gone
    assert len(streamed) == len(in_memory) == 101  # 200 steps, every second one and the last
    for name in ("t", "q", "v", "x", "tau"):
        assert np.array_equal(getattr(streamed, name), getattr(in_memory, name))

"""The spherical-spherical Delta (robots/delta_ss) against oracles derived here.

* Mobility counted by hand: 3 shoulders and 7 ball joints give 24 velocity
  coordinates, 5 point closures 15 rows: 9 motions with the actuators still
  counted, 3 driven and 6 rod spins. The spins are built from the geometry (each
  rod turning about its own axis; leg 1's rod a with its platform ball turning
  back) and must be the loader's idle motions, pinned down by its locks.
* The platform's orientation is constant (the parallelograms) to 1e-9 rad under
  forward kinematics and along a simulated run.
* Forward kinematics against the classical Delta equations, three sphere
  constraints on the platform centre solved by scipy; ``J_T`` against central
  differences of that solution.
* The plant's reduced dynamics against ``pin.constraintDynamics``, energy
  conservation of the passive robot, the set point of the default scenario with
  the paper's gains, an adaptive Jacobian run on the scenario's uncertain set, and
  measurement noise that keeps the balls' quaternions on the manifold.
"""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import ROBOTS_DIR, assembled_configurations
from scipy.optimize import least_squares

import parallel_adaptive as pa
from parallel_adaptive.description.scenarios import load_scenario
from parallel_adaptive.kinematics.idle import split_motions
from parallel_adaptive.simulation import ClosedLoopPlant

FOLDER = ROBOTS_DIR / "delta_ss"
SIDECAR = yaml.safe_load((FOLDER / "delta_ss.yaml").read_text())
LEG_ANGLES = (0.0, 2.0 * math.pi / 3.0, -2.0 * math.pi / 3.0)
BALLS = [f"leg{i}_elbow_{s}" for i in (1, 2, 3) for s in "ab"] + ["leg1_wrist_a"]
ORIENTATION = 1e-9  # [rad]


def generator():
    """robots/delta_ss/generate.py as a module, for its design constants."""
    spec = importlib.util.spec_from_file_location("delta_ss_generate", FOLDER / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def robot():
    return pa.load_robot("delta_ss")


def platform_rotation(robot, q: np.ndarray) -> np.ndarray:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.model.getFrameId("platform_centre")].rotation.copy()


def rotation_angle(R: np.ndarray, R0: np.ndarray) -> float:
    return float(np.linalg.norm(pin.log3(R @ R0.T)))


def sphere_centre(lengths: dict, shoulders, r_platform: float, guess) -> np.ndarray:
    """The platform centre ``p`` of the translational Delta: for each leg i,
    ``|p + r_p e_i − E_i| = lf_i`` with the elbow midpoint
    ``E_i = r_base e_i + la_i (cos θ_i e_i − sin θ_i z)`` (shoulder angle θ_i from the
    horizontal, positive down), solved by scipy's least squares."""
    z = np.array([0.0, 0.0, 1.0])
    elbows, radial = [], []
    for i, (angle, theta) in enumerate(zip(LEG_ANGLES, shoulders, strict=True), start=1):
        e = np.array([math.cos(angle), math.sin(angle), 0.0])
        radial.append(e)
        elbows.append(lengths["r_base"] * e + lengths[f"la_{i}"] * (math.cos(theta) * e - math.sin(theta) * z))

    def gap(p):
        return [np.linalg.norm(p + r_platform * e - E) - lengths[f"lf_{i}"]
                for i, (e, E) in enumerate(zip(radial, elbows, strict=True), start=1)]

    p = least_squares(gap, guess, xtol=1e-15, ftol=1e-15, gtol=1e-15).x
    assert np.abs(gap(p)).max() <= 1e-14
    return p


# -- mobility and idle spins --------------------------------------------------------------
def test_the_ball_joints_are_spherical_and_six_rod_spins_are_locked(robot):
    model = robot.model
    for name in BALLS:
        joint = model.joints[model.getJointId(name)]
        assert (joint.nq, joint.nv) == (4, 3), name
    assert (model.nq, model.nv) == (3 + 4 * 7, 3 + 3 * 7)
    assert robot.n_constraints == 15
    assert len(robot.locked_coordinates) == 6
    assert {name.split("[")[0] for name in robot.locked_coordinates} <= set(BALLS)


def rod_spins(robot, q: np.ndarray) -> np.ndarray:
    """The six rod spins (nv, 6), built from the geometry.

    A forearm's frame has its z axis along the rod, so a rod turning about its axis
    is the z component of its elbow ball's angular velocity. Leg 1's rod a carries
    the platform through its wrist ball, which turns back so that the platform
    stays still: ``ω_wrist = −R_wristᵀ R_rod z`` in the wrist's frame.
    """
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    spins = []
    for name in BALLS[:-1]:
        k = np.zeros(model.nv)
        joint = model.getJointId(name)
        k[model.joints[joint].idx_v + 2] = 1.0
        if name == "leg1_elbow_a":
            wrist = model.getJointId("leg1_wrist_a")
            axis = data.oMi[joint].rotation[:, 2]
            k[model.joints[wrist].idx_v:model.joints[wrist].idx_v + 3] = -data.oMi[wrist].rotation.T @ axis
        spins.append(k)
    return np.array(spins).T


def test_the_rod_spins_are_the_idle_motions_and_the_locks_pin_them(robot):
    model = robot.model
    for q in [robot.default_configuration(), *assembled_configurations(robot)[:4]]:
        K = rod_spins(robot, q)
        A = robot.constraint_jacobian(q)
        assert np.abs(A @ K).max() <= 1e-12  # they keep the closures
        assert np.abs(K[robot.idx_v_active]).max() == 0.0
        data = model.createData()
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        twist = pin.getFrameJacobian(model, data, model.getFrameId("platform_centre"),
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED) @ K
        assert np.abs(twist).max() <= 1e-12  # the platform does not move
        # nine motions with the actuators still: three driven, six spins
        S = np.zeros((3, model.nv))
        S[range(3), robot.idx_v_active] = 1.0
        assert model.nv - np.linalg.matrix_rank(np.vstack([A, S])) == 6
        # the loader's idle motions (those its locks hold) are these spins, and its locks pin each of them
        idle = split_motions(robot, robot.create_data(), q, hold_locked=False).idle
        assert idle.shape[1] == 6
        projector = idle @ np.linalg.pinv(idle)
        assert np.abs(projector @ K - K).max() <= 1e-10
        assert np.linalg.matrix_rank(K[robot.idx_v_locked]) == 6


# -- the platform keeps its orientation -----------------------------------------------------
@pytest.mark.parametrize("set_name", ["actual", "nominal"])
def test_orientation_is_constant_under_forward_kinematics(set_name):
    robot = pa.load_robot("delta_ss", set_name)
    q0 = robot.default_configuration()
    R0 = platform_rotation(robot, q0)
    if set_name == "nominal":  # the ball placements make the default the world's orientation
        assert rotation_angle(R0, np.eye(3)) <= 1e-14
    rng = np.random.default_rng(11)
    angles = []
    for _ in range(30):
        q = robot.forward_kinematics(q0[robot.idx_q_active] + rng.uniform(-0.35, 0.35, 3), q0)
        angles.append(rotation_angle(platform_rotation(robot, q), R0))
    assert max(angles) <= ORIENTATION, max(angles)


def test_forward_kinematics_against_the_sphere_equations(robot):
    lengths = SIDECAR["parameter_sets"]["actual"]["lengths"]
    r_platform = generator().R_PLATFORM
    q0 = robot.default_configuration()
    rng = np.random.default_rng(12)
    for _ in range(10):
        q = robot.forward_kinematics(q0[robot.idx_q_active] + rng.uniform(-0.35, 0.35, 3), q0)
        x = robot.end_effector(q)
        expected = sphere_centre(lengths, q[robot.idx_q_active], r_platform, x + 0.01)
        np.testing.assert_allclose(x, expected, atol=1e-12)


def test_task_jacobian_against_central_differences_of_the_sphere_equations(robot):
    lengths = SIDECAR["parameter_sets"]["actual"]["lengths"]
    r_platform = generator().R_PLATFORM
    h = 1e-6
    worst = 0.0
    for q in assembled_configurations(robot)[:5]:
        qa, x = q[robot.idx_q_active], robot.end_effector(q)
        J = robot.task_jacobian(q)
        fd = np.column_stack([
            (sphere_centre(lengths, qa + h * e, r_platform, x) - sphere_centre(lengths, qa - h * e, r_platform, x))
            / (2.0 * h) for e in np.eye(3)])
        worst = max(worst, float(np.abs(J - fd).max() / np.abs(fd).max()))
    assert worst <= 1e-8, worst


# -- dynamics -------------------------------------------------------------------------------
def test_plant_dynamics_against_constraint_dynamics_with_the_locks(robot):
    """``pin.constraintDynamics`` knows the closures but not the locks. The rods' spins
    carry no inertia (uniform rods, no inertia about their axis: ``M k = 0``) and no
    generalized force, so an armature ε on the locked coordinates alone makes ``M``
    invertible and costs ``½ ε |a_L|²`` in Gauss's principle and nothing else: its
    minimum is the locked dynamics, for any ε (tests/test_dynamics.py,
    ``oracle_model``). Two values of ε give the same accelerations."""
    plant = ClosedLoopPlant(robot)
    data = robot.create_data()
    rng = np.random.default_rng(13)
    M = pin.crba(robot.model, robot.model.createData(), robot.default_configuration())
    M = np.triu(M) + np.triu(M, 1).T
    assert np.linalg.eigvalsh(M)[:6].max() <= 1e-15 * np.abs(M).max()  # singular along the six spins
    for q in assembled_configurations(robot)[:4]:
        v_active, tau_active = rng.standard_normal(3), rng.standard_normal(3)
        a_active = plant.acceleration(q, v_active, tau_active)
        state = pa.dynamics.reduced.closed_loop_state(robot, data, q, v_active)
        expected = state.P @ a_active + state.Pdot @ v_active
        assert np.abs(expected[robot.idx_v_locked]).max() == 0.0
        for armature in (1e-3, 1.0):
            model = pin.Model(robot.model)
            model.armature[robot.idx_v_locked] = armature
            oracle = model.createData()
            constraints = pin.StdVec_RigidConstraintModel()
            for closure in robot.closures:
                f1, f2 = (model.frames[i] for i in closure.frame_ids)
                constraints.append(pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, f1.parentJoint,
                                                            f1.placement, f2.parentJoint, f2.placement,
                                                            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
            datas = pin.StdVec_RigidConstraintData()
            for constraint in constraints:
                datas.append(constraint.createData())
            pin.initConstraintDynamics(model, oracle, constraints, datas)
            tau = np.zeros(model.nv)
            tau[robot.idx_v_active] = tau_active
            settings = pin.ProximalSettings(1e-13, 1e-13, 0.0, 50)
            a = pin.constraintDynamics(model, oracle, q, state.v, tau, constraints, datas, settings)
            assert np.linalg.norm(a - expected) <= 1e-9 * np.linalg.norm(expected), (armature, a - expected)


def test_the_projected_plant_step_is_the_reduced_one(robot):
    """The default plant integrates the tree on constraintDynamics with an armature on the
    locked coordinates (the rods' spins carry nothing), then projects: the same step as the
    reduced one (re-assembled at every stage) to the integrator's order."""
    plant = ClosedLoopPlant(robot)
    assert plant.projected
    rng = np.random.default_rng(14)
    for q in assembled_configurations(robot)[:3]:
        v_active, tau = rng.standard_normal(3), rng.standard_normal(3)
        q_projected, va_projected = plant.step_projected(q, v_active, tau, 1e-3)
        q_reduced, va_reduced = plant.step(q, v_active, tau, 1e-3)
        assert np.abs(pin.difference(robot.model, q_reduced, q_projected)).max() <= 1e-10
        assert np.abs(va_projected - va_reduced).max() <= 1e-9 * max(1.0, np.abs(va_reduced).max())
        locked = pin.difference(robot.model, q, q_projected)[robot.idx_v_locked]
        assert np.abs(locked).max() <= 1e-12  # the locked coordinates stay


def test_the_passive_robot_conserves_energy(robot):
    """From rest the platform falls 0.2 s under gravity (the shoulders swing 0.8 rad, 2 J of
    potential energy turn kinetic); the total stays within 1e-8 of that exchange."""
    q0 = robot.default_configuration()
    result = pa.simulate(robot, lambda t, q, v: np.zeros(3), duration=0.2, dt=1e-3, q0=q0, record_energy=True,
                         progress=False)
    assert result.completed, result.message
    assert np.ptp(result.q[:, robot.idx_q_active], axis=0).min() > 0.5
    potential = [pin.computePotentialEnergy(robot.model, robot.model.createData(), q) for q in result.q]
    exchanged = float(np.ptp(potential))
    assert exchanged > 1.0
    assert np.abs(result.energy - result.energy[0]).max() <= 1e-8 * exchanged
    assert np.abs(robot.constraint_residual(result.q[-1])).max() <= 1e-11


# -- control --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def set_point_run(robot):
    """The default scenario (set point, nominal model 10 % heavier, upper arms uncertain) with
    the paper's gains β1 = β2 = k1 = k2 = 1, 6 s."""
    scenario = load_scenario(robot, "setpoint")
    par = pa.LinearParametrization(scenario.nominal_robot(robot), uncertain=list(scenario.adaptation.uncertain),
                                   inertia=scenario.adaptation.inertia)
    controller = pa.AdaptiveBackstepping(par, k1=1.0, k2=1.0, beta1=1.0, beta2=1.0)
    return pa.simulate(robot, controller, scenario.reference, 6.0, q0=scenario.initial_configuration(robot),
                       progress=False)


def test_set_point_converges_with_the_papers_gains(set_point_run):
    result = set_point_run
    assert result.completed, result.message
    error = np.linalg.norm(result.error, axis=1)
    assert error[0] > 0.04
    above = np.flatnonzero(error >= 1e-3)
    assert result.t[above[-1] + 1] < 4.5  # measured: 3.7 s
    assert error[-1] < 2e-4  # measured: 9e-5 m at 6 s


def test_orientation_is_constant_along_the_run(robot, set_point_run):
    R0 = platform_rotation(robot, robot.default_configuration())
    angles = [rotation_angle(platform_rotation(robot, q), R0) for q in set_point_run.q[::10]]
    assert max(angles) <= ORIENTATION, max(angles)
    assert np.linalg.norm(set_point_run.x[-1] - set_point_run.x[0]) > 0.04  # the platform did move


def test_adaptive_jacobian_runs_on_the_uncertain_set(robot):
    scenario = load_scenario(robot, "setpoint")
    par = pa.LinearParametrization(scenario.nominal_robot(robot), uncertain=list(scenario.adaptation.uncertain),
                                   inertia=scenario.adaptation.inertia)
    result = pa.simulate(robot, pa.AdaptiveJacobian(par), scenario.reference, 2.0,
                         q0=scenario.initial_configuration(robot), progress=False)
    assert result.completed, result.message
    error = np.linalg.norm(result.error, axis=1)
    assert error[-1] < 0.25 * error[0]
    assert np.abs(result.estimates[-1] - result.estimates[0]).max() > 0.0  # it adapted


def test_measurement_noise_keeps_the_quaternions_unit(robot):
    """Noise on q is drawn in the tangent space: the controller sees unit quaternions, the
    true configuration moved by ``σ`` per velocity coordinate."""
    seen = {}

    def controller(t, q, v):
        seen[round(t, 9)] = q.copy()
        return np.zeros(3)

    sigma = 1e-3
    result = pa.simulate(robot, controller, duration=0.02, dt=1e-3, q0=robot.default_configuration(),
                         sensor_noise={"q": sigma}, seed=3, progress=False)
    assert result.completed, result.message
    model, offsets = robot.model, []
    for t, q_true in zip(result.t, result.q, strict=True):
        q_seen = seen.get(round(float(t), 9))
        if q_seen is None:
            continue
        for name in BALLS:
            joint = model.joints[model.getJointId(name)]
            assert abs(np.linalg.norm(q_seen[joint.idx_q:joint.idx_q + 4]) - 1.0) <= 1e-12
        offsets.append(pin.difference(model, q_true, q_seen))
    offsets = np.array(offsets)
    assert len(offsets) >= 15
    assert 0.8 * sigma < offsets.std() < 1.2 * sigma


def test_info_lists_the_locked_spins():
    run = subprocess.run([sys.executable, "-m", "parallel_adaptive", "info", "delta_ss"], capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    idle = next(line for line in run.stdout.splitlines() if line.startswith("idle"))
    assert "6 idle motion(s)" in idle and idle.count("[") == 6

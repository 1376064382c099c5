"""Full-pose tasks (``task: [pose]``) on a serial 6R arm, against independent oracles.

The robot is example-robot-data's UR5 with a tiny sidecar written here (no closure,
six actuated joints, the tool frame's pose as the task; one length, the upper arm,
declared as a kinematic parameter for the adaptive tests).

* ``J_T`` (6 × 6, LOCAL_WORLD_ALIGNED rows: origin velocity, then ω) matches
  central differences of the placement on SE(3) (ω from ``log(R(t+h) R(t−h)ᵀ)/2h``
  computed by the oracle), and ``J̇_T v`` differences of ``J_T``.
* The log-map Jacobian ``W = J_l⁻¹`` matches the oracle's inverted series and
  Pinocchio's ``Jlog3``ᵀ, and its rate ``Ẇ`` central differences, from 1e-7 rad to
  3.1 rad.
* The exact error rate ``ė``, ``ν_d`` and their derivatives match central
  differences along a motion of the arm against a rotating, moving target.
* Inverse kinematics of a pose target reaches it (forward kinematics round trip),
  also 1 cm / 0.01 rad away (reported "outside the workspace" with angle tasks).
* Computed torque and backstepping converge to a set point pin.SE3; the exact
  ``q̈_d`` of pose backstepping matches differences of ``q̇_d``; with an uncertain
  length, the Lyapunov function never increases.
* Bad inputs give one clear InvalidInputError or DescriptionError.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import shipped_robot
from oracles import pose as oracle

from parallel_adaptive import (
    AdaptiveBackstepping,
    ComputedTorque,
    DescriptionError,
    InvalidInputError,
    LinearParametrization,
    PDGravity,
    PoseCircle,
    SetPoint,
    compute_metrics,
    load_result,
    load_robot,
    simulate,
)
from parallel_adaptive.analysis.metrics import lyapunov
from parallel_adaptive.kinematics import pose

SIDECAR = {
    "name": "ur5_pose",
    "source": {"example_robot_data": "ur5"},
    "actuated": ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
                 "wrist_3_joint"],
    "end_effector": {"frame": "tool0", "task": ["pose"]},
    "parameters": {"upper_arm": {"joint": "elbow_joint", "axis": "z"}},
    "parameter_sets": {"actual": {"lengths": {"upper_arm": 0.425}}, "nominal": {"lengths": {"upper_arm": 0.41}}},
    "initial_guess": {"shoulder_lift_joint": "-1.0 rad", "elbow_joint": "1.2 rad", "wrist_1_joint": "-0.5 rad",
                      "wrist_2_joint": "1.2 rad", "wrist_3_joint": "0.3 rad"},
}


def _write(folder, edit=None):
    content = yaml.safe_load(yaml.safe_dump(SIDECAR))
    if edit is not None:
        edit(content)
    path = folder / "ur5_pose.yaml"
    path.write_text(yaml.safe_dump(content, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def sidecar(tmp_path_factory):
    return _write(tmp_path_factory.mktemp("ur5_pose"))


@pytest.fixture(scope="module")
def arm(sidecar):
    return load_robot(sidecar)


def _target(arm, q, dp=(0.03, -0.02, 0.02), dr=(0.1, -0.1, 0.15)):
    M = arm.end_effector_placement(q)
    return pin.SE3(pin.exp3(np.array(dr)) @ M.rotation, M.translation + np.array(dp))


# -- kinematics ----------------------------------------------------------------------------
def test_pose_task_sizes_and_values(arm):
    q = arm.default_configuration()
    assert arm.pose_task and arm.task_dim == 6 and arm.task_value_dim == 7
    M = arm.end_effector(q)
    assert isinstance(M, pin.SE3) and M.isApprox(arm.end_effector_placement(q), 0.0)
    assert arm.task_jacobian(q).shape == (6, 6)


def test_task_jacobian_matches_finite_differences_on_se3(arm):
    """Rows: origin velocity, then world ω; measured agreement 1e-10, 1e-7 allowed."""
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(5):
        q = arm.default_configuration() + rng.uniform(-0.5, 0.5, 6)
        v = rng.normal(size=6)
        minus, plus = arm.end_effector_placement(q - h * v), arm.end_effector_placement(q + h * v)
        linear = (plus.translation - minus.translation) / (2 * h)
        angular = oracle.world_angular_velocity(minus.rotation, plus.rotation, h)
        J = arm.task_jacobian(q)
        assert np.max(np.abs(J @ v - np.concatenate([linear, angular]))) < 1e-7
        rate = (arm.task_jacobian(q + h * v) - arm.task_jacobian(q - h * v)) / (2 * h) @ v
        assert np.max(np.abs(arm.task_jacobian_time_variation(q, v) - rate)) < 1e-6


@pytest.mark.parametrize("angle", [1e-7, 1e-3, 0.2, 0.26, 1.0, 2.5, 3.1])
def test_log_jacobian_and_its_rate(angle):
    rng = np.random.default_rng(int(angle * 1e3))
    e = rng.normal(size=3)
    e *= angle / np.linalg.norm(e)
    W = pose.log_jacobian(e)
    assert np.max(np.abs(W - oracle.left_jacobian_inverse(e))) < 1e-12 * max(1.0, 1.0 / (np.pi - angle))
    # Pinocchio's Jlog3 (through log3 of exp3) is itself good to about 1e-10 at small angles
    assert np.max(np.abs(W - pin.Jlog3(pin.exp3(e)).T)) < 1e-9
    e_dot, h = rng.normal(size=3), 1e-6
    difference = (pose.log_jacobian(e + h * e_dot) - pose.log_jacobian(e - h * e_dot)) / (2 * h)
    assert np.max(np.abs(pose.log_jacobian_rate(e, e_dot) - difference)) < 1e-8


def test_error_rate_is_exact_along_a_motion(arm):
    """The arm moves with constant joint acceleration against a rotating, moving target;
    ė, ν_d, Ẇ and ν̇_d against central differences (measured 1e-10, 1e-7 allowed)."""
    q0 = arm.default_configuration()
    v0, a = np.array([0.3, -0.2, 0.4, 0.5, -0.3, 0.6]), np.array([0.2, 0.1, -0.3, 0.2, 0.4, -0.1])
    reference = PoseCircle(_target(arm, q0, dr=(0.5, -0.4, 0.6)), 0.05, omega=2.0, angular_velocity=[0.3, -0.5, 0.2])

    def at(t):
        q, v = q0 + v0 * t + 0.5 * a * t * t, v0 + a * t
        sample = reference.evaluate(t)
        return pose.pose_error(arm.end_effector_placement(q), arm.task_jacobian(q) @ v, sample.position,
                               sample.velocity, sample.acceleration)

    t, h = 0.4, 1e-6
    now, minus, plus = at(t), at(t - h), at(t + h)
    for value, rate in (("error", "rate"), ("weight", "weight_rate"), ("desired", "desired_rate")):
        difference = (getattr(plus, value) - getattr(minus, value)) / (2 * h)
        assert np.max(np.abs(getattr(now, rate) - difference)) < 1e-7, value
    # the rate's split: ė = B ẋ − ν_d
    assert np.allclose(now.rate, now.apply(arm.task_jacobian(q0 + v0 * t + 0.5 * a * t * t) @ (v0 + a * t))
                       - now.desired, atol=1e-12)


def test_pose_circle_samples_are_consistent():
    start = pin.SE3(pin.exp3(np.array([0.2, 0.1, -0.3])), np.array([0.4, 0.1, 0.3]))
    reference = PoseCircle(start, 0.05, omega=1.5, angular_velocity=[0.2, -0.1, 0.4], axes=(1, 2))
    assert reference.evaluate(0.0).position.isApprox(start, 1e-14)
    t, h = 0.7, 1e-5
    now, minus, plus = reference.evaluate(t), reference.evaluate(t - h), reference.evaluate(t + h)
    linear = (plus.position.translation - minus.position.translation) / (2 * h)
    angular = oracle.world_angular_velocity(minus.position.rotation, plus.position.rotation, h)
    assert np.allclose(now.velocity, np.concatenate([linear, angular]), atol=1e-8)
    assert np.allclose(now.acceleration, (plus.velocity - minus.velocity) / (2 * h), atol=1e-8)


@pytest.mark.parametrize(("dp", "dr"), [((0.01, 0.0, 0.0), (0.01, 0.0, 0.0)), ((0.0, 0.0, 0.0), (0.0, 0.0, 0.01)),
                                        ((0.1, -0.05, 0.05), (0.5, 0.3, -0.4))])
def test_inverse_kinematics_round_trip(arm, dp, dr):
    q0 = arm.default_configuration()
    target = _target(arm, q0, dp, dr)
    q = arm.inverse_kinematics(target, q0)
    assert np.max(np.abs(pose.placement_error(arm.end_effector(q), target))) < 1e-12


def test_end_effector_placement_of_a_vector_task():
    robot = shipped_robot("five_bar")
    q = robot.default_configuration()
    placement = robot.end_effector_placement(q)
    assert isinstance(placement, pin.SE3)
    x = robot.end_effector(q)
    assert np.allclose(placement.translation[robot.task_rows], x, atol=1e-15)
    assert robot.task_jacobian(q).shape == (robot.task_dim, robot.n_active)  # unchanged vector API


# -- control --------------------------------------------------------------------------------
def test_computed_torque_converges_to_a_set_point_placement(arm):
    """kp = 100, kd = 20 from 41 mm / 12° away: measured 2e-5 m and 1e-4 rad at 1 s."""
    q0 = arm.default_configuration()
    result = simulate(arm, ComputedTorque(arm), SetPoint(_target(arm, q0)), 1.0, q0=q0, progress=False)
    assert result.completed, result.message
    metrics = compute_metrics(result)
    assert metrics.final_error < 1e-4 and metrics.orientation_final_error < 1e-3
    assert result.x.shape[1] == 7 and result.x_dot.shape[1] == 6 and result.error.shape[1] == 6


def test_pd_gravity_converges_to_a_set_point_placement(arm):
    q0 = arm.default_configuration()
    result = simulate(arm, PDGravity(arm), SetPoint(_target(arm, q0)), 3.0, q0=q0, progress=False)
    metrics = compute_metrics(result)
    assert result.completed and metrics.final_error < 0.05 and metrics.orientation_final_error < 0.01


@pytest.fixture(scope="module")
def adaptive_run(arm):
    """Backstepping on the nominal model (upper arm 15 mm short, uncertain) to a set point."""
    nominal = arm.with_parameter_set("nominal")
    parametrization = LinearParametrization(nominal, ["upper_arm"], inertia="general", rank_tolerance=1e-7)
    controller = AdaptiveBackstepping(parametrization, k1=5.0, k2=20.0, beta2=0.01)
    q0 = arm.default_configuration()
    result = simulate(arm, controller, SetPoint(_target(arm, q0)), 3.0, q0=q0, progress=False)
    return result, parametrization


# raw gains, within a factor 4 of the sampled loop's limit on some robots: the run converges, and the
# warning that says so is tested in test_gains.py
@pytest.mark.filterwarnings("ignore::parallel_adaptive.SamplingWarning")
def test_backstepping_converges_with_an_uncertain_length(adaptive_run):
    """Measured: 6e-6 m and 3e-5 rad at 3 s, from 41 mm / 12°."""
    result, _ = adaptive_run
    assert result.completed, result.message
    metrics = compute_metrics(result)
    assert metrics.final_error < 1e-4 and metrics.orientation_final_error < 1e-3


def test_lyapunov_function_never_increases_on_a_pose_task(arm, adaptive_run):
    """V = ½|e|² + ½ρᵀM1ρ + ½β1|θ̃1|² + ½β2|θ̃7|² with the log error: V̇ = −k1|e|² − k2|ρ|² ≤ 0.
    Measured: largest increase between samples 20 ms apart −5e-8 (a decrease)."""
    result, parametrization = adaptive_run
    V = lyapunov(result, arm, parametrization, samples=range(0, len(result.t), 20))
    assert np.max(np.diff(V)) <= 1e-6 * V[0]
    assert V[-1] < 0.05 * V[0]


def test_pose_backstepping_reference_acceleration_is_exact(arm):
    """q̈_d against central differences of q̇_d on a rotating circle, control and plant at 10 kHz."""
    parametrization = LinearParametrization(arm, [], inertia="general")
    q0 = arm.default_configuration()
    reference = PoseCircle(arm.end_effector_placement(q0), 0.05, omega=2.0, angular_velocity=[0.0, 0.3, 0.4])
    h = 1e-4
    result = simulate(arm, AdaptiveBackstepping(parametrization, k1=5.0, k2=20.0), reference, 0.1, dt=h,
                      control_period=h, q0=q0, progress=False)
    assert result.completed, result.message
    qd_dot, qd_ddot = result.signals["qd_dot"], result.signals["qd_ddot"]
    difference = np.abs((qd_dot[2:] - qd_dot[:-2]) / (2.0 * h) - qd_ddot[1:-1]) / np.max(np.abs(qd_ddot))
    # the start from rest on a moving reference is the sharpest: 8e-4 there, O(h²) (checked at h/2, 2h)
    assert np.max(difference) <= 2e-3
    assert np.max(difference[50:]) <= 1e-4


def test_pose_result_file_round_trip(arm, tmp_path):
    q0 = arm.default_configuration()
    result = simulate(arm, ComputedTorque(arm), SetPoint(_target(arm, q0)), 0.05, q0=q0, progress=False)
    loaded = load_result(result.save(tmp_path / "run.npz"))
    assert loaded.pose_task and np.array_equal(loaded.error, result.error)


# -- bad input -------------------------------------------------------------------------------
def test_vector_target_for_a_pose_task_is_refused(arm):
    q0 = arm.default_configuration()
    with pytest.raises(InvalidInputError, match=r"^x for the pose task of 'ur5_pose' \(position and 3-D "
                       r"orientation\) must be a pin.SE3 placement \(pin.SE3\(R, p\)\), got \[0.1, 0.2, 0.3\]$"):
        arm.inverse_kinematics([0.1, 0.2, 0.3], q0)
    with pytest.raises(InvalidInputError, match=r"^the task of 'ur5_pose' is the full pose, so its reference gives "
                       r"pin.SE3 placements \(SetPoint\(pin.SE3\(R, p\)\), PoseCircle\), got SetPoint\(\[0"):
        simulate(arm, ComputedTorque(arm), SetPoint(np.zeros(6)), 0.01, q0=q0, progress=False)


def test_placement_for_a_vector_task_is_refused():
    robot = shipped_robot("five_bar")
    placement = pin.SE3.Identity()
    with pytest.raises(InvalidInputError, match=r"^x = .* is a pin.SE3 placement, but the task of 'five_bar' is "
                       r"the vector \(x, y\); give 2 numbers, or declare 'task: \[pose\]' in the sidecar"):
        robot.inverse_kinematics(placement)
    with pytest.raises(InvalidInputError, match=r"gives pin.SE3 placements, but the task of 'five_bar' is the "
                       r"vector \(x, y\); give SetPoint of 2 numbers, or declare 'task: \[pose\]'"):
        simulate(robot, ComputedTorque(robot), SetPoint(placement), 0.01, progress=False)


def test_pose_with_other_task_names_is_refused(tmp_path):
    path = _write(tmp_path, lambda d: d["end_effector"].update(task=["pose", "x"]))
    with pytest.raises(DescriptionError, match=r"the task 'pose' \(the full pose on SE\(3\)\) is given alone, as "
                       r"task: \[pose\]; got \['pose', 'x'\]"):
        load_robot(path)


@pytest.mark.parametrize(
    ("task", "message"),
    [
        (["x", "y", "z", "roll", "pitch", "yaw"], r"the task has the angles roll, pitch, yaw: rotations about two axes "
         r"do not commute, so the angles are not the integrals of their Jacobian rows; use task: \[pose\]"),
        (["x", "y", "z", "yaw"], r"task angle yaw is the angle about the world's z axis, but frame 'tool0' also turns "
         r"about x and y at the default configuration, so the angle is not the integral of its Jacobian row; use "
         r"task: \[pose\]"),
    ],
)
def test_task_angles_of_a_frame_that_turns_in_3d_are_refused(tmp_path, task, message):
    """The UR5's tool turns about every axis: its angles are no task coordinates, its pose is."""
    path = _write(tmp_path, lambda d: d["end_effector"].update(task=task))
    with pytest.raises(DescriptionError, match=message):
        load_robot(path)

"""The Stewart–Gough platform (robots/stewart) against closed forms written here.

* Inverse kinematics: a UPS leg's length is ``|p + R a_i − b_i|``, with the base and
  platform attachments ``b_i``, ``a_i`` on circles of the sidecar's radii at the
  design angles below and ``p`` the centre of the platform's joint plane.
* Inverse Jacobian: the leg rates are ``u_iᵀ v + ((c_i − x) × u_i)ᵀ ω`` for the
  task point's twist ``(v, ω)`` (world axes), with ``u_i`` the unit leg vector
  and ``c_i − x = R (a_i − h e_z)`` the attachment seen from the task point.
* IK → FK round trips on random poses within ±2 cm and ±5° of the default pose,
  and ``J_T`` against central differences on SE(3).
* The plant's accelerations against ``pin.constraintDynamics``; energy
  conservation of the passive platform under gravity.
* Backstepping from the default pose to the 2 cm and 5° set point.
* Pose references in the sidecar's scenarios; the refusal of the attachment radii
  as uncertain lengths, and what it proposes instead.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import ROBOTS_DIR, shipped_robot

import parallel_adaptive as pa
from parallel_adaptive import AdaptiveBackstepping, DescriptionError, LinearParametrization, simulate
from parallel_adaptive.description.scenarios import load_scenario
from parallel_adaptive.simulation.plant import ClosedLoopPlant

SIDECAR_PATH = ROBOTS_DIR / "stewart" / "stewart.yaml"
SIDECAR = yaml.safe_load(SIDECAR_PATH.read_text())
#: The design: b_i and a_i angles [deg] (robots/stewart/stewart.yaml's header).
BASE_ANGLES = (-15.0, 15.0, 105.0, 135.0, 225.0, 255.0)
PLATFORM_ANGLES = (-45.0, 45.0, 75.0, 165.0, 195.0, 285.0)
N_POSES = 12
ROUND_TRIP = 1e-10  # [m, rad]
FD_STEP = 1e-6  # [m] of leg length
FD_TOLERANCE = 1e-6  # relative
#: Backstepping gains: the paper's k1 = k2 = β1 = β2 = 1 leave 0.39 mm and 0.095 deg
#: after 10 s here (k2 = 1 N s/m barely damps a 3.3 kg platform).
GAINS = {"k1": 2.0, "k2": 20.0, "beta1": 0.1, "beta2": 1.0}


@pytest.fixture(scope="module")
def stewart():
    return shipped_robot("stewart")


def lengths_of(set_name: str = "actual") -> dict:
    return SIDECAR["parameter_sets"][set_name]["lengths"]


def circle(radius: float, degrees: float) -> np.ndarray:
    angle = math.radians(degrees)
    return np.array([radius * math.cos(angle), radius * math.sin(angle), 0.0])


def attachments(lengths: dict) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """b_i in the base frame and a_i in the platform frame (origin: the joint plane's centre)."""
    return ([circle(lengths["r_base"], angle) for angle in BASE_ANGLES],
            [circle(lengths["r_platform"], angle) for angle in PLATFORM_ANGLES])


def leg_vectors(lengths: dict, placement: pin.SE3) -> list[np.ndarray]:
    """p + R a_i − b_i for the task frame's placement (the task point is h_tool above p)."""
    R = placement.rotation
    p = placement.translation - R @ np.array([0.0, 0.0, lengths["h_tool"]])
    base, platform = attachments(lengths)
    return [p + R @ a - b for a, b in zip(platform, base, strict=True)]


def closed_form_ik(lengths: dict, placement: pin.SE3) -> np.ndarray:
    """The six leg lengths |p + R a_i − b_i| [m]."""
    return np.array([np.linalg.norm(leg) for leg in leg_vectors(lengths, placement)])


def inverse_jacobian(lengths: dict, placement: pin.SE3) -> np.ndarray:
    """J_T⁻¹ (6, 6): rows [u_iᵀ, (R (a_i − h e_z) × u_i)ᵀ] for the twist (v, ω) in world axes."""
    R = placement.rotation
    _, platform = attachments(lengths)
    rows = []
    for a, leg in zip(platform, leg_vectors(lengths, placement), strict=True):
        u = leg / np.linalg.norm(leg)
        arm = R @ (a - np.array([0.0, 0.0, lengths["h_tool"]]))
        rows.append(np.concatenate([u, np.cross(arm, u)]))
    return np.array(rows)


def random_poses(robot, count: int = N_POSES, seed: int = 11) -> list[pin.SE3]:
    """Placements within ±2 cm (each axis, |Δp| ≤ 2 cm) and 5° (about a random axis) of the default."""
    rng = np.random.default_rng(seed)
    home = robot.end_effector_placement(robot.default_configuration())
    poses = []
    for _ in range(count):
        shift = rng.standard_normal(3)
        shift *= rng.uniform(0.0, 0.02) / np.linalg.norm(shift)
        axis = rng.standard_normal(3)
        turn = pin.exp3(axis / np.linalg.norm(axis) * math.radians(rng.uniform(-5.0, 5.0)))
        poses.append(pin.SE3(turn @ home.rotation, home.translation + shift))
    return poses


def pose_error(a: pin.SE3, b: pin.SE3) -> tuple[float, float]:
    """(|p_a − p_b| [m], rotation angle of R_a R_bᵀ [rad])."""
    return (float(np.linalg.norm(a.translation - b.translation)),
            float(np.linalg.norm(pin.log3(a.rotation @ b.rotation.T))))


# -- the mechanism ---------------------------------------------------------------------------
def test_mobility_six_legs_and_no_idle_motion(stewart):
    """6 × 3 + 3 velocities, 15 closure rows, 6 actuators; a U at the base leaves no leg spin."""
    assert (stewart.nv, stewart.n_constraints, stewart.n_active) == (21, 15, 6)
    assert len(stewart.locked_coordinates) == 0
    assert stewart.task_dim == 6 and stewart.pose_task


def test_default_pose_is_level_at_the_home_height(stewart):
    """All six legs at the same length put the platform level above the base centre."""
    q = stewart.default_configuration()
    placement = stewart.end_effector_placement(q)
    np.testing.assert_allclose(placement.rotation, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(placement.translation[:2], 0.0, atol=1e-12)
    np.testing.assert_allclose(closed_form_ik(lengths_of(), placement), q[stewart.idx_q_active], atol=1e-12)


# -- kinematics against the closed forms --------------------------------------------------------
def test_inverse_kinematics_gives_the_closed_form_leg_lengths(stewart):
    guess = stewart.default_configuration()
    for target in random_poses(stewart):
        q = stewart.inverse_kinematics(target, guess)
        np.testing.assert_allclose(q[stewart.idx_q_active], closed_form_ik(lengths_of(), target), rtol=0, atol=1e-12)


def test_nominal_robot_follows_its_own_parameters(stewart):
    """The closed form with the nominal set's radii and tool height, on the nominal robot."""
    nominal = stewart.with_parameter_set("nominal")
    guess = nominal.default_configuration()
    for target in random_poses(nominal, 4):
        q = nominal.inverse_kinematics(target, guess)
        np.testing.assert_allclose(q[nominal.idx_q_active], closed_form_ik(lengths_of("nominal"), target), atol=1e-12)
        assert np.abs(q[nominal.idx_q_active] - closed_form_ik(lengths_of("actual"), target)).max() > 3e-4


def test_inverse_kinematics_forward_kinematics_round_trip(stewart):
    """IK → FK of the active coordinates lands on the target to 1e-10 (m and rad)."""
    guess = stewart.default_configuration()
    worst = 0.0
    for target in random_poses(stewart):
        q_ik = stewart.inverse_kinematics(target, guess)
        q_fk = stewart.forward_kinematics(q_ik[stewart.idx_q_active], guess)
        worst = max(worst, *pose_error(stewart.end_effector_placement(q_fk), target))
    assert worst <= ROUND_TRIP, f"round trip misses by {worst:.2e}"


def test_task_jacobian_inverts_the_leg_jacobian(stewart):
    guess = stewart.default_configuration()
    for target in random_poses(stewart):
        q = stewart.inverse_kinematics(target, guess)
        J = stewart.task_jacobian(q)
        J_inverse = inverse_jacobian(lengths_of(), target)
        np.testing.assert_allclose(J_inverse @ J, np.eye(6), rtol=0, atol=1e-10)


def test_task_jacobian_matches_finite_differences_on_se3(stewart):
    """Column i: (p(+h) − p(−h), log3(R(+h) R(−h)ᵀ)) / 2h along leg i, on assembled motions."""
    guess = stewart.default_configuration()
    for target in random_poses(stewart, 6):
        q = stewart.inverse_kinematics(target, guess)
        qa = q[stewart.idx_q_active]
        J = stewart.task_jacobian(q)
        fd = np.zeros_like(J)
        for i in range(6):
            step = np.zeros(6)
            step[i] = FD_STEP
            plus = stewart.end_effector_placement(stewart.forward_kinematics(qa + step, q))
            minus = stewart.end_effector_placement(stewart.forward_kinematics(qa - step, q))
            fd[:3, i] = plus.translation - minus.translation
            fd[3:, i] = pin.log3(plus.rotation @ minus.rotation.T)
        fd /= 2.0 * FD_STEP
        error = np.linalg.norm(fd - J) / np.linalg.norm(J)
        assert error <= FD_TOLERANCE, f"|J_T - finite differences| / |J_T| = {error:.2e}"


# -- dynamics ------------------------------------------------------------------------------------
def constraint_dynamics(robot, q, v, tau_active):
    """ddq of pin.constraintDynamics with the five point closures as 3-D contacts."""
    model = robot.model
    data = model.createData()
    models, datas = pin.StdVec_RigidConstraintModel(), pin.StdVec_RigidConstraintData()
    for name, attachment in ((f"leg{i}_piston", f"platform_attach{i}") for i in range(2, 7)):
        f1, f2 = model.frames[model.getFrameId(name)], model.frames[model.getFrameId(attachment)]
        constraint = pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, f1.parentJoint, f1.placement,
                                              f2.parentJoint, f2.placement, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        models.append(constraint)
        datas.append(constraint.createData())
    pin.initConstraintDynamics(model, data, models, datas)
    tau = np.zeros(model.nv)
    tau[robot.idx_v_active] = tau_active
    return pin.constraintDynamics(model, data, q, v, tau, models, datas, pin.ProximalSettings(1e-13, 1e-13, 1e-9, 50))


def test_plant_accelerations_match_constraint_dynamics(stewart):
    rng = np.random.default_rng(3)
    plant = ClosedLoopPlant(stewart)
    guess = stewart.default_configuration()
    for target in random_poses(stewart, 6):
        q = stewart.inverse_kinematics(target, guess)
        v_active = 0.3 * rng.standard_normal(6)
        tau = 20.0 * rng.standard_normal(6)  # [N], about the legs' share of the platform's weight
        a_active = plant.acceleration(q, v_active, tau)
        ddq = constraint_dynamics(stewart, q, stewart.velocity(q, v_active), tau)
        error = np.linalg.norm(a_active - ddq[stewart.idx_v_active]) / np.linalg.norm(a_active)
        assert error <= 1e-9, f"plant {a_active} vs constraintDynamics {ddq[stewart.idx_v_active]}"


def test_passive_platform_conserves_energy(stewart):
    """No actuator force, gravity on: thrown up and turning, the platform rises and falls back.

    The drift of the total energy is measured against the largest kinetic energy of
    the run (independent of the potential's datum), which the exchange with the
    potential energy makes non-trivial.
    """
    q0 = stewart.default_configuration()
    twist = np.array([0.05, -0.03, 0.6, 0.3, -0.2, 0.4])  # (v [m/s], ω [rad/s]), world axes
    v_active0 = np.linalg.solve(stewart.task_jacobian(q0), twist)
    result = simulate(stewart, lambda t, q, v: np.zeros(6), duration=0.25, dt=1e-3, q0=q0, v_active0=v_active0,
                      record_energy=True, progress=False)
    assert result.status == "completed", result.message
    data = stewart.model.createData()
    kinetic = np.array([pin.computeKineticEnergy(stewart.model, data, q, v) for q, v in zip(result.q, result.v,
                                                                                               strict=True)])
    drift = np.abs(result.energy - result.energy[0]).max()
    assert drift <= 1e-8 * kinetic.max(), f"energy drift {drift:.3e} J vs max kinetic {kinetic.max():.3e} J"
    assert np.ptp(kinetic) > 0.5 * kinetic.max()  # energy flows between kinetic and potential
    worst = max(float(np.abs(stewart.constraint_residual(q)).max()) for q in result.q)
    assert worst <= 1e-10


# -- control -------------------------------------------------------------------------------------
# raw gains, within a factor 4 of the sampled loop's limit on some robots: the run converges, and the
# warning that says so is tested in test_gains.py
@pytest.mark.filterwarnings("ignore::parallel_adaptive.SamplingWarning")
def test_backstepping_reaches_the_pose_set_point(stewart):
    """From the default pose to 2 cm and 5° away: within 0.1 mm and 0.01° after 10 s.

    The controller knows the nominal set (every mass about 10 % off, radii 1-2 %
    off) and adapts the masses, the inertias and the tool height h_tool.
    """
    scenario = load_scenario(stewart, "pose_setpoint")
    q0 = scenario.initial_configuration(stewart)
    start = pose_error(stewart.end_effector_placement(q0), scenario.reference.target)
    assert start[0] == pytest.approx(0.02, abs=1e-4) and math.degrees(start[1]) == pytest.approx(5.0, abs=1e-2)
    nominal = scenario.nominal_robot(stewart)
    parametrization = LinearParametrization(nominal, scenario.adaptation.uncertain)
    assert parametrization.kinematic_parameter_names == ["h_tool"]
    result = simulate(stewart, AdaptiveBackstepping(parametrization, **GAINS), scenario.reference, 10.0, q0=q0,
                      progress=False)
    assert result.completed, result.message
    position, rotation = pose_error(stewart.end_effector_placement(result.q[-1]), scenario.reference.target)
    assert position <= 1e-4, f"position error {position * 1e3:.4f} mm"
    assert math.degrees(rotation) <= 0.01, f"rotation error {math.degrees(rotation):.5f} deg"


def test_attachment_radii_are_refused_with_what_would_work():
    """r_platform moves the leg Jacobian's inverse affinely, so J_T and the dynamics rationally."""
    nominal = pa.load_robot("stewart", "nominal")
    with pytest.raises(pa.ParametrizationError) as caught:
        LinearParametrization(nominal, ["r_platform"])
    message = str(caught.value)
    assert "r_platform" in message.split(";")[0] and "polynomial" in message
    assert "pass both checks alone: r_base (J_T does not depend on it" in message
    assert "h_tool" in message and "uncertain=[]" in message


# -- pose references in scenarios -------------------------------------------------------------------
def test_pose_circle_scenario_starts_on_its_reference(stewart):
    scenario = load_scenario(stewart, "pose_circle")
    reference = scenario.reference
    assert isinstance(reference, pa.PoseCircle) and reference.dim == 6
    np.testing.assert_allclose(reference.angular_velocity, [0.0, 0.02, 0.03])
    q0 = scenario.initial_configuration(stewart)
    assert max(pose_error(stewart.end_effector_placement(q0), reference.evaluate(0.0).position)) <= 1e-12
    later = reference.evaluate(10.0).position  # turned by |Ω| t about Ω
    assert pose_error(later, reference.start)[1] == pytest.approx(10.0 * math.hypot(0.02, 0.03), rel=1e-12)


def scenario_robot(tmp_path, reference, robot: str = "stewart"):
    """The shipped robot's sidecar, in tmp_path with the URDFs, with one scenario of the given reference."""
    source = ROBOTS_DIR / robot
    for urdf in source.glob("*.urdf"):
        (tmp_path / urdf.name).write_text(urdf.read_text())
    content = yaml.safe_load((source / f"{robot}.yaml").read_text())
    start = "reference"
    content["scenarios"] = {"only": {"reference": reference, "start": start, "duration": 1.0}}
    path = tmp_path / f"{robot}.yaml"
    path.write_text(yaml.safe_dump(content))
    return path


def test_setpoint_placement_from_the_sidecar(tmp_path):
    path = scenario_robot(tmp_path, {"type": "setpoint", "xyz": [0.01, 0.0, 0.55], "rpy": ["5 deg", 0.0, 0.1]})
    robot = pa.load_robot(path)
    target = load_scenario(robot).reference.target
    np.testing.assert_allclose(target.translation, [0.01, 0.0, 0.55])
    expected = pin.utils.rotate("z", 0.1) @ pin.utils.rotate("y", 0.0) @ pin.utils.rotate("x", math.radians(5.0))
    np.testing.assert_allclose(target.rotation, expected, atol=1e-15)


@pytest.mark.parametrize(
    "reference, message",
    [
        ({"type": "setpoint", "x": [0, 0, 0.55, 0, 0, 0], "xyz": [0, 0, 0.55]},
         r"gives x \(task coordinates\) or xyz and rpy \(a placement, for a pose task\), not both"),
        ({"type": "setpoint", "rpy": [0, 0, 0]}, r"a setpoint reference needs 'x' \(task coordinates\), or 'xyz'"),
        ({"type": "setpoint", "xyz": [0, 0, 0.55], "rpy": [0, 0]}, r"rpy is a list of 3 angles"),
        ({"type": "setpoint", "xyz": [0, 0, 0.55], "rpy": [0, "5 grad", 0]}, r"rpy\[1\]': expected a finite angle"),
        ({"type": "setpoint", "xyz": [0, 0.55]}, r"xyz': expected a list of 3 numbers"),
        ({"type": "setpoint", "xyz": [0, 0, 0.55], "angles": [0, 0, 0]}, r"unknown key"),
        ({"type": "pose_circle", "xyz": [0, 0, 0.55]}, r"a pose_circle reference needs 'radius'"),
        ({"type": "pose_circle", "xyz": [0, 0, 0.55], "radius": -0.1}, r"radius must be a non-negative number"),
        ({"type": "pose_circle", "xyz": [0, 0, 0.55], "radius": 0.02, "plane": "xx"}, r"plane must be one of"),
        ({"type": "pose_circle", "xyz": [0, 0, 0.55], "radius": 0.02, "angular_velocity": [0, 1]},
         r"angular_velocity': expected a list of 3 numbers"),
        ({"type": "square", "xyz": [0, 0, 0.55]}, r"reference type must be one of setpoint, circle, pose_circle"),
    ],
)
def test_bad_pose_references_are_refused_when_the_sidecar_is_read(tmp_path, reference, message):
    with pytest.raises(DescriptionError, match=message):
        pa.load_robot(scenario_robot(tmp_path, reference))


def test_task_coordinates_on_a_pose_task_are_refused(tmp_path):
    robot = pa.load_robot(scenario_robot(tmp_path, {"type": "setpoint", "x": [0, 0, 0.55, 0, 0, 0]}))
    with pytest.raises(DescriptionError, match=r"the reference is task coordinates, but the task of 'stewart' is "
                                               r"the full pose; give a placement: \{type: setpoint, xyz"):
        load_scenario(robot)


def test_a_placement_on_a_coordinate_task_is_refused(tmp_path):
    robot = pa.load_robot(scenario_robot(tmp_path, {"type": "setpoint", "xyz": [0.1, 0.28, 0.0]}, "five_bar"))
    with pytest.raises(DescriptionError, match=r"the reference is a placement, but the task of 'five_bar' is not a "
                                               r"pose; give task coordinates \(x, y\)"):
        load_scenario(robot)

"""Mechanisms beyond the shipped robots: joint conversions, idle spins, loops onto an ancestor.

The robots are written here (tests/urdf_builder.py) with the constructs of
example-parallel-robots: ``<limit>`` tags without bounds, ``joint_name``/``joint_type``
conversions (SPHERICAL, UJOINT, FIXED), 6d welds of frames that revolute joints carry,
a loop closed onto an ancestor body, and idle spins. The oracles are closed forms of
the geometry (scipy's root finder on the loop equation), a second cut of the same
loop, and the conservation of energy.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import yaml
from scipy.optimize import brentq
from urdf_builder import CRANK, ROCKER, ROD, D, H, ancestor_four_bar, rssr, welded_five_bar

import parallel_adaptive as pa
from parallel_adaptive import DescriptionError, MobilityError, NameNotFoundError
from parallel_adaptive.simulation import ClosedLoopPlant


def write(folder, urdf_text: str, sidecar: dict, name: str = "robot"):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.urdf").write_text(urdf_text)
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(sidecar, sort_keys=False))
    return path


def rssr_sidecar(conversions: dict | None = None) -> dict:
    return {
        "urdf": "robot.urdf",
        "joints": {"ball": "spherical", "mount": "fixed"} if conversions is None else conversions,
        "actuated": ["crank"],
        "closures": [{"name": "rod", "frames": ["rod_end", "rocker_end"], "type": "point"}],
        "end_effector": {"frame": "rocker_end", "task": ["x"]},
        "initial_guess": {"crank": 0.3, "rocker": 0.9},
    }


def rocker_angle(theta: float) -> float:
    """The rocker angle of the RSSR at crank angle θ: |crank tip − rocker tip| = ROD, by root finding."""
    crank_tip = np.array([CRANK * math.cos(theta), CRANK * math.sin(theta), 0.0])

    def gap(phi: float) -> float:  # rotation about y: (R cos φ, 0, −R sin φ)
        tip = np.array([D + ROCKER * math.cos(phi), 0.0, H - ROCKER * math.sin(phi)])
        return float(np.linalg.norm(crank_tip - tip) - ROD)

    return brentq(gap, 0.0, math.pi / 2, xtol=1e-15)


@pytest.fixture(scope="module")
def rssr_robot(tmp_path_factory):
    return pa.load_robot(write(tmp_path_factory.mktemp("rssr"), rssr(), rssr_sidecar()))


# -- conversions ------------------------------------------------------------------------
def test_spherical_conversion_and_its_idle_spin(rssr_robot):
    robot = rssr_robot
    ball = robot.model.joints[robot.model.getJointId("ball")]
    assert (ball.nq, ball.nv) == (4, 3)  # a quaternion
    assert not robot.model.existJointName("mount")  # fixed: locked at its neutral value
    assert robot.locked_coordinates and robot.locked_coordinates[0].startswith("ball[")
    assert len(robot.locked_coordinates) == 1  # the rod's spin about its own axis


@pytest.mark.parametrize("theta", [0.0, 0.3, 0.6, -0.4])
def test_rssr_forward_kinematics_against_the_loop_equation(rssr_robot, theta):
    q = rssr_robot.forward_kinematics([theta])
    phi = q[rssr_robot.model.joints[rssr_robot.model.getJointId("rocker")].idx_q]
    assert phi == pytest.approx(rocker_angle(theta), abs=1e-10)
    assert np.linalg.norm(q[rssr_robot.model.joints[rssr_robot.model.getJointId("ball")].idx_q:][:4]) == \
        pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("theta", [0.1, 0.5])
def test_rssr_task_jacobian_against_the_loop_equation(rssr_robot, theta):
    """x = D + R cos φ(θ): dx/dθ by central differences of the root-found φ."""
    q = rssr_robot.forward_kinematics([theta])
    h = 1e-6
    x = [D + ROCKER * math.cos(rocker_angle(theta + s * h)) for s in (1, -1)]
    assert rssr_robot.task_jacobian(q)[0, 0] == pytest.approx((x[0] - x[1]) / (2 * h), rel=1e-7)


def test_universal_conversion_has_no_idle_motion(tmp_path):
    """A universal joint is two revolutes (about z, then y): exact kinematics and their rates."""
    path = write(tmp_path, rssr(), rssr_sidecar({"ball": "universal_zy", "mount": "fixed"}))
    robot = pa.load_robot(path)
    model = robot.model
    assert [model.joints[model.getJointId(n)].shortname() for n in ("ball", "ball_y")] == ["JointModelRZ",
                                                                                          "JointModelRY"]
    assert model.frames[model.getFrameId("rod", pin.FrameType.BODY)].parentJoint == model.getJointId("ball_y")
    assert robot.locked_coordinates == []
    q = robot.forward_kinematics([0.4])
    assert q[model.joints[model.getJointId("rocker")].idx_q] == pytest.approx(rocker_angle(0.4), abs=1e-10)
    # J̇_T v_a against central differences of J_T along the motion, J_T from the loop equation
    h, rate = 1e-4, 0.7
    x = [D + ROCKER * math.cos(rocker_angle(0.4 + s * h * rate + t)) for s in (1, -1) for t in (h, -h)]
    slope = [(x[0] - x[1]) / (2 * h), (x[2] - x[3]) / (2 * h)]  # dx/dθ at θ ± h·rate
    assert robot.task_jacobian_time_variation(q, [rate])[0] == pytest.approx((slope[0] - slope[1]) / (2 * h) * rate,
                                                                             rel=1e-4)


def test_gepetto_conversion_keys(tmp_path):
    """joint_name/joint_type with SPHERICAL, FIXED and UJOINT_<ab>, and closed_loop/type/name_mot."""
    sidecar = {"closed_loop": [["rod_end", "rocker_end"]], "type": ["3d"], "name_mot": ["crank"],
               "joint_name": ["ball", "mount"], "joint_type": ["SPHERICAL", "FIXED"]}
    robot = pa.load_robot(write(tmp_path / "a", rssr(), sidecar))
    assert robot.model.joints[robot.model.getJointId("ball")].nq == 4
    assert len(robot.locked_coordinates) == 1
    sidecar["joint_type"] = ["UJOINT_ZY", "FIXED"]
    robot = pa.load_robot(write(tmp_path / "b", rssr(), sidecar))
    assert robot.model.existJointName("ball_y") and robot.model.joints[robot.model.getJointId("ball")].nv == 1
    assert robot.locked_coordinates == []


def test_a_gepetto_conversion_of_a_missing_joint_is_skipped_with_a_warning(tmp_path):
    sidecar = {"closed_loop": [["rod_end", "rocker_end"]], "type": ["3d"], "name_mot": ["crank"],
               "joint_name": ["ball", "mount", "bal"], "joint_type": ["SPHERICAL", "FIXED", "SPHERICAL"]}
    with pytest.warns(UserWarning, match=r'joint_name lists "bal", which is not a moving joint of the URDF \(did you '
                      r"mean 'ball'\?\); it is skipped"):
        pa.load_robot(write(tmp_path, rssr(), sidecar))


@pytest.mark.parametrize(
    ("conversions", "error", "message"),
    [
        ({"ball": "ball"}, DescriptionError, r"key 'joints.ball': unknown joint type 'ball'; types are: spherical, "
         r"spherical_zyx, universal, fixed, translation, planar, free_flyer"),
        ({"ball": "universal"}, DescriptionError, r"key 'joints.ball': a universal joint needs its axes"),
        ({"ball": "universal_xx"}, DescriptionError, r"key 'joints.ball.axes': a universal joint's axes are two "
         r"different axis names such as xy or zx, got 'xx'"),
        ({"ball": {"type": "spherical", "axes": "xy"}}, DescriptionError, r"axes are given for universal joints "
         r"only, not spherical"),
        ({"bal": "spherical"}, NameNotFoundError, r'Joint "bal" is not in robot.yaml, joints; joints are: .*ball'),
        ({"rod_end_joint": "spherical"}, DescriptionError, r'joint "rod_end_joint" is a fixed joint of the URDF; '
         r"only moving joints can be converted"),
    ],
)
def test_bad_conversions(tmp_path, conversions, error, message):
    with pytest.raises(error, match=message):
        pa.load_robot(write(tmp_path, rssr(), rssr_sidecar(conversions)))


def test_a_free_motion_is_a_mobility_error_naming_its_joints(tmp_path):
    """Without the mount locked, the rocker's plane turns about z: a motion that needs an actuator."""
    with pytest.raises(MobilityError, match=r"list exactly 2 actuated joint\(s\) or change the closures: with the "
                       r"actuators still, 1 motion\(s\) remain free, moving joints .*mount.*; actuate 1 of them "
                       r"\(1 idle motion\(s\)") as info:
        pa.load_robot(write(tmp_path, rssr(), rssr_sidecar({"ball": "spherical"})))
    assert info.value.idle == 1 and "mount" in info.value.free_joints


def test_a_dangling_passive_joint_is_refused(tmp_path):
    """A pendulum in no loop moves no other joint: it would pass for idle, but it swings."""
    with pytest.raises(DescriptionError, match=r"key 'actuated': passive joint\(s\) pendulum carry no closure frame "
                       r"and no end-effector, so nothing determines them; actuate them, lock them \(joints: "
                       r"\{pendulum: fixed\}\) or close a loop through them"):
        pa.load_robot(write(tmp_path, rssr(pendulum=True), rssr_sidecar()))


# -- the passive RSSR: energy is conserved with the idle spin locked -------------------------
def test_passive_rssr_conserves_energy(rssr_robot):
    assert ClosedLoopPlant(rssr_robot).projected  # the thin rod's spin carries nothing
    result = pa.simulate(rssr_robot, lambda t, q, v: np.zeros(1), duration=1.0, dt=1e-3, q_active0=[0.3],
                         record_energy=True, progress=False)
    drift = np.max(np.abs(result.energy - result.energy[0]))
    swing = np.ptp(result.q[:, rssr_robot.idx_q_active[0]])
    assert swing > 0.1  # it moved
    assert drift < 1e-6 * max(1.0, abs(result.energy[0]))
    assert np.max(np.abs(rssr_robot.constraint_residual(result.q[-1]))) < 1e-10


# -- welds of revolute-carried frames (the example-parallel-robots five-bar) --------------
def test_welded_five_bar_in_the_gepetto_convention(tmp_path):
    sidecar = {"closed_loop": [["closedloop1_A", "closedloop1_B"]], "type": ["6d"], "name_mot": ["mot1", "mot2"]}
    robot = pa.load_robot(write(tmp_path, welded_five_bar(), sidecar))
    assert len(robot.locked_coordinates) == 1  # the welded pair turning together
    assert robot.locked_coordinates[0] in ("closedloop1_A", "closedloop1_B")
    q0 = robot.default_configuration()
    q = robot.forward_kinematics(q0[robot.idx_q_active] + [0.05, -0.05], q0)
    assert np.max(np.abs(robot.constraint_residual(q))) < 1e-12
    # gravity in the mechanism's plane, so that it swings (and away from its singular poses)
    swinging = robot.with_gravity([0.0, 9.81, 0.0])
    result = pa.simulate(swinging, lambda t, q, v: np.zeros(2), duration=0.3, dt=1e-3, q0=q0, record_energy=True,
                         progress=False)
    assert result.status == "completed"
    assert np.ptp(result.q[:, robot.idx_q_active[0]]) > 0.5  # it moved
    assert np.max(np.abs(robot.constraint_residual(result.q[-1]))) < 1e-10
    # the lock is an ideal constraint: the plant must hold it (the tree's constraintDynamics alone
    # would let the welded pair spin, and the projection then drains energy: 1e-4 J here); the
    # pair's turning carries inertia, so the plant takes the reduced step
    assert not ClosedLoopPlant(swinging).projected
    assert np.max(np.abs(result.energy - result.energy[0])) < 1e-8 * abs(result.energy[0])


# -- a loop closed onto an ancestor body --------------------------------------------------------
def four_bar(tmp_path, cut: str, guess: dict):
    sidecar = {
        "urdf": "robot.urdf",
        "actuated": ["swing", "crank"],
        "closures": [{"name": "loop", "frames": ["loop_a", "loop_b"], "type": "planar_point", "plane": "xy"}],
        "end_effector": {"frame": "tool", "task": ["x", "y"]},
        "initial_guess": guess,
    }
    return pa.load_robot(write(tmp_path / cut, ancestor_four_bar(cut), sidecar))


def test_a_loop_closed_onto_an_ancestor_matches_another_cut(tmp_path):
    branches = four_bar(tmp_path, "branches", {"swing": 0.2, "crank": 1.6, "coupler": -2.0, "rocker": 1.2})
    # the same assembly mode, described by the other cut: the rocker angle relative to the coupler
    q_b = branches.default_configuration()
    pin.framesForwardKinematics(branches.model, branches.data, q_b)
    oMf = branches.data.oMf
    coupler = oMf[branches.model.getFrameId("coupler_link")].rotation
    pivot = oMf[branches.model.getFrameId("rocker_link")].translation
    tip = oMf[branches.model.getFrameId("loop_a")].translation
    direction = coupler.T @ (pivot - tip)
    joints = branches.model.joints
    names = {n: float(q_b[joints[branches.model.getJointId(n)].idx_q]) for n in ("swing", "crank", "coupler")}
    ancestor = four_bar(tmp_path, "ancestor", {**names, "rocker": float(math.atan2(direction[1], direction[0]))})
    for q_active in ([0.2, 1.6], [0.5, 1.4], [-0.3, 1.9]):
        qb = branches.forward_kinematics(q_active)
        qa = ancestor.forward_kinematics(q_active)
        np.testing.assert_allclose(ancestor.end_effector(qa), branches.end_effector(qb), atol=1e-12)
        np.testing.assert_allclose(ancestor.task_jacobian(qa), branches.task_jacobian(qb), atol=1e-12)


def test_coupled_actuators_are_named(tmp_path):
    """The crank and the rocker of a four-bar cannot both be driven."""
    sidecar = rssr_sidecar()
    sidecar["actuated"] = ["crank", "rocker"]
    sidecar["end_effector"]["task"] = ["x", "z"]
    with pytest.raises(MobilityError, match=r"mobility 2 \(nv = 5 minus constraint rank 3\) but 2 actuated joint\(s\); "
                       r"list exactly 1 actuated joint\(s\) or change the closures: the closures couple the actuated "
                       r"joints crank, rocker, which cannot all move independently") as info:
        pa.load_robot(write(tmp_path, rssr(), sidecar))
    assert info.value.coupled == ("crank", "rocker")
    # the advice, followed, gives a redundantly actuated robot of one degree of freedom
    assert len(info.value.redundant) == 1 and f"redundant: [{info.value.redundant[0]}]" in str(info.value)
    sidecar["redundant"] = list(info.value.redundant)
    robot = pa.load_robot(write(tmp_path, rssr(), sidecar))
    assert robot.redundant_joints == info.value.redundant and robot.n_active == 1 and robot.n_actuators == 2


def test_a_dangling_joint_of_a_gepetto_sidecar_is_locked_with_a_warning(tmp_path):
    sidecar = {"closed_loop": [["rod_end", "rocker_end"]], "type": ["3d"], "name_mot": ["crank"],
               "joint_name": ["ball", "mount"], "joint_type": ["SPHERICAL", "FIXED"]}
    with pytest.warns(UserWarning, match=r"passive joint\(s\) pendulum carry no closure frame and no end-effector, so "
                      r"nothing determines them; they are locked at their initial values"):
        robot = pa.load_robot(write(tmp_path, rssr(pendulum=True), sidecar))
    assert "pendulum" in robot.locked_coordinates and len(robot.locked_coordinates) == 2  # and the rod's spin


def test_loops_that_cannot_close_name_the_worst_closure():
    """Five-bar legs of 2 cm each on a 21 cm base cannot meet, whatever the actuation."""
    five_bar = pa.load_robot("five_bar")
    with pytest.raises(pa.ConvergenceError, match=r"^the loops of 'five_bar' do not close near its initial guess, "
                       r"whatever the actuation: .* the least-squares fit leaves a closure residual of 0\.1[67]\d*, "
                       r"the largest at closure 'C' \(C = C_right, planar_point: 0\.1[67]\d*\)"):
        five_bar.with_parameters(l11=0.01, l12=0.01, l21=0.01, l22=0.01)

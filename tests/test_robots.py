"""The shipped robots against closed forms derived here, by hand.

* five-bar: loop closure and task Jacobian from the absolute link angles and the
  sidecar's lengths, assembly mode, parameter sets and ``with_parameters``;
* double pendulum: the serial degenerate case (no closure, P = I).
"""

from __future__ import annotations

import example_robot_data
import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import ROBOT_NAMES, ROBOTS_DIR, assembled_configurations, shipped_robot

from parallel_adaptive import DescriptionError, InvalidInputError, load_robot

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
FIVE_BAR_SIDECAR = yaml.safe_load((ROBOTS_DIR / "five_bar" / "five_bar.yaml").read_text())


def sidecar_set(name: str) -> dict:
    return FIVE_BAR_SIDECAR["parameter_sets"][name]


def u(theta: float) -> np.ndarray:
    """Unit vector at angle theta from +x."""
    return np.array([np.cos(theta), np.sin(theta)])


def du(theta: float) -> np.ndarray:
    """d u / d theta."""
    return np.array([-np.sin(theta), np.cos(theta)])


def cross2(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def five_bar_angles(robot, q: np.ndarray) -> tuple[float, float, float, float]:
    """Absolute angles from +x of links AB, BC, CD (from D to C) and ED."""
    model = robot.model
    assert [model.names[j] for j in range(1, model.njoints)] == ["A", "B", "E", "D"]
    qA, qB, qE, qD = q
    return qA, qA + qB, qE + qD, qE


def five_bar_points(lengths: dict, q: np.ndarray) -> dict[str, np.ndarray]:
    """Joint positions in the x-y plane, through leg 1 (C) and leg 2 (C_right)."""
    qA, qB, qE, qD = q
    theta1, theta2, theta3, theta4 = qA, qA + qB, qE + qD, qE
    A = np.zeros(2)
    E = np.array([2.0 * lengths["l0"], 0.0])
    B = A + lengths["l11"] * u(theta1)
    D = E + lengths["l21"] * u(theta4)
    return {
        "A": A,
        "B": B,
        "C": B + lengths["l12"] * u(theta2),
        "C_right": D + lengths["l22"] * u(theta3),
        "D": D,
        "E": E,
    }


def five_bar_task_jacobian(lengths: dict, q: np.ndarray) -> np.ndarray:
    """∂C/∂(θ1, θ4) from the loop equation, with no use of the library's P.

    C = A + l11 u(θ1) + l12 u(θ2) = E + l21 u(θ4) + l22 u(θ3). Differentiating,
    ``l12 u'(θ2) θ̇2 - l22 u'(θ3) θ̇3 = l21 u'(θ4) θ̇4 - l11 u'(θ1) θ̇1``, a 2×2 system
    for the passive absolute rates; then ``Ċ = l11 u'(θ1) θ̇1 + l12 u'(θ2) θ̇2``.
    The active coordinates are θ1 = q_A and θ4 = q_E.
    """
    qA, qB, qE, qD = q
    theta1, theta2, theta3, theta4 = qA, qA + qB, qE + qD, qE
    l11, l12, l21, l22 = (lengths[k] for k in ("l11", "l12", "l21", "l22"))
    M = np.column_stack([l12 * du(theta2), -l22 * du(theta3)])
    N = np.column_stack([-l11 * du(theta1), l21 * du(theta4)])
    passive_rates = np.linalg.solve(M, N)  # rows: θ̇2, θ̇3 per unit (θ̇1, θ̇4)
    return np.column_stack([l11 * du(theta1), np.zeros(2)]) + np.outer(l12 * du(theta2), passive_rates[0])


# -- five-bar -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def five_bar():
    return shipped_robot("five_bar")


def test_five_bar_loop_closes_in_closed_form(five_bar):
    lengths = sidecar_set("actual")["lengths"]
    for q in assembled_configurations(five_bar):
        points = five_bar_points(lengths, q)
        np.testing.assert_allclose(points["C"], points["C_right"], atol=1e-12)
        np.testing.assert_allclose(five_bar.end_effector(q), points["C"], atol=1e-12)


def test_five_bar_task_jacobian_matches_closed_form(five_bar):
    lengths = sidecar_set("actual")["lengths"]
    for q in assembled_configurations(five_bar):
        np.testing.assert_allclose(five_bar.task_jacobian(q), five_bar_task_jacobian(lengths, q), rtol=0, atol=1e-12)


def test_five_bar_closed_form_agrees_with_point_velocities(five_bar):
    """The same J_T from rigid-body velocities: Ċ = θ̇1 k×(B−A) + θ̇2 k×(C−B) = θ̇4 k×(D−E) + θ̇3 k×(C−D)."""
    lengths = sidecar_set("actual")["lengths"]
    k_cross = np.array([[0.0, -1.0], [1.0, 0.0]])
    for q in assembled_configurations(five_bar)[:3]:
        p = five_bar_points(lengths, q)
        M = np.column_stack([k_cross @ (p["C"] - p["B"]), -k_cross @ (p["C"] - p["D"])])
        N = np.column_stack([-k_cross @ (p["B"] - p["A"]), k_cross @ (p["D"] - p["E"])])
        rates = np.linalg.solve(M, N)
        J = np.column_stack([k_cross @ (p["B"] - p["A"]), np.zeros(2)]) + np.outer(
            k_cross @ (p["C"] - p["B"]), rates[0]
        )
        np.testing.assert_allclose(J, five_bar_task_jacobian(lengths, q), atol=1e-12)


def test_five_bar_default_configuration_has_both_elbows_outward(five_bar):
    """B lies left of the line A→C and D right of the line E→C (the sidecar's assembly mode)."""
    model, data = five_bar.model, five_bar.model.createData()
    for q in [five_bar.default_configuration(), *assembled_configurations(five_bar)]:
        pin.framesForwardKinematics(model, data, q)
        point = {name: data.oMi[model.getJointId(name)].translation[:2] for name in ("A", "B", "D", "E")}
        point["C"] = data.oMf[model.getFrameId("C")].translation[:2]
        assert cross2(point["C"] - point["A"], point["B"] - point["A"]) > 0.0
        assert cross2(point["C"] - point["E"], point["D"] - point["E"]) < 0.0


def test_five_bar_default_configuration_follows_the_initial_guess(five_bar):
    q = five_bar.default_configuration()
    np.testing.assert_allclose(q[five_bar.idx_q_active], np.radians([100.0, 60.0]), atol=1e-15)


def rod_check(inertia: pin.Inertia, mass: float, length: float) -> None:
    """A uniform rod along +x from the joint: com at l/2, m l²/12 about y and z."""
    assert inertia.mass == pytest.approx(mass, rel=1e-14)
    np.testing.assert_allclose(inertia.lever, [length / 2.0, 0.0, 0.0], atol=1e-15)
    rod = mass * length**2 / 12.0
    np.testing.assert_allclose(inertia.inertia, np.diag([0.0, rod, rod]), atol=1e-15)


def joint_offset(robot, joint: str) -> np.ndarray:
    return robot.model.jointPlacements[robot.model.getJointId(joint)].translation


def frame_offset(robot, frame: str) -> np.ndarray:
    return robot.model.frames[robot.model.getFrameId(frame)].placement.translation


@pytest.mark.parametrize("set_name", ["actual", "nominal"])
def test_five_bar_parameter_sets_load_as_written(set_name):
    robot = load_robot("five_bar", set_name)
    values = sidecar_set(set_name)
    lengths, masses = values["lengths"], values["masses"]
    assert robot.parameter_set == set_name
    assert robot.parameters == lengths
    assert robot.masses == masses
    np.testing.assert_allclose(joint_offset(robot, "B"), [lengths["l11"], 0, 0], atol=1e-15)
    np.testing.assert_allclose(joint_offset(robot, "E"), [2.0 * lengths["l0"], 0, 0], atol=1e-15)
    np.testing.assert_allclose(joint_offset(robot, "D"), [lengths["l21"], 0, 0], atol=1e-15)
    np.testing.assert_allclose(frame_offset(robot, "C"), [lengths["l12"], 0, 0], atol=1e-15)
    np.testing.assert_allclose(frame_offset(robot, "C_right"), [lengths["l22"], 0, 0], atol=1e-15)
    for link, joint, length in (("AB", "A", "l11"), ("BC", "B", "l12"), ("DE", "E", "l21"), ("CD", "D", "l22")):
        rod_check(robot.model.inertias[robot.model.getJointId(joint)], masses[link], lengths[length])
    q = robot.default_configuration()
    points = five_bar_points(lengths, q)
    np.testing.assert_allclose(robot.end_effector(q), points["C"], atol=1e-12)
    np.testing.assert_allclose(points["C"], points["C_right"], atol=1e-12)


def test_with_parameters_moves_joint_and_rebuilds_rod_inertia(five_bar):
    mass = sidecar_set("actual")["masses"]["AB"]
    changed = five_bar.with_parameters(l11=0.25)
    assert changed.parameters["l11"] == 0.25
    assert changed.parameter_set == "custom"
    np.testing.assert_allclose(joint_offset(changed, "B"), [0.25, 0.0, 0.0], atol=1e-15)
    rod_check(changed.model.inertias[changed.model.getJointId("A")], mass, 0.25)
    # the original is untouched
    np.testing.assert_allclose(joint_offset(five_bar, "B"), [0.18, 0.0, 0.0], atol=1e-15)
    rod_check(five_bar.model.inertias[five_bar.model.getJointId("A")], mass, 0.18)
    # and the kinematics follow the new length
    lengths = dict(sidecar_set("actual")["lengths"], l11=0.25)
    q = changed.default_configuration()
    points = five_bar_points(lengths, q)
    np.testing.assert_allclose(points["C"], points["C_right"], atol=1e-12)
    np.testing.assert_allclose(changed.task_jacobian(q), five_bar_task_jacobian(lengths, q), atol=1e-12)


def test_with_parameters_distal_length_moves_the_closure_frame(five_bar):
    mass = sidecar_set("actual")["masses"]["BC"]
    changed = five_bar.with_parameters(lengths={"l12": 0.22})
    np.testing.assert_allclose(frame_offset(changed, "C"), [0.22, 0.0, 0.0], atol=1e-15)
    rod_check(changed.model.inertias[changed.model.getJointId("B")], mass, 0.22)


def test_with_parameters_scaled_binding(five_bar):
    """l0 binds joint E with scale 2: |AE| = 2 l0."""
    changed = five_bar.with_parameters(l0=0.12)
    np.testing.assert_allclose(joint_offset(changed, "E"), [0.24, 0.0, 0.0], atol=1e-15)


def test_with_parameters_changes_a_mass(five_bar):
    changed = five_bar.with_parameters(AB=0.3, masses={"CD": 0.25})
    assert changed.masses["AB"] == 0.3 and changed.masses["CD"] == 0.25
    rod_check(changed.model.inertias[changed.model.getJointId("A")], 0.3, 0.18)
    rod_check(changed.model.inertias[changed.model.getJointId("D")], 0.25, 0.20)
    rod_check(five_bar.model.inertias[five_bar.model.getJointId("A")], 0.21, 0.18)


# -- double pendulum ---------------------------------------------------------------
@pytest.fixture(scope="module")
def pendulum():
    return shipped_robot("double_pendulum")


def test_double_pendulum_is_serial(pendulum):
    assert pendulum.n_constraints == 0 and pendulum.closures == ()
    assert pendulum.passive_joints == ()
    rng = np.random.default_rng(6)
    for q in assembled_configurations(pendulum):
        assert np.array_equal(pendulum.dependency_matrix(q), np.eye(2))
        assert np.array_equal(
            pendulum.dependency_matrix_time_variation(q, rng.standard_normal(2), rng.standard_normal(2)), np.zeros(2)
        )
        assert np.array_equal(pendulum.forward_kinematics(q, q), q)


def test_double_pendulum_task_jacobian_is_the_frame_jacobian(pendulum):
    """J_T = rows (y, z) of the tip's LOCAL_WORLD_ALIGNED Jacobian, on the example-robot-data model
    with the tip frame added here (link2, offset (-0.005, 0, 0.2))."""
    model = example_robot_data.load("double_pendulum").model
    link2 = model.frames[model.getFrameId("link2")]
    tip = model.addFrame(
        pin.Frame(
            "tip_here",
            link2.parentJoint,
            model.getFrameId("link2"),
            link2.placement * pin.SE3(np.eye(3), np.array([-0.005, 0.0, 0.2])),
            pin.FrameType.OP_FRAME,
        )
    )
    data = model.createData()
    for q in assembled_configurations(pendulum):
        J = pin.computeFrameJacobian(model, data, q, tip, LWA)
        np.testing.assert_allclose(pendulum.task_jacobian(q), J[[1, 2]], atol=1e-14)
        np.testing.assert_allclose(pendulum.end_effector(q), data.oMf[tip].translation[[1, 2]], atol=1e-14)
        J_own = pin.computeFrameJacobian(pendulum.model, pendulum.model.createData(), q, pendulum.ee_frame_id, LWA)
        np.testing.assert_allclose(pendulum.task_jacobian(q), J_own[[1, 2]], atol=1e-14)


def double_pendulum_tip(l1: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tip (y, z) and its Jacobian by hand: both joints turn about x; joint1 sits at
    z = 0.035, joint2 at l1 along link1's z, the tip 0.2 along link2's z."""
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    x = np.array([-l1 * s1 - 0.2 * s12, 0.035 + l1 * c1 + 0.2 * c12])
    J = np.array([[-l1 * c1 - 0.2 * c12, -0.2 * c12], [-l1 * s1 - 0.2 * s12, -0.2 * s12]])
    return x, J


@pytest.mark.parametrize("l1", [None, 0.15])
def test_double_pendulum_in_closed_form(pendulum, l1):
    robot = pendulum if l1 is None else pendulum.with_parameters(l1=l1)
    assert robot.parameters["l1"] == pytest.approx(0.1 if l1 is None else l1, abs=1e-15)
    for q in assembled_configurations(pendulum)[:5]:
        x, J = double_pendulum_tip(robot.parameters["l1"], q)
        np.testing.assert_allclose(robot.end_effector(q), x, atol=1e-14)
        np.testing.assert_allclose(robot.task_jacobian(q), J, atol=1e-14)


def test_discovery_finds_the_shipped_robots():
    assert {"five_bar", "double_pendulum"} <= set(ROBOT_NAMES)


def test_a_shipped_name_loads_the_shipped_robot_where_a_folder_has_that_name(tmp_path, monkeypatch):
    """A campaign's output folder called five_bar does not shadow the shipped five-bar; ./five_bar is the folder."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "five_bar").mkdir()
    (tmp_path / "five_bar" / "runs.csv").write_text("run\n")
    with pytest.warns(UserWarning, match=r"'five_bar' is a shipped robot and also an entry of the current folder"):
        robot = load_robot("five_bar")
    assert robot.name == "five_bar" and robot.n_active == 2
    with pytest.raises(DescriptionError, match="holds no single sidecar"):
        load_robot("./five_bar")
    for bad in (5, None, ""):
        with pytest.raises(InvalidInputError, match="a robot is the name of a shipped robot or the path of a sidecar"):
            load_robot(bad)


def test_a_urdf_instead_of_its_sidecar_is_refused_naming_the_sidecar():
    urdf = ROBOTS_DIR / "five_bar" / "five_bar.urdf"
    with pytest.raises(DescriptionError, match=r"a URDF was given: load_robot takes the YAML sidecar that names it "
                                               r"\(.*five_bar\.yaml beside it\)"):
        load_robot(urdf)

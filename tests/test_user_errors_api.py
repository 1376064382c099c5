"""Bad values a new user gives the Python API get a clear error of the family, not a wrong answer.

Each test reproduces a finding of a new-user test: a matrix that is not a rotation
as a pose target, a quaternion that is not of unit norm in ``q``, the viewer's pose
targets and camera points, closure keys that their type does not read, a circle
around a one-coordinate centre, and the analysis functions given a path or another
robot's truth.
"""

from __future__ import annotations

import shutil
import socket

import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import ROBOTS_DIR, shipped_robot

import parallel_adaptive as pa
from parallel_adaptive import DescriptionError, InvalidInputError
from parallel_adaptive.analysis.plotting import plot_result

FIVE_BAR = ROBOTS_DIR / "five_bar"
DT = 1e-3  # [s]


@pytest.fixture(scope="module")
def stewart():
    return shipped_robot("stewart")


@pytest.fixture(scope="module")
def five_bar():
    return shipped_robot("five_bar")


def _not_a_rotation(robot):
    """A pin.SE3 at the default end-effector position whose "rotation" is diag(2, 1, 1)."""
    R = np.eye(3)
    R[0, 0] = 2.0
    return pin.SE3(R, robot.end_effector(robot.default_configuration()).translation)


# -- 1. a pose target whose rotation is not one --------------------------------------------
def test_a_pose_target_that_is_not_a_rotation_is_refused(stewart):
    M = _not_a_rotation(stewart)
    rotation = r"must be a pin.SE3 whose rotation is a rotation matrix \(orthonormal with determinant \+1"
    with pytest.raises(InvalidInputError, match=r"^x for a SetPoint " + rotation + r".*det R = 2;"):
        pa.SetPoint(M)
    with pytest.raises(InvalidInputError, match=r"^x for the pose task of 'stewart' .*" + rotation):
        stewart.check_task_target(M)
    with pytest.raises(InvalidInputError, match=rotation + r".*pin.rpy.rpyToMatrix"):
        stewart.inverse_kinematics(M)
    with pytest.raises(InvalidInputError, match=r"^start for a PoseCircle " + rotation):
        pa.PoseCircle(M, 0.01)
    mirror = pin.SE3(np.diag([1.0, 1.0, -1.0]), M.translation)  # orthonormal, det −1
    with pytest.raises(InvalidInputError, match=r"det R = -1;"):
        pa.SetPoint(mirror)
    # a rotation accepted to rounding, and a real one
    turned = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), M.translation)
    assert pa.SetPoint(turned).pose
    nearly = pin.SE3(turned.rotation * (1 + 1e-12), M.translation)
    stewart.check_task_target(nearly)


def test_a_reference_of_ones_own_whose_first_pose_is_not_a_rotation_is_refused(stewart):
    """A user's reference object is not checked per step, but its first sample is."""
    M = _not_a_rotation(stewart)

    class Bad:
        def evaluate(self, t):
            return pa.ReferenceSample(M, np.zeros(6), np.zeros(6))

    with pytest.raises(InvalidInputError, match=r"^the position for the reference .* at t = 0 s must be a pin.SE3 "
                                                r"whose rotation is a rotation matrix"):
        pa.simulate(stewart, lambda t, q, v: np.zeros(6), Bad(), 0.01, progress=False)


# -- 2. a quaternion of q that is not of unit norm -------------------------------------
def test_a_configuration_with_a_non_unit_quaternion_is_refused(stewart):
    q = stewart.default_configuration()
    joint = stewart.model.joints[stewart.model.getJointId("platform_mount")]
    assert joint.shortname() == "JointModelSpherical" and (joint.idx_q, joint.nq) == (3, 4)
    q[3:7] = [0.3, 0.0, 0.0, 2.0]
    message = (r'^q is off the configuration manifold at joint "platform_mount" \(JointModelSpherical, '
               r"q\[3:7\] = \[0.3, 0, 0, 2\]: its quaternion \(x, y, z, w\) must have norm 1\), to 1e-09; "
               r"normalise it with pin.normalize\(robot.model, q\)$")
    for call in (stewart.end_effector, stewart.constraint_residual, stewart.constraint_jacobian,
                 stewart.singularity_margins, lambda q: stewart.forward_kinematics(q[stewart.idx_q_active], q),
                 lambda q: stewart.inverse_kinematics(stewart.end_effector(stewart.default_configuration()), q)):
        with pytest.raises(InvalidInputError, match=message):
            call(q)
    fixed = pin.normalize(stewart.model, q)
    assert stewart.end_effector(fixed).rotation.T @ stewart.end_effector(fixed).rotation == pytest.approx(np.eye(3))
    with pytest.raises(InvalidInputError, match=r"off the configuration manifold .* must have norm 1"):
        pa.simulate(stewart, lambda t, q, v: np.zeros(6), pa.SetPoint(stewart.end_effector(fixed)), 0.002, DT,
                    q0=q, progress=False)


# -- 3. the viewer's pose targets and camera points ------------------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def stewart_viewer(stewart):
    view = pa.Viewer(stewart, port=_free_port())
    yield view
    view.close()


def test_the_viewer_takes_pin_se3_targets_of_a_pose_task(stewart_viewer, stewart):
    M = stewart.end_effector(stewart.default_configuration())
    stewart_viewer.show_target(M)
    np.testing.assert_allclose(stewart_viewer.task_points(M), [M.translation])
    shifted = [M, pin.SE3(M.rotation, M.translation + [0.01, 0.0, 0.0])]
    stewart_viewer.show_path(shifted)
    np.testing.assert_allclose(stewart_viewer.task_points(shifted)[:, 0], [M.translation[0], M.translation[0] + 0.01])
    with pytest.raises(InvalidInputError, match=r"^the target for the pose task of 'stewart' .* rotation matrix"):
        stewart_viewer.show_target(_not_a_rotation(stewart))
    with pytest.raises(InvalidInputError, match=r"must have shape \(7,\) or \(N, 7\), a pin.SE3 or a list of them, "
                                                r"got shape \(4, 4\)"):
        stewart_viewer.show_target(M.homogeneous)


def test_the_viewer_checks_the_points_to_frame(stewart_viewer):
    with pytest.raises(InvalidInputError, match=r"^points must be world points of shape \(3,\) or \(N, 3\) \[m\], "
                                                r"got shape \(2, 2\)$"):
        stewart_viewer.frame(np.zeros((2, 2)))
    with pytest.raises(InvalidInputError, match=r"points must be world points \(N, 3\) \[m\], got 'a'"):
        stewart_viewer.frame("a")
    with pytest.raises(InvalidInputError, match="points hold NaN or infinite values"):
        stewart_viewer.frame([0.0, np.nan, 0.0])
    with pytest.raises(InvalidInputError, match=r"margin must be a positive number, got 0"):
        stewart_viewer.frame(margin=0)
    stewart_viewer.frame([0.0, 0.0, 0.5])
    stewart_viewer.frame([[0.0, 0.0, 0.5], [0.1, 0.0, 0.5]])


# -- 4. closure keys their type does not read --------------------------------------------
@pytest.fixture
def write_five_bar(tmp_path):
    shutil.copy(FIVE_BAR / "five_bar.urdf", tmp_path / "five_bar.urdf")
    content = yaml.safe_load((FIVE_BAR / "five_bar.yaml").read_text())

    def write(closure: dict):
        edited = yaml.safe_load(yaml.safe_dump(content))
        edited["closures"][0] = {"name": "C", "frames": ["C", "C_right"], **closure}
        path = tmp_path / "five_bar.yaml"
        path.write_text(yaml.safe_dump(edited, sort_keys=False))
        return path

    return write


@pytest.mark.parametrize("closure, key, message", [
    ({"type": "point", "rows": ["tx"]}, "rows", "rows is given for rows closures only, not point; a point closure "
                                                "takes name, frames and type only"),
    ({"type": "point", "plane": "xy"}, "plane", "plane is given for planar_point closures only, not point"),
    ({"type": "point", "axis": "z"}, "axis", "axis is given for revolute closures only, not point"),
    ({"type": "revolute", "plane": "xy"}, "plane", "not revolute; a revolute closure takes axis besides name, "
                                                   "frames and type"),
    ({"type": "planar_point", "axis": "z"}, "axis", "a planar_point closure takes plane besides"),
    ({"type": "rows", "rows": ["tx", "ty"], "axis": "z"}, "axis", "a rows closure takes rows besides"),
    ({"plane": "xy"}, "plane", r"not point; .*\(without a type it is point: give type: planar_point\)"),
])
def test_a_closure_key_its_type_does_not_read_is_refused(write_five_bar, closure, key, message):
    with pytest.raises(DescriptionError, match=rf"key 'closures\[0\]\.{key}': .*{message}"):
        pa.load_robot(write_five_bar(closure))


def test_the_keys_a_closure_type_reads_still_load(write_five_bar):
    robot = pa.load_robot(write_five_bar({"type": "planar_point", "plane": "xy"}))
    assert robot.closures[0].name == "C"
    robot = pa.load_robot(write_five_bar({"type": "rows", "rows": ["tx", "ty"]}))
    assert robot.constraint_residual(robot.default_configuration()).shape == (2,)


# -- 5. a circle around a one-coordinate centre -----------------------------------------
def test_a_circle_needs_a_centre_of_two_coordinates():
    with pytest.raises(InvalidInputError, match=r"^center must have at least 2 task coordinates, the circle's plane, "
                                                r"got \[0.1\]; "):
        pa.Circle([0.1], 0.02)
    with pytest.raises(InvalidInputError, match=r"axes must be two distinct integer indices below 2"):
        pa.Circle([0.1, 0.2], 0.02, axes=(0, 2))
    assert pa.Circle([0.1, 0.2], 0.02).dim == 2


# -- 6. the analysis given a path, another object, or another robot's truth --------------
@pytest.fixture(scope="module")
def five_bar_run(five_bar, tmp_path_factory):
    result = pa.simulate(five_bar, lambda t, q, v: np.zeros(2), pa.SetPoint([0.1, 0.28]), 0.01, DT, progress=False)
    return result, result.save(tmp_path_factory.mktemp("run") / "sim.npz")


def test_the_analysis_reads_a_saved_run_from_its_path(five_bar_run, tmp_path):
    result, path = five_bar_run
    assert pa.compute_metrics(str(path)).as_dict() == pa.compute_metrics(result).as_dict()
    assert pa.compute_metrics(path).rms_error == pa.compute_metrics(result).rms_error
    assert plot_result(str(path), tmp_path / "a.png").is_file()
    with pytest.raises(pa.ResultFileError):
        pa.compute_metrics(tmp_path / "missing.npz")
    with pytest.raises(InvalidInputError, match=r"^compute_metrics\(\) takes a SimulationResult \(from pa.simulate, "
                                                r"or pa.load_result\(path\)\) or the path of a saved one, got int 5$"):
        pa.compute_metrics(5)
    with pytest.raises(InvalidInputError, match=r"^plot_result\(\) takes a SimulationResult"):
        plot_result({"t": [0.0]}, tmp_path / "b.png")


def test_the_truth_must_be_the_robot_of_the_run(five_bar_run, five_bar, stewart):
    result, _ = five_bar_run
    with pytest.raises(InvalidInputError, match=r"^truth is the robot 'stewart', but the run simulated 'five_bar' "
                                                r"\(result.meta\['robot'\]\); pass the robot the run simulated"):
        pa.compute_metrics(result, truth=stewart)
    assert pa.compute_metrics(result, truth=five_bar.with_parameters(l11=0.19)).status == result.status

"""Every bad input gets a clear error of the ParallelAdaptiveError family.

Broken descriptions are written to a temporary folder: the five-bar's URDF is
copied and its sidecar edited. Messages are checked, since users read them.
"""

from __future__ import annotations

import pickle
import re
import shutil
import subprocess
import sys
import warnings

import numpy as np
import pytest
import yaml
from conftest import ROBOTS_DIR, shipped_robot

from parallel_adaptive import (
    ConvergenceError,
    DescriptionError,
    InvalidInputError,
    LinearParametrization,
    MobilityError,
    NameNotFoundError,
    ParallelAdaptiveError,
    SingularityError,
    UnreachableTargetError,
    load_robot,
)
from parallel_adaptive.exceptions import ViewerError
from parallel_adaptive.files import OutputError

FIVE_BAR = ROBOTS_DIR / "five_bar"
SIDECAR = yaml.safe_load((FIVE_BAR / "five_bar.yaml").read_text())


@pytest.fixture
def write_sidecar(tmp_path):
    """write_sidecar(edit=None, text=None) -> path of an edited five-bar sidecar in tmp_path."""
    shutil.copy(FIVE_BAR / "five_bar.urdf", tmp_path / "five_bar.urdf")

    def write(edit=None, text=None):
        path = tmp_path / "five_bar.yaml"
        if text is None:
            content = yaml.safe_load(yaml.safe_dump(SIDECAR))
            if edit is not None:
                edit(content)
            text = yaml.safe_dump(content, sort_keys=False)
        path.write_text(text)
        return path

    return write


@pytest.fixture
def five_bar():
    return shipped_robot("five_bar")


def test_the_family_has_one_base():
    for error in (
        ConvergenceError,
        DescriptionError,
        InvalidInputError,
        MobilityError,
        NameNotFoundError,
        SingularityError,
        UnreachableTargetError,
    ):
        assert issubclass(error, ParallelAdaptiveError)


def test_the_unedited_copy_loads(write_sidecar):
    robot = load_robot(write_sidecar())
    assert robot.name == "five_bar" and robot.n_active == 2


# -- files -------------------------------------------------------------------------
def test_missing_urdf_file(write_sidecar):
    path = write_sidecar(lambda d: d.update(urdf="missing.urdf"))
    with pytest.raises(
        DescriptionError, match=r"five_bar\.yaml, key 'urdf': file missing\.urdf does not exist"
    ) as info:
        load_robot(path)
    assert info.value.key == "urdf"


def test_missing_sidecar(tmp_path):
    with pytest.raises(DescriptionError, match=r"nothere\.yaml: the sidecar file does not exist"):
        load_robot(tmp_path / "nothere.yaml")


@pytest.mark.parametrize(
    "corrupt",
    [
        pytest.param(lambda text: text[: len(text) // 2], id="truncated"),
        pytest.param(lambda text: text.replace("</link>", "</lnk>", 1), id="mismatched-tag"),
        pytest.param(lambda text: text.replace("</robot>", ""), id="unclosed-root"),
    ],
)
def test_malformed_urdf_xml(write_sidecar, tmp_path, corrupt):
    (tmp_path / "broken.urdf").write_text(corrupt((FIVE_BAR / "five_bar.urdf").read_text()))
    path = write_sidecar(lambda d: d.update(urdf="broken.urdf"))
    with pytest.raises(DescriptionError, match=r"broken\.urdf: malformed URDF XML \(.*line \d+, column \d+\)"):
        load_robot(path)


def test_malformed_yaml(write_sidecar):
    path = write_sidecar(text="name: five_bar\nurdf: five_bar.urdf\nactuated: [A, E\n")
    with pytest.raises(
        DescriptionError,
        match=r"five_bar\.yaml: malformed YAML at line 4, column 1: expected ',' or "
        r"'\]', but got '<stream end>' \(while parsing a flow sequence at line 3, "
        r"column 11\)$",
    ) as info:
        load_robot(path)
    assert "\n" not in str(info.value)


def test_sidecar_that_is_not_a_mapping(write_sidecar):
    path = write_sidecar(text="- A\n- E\n")
    with pytest.raises(DescriptionError, match="the sidecar must be a YAML mapping"):
        load_robot(path)


def test_unknown_top_level_key(write_sidecar):
    path = write_sidecar(lambda d: d.update(actuators=["A", "E"]))
    with pytest.raises(DescriptionError, match=r"unknown key\(s\) \['actuators'\]; valid keys: actuated, "):
        load_robot(path)


def example_parallel_robots_convention(d):
    """The five-bar's actuation and closure written as in example-parallel-robots."""
    del d["actuated"], d["closures"]
    d.update(name_mot=["A", "E"], closed_loop=[["C", "C_right"]], type=["3d"])


def test_example_parallel_robots_convention_loads(write_sidecar):
    robot = load_robot(write_sidecar(example_parallel_robots_convention))
    assert robot.active_joints == ("A", "E") and robot.closures[0].name == "closed_loop0"


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ({"actuated": ["A", "E"]}, r"actuated cannot be given"),
        ({"closures": SIDECAR["closures"]}, r"closures cannot be given"),
        ({"actuated": ["A", "E"], "closures": SIDECAR["closures"]}, r"actuated and closures cannot be given"),
    ],
)
def test_two_conventions_at_once(write_sidecar, extra, message):
    path = write_sidecar(lambda d: (example_parallel_robots_convention(d), d.update(extra)))
    with pytest.raises(
        DescriptionError,
        match=rf"key '{sorted(extra)[0]}': {message} with closed_loop/name_mot \(the example-parallel-robots "
        r"convention\); use one convention: actuated and closures, or name_mot, closed_loop and type$",
    ):
        load_robot(path)


def test_type_outside_the_example_parallel_robots_convention(write_sidecar):
    path = write_sidecar(lambda d: d.update(type=["3d"]))
    with pytest.raises(
        DescriptionError,
        match=r"key 'type': type belongs to the example-parallel-robots convention \(with closed_loop and "
        r"name_mot\); give each closure's type inside its item of closures$",
    ):
        load_robot(path)


def test_both_urdf_and_source(write_sidecar):
    path = write_sidecar(lambda d: d.update(source={"example_robot_data": "double_pendulum"}))
    with pytest.raises(DescriptionError, match=r"key 'source': give one of urdf and source, not both$"):
        load_robot(path)


def test_plane_error_lists_every_accepted_plane(write_sidecar):
    path = write_sidecar(lambda d: d["closures"][0].update(plane="xw"))
    with pytest.raises(
        DescriptionError,
        match=r"key 'closures\[0\]\.plane': plane must be one of xy, yz, xz, zx, "
        r"got 'xw'$",
    ):
        load_robot(path)


def test_leg_joint_error_lists_every_accepted_type(write_sidecar):
    path = write_sidecar(lambda d: d.update(legs=[{"urdf": "five_bar.urdf", "joint": "ball"}]))
    with pytest.raises(
        DescriptionError,
        match=r"key 'legs\[0\]\.joint': joint must be fixed, revolute, prismatic or continuous, got 'ball'$",
    ):
        load_robot(path)


def test_disagreeing_placements_print_plain_numbers(write_sidecar):
    path = write_sidecar(lambda d: d["parameters"].update(l11=[{"joint": "B"}, {"joint": "D"}]))
    with pytest.raises(
        DescriptionError,
        match=r"key 'parameters\.l11': the placements bound to 'l11' disagree in the URDF: "
        r"\[0\.18, 0\.21\]$",
    ):
        load_robot(path)


@pytest.mark.parametrize(
    ("generator", "fix"),
    [
        (True, r"run \w+/generate\.py to write the URDF from that set"),
        (False, "write the URDF from that set, or correct the set"),
    ],
    ids=["with-generate.py", "without"],
)
def test_urdf_that_was_not_written_from_its_parameter_set(write_sidecar, tmp_path, generator, fix):
    """five_bar.urdf is written from the set "actual"; "nominal" has l0 = 0.1 m, not 0.105 m."""
    if generator:
        shutil.copy(FIVE_BAR / "generate.py", tmp_path / "generate.py")
    path = write_sidecar(lambda d: d.update(urdf_parameter_set="nominal"))
    with pytest.raises(
        DescriptionError,
        match=rf"key 'urdf_parameter_set': parameter 'l0' is 0\.105 in the URDF but 0\.1 in the set 'nominal' "
        rf"the URDF was written from; {fix}$",
    ):
        load_robot(path)


# -- names -------------------------------------------------------------------------
def test_unknown_actuated_joint_lists_the_joints(write_sidecar):
    path = write_sidecar(lambda d: d.update(actuated=["A", "Ex"]))
    with pytest.raises(
        NameNotFoundError, match=r'^Joint "Ex" is not in five_bar\.yaml; joints are: A, B, D, E$'
    ) as info:
        load_robot(path)
    assert (info.value.kind, info.value.name, info.value.valid) == ("joint", "Ex", ["A", "B", "D", "E"])


def test_unknown_closure_frame(write_sidecar):
    path = write_sidecar(lambda d: d["closures"][0].update(frames=["C", "Cx"]))
    with pytest.raises(
        NameNotFoundError, match=r"""Frame "Cx" is not in five_bar\.yaml, closure 'C'; frames are: .*C_right"""
    ):
        load_robot(path)


def test_closure_frames_on_the_same_body(write_sidecar):
    path = write_sidecar(lambda d: d["closures"][0].update(frames=["C", "BC"]))
    with pytest.raises(DescriptionError, match=r"closure 'C' joins frames 'C' and 'BC' of the same body \(both move "
                       r"with joint 'B'\), whose placement cannot change; a closure joins frames of two different "
                       r"bodies"):
        load_robot(path)


def test_continuous_actuated_joint(write_sidecar, tmp_path):
    urdf = (
        (FIVE_BAR / "five_bar.urdf")
        .read_text()
        .replace('<joint name="A" type="revolute">', '<joint name="A" type="continuous">')
    )
    (tmp_path / "continuous.urdf").write_text(urdf)
    path = write_sidecar(lambda d: d.update(urdf="continuous.urdf"))
    with pytest.raises(
        DescriptionError,
        match=r"""key 'actuated': actuated joint "A" has nq = 2, nv = 1; actuated joints must be revolute or """
        r"prismatic, with one coordinate \(nq = nv = 1; a continuous joint has nq = 2\)$",
    ):
        load_robot(path)


def test_closure_of_a_frame_with_itself(write_sidecar):
    path = write_sidecar(lambda d: d["closures"][0].update(frames=["C", "C"]))
    with pytest.raises(DescriptionError, match=r'a closure joins two different frames, got "C" twice'):
        load_robot(path)


def test_unknown_robot_name():
    with pytest.raises(
        NameNotFoundError, match=r'^Robot "nope" is not in robots/ .*; robots are: .*double_pendulum, five_bar'
    ):
        load_robot("nope")


def test_unknown_parameter_set():
    with pytest.raises(
        NameNotFoundError,
        match=r'^Parameter set "bogus" is not in five_bar\.yaml; parameter sets are: actual, nominal$',
    ):
        load_robot("five_bar", "bogus")


def test_unknown_parameter_in_with_parameters(five_bar):
    with pytest.raises(
        NameNotFoundError, match=r'^Parameter "l99" is not in five_bar .*; parameters are: .*l0, l11, l12'
    ) as info:
        five_bar.with_parameters(l99=0.1)
    assert "AB" in info.value.valid  # link masses are valid names too


def test_unknown_length_in_with_parameters(five_bar):
    with pytest.raises(
        NameNotFoundError, match=r'^Parameter "AB" is not in five_bar; parameters are: l0, l11, l12, l21, l22$'
    ):
        five_bar.with_parameters(lengths={"AB": 0.2})


def test_mass_of_a_massless_link_is_refused(five_bar):
    """Link C has no inertia and no rod: a mass for it would be silently ignored."""
    with pytest.raises(NameNotFoundError, match=r'Parameter "C" is not in five_bar') as info:
        five_bar.with_parameters(C=0.5)
    assert "C" not in info.value.valid and "base" not in info.value.valid


def test_parameter_set_mass_of_a_massless_link_is_refused(write_sidecar):
    path = write_sidecar(lambda d: d["parameter_sets"]["actual"]["masses"].update(C=0.1))
    with pytest.raises(
        NameNotFoundError,
        match=r'^Link "C" is not in five_bar\.yaml, parameter_sets\.actual\.masses; '
        r"links are: AB, BC, CD, DE$",
    ):
        load_robot(path)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), "0.2"])
def test_non_finite_parameter_value(five_bar, value):
    with pytest.raises(InvalidInputError, match=r"^l11 must be a finite number, got "):
        five_bar.with_parameters(l11=value)


def test_non_positive_mass(five_bar):
    with pytest.raises(InvalidInputError, match=r"mass of link 'AB' must be positive, got -1\.0"):
        five_bar.with_parameters(AB=-1.0)


# -- mobility ----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("actuated", "closures", "mobility"),
    [
        pytest.param(["A"], None, 2, id="one-actuator"),
        pytest.param(["A", "B", "E"], None, 2, id="three-actuators"),
        pytest.param(["A", "B", "E", "D"], None, 2, id="all-actuated"),
        pytest.param(["A", "E"], [], 4, id="no-closure"),
    ],
)
def test_mobility_mismatch(write_sidecar, actuated, closures, mobility):
    def edit(d):
        d["actuated"] = actuated
        if closures is not None:
            d["closures"] = closures

    path = write_sidecar(edit)
    rank = 4 - mobility
    message = (
        rf"the mechanism has mobility {mobility} \(nv = 4 minus constraint rank {rank}\) but {len(actuated)} "
        rf"actuated joint\(s\); list exactly {mobility} actuated joint\(s\)"
    )
    with pytest.raises(MobilityError, match=message) as info:
        load_robot(path)
    assert (info.value.mobility, info.value.n_actuated) == (mobility, len(actuated))


@pytest.mark.parametrize(
    ("actuated", "mobility"),
    [pytest.param(["A"], 2, id="one-actuator"), pytest.param(["A", "B", "E"], 2, id="three-actuators")],
)
def test_mobility_mismatch_from_a_singular_guess(write_sidecar, actuated, mobility):
    """With all legs stretched straight the rank of A drops to 1; the mobility is still 2."""
    path = write_sidecar(lambda d: d.update(actuated=actuated, initial_guess={"A": 0.0}))
    with pytest.raises(MobilityError, match=r"mobility 2 \(nv = 4 minus constraint rank 2\)") as info:
        load_robot(path)
    assert (info.value.mobility, info.value.n_actuated) == (mobility, len(actuated))


def test_singular_guess_with_the_right_actuators(write_sidecar):
    """A = 0 with every other angle zero stretches both legs along the base: Newton cannot start."""
    path = write_sidecar(lambda d: d.update(initial_guess={"A": 0.0}))
    with pytest.raises(
        ConvergenceError,
        match=r"^forward kinematics of 'five_bar' did not converge: .*; the actuated joints match the mobility "
        r"\(2\), but the default configuration does not assemble from the initial_guess of five_bar\.yaml: "
        r"change initial_guess \(away from singular poses such as a leg stretched straight, nearer an assembly "
        r"in the mode wanted\)$",
    ):
        load_robot(path)


def test_a_singular_zero_pose_without_initial_guess_asks_for_one(write_sidecar):
    """Without initial_guess the guess is the zero pose, singular here: the message says so, not 'change'."""
    path = write_sidecar(lambda d: d.pop("initial_guess"))
    with pytest.raises(
        ConvergenceError,
        match=r"the default configuration does not assemble from the zero pose of its joints \(five_bar\.yaml "
        r"gives no initial_guess\): give initial_guess \(away from singular poses",
    ):
        load_robot(path)


# -- arrays ------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("q_active", "message"),
    [
        ([np.nan, 1.0], r"^q_active holds NaN or infinite values"),
        ([np.inf, 1.0], r"^q_active holds NaN or infinite values"),
        ([1.0, 1.0, 1.0], r"^q_active must have shape \(2,\), got shape \(3,\)$"),
        (np.ones((2, 1)), r"^q_active must have shape \(2,\), got shape \(2, 1\)$"),
        ("ab", r"^q_active must be an array of 2 numbers, got 'ab'$"),
        (["0.1", "0.2"], r"^q_active must be an array of 2 numbers, got \['0\.1', '0\.2'\]$"),
        ([True, False], r"^q_active must be an array of 2 numbers, got \[True, False\]$"),
        ([None, 1.0], r"^q_active must be an array of 2 numbers, got \[None, 1\.0\]$"),
        ([[1.0], [1.0, 2.0]], r"^q_active must be an array of 2 numbers, got \[\[1\.0\], \[1\.0, 2\.0\]\]$"),
    ],
)
def test_bad_arrays_to_forward_kinematics(five_bar, q_active, message):
    with pytest.raises(InvalidInputError, match=message):
        five_bar.forward_kinematics(q_active)


def test_bad_guess_to_forward_kinematics(five_bar):
    with pytest.raises(InvalidInputError, match=r"^q must have shape \(4,\), got shape \(3,\)$"):
        five_bar.forward_kinematics([1.7, 1.0], np.zeros(3))


@pytest.mark.parametrize(
    ("q", "message"),
    [
        ([np.nan, 0.0, 0.0, 0.0], r"^q holds NaN or infinite values"),
        ([0.0, -np.inf, 0.0, 0.0], r"^q holds NaN or infinite values"),
        (np.zeros(3), r"^q must have shape \(4,\), got shape \(3,\)$"),
        (np.zeros((4, 4)), r"^q must have shape \(4,\), got shape \(4, 4\)$"),
    ],
)
def test_bad_arrays_to_task_jacobian(five_bar, q, message):
    with pytest.raises(InvalidInputError, match=message):
        five_bar.task_jacobian(q)


def test_bad_velocity_to_time_variation(five_bar):
    q = five_bar.default_configuration()
    with pytest.raises(InvalidInputError, match=r"^v_active must have shape \(2,\), got shape \(3,\)$"):
        five_bar.task_jacobian_time_variation(q, np.zeros(3))
    with pytest.raises(InvalidInputError, match=r"^w holds NaN or infinite values"):
        five_bar.dependency_matrix_time_variation(q, np.zeros(2), [np.nan, 0.0])


# -- solvers -----------------------------------------------------------------------
def test_unreachable_inverse_kinematics_target(five_bar):
    with pytest.raises(
        UnreachableTargetError, match=r"^inverse kinematics of 'five_bar': target x = \[5\.0, 5\.0\] is not reached"
    ) as info:
        five_bar.inverse_kinematics([5.0, 5.0])
    assert info.value.residual > 1.0


def test_forward_kinematics_outside_the_workspace(five_bar):
    """A at 180° and E at 0° put B and D 0.6 m apart, farther than l12 + l22 = 0.39 m."""
    with pytest.raises(
        ConvergenceError,
        match=r"^forward kinematics of 'five_bar' did not converge: closure residual .* "
        r"at q_active = \[3\.141593, 0\.0\]; the active coordinates may be outside",
    ) as info:
        five_bar.forward_kinematics([np.pi, 0.0])
    assert type(info.value) is ConvergenceError
    assert info.value.residual > 1e-3 and info.value.iterations > 0
    assert f"after {info.value.iterations} iterations" in str(info.value)


def five_bar_with_a_nan_placement(five_bar):
    robot = five_bar.copy()
    joint = robot.model.getJointId("B")
    placement = robot.model.jointPlacements[joint].copy()
    placement.translation[0] = np.nan
    robot.model.jointPlacements[joint] = placement
    return robot


def test_forward_kinematics_with_a_non_finite_residual(five_bar):
    robot = five_bar_with_a_nan_placement(five_bar)
    with pytest.raises(
        ConvergenceError,
        match=r"^forward kinematics of 'five_bar' did not converge: the closure residual became non-finite \(nan\) "
        r"after 1 iteration at q_active = \[1\.7, 1\.0\]; check that the lengths and placements of the model "
        r"are finite$",
    ) as info:
        robot.forward_kinematics([1.7, 1.0], five_bar.default_configuration())
    assert info.value.iterations == 1


def test_inverse_kinematics_with_a_non_finite_residual(five_bar):
    robot = five_bar_with_a_nan_placement(five_bar)
    with pytest.raises(
        UnreachableTargetError,
        match=r"^inverse kinematics of 'five_bar': target x = \[0\.1, 0\.28\] is not reached: the residual became "
        r"non-finite \(nan\) after 1 iteration; check that",
    ) as info:
        robot.inverse_kinematics([0.1, 0.28], five_bar.default_configuration())
    assert info.value.iterations == 1


def singular_five_bar():
    """Nominal five-bar (all links 0.2 m, |AE| = 0.2 m) with B, C, D collinear.

    With θ1 = 120° and θ4 = 60°, B = (-0.1, 0.1√3) and D = (0.3, 0.1√3) are
    0.4 m = l12 + l22 apart: the distal links are aligned along +x and C is the
    midpoint (0.1, 0.1√3). So q_B = 0 - 120° and q_D = 180° - 60°.
    """
    robot = load_robot("five_bar", "nominal")
    q = np.radians([120.0, -120.0, 60.0, 120.0])
    assert np.max(np.abs(robot.constraint_residual(q))) < 1e-15
    return robot, q


@pytest.mark.parametrize("method", ["dependency_matrix", "task_jacobian", "forward_kinematics"])
def test_parallel_singularity(method):
    robot, q = singular_five_bar()
    call = {
        "dependency_matrix": lambda: robot.dependency_matrix(q),
        "task_jacobian": lambda: robot.task_jacobian(q),
        "forward_kinematics": lambda: robot.forward_kinematics(q[robot.idx_q_active], q),
    }[method]
    with pytest.raises(
        SingularityError, match=r"^parallel singularity: sigma_min\(A_p\) = .* < 1\.0e-07 at q = \[2\.094395, "
    ) as info:
        call()
    assert info.value.kind == "parallel"
    assert 0.0 <= info.value.sigma_min < 1e-12
    np.testing.assert_allclose(info.value.q, q)


def test_singularity_margins_report_without_raising():
    robot, q = singular_five_bar()
    assert robot.singularity_margins(q).parallel < 1e-12
    assert robot.singularity_margins(robot.default_configuration()).parallel > 1e-3


# -- command line ------------------------------------------------------------------
def test_cli_unknown_robot_exits_2_with_one_line():
    result = subprocess.run(
        [sys.executable, "-m", "parallel_adaptive", "info", "nope"], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert re.match(r'^error: Robot "nope" is not in robots/.*; robots are: .*five_bar', lines[0])


def test_cli_malformed_sidecar_exits_2_with_one_line(write_sidecar):
    path = write_sidecar(text="name: five_bar\nactuated: [A, E\n")
    result = subprocess.run(
        [sys.executable, "-m", "parallel_adaptive", "info", str(path)], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert re.match(r"^error: .*five_bar\.yaml: malformed YAML at line 3, column 1: ", lines[0])


def test_cli_info_prints_the_robot():
    result = subprocess.run(
        [sys.executable, "-m", "parallel_adaptive", "info", "five_bar"], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    assert re.search(r"^DOF\s+2\s", result.stdout, re.MULTILINE)
    assert re.search(r"^active\s+A, E$", result.stdout, re.MULTILINE)
    assert re.search(r"^summary\s+Planar five-bar linkage \(paper Fig\. 1\), two actuated", result.stdout, re.MULTILINE)


def test_every_error_of_the_family_pickles_with_its_message_and_attributes():
    """A campaign's process and dask workers send a run's error back pickled: it must survive whole."""
    errors = [
        ConvergenceError("no convergence", 0.5, 7), UnreachableTargetError("too far", 0.1, 3),
        DescriptionError("robots/a/a.yaml", "a key is wrong", "closures.c"),
        NameNotFoundError("robot", "fiv_bar", ["five_bar", "delta"], "robots/"),
        MobilityError(2, 1, 4, 2, free_joints=["B"], n_free=1),
        SingularityError("parallel", 1e-9, np.arange(3.0), 1e-6), ViewerError("no port", "127.0.0.1", 7000),
        InvalidInputError("x must be finite"), OutputError("out/run.npz", "out/run.npz: cannot write", "/tmp/fallback"),
    ]
    for error in errors:
        error.add_note("a note")
        copy = pickle.loads(pickle.dumps(error))
        assert type(copy) is type(error) and str(copy) == str(error) and copy.args == error.args
        assert copy.__notes__ == ["a note"]
        for name, value in vars(error).items():
            same = np.array_equal(getattr(copy, name), value) if isinstance(value, np.ndarray) else \
                getattr(copy, name) == value
            assert same, name


def test_warnings_name_the_callers_line_however_deep_they_are_raised(tmp_path, monkeypatch):
    """A warning of the library points at the code that called it, not at the package's internals."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "five_bar").mkdir()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = load_robot("five_bar")  # the shipped robot, though a folder here has its name
        LinearParametrization(robot, ["l0"], inertia="rods")  # l0 does not change J_T
    assert len(caught) == 2
    assert all(warning.filename == __file__ for warning in caught), [(w.filename, w.lineno) for w in caught]

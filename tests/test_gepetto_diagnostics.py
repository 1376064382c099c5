"""The errors of example-parallel-robots sidecars that do not assemble name what their reading let pass.

A ``joint_name`` that is no joint of the URDF is skipped, closure frames that
``closed_loop`` does not list stay open, a joint named as a ball joint may be left a
hinge: each is read as that collection's loader reads it, and each is then noted in
the mobility or convergence error of the robot (parallel_adaptive/description/notes.py).
The robots are small ones written here (tests/urdf_builder.py), not the collection's.
"""

from __future__ import annotations

import warnings

import pytest
import yaml
from urdf_builder import CRANK, ROCKER, ROD, rssr, welded_five_bar

import parallel_adaptive as pa
from parallel_adaptive import ConvergenceError, MobilityError
from parallel_adaptive.kinematics import construction
from parallel_adaptive.kinematics.loading import load_blueprint


def write(folder, urdf_text: str, sidecar: dict):
    """robot.urdf and robot.yaml in ``folder``/robot (the robot's name is its folder's)."""
    folder = folder / "robot"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "robot.urdf").write_text(urdf_text)
    path = folder / "robot.yaml"
    path.write_text(yaml.safe_dump(sidecar, sort_keys=False))
    return path


def with_frames(urdf_text: str, frames: dict[str, tuple[str, tuple]]) -> str:
    """The URDF with frames as the collection's generator writes them: link ``F``, fixed joint ``F_frame``."""
    parts = []
    for name, (parent, xyz) in frames.items():
        parts.append(f'<link name="{name}"/>')
        parts.append(f'<joint name="{name}_frame" type="fixed"><parent link="{parent}"/><child link="{name}"/>'
                     f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}"/></joint>')
    return urdf_text.replace("</robot>", "\n".join(parts) + "\n</robot>")


def rssr_sidecar(joint_name: list[str], closures=(("rod_end", "rocker_end"),)) -> dict:
    return {"closed_loop": [list(pair) for pair in closures], "type": ["3d"] * len(closures), "name_mot": ["crank"],
            "joint_name": joint_name, "joint_type": ["SPHERICAL", "FIXED"][:len(joint_name)]}


def five_bar_sidecar(joint_name: list[str]) -> dict:
    return {"closed_loop": [["closedloop1_A", "closedloop1_B"]], "type": ["6d"], "name_mot": ["mot1"],
            "joint_name": joint_name, "joint_type": ["FIXED"] * len(joint_name)}


def quietly_load(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return pa.load_robot(path)


def blueprint_of(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return load_blueprint(path.resolve())


#: RSSR frames: the closure's two (listed), and a pair the sidecar does not list.
LISTED = {"closedloop0_A_3D": ("rod", (ROD, 0, 0)), "closedloop0_B_3D": ("rocker_link", (ROCKER, 0, 0))}
UNLISTED = {"closedloop1_A": ("crank_link", (CRANK, 0, 0)), "closedloop1_B": ("mount_link", (0, 0, 0))}
UNLISTED_NOTE = ("the URDF has closure frames closedloop1_A/closedloop1_B that closed_loop does not list, so their "
                 "loop is left open")


# -- skipped conversions -------------------------------------------------------------------
def test_a_skipped_conversion_is_noted_on_the_blueprint(tmp_path):
    blueprint = blueprint_of(write(tmp_path, rssr(), rssr_sidecar(["bal", "mount"])))
    assert blueprint.notes == ("the spherical conversion of 'bal' was skipped: the URDF has no moving joint of that "
                               "name (did you mean 'ball'?)",)


def test_a_sidecar_read_without_skips_has_no_notes(tmp_path):
    assert blueprint_of(write(tmp_path, rssr(), rssr_sidecar(["ball", "mount"]))).notes == ()


def test_a_skipped_conversion_is_named_in_the_convergence_error(tmp_path):
    """The ball left a hinge, the RSSR's loop cannot close: the error says which conversion was skipped."""
    with pytest.raises(ConvergenceError, match=r"^the loops of 'robot' do not close near its initial guess.*; note: "
                       r"the spherical conversion of 'bal' was skipped: the URDF has no moving joint of that name "
                       r"\(did you mean 'ball'\?\)$"):
        quietly_load(write(tmp_path, rssr(), rssr_sidecar(["bal", "mount"])))


def test_a_skipped_conversion_is_named_in_the_mobility_error(tmp_path):
    """free1 not locked, the five-bar keeps two degrees of freedom for its one motor."""
    assert quietly_load(write(tmp_path / "right", welded_five_bar(), five_bar_sidecar(["free1"]))).n_active == 1
    with pytest.raises(MobilityError, match=r"^the mechanism has mobility 3 .* are locked and need no actuator\); "
                       r"note: the fixed conversion of 'fre1' was skipped: the URDF has no moving joint of that name "
                       r"\(did you mean 'free1'\?\)$"):
        quietly_load(write(tmp_path / "misspelt", welded_five_bar(), five_bar_sidecar(["fre1"])))


# -- closure frames that closed_loop does not list -------------------------------------------
def test_an_unlisted_pair_of_closure_frames_is_warned_about(tmp_path):
    """closedloop1_A/_B are named (a link and its fixed joint _frame each) once; the listed pair not at all."""
    path = write(tmp_path, with_frames(rssr(), LISTED | UNLISTED),
                 rssr_sidecar(["ball", "mount"], closures=[("closedloop0_A_3D", "closedloop0_B_3D")]))
    with pytest.warns(UserWarning, match=r"^robot.yaml: the URDF has closure frames closedloop1_A/closedloop1_B that "
                      r"closed_loop does not list; their loop is left open \(list them in closed_loop, with their "
                      r"type, if they close a loop\)$") as caught:
        robot = pa.load_robot(path)  # the pair closes nothing here: the robot loads
    assert [str(w.message).count("closedloop") for w in caught if "closed_loop does not list" in str(w.message)] == [2]
    assert robot.blueprint.notes == (UNLISTED_NOTE,)


@pytest.mark.parametrize("closure", [("closedloop0_A_3D", "closedloop0_B_3D"),
                                     ("closedloop0_B_3D_frame", "closedloop0_A_3D_frame")])
def test_listed_closure_frames_are_not_warned_about(tmp_path, closure):
    """A pair is listed by its links or by the fixed joints that carry them, in either order."""
    path = write(tmp_path, with_frames(rssr(), LISTED), rssr_sidecar(["ball", "mount"], closures=[closure]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = pa.load_robot(path)
    assert robot.blueprint.notes == ()


def test_the_welded_five_bar_in_the_gepetto_convention_has_no_notes(tmp_path):
    """Closure frames that are revolute joints, listed: no warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = pa.load_robot(write(tmp_path, welded_five_bar(), five_bar_sidecar(["free1"])))
    assert robot.blueprint.notes == ()


def test_frames_named_like_closures_are_not_checked_in_the_projects_convention(tmp_path):
    sidecar = {"urdf": "robot.urdf", "joints": {"ball": "spherical", "mount": "fixed"}, "actuated": ["crank"],
               "closures": [{"name": "rod", "frames": ["closedloop0_A_3D", "closedloop0_B_3D"], "type": "point"}],
               "initial_guess": {"crank": 0.3, "rocker": 0.9}}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = pa.load_robot(write(tmp_path, with_frames(rssr(), LISTED | UNLISTED), sidecar))
    assert robot.blueprint.notes == ()


def test_the_error_notes_the_unlisted_pair_and_the_skipped_conversion(tmp_path):
    path = write(tmp_path, with_frames(rssr(), LISTED | UNLISTED),
                 rssr_sidecar(["bal", "mount"], closures=[("closedloop0_A_3D", "closedloop0_B_3D")]))
    with pytest.raises(ConvergenceError) as info:
        quietly_load(path)
    assert str(info.value).endswith("; note: the spherical conversion of 'bal' was skipped: the URDF has no moving "
                                    f"joint of that name (did you mean 'ball'?); note: {UNLISTED_NOTE}")


# -- joints named as ball joints that stay hinges ----------------------------------------------
def misnamed_ball_sidecar(tmp_path):
    """The ball joint misspelt in the URDF (sherical_ball), and no joint_name at all."""
    urdf_text = rssr().replace('joint name="ball"', 'joint name="sherical_ball"')
    sidecar = {"closed_loop": [["rod_end", "rocker_end"]], "type": ["3d"], "name_mot": ["crank"]}
    return write(tmp_path, urdf_text, sidecar)


def test_a_joint_named_as_a_ball_joint_but_not_converted_is_noted(tmp_path):
    assert blueprint_of(misnamed_ball_sidecar(tmp_path)).notes == (
        "joint(s) sherical_ball of the URDF are named as ball joints but have one degree of freedom, and joint_name "
        "does not convert them",)


def test_the_suggestion_of_a_skipped_conversion_is_noted_once(tmp_path):
    """ball is what 'bal' should have been: the skipped conversion names it, not the ball-joint note."""
    notes = blueprint_of(write(tmp_path, rssr().replace('joint name="ball"', 'joint name="spherical"'),
                               rssr_sidecar(["spherica", "mount"]))).notes
    assert notes == ("the spherical conversion of 'spherica' was skipped: the URDF has no moving joint of that name "
                     "(did you mean 'spherical'?)",)


def test_a_joint_named_as_a_ball_joint_is_noted_in_the_error(tmp_path):
    with pytest.raises(pa.ParallelAdaptiveError, match=r"; note: joint\(s\) sherical_ball of the URDF are named as "
                       r"ball joints but have one degree of freedom, and joint_name does not convert them$"):
        quietly_load(misnamed_ball_sidecar(tmp_path))


# -- annotate ----------------------------------------------------------------------------------
def test_annotate_appends_the_notes_once(tmp_path):
    blueprint = blueprint_of(write(tmp_path, rssr(), rssr_sidecar(["bal", "mount"])))
    error = MobilityError(2, 1, 5, 3)
    assert blueprint.annotate(blueprint.annotate(error)) is error
    assert str(error).count("; note: ") == 1 and str(error).endswith("(did you mean 'ball'?)")
    error = ConvergenceError("the loops do not close", 0.1, 3)
    assert blueprint_of(write(tmp_path / "b", rssr(), rssr_sidecar(["ball", "mount"]))).annotate(error) is error
    assert str(error) == "the loops do not close" and (error.residual, error.iterations) == (0.1, 3)


# -- the unclosed-loops error when the fit does close them -------------------------------------------
def test_the_unclosed_loops_error_says_when_the_fit_closes_the_loops(tmp_path):
    """An RSSR that assembles: the loops are not to blame, the forward kinematics at the guess's actuation is."""
    robot = quietly_load(write(tmp_path, rssr(), rssr_sidecar(["ball", "mount"])))
    cause = ConvergenceError("forward kinematics of 'robot' did not converge: (the cause)", 1.0, 60)
    error = construction.unclosed_loops_error(robot, robot.create_data(), cause)
    assert error.residual <= 1e-10
    assert str(error).startswith("the least-squares fit of the closures of 'robot' closes its loops from its "
                                 "initial guess (closure residual ")
    assert ("the loops are not to blame, the forward kinematics at the guess's actuation fails (forward kinematics "
            "of 'robot' did not converge: (the cause)); check the actuation") in str(error)
    assert "do not close" not in str(error)

"""Sidecar and URDF values: every bad one is refused by name, none is ignored.

The five-bar's files are copied to a temporary folder and edited: its sidecar
(YAML text, or the mapping re-dumped), or its URDF. Messages are compared in full,
since users read them.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest
import yaml
from conftest import ROBOTS_DIR

from parallel_adaptive import DescriptionError, NameNotFoundError, load_robot
from parallel_adaptive.description.scenarios import load_scenario
from parallel_adaptive.description.sidecar import load_description, parse_angle
from parallel_adaptive.description.yaml_loader import MAX_BYTES, MAX_DEPTH
from parallel_adaptive.native_output import call_quietly, native_errors

FIVE_BAR = ROBOTS_DIR / "five_bar"
SIDECAR_TEXT = (FIVE_BAR / "five_bar.yaml").read_text()
URDF_TEXT = (FIVE_BAR / "five_bar.urdf").read_text()
#: Link AB's inertia in five_bar.urdf (a rod along x).
AB_INERTIA = ('ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0005669999999999999" iyz="0.0" '
              'izz="0.0005669999999999999"')


@pytest.fixture
def write_sidecar(tmp_path):
    """write_sidecar(edit=None, text=None, urdf=None) -> path of an edited five-bar sidecar.

    ``edit`` changes the sidecar's mapping, ``text`` replaces its text, ``urdf``
    replaces the text of five_bar.urdf.
    """

    def write(edit=None, text=None, urdf=None):
        (tmp_path / "five_bar.urdf").write_text(URDF_TEXT if urdf is None else urdf)
        path = tmp_path / "five_bar.yaml"
        if text is None:
            content = yaml.safe_load(SIDECAR_TEXT)
            if edit is not None:
                edit(content)
            text = yaml.safe_dump(content, sort_keys=False)
        path.write_text(text)
        return path

    return write


def refused(path, message: str, key: str | None = None) -> DescriptionError:
    """The DescriptionError of loading ``path``: its message after the file and key."""
    with pytest.raises(DescriptionError) as info:
        load_robot(path)
    where = f"{path}" + (f", key '{key}'" if key else "")
    assert str(info.value) == f"{where}: {message}"
    assert info.value.key == key
    return info.value


def scenario(name="setpoint"):
    """An edit of the five-bar's scenario ``name``: scenario(name)(function of the scenario mapping)."""
    return lambda change: lambda d: change(d["scenarios"][name])


# -- YAML ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        pytest.param("name: five_bar\n", "name: five_bar\nname: other\n",
                     "duplicate key 'name' at line 8, column 1 (first given at line 7): a key may be given once "
                     "per mapping", id="top-level"),
        pytest.param("    duration: 20.0\n  circle:", "    duration: 20.0\n    duration: 5.0\n  circle:",
                     "duplicate key 'duration' at line 50, column 5 (first given at line 49): a key may be given "
                     "once per mapping", id="in-a-scenario"),
        pytest.param("{l11: 0.18,", "{l11: 0.18, l11: 0.17,",
                     "duplicate key 'l11' at line 34, column 26 (first given at line 34): a key may be given once "
                     "per mapping", id="in-a-flow-mapping"),
    ],
)
def test_duplicate_keys_are_refused(write_sidecar, old, new, message):
    assert old in SIDECAR_TEXT
    refused(write_sidecar(text=SIDECAR_TEXT.replace(old, new, 1)), message)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        pytest.param("a: &x [1, 2]\nb: *x\n",
                     "alias *x at line 2, column 4: aliases are not accepted (they can expand without bound); "
                     "write the value out", id="alias"),
        pytest.param("".join(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]\n" for i in range(1, 10))
                     .replace("*l0", "lol"),
                     "alias *l1 at line 2, column 10: aliases are not accepted (they can expand without bound); "
                     "write the value out", id="alias-bomb"),
        pytest.param("a: {x: 1}\nb:\n  <<: {y: 2}\n",
                     "merge key << at line 3, column 3: merge keys are not accepted; write the keys out", id="merge"),
        pytest.param("name: five_bar\nyes: 1\n",
                     "key yes at line 2, column 1: keys are names, not booleans; put it in quotes", id="bool-key"),
        pytest.param("initial_guess: {1: 0.5}\n",
                     "key 1 at line 1, column 17: keys are names, not integers; put it in quotes", id="int-key"),
        pytest.param("a: " + "[" * (MAX_DEPTH + 5) + "]" * (MAX_DEPTH + 5) + "\n",
                     f"nesting deeper than {MAX_DEPTH} levels at line 1, column {MAX_DEPTH + 3} is not accepted",
                     id="deep"),
    ],
)
def test_yaml_the_loader_refuses(write_sidecar, text, message):
    refused(write_sidecar(text=text), message)


def test_an_anchor_without_alias_is_plain_yaml(write_sidecar):
    path = write_sidecar(text=SIDECAR_TEXT.replace("name: five_bar", "name: &n five_bar"))
    assert load_description(path).name == "five_bar"


def test_a_large_file_is_refused(write_sidecar):
    path = write_sidecar(text=SIDECAR_TEXT + "#" * MAX_BYTES)
    refused(path, "the sidecar is larger than 1 MiB; is it the right file?")


def test_a_binary_file_is_refused(write_sidecar):
    path = write_sidecar()
    path.write_bytes(b"name: \xff\xfe\n")
    refused(path, "the sidecar is not UTF-8 text (byte 0xff at offset 6)")


def test_exponents_without_a_dot_are_numbers(write_sidecar):
    """YAML 1.1 reads 1e1 as a string; the loader reads it as YAML 1.2 does."""
    path = write_sidecar(text=SIDECAR_TEXT.replace("duration: 20.0", "duration: 1e1", 1))
    assert load_scenario(load_robot(path), "setpoint").duration == 10.0


# -- unknown keys ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("edit", "key", "message"),
    [
        pytest.param(scenario()(lambda s: s.update(duraton=5.0)), "scenarios.setpoint",
                     "unknown key(s) ['duraton']; valid keys: adaptation, duration, gains, reference, start; "
                     "did you mean 'duration'?", id="scenario"),
        pytest.param(scenario()(lambda s: s.update(adaptation={"uncertian": ["l11"]})),
                     "scenarios.setpoint.adaptation",
                     "unknown key(s) ['uncertian']; valid keys: inertia, mass_error, nominal, uncertain; "
                     "did you mean 'uncertain'?", id="scenario-adaptation"),
        pytest.param(lambda d: d["scenarios"]["adaptation"].update(masserror=0.1), "scenarios.adaptation",
                     "unknown key(s) ['masserror']; valid keys: inertia, mass_error, nominal, uncertain; "
                     "did you mean 'mass_error'?", id="shared-adaptation"),
        pytest.param(scenario("circle")(lambda s: s["reference"].update(speed=2.0)), "scenarios.circle.reference",
                     "unknown key(s) ['speed']; valid keys: center, omega, phase, radius, type", id="circle-reference"),
        pytest.param(scenario()(lambda s: s["reference"].update(radius=0.1)), "scenarios.setpoint.reference",
                     "unknown key(s) ['radius']; valid keys: rpy, type, x, xyz", id="setpoint-reference"),
        pytest.param(lambda d: d["end_effector"].update(frames="C"), "end_effector",
                     "unknown key(s) ['frames']; valid keys: frame, task; did you mean 'frame'?", id="end-effector"),
        pytest.param(lambda d: d.update(frames={"tip": {"parent": "C", "xzy": [0, 0, 0]}}), "frames.tip",
                     "unknown key(s) ['xzy']; valid keys: parent, rpy, xyz; did you mean 'xyz'?", id="frame"),
        pytest.param(lambda d: d["closures"][0].update(planes="xy", axes="z"), "closures[0]",
                     "unknown key(s) ['axes', 'planes']; valid keys: axis, frames, name, plane, rows, type; "
                     "did you mean 'plane' for 'planes', 'axis' for 'axes'?", id="closure"),
        pytest.param(lambda d: d["parameters"].update(l11={"joint": "B", "sacle": 1.0}), "parameters.l11",
                     "unknown key(s) ['sacle']; valid keys: axis, frame, joint, scale; did you mean 'scale'?",
                     id="binding"),
        pytest.param(lambda d: d["parameter_sets"]["actual"].update(length={}), "parameter_sets.actual",
                     "unknown key(s) ['length']; valid keys: lengths, masses; did you mean 'lengths'?",
                     id="parameter-set"),
        pytest.param(lambda d: d.update(legs=[{"urdf": "five_bar.urdf", "prefx": "x_"}]), "legs[0]",
                     "unknown key(s) ['prefx']; valid keys: axis, joint, joint_name, parent, prefix, rpy, urdf, xyz; "
                     "did you mean 'prefix'?", id="leg"),
        pytest.param(lambda d: (d.pop("urdf"), d.update(source={"example_robot_datas": "x"})), "source",
                     "unknown key(s) ['example_robot_datas']; valid keys: example_robot_data; "
                     "did you mean 'example_robot_data'?", id="source"),
        pytest.param(lambda d: d.update(gravty=[0, 0, -9.81]), None,
                     "unknown key(s) ['gravty']; valid keys: actuated, closed_loop, closures, description, "
                     "end_effector, frames, gravity, initial_guess, joint_name, joint_type, joints, legs, name, "
                     "name_mot, parameter_sets, parameters, redundant, rods, scenarios, source, type, urdf, "
                     "urdf_parameter_set; "
                     "did you mean 'gravity'?",
                     id="top-level"),
    ],
)
def test_unknown_keys_at_every_level(write_sidecar, edit, key, message):
    refused(write_sidecar(edit), message, key)


# -- values of scenarios ---------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "change", "key", "message"),
    [
        ("setpoint", {"duration": "long"}, "duration", "duration [s] must be a positive number, got 'long'"),
        ("setpoint", {"duration": -5.0}, "duration", "duration [s] must be a positive number, got -5.0"),
        ("setpoint", {"duration": 0}, "duration", "duration [s] must be a positive number, got 0"),
        ("setpoint", {"duration": math.inf}, "duration", "duration [s] must be a positive number, got inf"),
        ("setpoint", {"duration": math.nan}, "duration", "duration [s] must be a positive number, got nan"),
        ("setpoint", {"duration": True}, "duration", "duration [s] must be a positive number, got True"),
        ("setpoint", {"reference": {"type": "setpoint", "x": [0.1, "y"]}}, "reference.x[1]",
         "expected a finite number, got 'y'"),
        ("setpoint", {"reference": {"type": "setpoint", "x": 0.1}}, "reference.x",
         "expected a non-empty list of numbers, got 0.1"),
        ("setpoint", {"reference": {"type": "setpoint"}}, "reference",
         "a setpoint reference needs 'x' (task coordinates), or 'xyz' and 'rpy' (a placement, for a pose task)"),
        ("setpoint", {"reference": {"type": "setpiont", "x": [0.1, 0.2]}}, "reference.type",
         "reference type must be one of setpoint, circle, pose_circle, got 'setpiont'"),
        ("setpoint", {"start": {"A": "1.2.3 deg", "E": 1.0}}, "start.A",
         "expected a finite angle such as 1.2 or \"70 deg\", got '1.2.3 deg'"),
        ("setpoint", {"start": {"A": math.nan, "E": 1.0}}, "start.A",
         "expected a finite angle such as 1.2 or \"70 deg\", got nan"),
        ("setpoint", {"start": ["A", "E"]}, "start",
         "start is 'reference' or a mapping of active joints to angles, got ['A', 'E']"),
        ("circle", {"reference": {"type": "circle", "center": [0.1, 0.25], "radius": -0.05}}, "reference.radius",
         "radius must be a positive number, got -0.05"),
        ("circle", {"reference": {"type": "circle", "center": [0.1, 0.25], "radius": "5 cm"}}, "reference.radius",
         "radius must be a positive number, got '5 cm'"),
        ("circle", {"reference": {"type": "circle", "center": [0.1, 0.25], "radius": 0.05, "omega": math.inf}},
         "reference.omega", "expected a finite number, got inf"),
        ("circle", {"reference": {"type": "circle", "center": [0.1, 0.25], "radius": 0.05, "phase": "x deg"}},
         "reference.phase", "expected a finite angle such as 1.2 or \"70 deg\", got 'x deg'"),
        ("circle", {"reference": {"type": "circle", "center": [0.1], "radius": 0.05}}, "reference.center",
         "a circle spans the first two task coordinates, got [0.1]"),
        ("setpoint", {"adaptation": {"mass_error": "10 %"}}, "adaptation.mass_error",
         "expected a finite number, got '10 %'"),
        ("setpoint", {"adaptation": {"mass_error": -1.0}}, "adaptation.mass_error",
         "mass_error must be above -1 (masses stay positive), got -1.0"),
        ("setpoint", {"adaptation": {"inertia": "rod"}}, "adaptation.inertia",
         "inertia must be rods or general, got 'rod'"),
        ("setpoint", {"adaptation": {"uncertain": "l11"}}, "adaptation.uncertain",
         "expected a list of parameter names, got 'l11'"),
        ("setpoint", {"adaptation": {"uncertain": ["l11", "l11"]}}, "adaptation.uncertain",
         "parameters are listed twice: ['l11', 'l11']"),
        ("setpoint", {"adaptation": {"nominal": 3}}, "adaptation.nominal", "expected a non-empty string, got 3"),
    ],
)
def test_bad_scenario_values(write_sidecar, name, change, key, message):
    path = write_sidecar(lambda d: d["scenarios"][name].update(change))
    refused(path, message, f"scenarios.{name}.{key}")


def test_default_scenario_must_exist(write_sidecar):
    path = write_sidecar(lambda d: d["scenarios"].update(default="setpiont"))
    refused(path, "'setpiont' is not a scenario; scenarios are: setpoint, circle", "scenarios.default")


def test_a_scenario_start_names_active_joints_only(write_sidecar):
    path = write_sidecar(lambda d: d["scenarios"]["setpoint"]["start"].update(B="10 deg"))
    with pytest.raises(NameNotFoundError, match=r'^Active joint "B" is not in five_bar\.yaml, '
                       r"scenarios\.setpoint\.start; active joints are: A, E$"):
        load_scenario(load_robot(path), "setpoint")


def test_valid_scenario_values_still_load(write_sidecar):
    def edit(d):
        d["scenarios"]["circle"]["reference"].update(phase="90 deg", omega=0)
        d["scenarios"]["circle"].update(duration=3, adaptation={"mass_error": 0.25, "uncertain": []})

    chosen = load_scenario(load_robot(write_sidecar(edit)), "circle")
    assert chosen.reference.phase == pytest.approx(math.pi / 2) and chosen.reference.omega == 0.0
    assert chosen.duration == 3.0 and chosen.adaptation.mass_error == 0.25 and chosen.adaptation.uncertain == ()
    assert chosen.adaptation.nominal == "nominal" and chosen.adaptation.inertia == "rods"  # the shared ones


# -- other values -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("edit", "key", "message"),
    [
        pytest.param(lambda d: d.update(gravity=[0.0, math.nan, 0.0]), "gravity[1]",
                     "expected a finite number, got nan", id="gravity"),
        pytest.param(lambda d: d["initial_guess"].update(A="1.2.3 deg"), "initial_guess.A",
                     "expected a finite angle such as 1.2 or \"70 deg\", got '1.2.3 deg'", id="angle-two-dots"),
        pytest.param(lambda d: d["initial_guess"].update(A="1e999 deg"), "initial_guess.A",
                     "expected a finite angle such as 1.2 or \"70 deg\", got '1e999 deg'", id="angle-overflow"),
        pytest.param(lambda d: d["initial_guess"].update(A=True), "initial_guess.A",
                     "expected a finite angle such as 1.2 or \"70 deg\", got True", id="angle-bool"),
        pytest.param(lambda d: d["parameter_sets"]["actual"]["masses"].update(AB=math.inf),
                     "parameter_sets.actual.masses.AB", "expected a finite number, got inf", id="mass"),
        pytest.param(lambda d: d["parameters"].update(l11={"joint": "B", "scale": True}), "parameters.l11.scale",
                     "expected a finite number, got True", id="scale"),
        pytest.param(lambda d: d["parameters"].update(l11={"joint": "B", "axis": [1, 0, 0]}), "parameters.l11.axis",
                     "axis must be x, y or z, got [1, 0, 0]", id="binding-axis-list"),
        pytest.param(lambda d: d["parameters"].update(l11=[]), "parameters.l11",
                     "a parameter needs at least one binding", id="no-binding"),
        pytest.param(lambda d: d["closures"][0].update(type="revolute", axis=[0, 0, 1]), "closures[0].axis",
                     "the hinge axis must be x, y or z of the second frame, got [0, 0, 1]", id="hinge-axis-list"),
        pytest.param(lambda d: d.update(urdf_parameter_set=["actual"]), "urdf_parameter_set",
                     "['actual'] is not a parameter set; sets are: actual, nominal", id="set-name-list"),
        pytest.param(lambda d: d.update(legs=[{"urdf": "five_bar.urdf", "parent": ["base"]}]), "legs[0].parent",
                     "expected a non-empty string, got ['base']", id="leg-parent"),
        pytest.param(lambda d: d.update(legs=[{"urdf": "five_bar.urdf", "joint": "revolute", "axis": [0, 0, 0]}]),
                     "legs[0].axis", "the axis of a revolute mount joint must be non-zero", id="leg-axis"),
        pytest.param(lambda d: d.update(legs={"urdf": "five_bar.urdf"}), "legs",
                     "expected a list of legs, got dict", id="legs-mapping"),
    ],
)
def test_bad_values(write_sidecar, edit, key, message):
    refused(write_sidecar(edit), message, key)


@pytest.mark.parametrize(
    ("text", "radians"),
    [("100 deg", math.radians(100.0)), ("-1.5e-1 rad", -0.15), (" 2 ", 2.0), (".5deg", math.radians(0.5)),
     ("+3.", 3.0), (1, 1.0), (-0.25, -0.25)],
)
def test_angles_that_are_read(text, radians):
    assert parse_angle(text, FIVE_BAR / "five_bar.yaml", "k") == pytest.approx(radians, rel=1e-15)


# -- URDF values -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        pytest.param('<mass value="0.21"/>', '<mass value="inf"/>',
                     "link 'AB': the mass must be a finite number >= 0 [kg], got inf", id="mass-inf"),
        pytest.param('<mass value="0.21"/>', '<mass value="nan"/>',
                     "link 'AB': the mass must be a finite number >= 0 [kg], got nan", id="mass-nan"),
        pytest.param('<mass value="0.21"/>', '<mass value="-0.21"/>',
                     "link 'AB': the mass must be a finite number >= 0 [kg], got -0.21", id="mass-negative"),
        pytest.param('<mass value="0.21"/>', '<mass value="0"/>',
                     "link 'AB': the mass is 0 but the inertia is not (ixx=0, ixy=0, ixz=0, iyy=0.000567, iyz=0, "
                     "izz=0.000567); give the mass, or a zero inertia for a massless link", id="mass-zero"),
        pytest.param(AB_INERTIA, 'ixx="0" ixy="0" ixz="0" iyy="inf" iyz="0" izz="1e-3"',
                     "link 'AB': the inertia must be finite, got ixx=0, ixy=0, ixz=0, iyy=inf, iyz=0, izz=0.001",
                     id="inertia-inf"),
        pytest.param(AB_INERTIA, 'ixx="0" ixy="0" ixz="0" iyy="-1e-3" iyz="0" izz="1e-3"',
                     "link 'AB': the inertia is not positive semi-definite (principal moments [-0.001, 0, 0.001]; "
                     "ixx=0, ixy=0, ixz=0, iyy=-0.001, iyz=0, izz=0.001)", id="inertia-negative"),
        pytest.param(AB_INERTIA, 'ixx="1e-3" ixy="2e-3" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"',
                     "link 'AB': the inertia is not positive semi-definite (principal moments [-0.001, 0.001, "
                     "0.003]; ixx=0.001, ixy=0.002, ixz=0, iyy=0.001, iyz=0, izz=0.001)", id="inertia-indefinite"),
        pytest.param(AB_INERTIA, 'ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="3e-3"',
                     "link 'AB': no rigid body has this inertia: its principal moments [0.001, 0.001, 0.003] "
                     "violate the triangle inequality (the largest exceeds the sum of the other two; ixx=0.001, "
                     "ixy=0, ixz=0, iyy=0.001, iyz=0, izz=0.003)", id="inertia-triangle"),
        pytest.param('<origin xyz="0.09 0.0 0.0"', '<origin xyz="nan 0.0 0.0"',
                     "link 'AB': the <origin> of <inertial> must be finite", id="inertial-origin"),
        pytest.param('<origin xyz="0.18 0.0 0.0"', '<origin xyz="0.18 inf 0.0"',
                     "joint 'B': the <origin> must be finite", id="joint-origin"),
        pytest.param('<axis xyz="0.0 0.0 1.0"/>', '<axis xyz="0 0 0"/>',
                     "joint 'A': the <axis> must be 3 finite numbers, not all zero, got [0.0, 0.0, 0.0]",
                     id="joint-axis"),
    ],
)
def test_unphysical_urdf_values(write_sidecar, old, new, message):
    assert old in URDF_TEXT
    path = write_sidecar(urdf=URDF_TEXT.replace(old, new, 1))
    with pytest.raises(DescriptionError) as info:
        load_robot(path)
    assert str(info.value) == f"{path.parent / 'five_bar.urdf'}: {message}"


def test_a_massless_link_is_accepted(write_sidecar):
    """Mass 0 with a zero inertia is a massless link, as one without <inertial>; rod AB takes the set's mass."""
    urdf = URDF_TEXT.replace('<mass value="0.21"/>', '<mass value="0"/>', 1).replace(
        AB_INERTIA, 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"', 1)
    path = write_sidecar(urdf=urdf)
    with pytest.raises(DescriptionError, match=r"rod 'AB' has no mass in the URDF nor in the parameter set"):
        load_robot(path, parameters=None)
    assert load_robot(path).masses["AB"] == 0.21


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        pytest.param('<mass value="0.21"/>', '<mass value="0.2_1"/>',
                     "Pinocchio's URDF parser refused part of it: Inertial: mass [0.2_1] is not a float; "
                     "Could not parse inertial element for Link [AB]", id="refused-part"),
        pytest.param('lower="-6.283185307179586"', 'lower="nan"',
                     "Pinocchio cannot build the model: The XML stream does not contain a valid URDF model. "
                     "(joint [A]: lower value (nan) is not a valid float; Could not parse limit element for joint "
                     "[A]; joint xml is not initialized correctly)", id="no-model"),
    ],
)
def test_what_only_pinocchio_refuses(write_sidecar, capfd, old, new, message):
    """yourdfpy reads these; Pinocchio's parser does not: one error, nothing printed."""
    path = write_sidecar(urdf=URDF_TEXT.replace(old, new, 1))
    with pytest.raises(DescriptionError) as info:
        load_robot(path)
    assert str(info.value) == f"{path.parent / 'five_bar.urdf'}: {message}"
    assert capfd.readouterr() == ("", "")


def test_what_only_pinocchio_refuses_in_a_leg_names_the_leg(write_sidecar, capfd):
    path = write_sidecar(lambda d: (d.pop("urdf"), d.update(legs=[{"urdf": "leg.urdf"}])))
    (path.parent / "leg.urdf").write_text(URDF_TEXT.replace('<mass value="0.21"/>', '<mass value="1_0"/>', 1))
    with pytest.raises(DescriptionError) as info:
        load_robot(path)
    assert str(info.value) == (f"{path.parent / 'leg.urdf'}: Pinocchio's URDF parser refused part of it: Inertial: "
                               "mass [1_0] is not a float; Could not parse inertial element for Link [AB]")
    assert capfd.readouterr() == ("", "")


def test_call_quietly_captures_and_restores_the_descriptors(capfd):
    assert call_quietly(os.write, 2, b"Error:   from C\n") == (16, "Error:   from C\n")
    with pytest.raises(ZeroDivisionError) as info:
        call_quietly(lambda: (os.write(1, b"partial"), 1 / 0))
    assert info.value.native_output == "partial"
    os.write(2, b"after\n")
    assert capfd.readouterr() == ("", "after\n")
    assert native_errors("Error:   one\n         at line 3 in x.cpp\nWarning: w\nError: two\n") == ["one", "two"]


# -- names ---------------------------------------------------------------------------------------
def test_a_link_named_like_the_joint_that_carries_it(write_sidecar):
    """URDF keeps links and joints apart: link "D" carried by joint "D" is one frame of the model."""
    urdf = URDF_TEXT.replace('name="CD"', 'name="D"').replace('link="CD"', 'link="D"')

    def edit(d):
        d["rods"]["D"] = d["rods"].pop("CD")
        for values in d["parameter_sets"].values():
            values["masses"]["D"] = values["masses"].pop("CD")

    robot = load_robot(write_sidecar(edit, urdf=urdf))
    five_bar = load_robot(FIVE_BAR / "five_bar.yaml")
    q = robot.forward_kinematics([1.7, 1.1])
    assert np.allclose(robot.end_effector(q), five_bar.end_effector(five_bar.forward_kinematics([1.7, 1.1])),
                       atol=1e-14)
    assert robot.masses["D"] == five_bar.masses["CD"]


def test_a_link_named_like_a_joint_elsewhere(write_sidecar):
    """Link "B" (the old BC, carried by joint B) is fine; link "A" carried by joint B is at another place."""
    urdf = URDF_TEXT.replace('name="BC"', 'name="A"').replace('link="BC"', 'link="A"')
    path = write_sidecar(urdf=urdf)
    with pytest.raises(DescriptionError) as info:
        load_robot(path)
    assert str(info.value) == (
        f"{path.parent / 'five_bar.urdf'}: a link and a joint share a name but are at different places (each is a "
        'frame of the model, and frames are found by name); given more than once: "A" (joint and link); rename all '
        "but one"
    )


def test_a_sidecar_frame_named_like_a_link(write_sidecar):
    path = write_sidecar(lambda d: d.update(frames={"BC": {"parent": "C"}}))
    refused(path, 'the model has a link named "BC" already; give the frame another name', "frames.BC")


# -- command line -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("edit", "urdf", "pattern"),
    [
        pytest.param(None, URDF_TEXT.replace('<mass value="0.21"/>', '<mass value="0.2_1"/>', 1),
                     r"five_bar\.urdf: Pinocchio's URDF parser refused part of it: Inertial: mass \[0\.2_1\]",
                     id="urdf-parser"),
        pytest.param(lambda d: d["scenarios"]["setpoint"].update(duration="long"), None,
                     r"five_bar\.yaml, key 'scenarios\.setpoint\.duration': duration \[s\] must be a positive",
                     id="scenario-value"),
        pytest.param(lambda d: d["scenarios"]["setpoint"].update(duraton=5.0), None,
                     r"five_bar\.yaml, key 'scenarios\.setpoint': unknown key\(s\) \['duraton'\]", id="scenario-key"),
    ],
)
def test_cli_prints_one_line(write_sidecar, edit, urdf, pattern):
    path = write_sidecar(edit, urdf=urdf)
    result = subprocess.run(
        [sys.executable, "-m", "parallel_adaptive", "info", str(path)], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert re.match(rf"^error: .*{pattern}", lines[0])


def test_the_shipped_sidecars_pass_the_checks():
    for folder in sorted(p for p in ROBOTS_DIR.iterdir() if p.is_dir()):
        for sidecar in folder.glob("*.yaml"):
            assert load_description(sidecar).name == folder.name


def test_a_joint_limit_without_lower_and_upper_is_read_as_the_specification_says(write_sidecar):
    """The URDF specification lets ``lower`` and ``upper`` default to 0 (robots in the
    example-parallel-robots collection rely on it); other URDF errors are still refused."""
    limit = re.compile(r'(<joint name="A" type="revolute">.*?)<limit [^>]*/>', re.S)
    urdf = limit.sub(r'\1<limit effort="10.0" velocity="20.0"/>', URDF_TEXT, count=1)
    assert urdf != URDF_TEXT
    robot = load_robot(write_sidecar(urdf=urdf))
    assert np.allclose(robot.constraint_residual(robot.default_configuration()), 0.0, atol=1e-12)
    missing_effort = limit.sub(r'\1<limit velocity="20.0"/>', URDF_TEXT, count=1)
    with pytest.raises(DescriptionError, match="invalid URDF: .*effort"):
        load_robot(write_sidecar(urdf=missing_effort))

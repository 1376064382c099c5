"""Units per task coordinate and per actuator, in every printer.

Prismatic actuators (the Stewart platform) have forces in N and rates in m/s,
revolute ones (the five-bar, the 3-RRR) torques in N·m and rates in rad/s; a robot
with one of each (a serial R-P arm written here) gets each actuator's own. A task
that holds lengths and an angle (the 3-RRR's x, y, yaw) has its position error in
mm and its angle error in deg, never one norm of both. The metrics' summary, the
reproduce table, the campaign report, the figures' axis labels (read back from
the matplotlib figures) and the command line are checked.
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
import yaml
from urdf_builder import J, urdf

import parallel_adaptive as pa
from parallel_adaptive.analysis import plotting
from parallel_adaptive.analysis.metrics import compute_metrics, error_norm, orientation_error
from parallel_adaptive.cli import main
from parallel_adaptive.description.scenarios import load_scenario
from parallel_adaptive.experiments.campaigns import run_campaign
from parallel_adaptive.experiments.campaigns.report import distributions
from parallel_adaptive.experiments.reproduce import format_metrics_table, format_metrics_text, metrics_rows, run
from parallel_adaptive.model.units import PRISMATIC, REVOLUTE, Units, joint_kind
from parallel_adaptive.references import SetPoint
from parallel_adaptive.simulation.results import SimulationResult


# -- the units of the robots ----------------------------------------------------------
def test_joint_kinds_of_pinocchio_joints():
    assert [joint_kind(n) for n in ("JointModelPX", "JointModelPZ", "JointModelPrismaticUnaligned")] == [PRISMATIC] * 3
    assert [joint_kind(n) for n in ("JointModelRX", "JointModelRZ", "JointModelRevoluteUnaligned",
                                    "JointModelRUBZ")] == [REVOLUTE] * 4
    assert joint_kind("JointModelSpherical") == "unknown"


def test_units_of_the_shipped_robots():
    five_bar, stewart, three_rrr = (pa.load_robot(name) for name in ("five_bar", "stewart", "three_rrr"))
    assert five_bar.units.effort_units == ("N·m", "N·m") and five_bar.units.rate_units == ("rad/s", "rad/s")
    assert five_bar.units.task_units == ("m", "m") and not five_bar.units.angle_rows
    assert stewart.units.effort_units == ("N",) * 6 and stewart.units.rate_units == ("m/s",) * 6
    assert stewart.units.coordinate_units == ("m",) * 6 and stewart.units.effort_name == "force"
    assert stewart.units.task_units == ("m", "m", "m", "rad", "rad", "rad")
    assert three_rrr.units.task_units == ("m", "m", "rad") and three_rrr.units.mixed_task
    assert three_rrr.units.position_rows == (0, 1) and three_rrr.units.angle_rows == (2,)


# -- a robot with a revolute and a prismatic actuator -----------------------------------
def _rp_arm(folder):
    """A serial arm in the horizontal plane: R about z, then P along the arm; task x, y of its tip."""
    joints = [J("R", "revolute", "base", "arm", rod=(0.2, 0.0, 0.0)),
              J("P", "prismatic", "arm", "slider", xyz=(0.2, 0.0, 0.0), axis=(1.0, 0.0, 0.0), rod=(0.1, 0.0, 0.0))]
    (folder / "rp.urdf").write_text(urdf("rp", joints, frames={"tip": ("slider", (0.1, 0.0, 0.0))}))
    sidecar = {"name": "rp", "urdf": "rp.urdf", "gravity": [0.0, 0.0, -9.81], "actuated": ["R", "P"],
               "end_effector": {"frame": "tip", "task": ["x", "y"]}, "initial_guess": {"R": 0.3, "P": 0.05}}
    path = folder / "rp.yaml"
    path.write_text(yaml.safe_dump(sidecar, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def rp(tmp_path_factory):
    """The R-P arm and a short run under constant efforts: 0.1 N·m at R, 2 N at P."""
    path = _rp_arm(tmp_path_factory.mktemp("rp"))
    robot = pa.load_robot(path)
    result = pa.simulate(robot, lambda t, q, v: np.array([0.1, 2.0]), SetPoint(robot.end_effector(
        robot.default_configuration()) + [0.01, 0.0]), 0.05, 1e-3, progress=False)
    return path, robot, result


def test_a_mixed_robot_has_each_actuators_units(rp):
    _, robot, result = rp
    assert robot.units.actuators == (REVOLUTE, PRISMATIC)
    assert result.meta["actuator_types"] == ["revolute", "prismatic"]
    metrics = compute_metrics(result)
    summary = metrics.summary()
    assert "R 0.1 N·m, P 2 N" in summary.splitlines()[5]  # rms force/torque
    assert "(all N·m: 0.1, all N: 2)" in summary
    rates = next(line for line in summary.splitlines() if line.startswith("rate variation"))
    assert " rad/s, P " in rates and rates.split("(speed")[0].rstrip().endswith("m/s")
    assert [group[:2] for group in metrics.effort_groups()] == [("N·m", pytest.approx(0.1)), ("N", pytest.approx(2.0))]
    table = format_metrics_table(metrics_rows([("push", "constant", metrics)]))
    assert "rms τ [N·m]" in table and "rms τ [N]" in table and "angle" not in table
    rows = metrics_rows([("push", "constant", metrics)])
    assert rows[0]["rms_torque_Nm"] == pytest.approx(0.1) and rows[0]["rms_force_N"] == pytest.approx(2.0)


def _captured_figures(monkeypatch):
    """The figures the plotting module saves, kept for reading back."""
    figures = []
    save = plotting.save_figure

    def keep(figure, path, **options):
        figures.append(figure)
        return save(figure, path, **options)

    monkeypatch.setattr(plotting, "save_figure", keep)
    return figures


def _labels(figure):
    return [axes.get_ylabel() for axes in figure.axes]


def _legends(axes):
    return [text.get_text() for text in axes.get_legend().get_texts()]


def test_figures_of_a_mixed_robot_label_each_actuator(rp, tmp_path, monkeypatch):
    _, _, result = rp
    figures = _captured_figures(monkeypatch)
    plotting.plot_result(result, tmp_path / "rp.png")
    overview = figures.pop()
    bottom = overview.axes[3:6]
    assert [axes.get_ylabel() for axes in bottom] == ["active coordinates [rad, m]", "active rates [rad/s, m/s]",
                                                      "forces/torques τ [N·m, N]"]
    assert _legends(bottom[2]) == ["R [N·m]", "P [N]"] and _legends(bottom[0]) == ["R [rad]", "P [m]"]
    paths = plotting.plot_paper_figures({"run": result}, "push", tmp_path)
    labels = {path.stem.split("_push_")[1]: _labels(figure)[0] for path, figure in zip(paths, figures, strict=True)}
    assert labels["q_R"] == "q_R [rad]" and labels["q_P"] == "q_P [m]"
    assert labels["qdot_R"] == "q̇_R [rad/s]" and labels["qdot_P"] == "q̇_P [m/s]"
    assert labels["torque_R"] == "τ_R [N·m]" and labels["torque_P"] == "τ_P [N]"
    assert labels["path"] == "y [m]" and labels["speed"] == "|ṗ| [m/s]"
    assert "angle_error" not in labels


def test_cli_info_of_a_mixed_robot(rp, capsys):
    path, _, _ = rp
    assert main(["info", str(path)]) == 0
    printed = capsys.readouterr().out
    assert "actuators    revolute (rad, rad/s, N·m): R; prismatic (m, m/s, N): P" in printed
    assert "task         x [m], y [m] of frame tip" in printed


# -- a task of lengths and an angle: the 3-RRR ---------------------------------------------
def _planar_result(yaw_error: float) -> SimulationResult:
    """Constant errors of 2 mm in x and ``yaw_error`` [rad] in yaw, on a 3-RRR-like run of 1 s."""
    t = np.linspace(0.0, 1.0, 101)
    x_desired = np.tile([0.01, 0.02, 0.3], (t.size, 1))
    x = x_desired + [0.002, 0.0, yaw_error]
    meta = {"robot": "planar", "active_joints": ["a", "b", "c"], "actuator_types": ["revolute"] * 3,
            "idx_q_active": [0, 1, 2], "idx_v_active": [0, 1, 2], "task_coordinates": ["x", "y", "yaw"]}
    result = SimulationResult(t=t, q=np.zeros((t.size, 3)), v=np.zeros((t.size, 3)), x=x,
                              x_dot=np.zeros((t.size, 3)), tau=np.ones((t.size, 3)), x_desired=x_desired, meta=meta)
    result._count = t.size
    return result


def test_a_yaw_error_is_an_angle_not_millimetres():
    metrics = compute_metrics(_planar_result(0.1))
    # one norm of both would be |(0.002, 0.1)| = 0.10002, "100 mm"
    assert metrics.rms_error == pytest.approx(0.002) and metrics.final_error == pytest.approx(0.002)
    assert metrics.settling_time == math.inf  # 2 mm is outside the 1 mm band
    assert metrics.orientation_rms_error == pytest.approx(0.1) and metrics.orientation_final_error == pytest.approx(0.1)
    summary = metrics.summary()
    assert "100 mm" not in summary and "rms |p-p_d|        2 mm" in summary
    assert f"rms angle error    {math.degrees(0.1):.4g} deg" in summary
    # an angle error across ±π is the short way round
    np.testing.assert_allclose(orientation_error(_planar_result(2 * math.pi - 0.1)), 0.1, rtol=1e-9)
    np.testing.assert_allclose(error_norm(_planar_result(0.1)), 0.002)
    table = format_metrics_text(metrics_rows([("hold", "none", metrics)]))
    assert "rms angle error [deg]" in table and "rms |p−p_d| [mm]" in table
    rows = metrics_rows([("hold", "none", metrics)])
    assert rows[0]["rms_angle_error_deg"] == pytest.approx(math.degrees(0.1))
    assert rows[0]["rms_error_mm"] == pytest.approx(2.0)


def test_planar_figures_have_the_angle_error_apart(tmp_path, monkeypatch):
    figures = _captured_figures(monkeypatch)
    paths = plotting.plot_paper_figures({"run": _planar_result(0.1)}, "hold", tmp_path)
    labels = {path.stem.split("_hold_")[1]: _labels(figure) for path, figure in zip(paths, figures, strict=True)}
    assert labels["error"] == ["|p − p_d| [mm]", "|p − p_d| [mm], log scale"]
    assert labels["angle_error"] == ["angle error [deg]", "angle error [deg], log scale"]
    assert labels["path"] == ["y [m]"] and labels["torque_a"] == ["τ_a [N·m]"]
    plotting.plot_result(_planar_result(0.1), tmp_path / "overview.png")
    overview = figures[-1]
    assert "angle error [deg] (dashed)" in _labels(overview)
    assert "|p − p_d| [mm]" in _labels(overview)


def test_cli_simulate_of_the_3rrr_prints_the_yaw_in_degrees(tmp_path, capsys):
    assert main(["simulate", "three_rrr", "--duration", "0.02", "--out", str(tmp_path / "run.npz")]) == 0
    lines = capsys.readouterr().out.splitlines()
    line = {text[:19].strip(): text[19:] for text in lines}
    assert line["rms |p-p_d|"].endswith("mm)") and line["rms angle error"].split()[1] == "deg"
    assert line["rms torque"].split("(")[0].rstrip().endswith("N·m")
    assert line["rate variation"].split("(")[0].rstrip().endswith("rad/s")


def test_campaign_of_the_3rrr_records_and_reports_the_angle(tmp_path):
    run_campaign("three_rrr", 1, "backstepping", duration=0.02, executor="serial", progress=False, out_dir=tmp_path)
    with open(tmp_path / "runs.csv", newline="") as stream:
        row = next(csv.DictReader(stream))
    assert float(row["orientation_rms_error"]) > 0.0 and float(row["rms_error"]) > 0.0
    report = (tmp_path / "report.md").read_text()
    assert "| rms angle error [deg] |" in report and "| rms \\|p−p_d\\| [mm] |" in report
    assert "| peak \\|τ\\| [N·m] |" in report and "| torque limit [N·m] |" in report


# -- prismatic actuators: the Stewart platform -----------------------------------------------
@pytest.fixture(scope="module")
def stewart_run():
    truth = pa.load_robot("stewart")
    return truth, run(truth, load_scenario(truth, None), "backstepping", 0.02)


def test_a_prismatic_robot_prints_newtons_and_metres_per_second(stewart_run):
    _, item = stewart_run
    summary = item.metrics.summary()
    lines = {text[:19].strip(): text[19:] for text in summary.splitlines()}
    assert lines["rms force"].split("(")[0].rstrip().endswith(" N")
    assert lines["peak |force|"].endswith(" N") and lines["force variation"].split("(")[0].rstrip().endswith(" N")
    assert lines["rate variation"].split("(")[0].rstrip().endswith(" m/s")
    assert "N·m" not in summary and "rad/s" not in summary and "N m" not in summary
    assert lines["rms angle error"].split()[1] == "deg"
    assert " N)" in repr(item.metrics)
    table = format_metrics_table(metrics_rows([("pose", "backstepping", item.metrics)]))
    assert "rms τ [N]" in table and "peak \\|τ\\| [N]" in table and "N·m" not in table
    assert "rms angle error [deg]" in table


def test_figures_of_a_prismatic_robot(stewart_run, tmp_path, monkeypatch):
    _, item = stewart_run
    figures = _captured_figures(monkeypatch)
    plotting.plot_result(item.result, tmp_path / "stewart.png")
    overview = figures.pop()
    assert overview.axes[0].get_xlabel() == "x [m]" and overview.axes[0].get_ylabel() == "y [m]"
    assert [axes.get_ylabel() for axes in overview.axes[3:6]] == ["active coordinates [m]", "active rates [m/s]",
                                                                  "forces τ [N]"]
    assert overview._suptitle.get_text() == "stewart: backstepping, completed"
    plotting.plot_paper_figures({"run": item.result}, "pose", tmp_path)
    by_label = {_labels(figure)[0] for figure in figures}
    assert "τ_leg1_slider [N]" in by_label and "q̇_leg1_slider [m/s]" in by_label and "q_leg1_slider [m]" in by_label
    assert "angle error [deg]" in by_label
    titles = [figure.axes[0].get_title() for figure in figures]
    assert any(title.startswith("Fig. ") and "Force at joint leg1_slider" in title for title in titles)


def test_cli_info_of_the_stewart_and_the_five_bar(capsys):
    assert main(["info", "stewart"]) == 0
    printed = capsys.readouterr().out
    assert "prismatic (m, m/s, N): leg1_slider, " in printed
    assert "task         pose: position p [m], orientation R [rad] of frame" in printed
    assert main(["info", "five_bar"]) == 0
    printed = capsys.readouterr().out
    assert "actuators    revolute (rad, rad/s, N·m): A, E" in printed and "x [m], y [m] of frame C" in printed


def test_campaign_report_rows_in_the_robots_units():
    stewart = pa.load_robot("stewart").units
    labels = [label for _, label, _, _ in distributions(stewart)]
    assert "peak \\|τ\\| [N]" in labels and "rms angle error [deg]" in labels
    mixed = Units.of(("x", "y"), ("R", "P"), (REVOLUTE, PRISMATIC))
    assert "peak \\|τ\\| [N·m, N]" in [label for _, label, _, _ in distributions(mixed)]
    assert mixed.effort_groups() == {"N·m": (0,), "N": (1,)}

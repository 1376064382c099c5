"""Metrics on hand-computable runs, the Lyapunov law on a short run, the run commands.

Synthetic results (an exponentially decaying error, a sine torque) have metrics in
closed form; the Lyapunov function of the adaptive backstepping law must lose
exactly ``∫(k1|e|² + k2|ρ|²) dt`` up to the O(dt) error of 1 kHz sampling. The
long ``reproduce`` command is not run here, only its table writer.
"""

from __future__ import annotations

import csv
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

import parallel_adaptive as pa
from parallel_adaptive.analysis.metrics import compute_metrics, lyapunov, settling_time, total_variation
from parallel_adaptive.analysis.plotting import plot_paper_figures, plot_result
from parallel_adaptive.cli import main
from parallel_adaptive.description.scenarios import load_scenario
from parallel_adaptive.experiments.reproduce import (
    TABLE_COLUMNS,
    format_metrics_text,
    metrics_rows,
    write_metrics_table,
)
from parallel_adaptive.simulation.results import SimulationResult

DT = 1e-3  # [s]


def synthetic_result(t, error, tau, x_dot=None, estimates=None, name="fake", status="completed"):
    """A SimulationResult of a 2-joint robot whose task error along x is ``error``."""
    n = t.size
    x_desired = np.tile([0.1, 0.28], (n, 1))
    x = x_desired + np.c_[error, np.zeros(n)]
    q = np.c_[np.linspace(0.0, 1.0, n), np.zeros(n), np.linspace(1.0, 0.5, n)]
    meta = {"robot": "fake", "controller": name, "active_joints": ["A", "E"], "actuator_types": ["revolute"] * 2,
            "idx_q_active": [0, 2], "idx_v_active": [0, 2], "task_coordinates": ["x", "y"]}
    result = SimulationResult(t=t, q=q, v=np.gradient(q, t, axis=0), x=x,
                              x_dot=np.zeros((n, 2)) if x_dot is None else x_dot, tau=tau, x_desired=x_desired,
                              estimates=estimates, status=status, meta=meta)
    result._count = n
    return result


@pytest.fixture
def decay():
    """|e| = e0 exp(−t/T) over 10 s, τ = (sin t, 0.3)."""
    t = np.arange(0.0, 10.0 + DT / 2, DT)
    e0, time_constant = 0.04, 0.8  # [m], [s]
    tau = np.c_[np.sin(t), np.full(t.size, 0.3)]
    result = synthetic_result(t, e0 * np.exp(-t / time_constant), tau)
    return SimpleNamespace(t=t, e0=e0, T=time_constant, result=result)


def test_exponential_decay_has_closed_form_metrics(decay):
    m = compute_metrics(decay.result)
    e0, T, end = decay.e0, decay.T, decay.t[-1]
    assert m.settling_time == pytest.approx(T * math.log(e0 / 1e-3), abs=DT)
    assert m.max_error == pytest.approx(e0)
    assert m.final_error == pytest.approx(e0 * math.exp(-end / T))
    assert m.integral_error == pytest.approx(e0 * T * (1 - math.exp(-end / T)), rel=1e-6)
    # mean of e0² exp(−2t/T) over the samples ≈ its time average (rectangle rule, O(dt/T))
    assert m.rms_error == pytest.approx(e0 * math.sqrt(T / (2 * end) * (1 - math.exp(-2 * end / T))), rel=1e-3)
    start = 0.8 * end
    window = e0**2 * T / 2 * (math.exp(-2 * start / T) - math.exp(-2 * end / T)) / (end - start)
    assert m.rms_error_final == pytest.approx(math.sqrt(window), rel=1e-2)
    assert m.duration == pytest.approx(end)
    assert m.status == "completed" and m.controller == "fake" and m.joints == ("A", "E")


def test_torque_metrics_of_a_sine_and_a_constant():
    t = np.linspace(0.0, 2 * math.pi, 6284)
    tau = np.c_[np.sin(t), np.full(t.size, -0.5)]
    m = compute_metrics(synthetic_result(t, np.zeros(t.size), tau))
    np.testing.assert_allclose(m.rms_torque, [1 / math.sqrt(2), 0.5], rtol=1e-3)
    np.testing.assert_allclose(m.peak_torque, [1.0, 0.5], rtol=1e-6)
    np.testing.assert_allclose(m.torque_variation, [4.0, 0.0], atol=1e-5)  # up 1, down 2, up 1
    assert m.rms_torque_all == pytest.approx(math.sqrt((0.5 + 0.25) / 2), rel=1e-3)
    assert m.peak_torque_all == pytest.approx(1.0)
    assert m.torque_variation_all == pytest.approx(4.0, abs=1e-5)
    assert m.settling_time == 0.0  # never outside the band
    np.testing.assert_allclose(m.rate_variation, [0.0, 0.0], atol=1e-9)  # constant rates


def test_settling_time_takes_the_last_exit():
    t = np.arange(6) * 0.5
    assert settling_time(t, np.array([5, 0.5, 5, 0.5, 0.5, 0.5]) * 1e-3) == 1.5
    assert settling_time(t, np.full(6, 2e-3)) == math.inf
    assert settling_time(t, np.array([0.5, 0.5, 0.5, 0.5, 0.5, 2.0]) * 1e-3) == math.inf
    assert settling_time(t, np.full(6, 0.5e-3)) == 0.0
    assert settling_time(t, np.array([5, 5, 5, 5, 5, 5]) * 1e-3, tolerance=6e-3) == 0.0
    np.testing.assert_allclose(total_variation(np.array([0.0, 1.0, -1.0, 2.0])), 6.0)


def test_never_settling_error_and_plain_dict(decay):
    t = decay.t
    result = synthetic_result(t, np.full(t.size, 2e-3), decay.result.tau, status="diverged")
    m = compute_metrics(result)
    assert m.settling_time == math.inf and m.status == "diverged"
    plain = m.as_dict()
    assert isinstance(plain["rms_torque"], list) and plain["theta1_error"] is None
    json.dumps(plain)  # serialisable
    assert "settling to 1 mm" in m.summary()


def test_parameter_errors_against_the_truth(decay):
    t = decay.t
    estimates = np.tile([1.0, 2.0, 0.2, 0.2], (t.size, 1))
    estimates[-1] = [1.5, 2.0, 0.18, 0.25]
    result = synthetic_result(t, np.zeros(t.size), decay.result.tau, estimates=estimates)
    parametrization = SimpleNamespace(dynamic_parameters=lambda robot: np.array([1.0, 1.0]),
                                      kinematic_parameters=lambda robot: np.array([0.18, 0.21]))
    m = compute_metrics(result, truth=object(), parametrization=parametrization)
    np.testing.assert_allclose(m.theta1_error, [0.5, 1.0])
    np.testing.assert_allclose(m.theta7_error, [0.0, 0.04], atol=1e-15)
    assert m.theta1_error_norm == pytest.approx(math.hypot(0.5, 1.0))
    assert m.theta1_relative_error == pytest.approx(math.hypot(0.5, 1.0) / math.sqrt(2))
    assert m.theta7_relative_error == pytest.approx(0.04 / math.hypot(0.18, 0.21))
    assert m.theta7_initial_error_norm == pytest.approx(math.hypot(0.02, 0.01))
    assert math.isnan(m.lyapunov_initial)  # no ρ recorded


@pytest.fixture(scope="module")
def five_bar_setpoint():
    truth = pa.load_robot("five_bar")
    scenario = load_scenario(truth, "setpoint")
    nominal = scenario.nominal_robot(truth)
    parametrization = pa.LinearParametrization(nominal, scenario.adaptation.uncertain,
                                               inertia=scenario.adaptation.inertia)
    return truth, scenario, parametrization


def _lyapunov_mismatch(truth, scenario, parametrization, dt):
    controller = pa.AdaptiveBackstepping(parametrization, k2=3.0)
    result = pa.simulate(truth, controller, scenario.reference, 0.2, dt, q0=scenario.initial_configuration(truth),
                         control_period=dt, progress=False)
    V = lyapunov(result, truth, parametrization)
    rate = controller.k1 * np.sum(result.error**2, axis=1) + controller.k2 * np.sum(result.signals["rho"] ** 2, axis=1)
    dissipated = np.sum(0.5 * (rate[1:] + rate[:-1]) * np.diff(result.t))
    return V, (V[0] - V[-1]) / dissipated - 1.0, result


def test_lyapunov_loses_what_the_law_dissipates(five_bar_setpoint):
    """V(0) − V(T) = ∫(k1|e|² + k2|ρ|²) dt, up to an O(dt) sampling error."""
    truth, scenario, parametrization = five_bar_setpoint
    V, coarse, result = _lyapunov_mismatch(truth, scenario, parametrization, 1e-3)
    _, fine, _ = _lyapunov_mismatch(truth, scenario, parametrization, 5e-4)
    assert np.all(np.diff(V) < 0)
    assert abs(coarse) < 0.1
    assert abs(fine) == pytest.approx(abs(coarse) / 2, rel=0.3)  # first order in the sampling period
    m = compute_metrics(result, truth, parametrization)
    assert m.lyapunov_initial == pytest.approx(V[0]) and m.lyapunov_final == pytest.approx(V[-1])
    assert m.theta7_initial_error_norm == pytest.approx(math.hypot(0.02, 0.01))  # l11, l21: 0.2 vs 0.18, 0.21


def test_lyapunov_needs_rho(decay, five_bar_setpoint):
    truth, _, parametrization = five_bar_setpoint
    with pytest.raises(pa.InvalidInputError, match="rho"):
        lyapunov(decay.result, truth, parametrization, 1.0, 1.0)


def test_cli_simulate_writes_a_result_that_loads(tmp_path, capsys):
    out = tmp_path / "run.npz"
    assert main(["simulate", "five_bar", "--duration", "0.05", "--out", str(out), "--plot"]) == 0
    printed = capsys.readouterr().out
    assert "rms |e|" in printed and "Lyapunov V" in printed
    result = pa.load_result(out)
    assert result.completed and result.t[-1] == pytest.approx(0.05)
    assert result.meta["controller"] == "backstepping" and result.meta["parameter_set"] == "actual"
    assert result.estimates is not None and "rho" in result.signals
    assert (tmp_path / "run.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--scenario", "spiral"], 'Scenario "spiral" is not in five_bar.yaml; scenarios are: circle, setpoint'),
        (["--parameters", "guess"], "guess"),
        (["--duration", "-1"], "--duration must be a positive number of seconds, got -1.0"),
    ],
)
def test_cli_simulate_errors_are_one_line(tmp_path, capsys, arguments, message):
    assert main(["simulate", "five_bar", "--out", str(tmp_path / "x.npz"), *arguments]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and message in err
    assert not (tmp_path / "x.npz").exists()


def test_cli_simulate_rejects_an_unknown_controller(tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        main(["simulate", "five_bar", "--controller", "lqr", "--out", str(tmp_path / "x.npz")])
    assert stop.value.code == 2
    assert "invalid choice: 'lqr'" in capsys.readouterr().err


def test_metrics_table_of_fake_runs(tmp_path, decay):
    t = decay.t
    never = synthetic_result(t, np.full(t.size, 2e-3), decay.result.tau, name="slow", status="diverged")
    entries = [("setpoint", "fast", compute_metrics(decay.result)), ("circle", "slow", compute_metrics(never))]
    paths = write_metrics_table(entries, tmp_path)
    assert [p.name for p in paths] == ["metrics.csv", "metrics.md", "metrics.json"]
    with open(tmp_path / "metrics.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert [r["scenario"] for r in rows] == ["setpoint", "circle"]
    assert list(rows[0]) == ["scenario", "controller", "status"] + [column for _, column, _, _ in TABLE_COLUMNS]
    assert float(rows[0]["rms_error_mm"]) == pytest.approx(1e3 * entries[0][2].rms_error)
    assert float(rows[0]["settling_time_1mm_s"]) == pytest.approx(decay.T * math.log(decay.e0 / 1e-3), abs=DT)
    assert rows[1]["settling_time_1mm_s"] == "inf" and rows[1]["status"] == "diverged"
    markdown = (tmp_path / "metrics.md").read_text().splitlines()
    assert len(markdown) == 4 and markdown[0].startswith("| scenario | controller | rms \\|e\\| [mm]")
    assert "| circle | slow (diverged) |" in markdown[3] and "never" in markdown[3]
    assert "– |" in markdown[3]  # no parameter errors without the truth
    full = json.loads((tmp_path / "metrics.json").read_text())
    assert full[0]["controller"] == "fast" and len(full[0]["rms_torque"]) == 2
    text = format_metrics_text(metrics_rows(entries))
    assert text.splitlines()[0].split() == ["setpoint/fast", "circle/slow", "(diverged)"]


def test_paper_figure_set_of_fake_runs(tmp_path, decay):
    t = decay.t
    other = synthetic_result(t, decay.e0 * np.exp(-t / 0.5), decay.result.tau, name="other")
    paths = plot_paper_figures({"one": decay.result, "two": other}, "setpoint", tmp_path)
    names = [p.name for p in paths]
    assert names == [f"fig{n:02d}_setpoint_{stem}.png" for n, stem in zip(
        range(4, 13), ["path", "error", "speed", "q_A", "q_E", "qdot_A", "qdot_E", "torque_A", "torque_E"],
        strict=True)]
    assert all(p.stat().st_size > 0 for p in paths)
    circle = plot_paper_figures({"one": decay.result}, "circle", tmp_path)
    assert circle[0].name == "fig13_circle_path.png" and circle[-1].name == "fig21_circle_torque_E.png"
    assert plot_result(decay.result, tmp_path / "overview.npz").name == "overview.png"

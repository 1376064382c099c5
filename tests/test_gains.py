"""Scale-free gains of the backstepping law, and the check of its sampled loop.

* The defaults carry over: with ``Gains()`` and no per-robot tuning, the default
  set point of every robot in robots/ settles in 10 s below 1 % of its initial
  error, with finite torques; so do copies of robots whose masses are scaled by
  1e-3 and 1e3.
* Dynamic similarity: scaling every mass (and inertia) by μ scales M1, G1 and the
  nominal parameters by μ, and the normalization scales K2, P and Γ1 by μ and Γ7 by
  1/μ, so the closed loop is the same motion with torques times μ.
* The normalization does what docs/gains.md says: with an exact model and a small
  step, the task error follows ``ÿ + 2ζω ẏ + ω² y = 0``.
* With matrix gains the Lyapunov function ``V = ½eᵀPe + ½ρᵀM1ρ + ½θ̃ᵀΓ⁻¹θ̃`` loses
  ``∫ (k1 eᵀPe + ρᵀK2ρ) dt``.
* The sampled-loop criterion: the critical period of the linearized loop matches the
  Jury conditions derived by hand; the warning fires when the paper's gains make a
  gram-scale robot diverge at 1 kHz and names a period at which the run then stays
  bounded, fires for them on the Stewart platform at 1 kHz but not at 10 kHz, and
  stays silent for the defaults.
* Scenario gains are read (raw or scale-free) and malformed ones refused.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
from conftest import ROBOT_NAMES, shipped_robot

import parallel_adaptive as pa
from parallel_adaptive import AdaptiveBackstepping, Gains, LinearParametrization, SamplingWarning, SetPoint, simulate
from parallel_adaptive.analysis.metrics import lyapunov
from parallel_adaptive.controllers.gains import ScaledGains, critical_period, sampled_loop, sampling_margin
from parallel_adaptive.controllers.registry import PAPER_GAINS
from parallel_adaptive.description.scenarios import load_scenario, scenario_names
from parallel_adaptive.experiments.reproduce import make_controller

SETTLING_DURATION = 10.0  # [s], the must-hold's
SETTLED = 0.01  # of the initial error
SCENARIO_ROBOTS = [name for name in ROBOT_NAMES if scenario_names(shipped_robot(name))]


def _actual(name):
    return shipped_robot(name).with_parameter_set("actual")


def _scaled(robot, factor):
    return robot.with_parameters(masses={link: mass * factor for link, mass in robot.masses.items()})


def _settling(result) -> tuple[float, np.ndarray]:
    """First time from which |e| stays below SETTLED of its initial value, and |e|."""
    error = np.linalg.norm(result.error, axis=1)
    above = np.flatnonzero(error >= SETTLED * error[0])
    if above.size == 0:
        return 0.0, error
    return (float(result.t[above[-1] + 1]) if above[-1] + 1 < len(result.t) else math.inf), error


def _scaled_run(name: str, factor: float, duration: float = SETTLING_DURATION, gains=None, **raw):
    """The default scenario of a robot with every mass of plant and model times ``factor``."""
    actual = _actual(name)
    scenario = load_scenario(actual)
    truth = _scaled(actual, factor)
    nominal = _scaled(scenario.nominal_robot(actual), factor)
    parametrization = LinearParametrization(nominal, list(scenario.adaptation.uncertain),
                                            inertia=scenario.adaptation.inertia)
    controller = AdaptiveBackstepping(parametrization, gains=gains if raw else (gains or Gains()), **raw)
    result = simulate(truth, controller, scenario.reference, duration, q0=scenario.initial_configuration(truth),
                      progress=False)
    return controller, result


# -- the defaults carry over ----------------------------------------------------------------
@pytest.mark.parametrize("name", SCENARIO_ROBOTS)
def test_default_gains_settle_every_robot(name):
    """The controller the command line builds (make_controller, no options): scale-free
    defaults on the scenario's nominal model. Measured settling to 1 % of |e(0)|:
    2.2-3.5 s (five-bar 2.5, 3-RRR 2.8, Delta 2.2, Delta-SS 2.2, double pendulum 2.3,
    Stewart 3.5 s), |e(10 s)| below 1e-5 |e(0)|; 10 s required."""
    actual = _actual(name)
    scenario = load_scenario(actual)
    controller, _ = make_controller("backstepping", actual, scenario)
    assert controller.gains == Gains()
    with warnings.catch_warnings():
        warnings.simplefilter("error", SamplingWarning)
        result = simulate(actual, controller, scenario.reference, SETTLING_DURATION,
                          q0=scenario.initial_configuration(actual), progress=False)
    assert result.completed, result.message
    settling, error = _settling(result)
    assert error[0] > 1e-2  # a real step: 1 cm or more (m and rad mixed)
    assert settling < SETTLING_DURATION
    assert error[-1] < SETTLED * error[0]
    assert np.all(np.isfinite(result.tau)) and np.all(np.isfinite(result.estimates))


@pytest.mark.parametrize("factor", [1e-3, 1e3])
@pytest.mark.parametrize("name", ["five_bar", "double_pendulum"])
def test_default_gains_settle_scaled_robots(name, factor):
    """Masses times 1e-3 (grams) and 1e3 (a tonne): the same defaults settle, and the
    motion is that of the unscaled robot (dynamic similarity) with torques times the
    factor. Measured: errors equal to 3e-14 of |e(0)|, torques to 2e-14 relative."""
    _, result = _scaled_run(name, factor)
    _, reference = _scaled_run(name, 1.0)
    assert result.completed, result.message
    settling, error = _settling(result)
    assert settling < SETTLING_DURATION and error[-1] < SETTLED * error[0]
    assert np.all(np.isfinite(result.tau))
    np.testing.assert_allclose(result.error, reference.error, rtol=0.0, atol=1e-10 * error[0])
    np.testing.assert_allclose(result.tau, factor * reference.tau, rtol=1e-9, atol=1e-12 * factor)


def test_paper_gains_do_not_carry_over():
    """The contrast that motivates the normalization: with k1 = k2 = β = 1 the gram-scale
    five-bar leaves the loop unstable at 1 kHz (torques blow up, the run stops early),
    and the tonne-scale one is still far from the set point after 10 s."""
    with pytest.warns(SamplingWarning):
        _, light = _scaled_run("five_bar", 1e-3, 0.05, k1=1.0, k2=1.0, beta1=1.0, beta2=1.0)
    assert not light.completed or np.max(np.abs(light.tau)) > 1e3
    _, heavy = _scaled_run("five_bar", 1e3, SETTLING_DURATION, k1=1.0, k2=1.0, beta1=1.0, beta2=1.0)
    error = np.linalg.norm(heavy.error, axis=1)
    assert error[-1] > 0.1 * error[0]


# -- what the normalization means -----------------------------------------------------------
@pytest.mark.parametrize("name, step", [("five_bar", [1e-4, -5e-5]), ("three_rrr", [1e-4, 5e-5, -1e-4])])
def test_small_step_with_an_exact_model_follows_the_second_order_response(name, step):
    """Exact model (plant = model = nominal), a step of 0.1 mm (and 0.1 mrad) from rest,
    the estimates (nearly) frozen (γ = 1e-9; adapting, they add the integral action's
    third pole, docs/gains.md): linearized, every direction obeys ÿ + 2ζω ẏ + ω² y = 0 with y(0) = e0, ẏ(0) = 0, so
    e(t) = e0 e^(−ζωt) (cos ω_d t + ζω/ω_d sin ω_d t), ω_d = ω√(1 − ζ²). What remains is
    the zero-order hold's, first order in the period: at 5 kHz, measured 7e-4 (five-bar)
    and 4e-3 (3-RRR) of |e0| (3.6e-3 and 2.3e-2 at 1 kHz); 1e-2 allowed."""
    robot = shipped_robot(name)
    q0 = robot.default_configuration()
    x0 = robot.end_effector(q0)
    target = x0 + np.array(step)
    gains = Gains(bandwidth=4.0, damping=0.5, adaptation=1e-9, kinematic_adaptation=1e-9)
    controller = AdaptiveBackstepping(LinearParametrization(robot, []), gains=gains)
    h = 2e-4
    result = simulate(robot, controller, SetPoint(target), 2.0, dt=h, control_period=h, q0=q0, record_every=5,
                      progress=False)
    assert result.completed, result.message
    omega, zeta = gains.bandwidth, gains.damping
    damped = omega * math.sqrt(1.0 - zeta**2)
    t = result.t[:, None]
    expected = (x0 - target) * np.exp(-zeta * omega * t) * (np.cos(damped * t)
                                                            + zeta * omega / damped * np.sin(damped * t))
    deviation = np.max(np.linalg.norm(result.error - expected, axis=1))
    assert deviation < 1e-2 * np.linalg.norm(step)
    # the response overshoots by e^(−πζ/√(1−ζ²)) = 16 %, as a second-order system does
    along = result.error @ (x0 - target) / np.dot(x0 - target, x0 - target)
    assert along.min() == pytest.approx(-math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), abs=0.02)


def test_lyapunov_function_with_matrix_gains_loses_the_dissipated_energy():
    """Five-bar set point (true plant, nominal model) with the defaults: V never rises by
    more than the hold's share, and V(0) − V(T) = ∫ (k1 eᵀPe + ρᵀK2ρ) dt, the identity
    of docs/gains.md with the constant matrices K2, P, Γ1. Measured 0.5 % apart; 2 % allowed."""
    actual = _actual("five_bar")
    scenario = load_scenario(actual, "setpoint")
    controller, parametrization = make_controller("backstepping", actual, scenario)
    result = simulate(actual, controller, scenario.reference, 3.0, q0=scenario.initial_configuration(actual),
                      progress=False)
    V = lyapunov(result, actual, parametrization)
    scaled = controller.scaled
    e, rho = result.error, result.signals["rho"]
    dissipation = scaled.k1 * np.einsum("ti,ij,tj->t", e, scaled.P, e) + np.einsum("ti,ij,tj->t", rho, scaled.K2, rho)
    dissipated = np.sum(0.5 * (dissipation[1:] + dissipation[:-1]) * np.diff(result.t))
    assert V[0] - V[-1] == pytest.approx(dissipated, rel=0.02)
    assert np.max(np.diff(V)) <= 1e-3 * V[0]


# -- the sampled loop -----------------------------------------------------------------------
def _diagonal(m, k1, c, p) -> ScaledGains:
    """Decoupled axes: M1 = diag(m), J = I, K2 = c M1, P = p I."""
    m = np.asarray(m, dtype=float)
    return ScaledGains(k1=k1, K2=np.diag(c * m), P=p * np.eye(m.size), gamma1=np.eye(1), gamma7=np.ones(0),
                       M1=np.diag(m), J=np.eye(m.size))


@pytest.mark.parametrize("m, k1, c, p", [([1.0], 1.0, 50.0, 1.0), ([2.0, 1e-3], 1.0, 1.0, 1.0),
                                         ([0.5, 3.0], 20.0, 5.0, 4e4)])
def test_critical_period_is_the_jury_bound(m, k1, c, p):
    """Per axis the held law is v̇ = −d v − s y with d = k1 + c, s = p/m + k1 c; the
    period map has the characteristic polynomial z² − (2 − dT − sT²/2) z + (1 − dT + sT²/2),
    whose roots stay in the unit disc iff dT < 2 and sT < 2d (Jury). So the critical
    period is min over the axes of min(2/d, 2d/s)."""
    gains = _diagonal(m, k1, c, p)
    d = k1 + c
    expected = min(min(2.0 / d, 2.0 * d / (p / mi + k1 * c)) for mi in m)
    assert critical_period(gains) == pytest.approx(expected, rel=2e-3)


def test_the_paper_gains_warn_on_a_gram_scale_robot_and_name_a_period_that_works():
    """Five-bar with masses × 1e-3 and k1 = k2 = β = 1: at 1 kHz the warning fires (and the
    run blows up, see above); at the period it names the same run keeps finite torques
    and V falls."""
    with pytest.warns(SamplingWarning, match=r"sample at .* Hz or faster \(control_period <= ") as caught:
        controller, _ = _scaled_run("five_bar", 1e-3, 0.002, k1=1.0, k2=1.0, beta1=1.0, beta2=1.0)
    assert "scale-free gains" in str(caught[0].message)
    margin = sampling_margin(controller.scaled, 1e-3)
    assert margin.near and margin.damping_number > 2.0  # k2 T / λ_min(M1) far above 2: unstable
    period = margin.safe_period
    actual = _scaled(_actual("five_bar"), 1e-3)
    scenario = load_scenario(_actual("five_bar"))
    nominal = _scaled(scenario.nominal_robot(_actual("five_bar")), 1e-3)
    parametrization = LinearParametrization(nominal, list(scenario.adaptation.uncertain))
    controller = AdaptiveBackstepping(parametrization, k1=1.0, k2=1.0, beta1=1.0, beta2=1.0)
    dt = 1e-3 / math.ceil(1e-3 / period)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SamplingWarning)
        result = simulate(actual, controller, scenario.reference, 0.02, dt=dt, control_period=dt,
                          q0=scenario.initial_configuration(actual), progress=False, record_every=10)
    assert result.completed, result.message
    assert np.all(np.isfinite(result.tau)) and np.max(np.abs(result.tau)) < 1.0
    V = lyapunov(result, actual, parametrization)
    assert V[-1] < V[0]


@pytest.mark.parametrize("name", ["five_bar", "stewart"])
def test_no_warning_for_the_defaults(name):
    """Without the estimates the defaults' map is the same on every robot, with the critical
    period min(1/(ζω), 4ζ/ω) = 0.36 s of the Jury bound; with the estimates' integral
    action it is 42 ms (five-bar) and 28 ms (Stewart), 28 times 1 ms or more."""
    actual = _actual(name)
    scenario = load_scenario(actual)
    controller, _ = make_controller("backstepping", actual, scenario)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SamplingWarning)
        simulate(actual, controller, scenario.reference, 0.002, q0=scenario.initial_configuration(actual),
                 progress=False)
    margin = sampling_margin(controller.scaled, 1e-3)
    assert not margin.near and margin.critical > 0.02
    zeta, omega = Gains().damping, Gains().bandwidth
    frozen = critical_period(dataclasses.replace(controller.scaled, gravity=None))
    assert frozen == pytest.approx(min(1 / (zeta * omega), 4 * zeta / omega), rel=1e-2)


def test_the_paper_gains_warn_on_the_stewart_platform_at_1_khz_but_not_at_10_khz():
    """With k1 = k2 = β = 1 the Stewart's estimates adapt fast (β = 1 against gravity
    regressors of ~10 N per parameter): the linearized sampled loop, estimates included,
    has a spectral radius of 1.0008 at 1 kHz (a slowly growing oscillation; the study of
    docs/gains.md shows V rising there) and 0.99999 at 10 kHz. The warning fires at 1 kHz
    and not at 10 kHz; on the shipped five-bar the same gains leave a factor 28."""
    actual = _actual("stewart")
    scenario = load_scenario(actual)
    controller, _ = make_controller("backstepping", actual, scenario, dict(PAPER_GAINS))
    q0 = scenario.initial_configuration(actual)
    with pytest.warns(SamplingWarning, match="use the scale-free gains"):
        simulate(actual, controller, scenario.reference, 0.002, q0=q0, progress=False)
    assert np.max(np.abs(np.linalg.eigvals(sampled_loop(controller.scaled, 1e-3)))) > 1.0
    assert np.max(np.abs(np.linalg.eigvals(sampled_loop(controller.scaled, 1e-4)))) < 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("error", SamplingWarning)
        simulate(actual, controller, scenario.reference, 0.002, dt=1e-4, control_period=1e-4, q0=q0,
                 progress=False)
    five_bar = _actual("five_bar")
    controller, _ = make_controller("backstepping", five_bar, load_scenario(five_bar), dict(PAPER_GAINS))
    with warnings.catch_warnings():
        warnings.simplefilter("error", SamplingWarning)
        simulate(five_bar, controller, load_scenario(five_bar).reference, 0.002,
                 q0=load_scenario(five_bar).initial_configuration(five_bar), progress=False)
    assert sampling_margin(controller.scaled, 1e-3).ratio < 0.05


def test_a_high_bandwidth_warns_and_names_a_lower_one():
    actual = _actual("five_bar")
    scenario = load_scenario(actual)
    controller, _ = make_controller("backstepping", actual, scenario, {"bandwidth": 600.0})
    with pytest.warns(SamplingWarning, match=r"or lower the bandwidth to (\d+(\.\d+)?) rad/s or less") as caught:
        simulate(actual, controller, scenario.reference, 0.002, q0=scenario.initial_configuration(actual),
                 progress=False)
    bandwidth = float(str(caught[0].message).split("lower the bandwidth to ")[1].split(" ")[0])
    controller, _ = make_controller("backstepping", actual, scenario, {"bandwidth": 0.99 * bandwidth})
    with warnings.catch_warnings():
        warnings.simplefilter("error", SamplingWarning)
        simulate(actual, controller, scenario.reference, 0.002, q0=scenario.initial_configuration(actual),
                 progress=False)


# -- the API and the scenarios' gains ----------------------------------------------------------
def test_raw_and_scale_free_gains_are_not_mixed():
    parametrization = LinearParametrization(shipped_robot("five_bar"), [])
    with pytest.raises(pa.InvalidInputError, match="not both: got gains and k2"):
        AdaptiveBackstepping(parametrization, k2=2.0, gains=Gains())
    with pytest.raises(pa.InvalidInputError, match=r"^gains: damping must be a number in \(0, 1\), got 1.0$"):
        Gains(damping=1.0)
    with pytest.raises(pa.InvalidInputError, match="unknown key"):
        AdaptiveBackstepping(parametrization, gains={"omega": 2.0})
    with pytest.raises(pa.InvalidInputError, match="not both"):
        make_controller("backstepping", _actual("five_bar"), load_scenario(_actual("five_bar")),
                        {"k1": 1.0, "bandwidth": 2.0})


def _sidecar_with_gains(tmp_path, gains: str):
    """The five-bar's sidecar with ``gains`` added to its set point."""
    source = shipped_robot("five_bar").description.path
    folder = tmp_path / "five_bar"
    folder.mkdir(parents=True)
    for path in source.parent.iterdir():
        if path.is_file():
            (folder / path.name).write_bytes(path.read_bytes())
    text = (folder / source.name).read_text()
    marker = "    duration: 20.0\n  circle:"
    assert marker in text
    (folder / source.name).write_text(text.replace(marker, f"    duration: 20.0\n    gains: {gains}\n  circle:"))
    return folder / source.name


def test_scenario_gains_are_used(tmp_path):
    raw = pa.load_robot(_sidecar_with_gains(tmp_path / "raw", "{k1: 2.0, k2: 3.0}"), parameters="actual")
    controller, _ = make_controller("backstepping", raw, load_scenario(raw, "setpoint"))
    assert (controller.gains, controller.k1, controller.k2, controller.beta1) == (None, 2.0, 3.0, 1.0)
    free = pa.load_robot(_sidecar_with_gains(tmp_path / "free", "{bandwidth: 2.5}"), parameters="actual")
    controller, _ = make_controller("backstepping", free, load_scenario(free, "setpoint"))
    assert controller.gains == Gains(bandwidth=2.5)
    controller, _ = make_controller("backstepping", free, load_scenario(free, "setpoint"), {"damping": 0.5})
    assert controller.gains == Gains(bandwidth=2.5, damping=0.5)
    # reproduce keeps the paper's gains whatever the scenario says
    controller, _ = make_controller("backstepping", free, load_scenario(free, "setpoint"), dict(PAPER_GAINS))
    assert controller.gains is None and controller.k1 == controller.k2 == 1.0


@pytest.mark.parametrize("gains, message", [
    ("{k1: 1.0, bandwidth: 2.0}", "not both"),
    ("{omega: 2.0}", r"unknown gain\(s\) \['omega'\]"),
    ("{damping: 1.5}", r"damping is a damping ratio in \(0, 1\), got 1.5"),
    ("{k2: -1}", "k2"),
    ("3.0", "gains is a mapping"),
])
def test_malformed_scenario_gains_are_refused(tmp_path, gains, message):
    with pytest.raises(pa.DescriptionError, match=message):
        pa.load_robot(_sidecar_with_gains(tmp_path, gains))


def test_campaign_options_take_scale_free_gains():
    from parallel_adaptive.experiments.campaigns.spec import CampaignSpecError, ControllerSpec

    spec = ControllerSpec.parse("backstepping:bandwidth=3,damping=0.5")
    actual = _actual("five_bar")
    controller, _ = make_controller(spec.kind, actual, load_scenario(actual), dict(spec.options))
    assert controller.gains == Gains(bandwidth=3.0, damping=0.5)
    with pytest.raises(CampaignSpecError, match="has no option 'bandwidth'"):
        ControllerSpec.parse("adaptive-jacobian:bandwidth=3")

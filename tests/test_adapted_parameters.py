"""LinearParametrization(adapted=...): adapting named lifted parameters (the paper's 14-entry θ1).

* Exact dynamics: ``Y1 θ1(truth)`` with ``Y1 = Y_b T`` equals ``M1 ẇ + C1 w + G1`` of the
  true five-bar from its reduced dynamics (an independent oracle), and ``Y1`` equals
  the straightforward lifted regressor's columns of the named parameters.
* The gradient law in the named coordinates: with the paper's 14 entries, the
  backstepping law's base-parameter image ``T θ̂1`` follows the base-parameter law
  whose rate is multiplied by ``T Tᵀ`` (the law emulated in base coordinates), and
  the part of ``θ̃1`` in the null space of ``T`` never moves.
* The paper's V (with θ̃1 in the 14 coordinates) loses ``∫(k1|e|² + k2|ρ|²)dt``.
* Bad names give clear errors; without ``adapted`` nothing changes.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import parallel_adaptive as pa
from parallel_adaptive.analysis.metrics import lyapunov
from parallel_adaptive.description.scenarios import load_scenario
from parallel_adaptive.dynamics.reduced import reduced_dynamics
from parallel_adaptive.experiments.paper import PAPER_THETA1_LIFTED

SEED = 3


@pytest.fixture(scope="module")
def robots():
    return pa.load_robot("five_bar", "nominal"), pa.load_robot("five_bar", "actual")


@pytest.fixture(scope="module")
def base(robots):
    return pa.LinearParametrization(robots[0], ["l11", "l21"])


@pytest.fixture(scope="module")
def paper(robots):
    return pa.LinearParametrization(robots[0], ["l11", "l21"], adapted=PAPER_THETA1_LIFTED)


def states(robot, count=6, seed=SEED):
    """Assembled states of ``robot`` near its default configuration, with random v_a, w, ẇ."""
    rng = np.random.default_rng(seed)
    q_default = robot.default_configuration()
    for _ in range(count):
        q_active = q_default[robot.idx_q_active] + rng.uniform(-0.15, 0.15, robot.n_active)
        q = robot.forward_kinematics(q_active, q_default)
        v_active, w, w_dot = (rng.standard_normal(robot.n_active) for _ in range(3))
        yield q, robot.dependency_matrix(q) @ v_active, v_active, w, w_dot


def test_paper_theta1_has_fourteen_entries_over_the_twelve_base_directions(paper, base, robots):
    _, actual = robots
    assert paper.n_dynamic == 14 and paper.n_base == base.n_dynamic == 12
    assert paper.dynamic_parameter_names == list(PAPER_THETA1_LIFTED)
    assert paper.adapted_map.shape == (12, 14) and np.linalg.matrix_rank(paper.adapted_map) == 12
    # the paper's entries of the true robot: a rod mass times a monomial of l11, l21
    m, l11, l21 = actual.masses, actual.parameters["l11"], actual.parameters["l21"]
    assert paper.dynamic_parameters(actual)[0] == pytest.approx(m["AB"] * l11**2, rel=1e-14)
    assert paper.dynamic_parameters(actual)[-1] == pytest.approx(m["DE"] * l21, rel=1e-14)
    np.testing.assert_allclose(paper.to_base(paper.dynamic_parameters(actual)), base.dynamic_parameters(actual),
                               rtol=1e-13)


def test_paper_regressor_gives_the_true_torques(paper, robots):
    """The oracle: τ = M1 ẇ + C1 w + G1 of the true robot's reduced dynamics."""
    _, actual = robots
    theta1 = paper.dynamic_parameters(actual)
    data = actual.create_data()
    for q, v, v_active, w, w_dot in states(actual):
        dynamics = reduced_dynamics(actual, data, q, v_active)
        tau = dynamics.M1 @ w_dot + dynamics.C1 @ w + dynamics.G1
        predicted = paper.dynamic_regressor(q, v, w, w_dot) @ theta1
        assert np.max(np.abs(predicted - tau)) <= 1e-9 * np.max(np.abs(tau))


def test_paper_regressor_is_the_lifted_regressors_columns(paper, robots):
    _, actual = robots
    columns = [paper.lifted_names.index(name) for name in PAPER_THETA1_LIFTED]
    for q, v, _, w, w_dot in states(actual, 3):
        lifted = paper.lifted_dynamic_regressor(q, v, w, w_dot)[:, columns]
        np.testing.assert_allclose(paper.dynamic_regressor(q, v, w, w_dot), lifted,
                                   atol=1e-10 * np.max(np.abs(lifted)))


class _EmulatedPaperLaw(pa.AdaptiveBackstepping):
    """The base-parameter law with its θ1 rate multiplied by T Tᵀ: the paper's law in base coordinates."""

    def __init__(self, parametrization, T):
        super().__init__(parametrization)
        self._TT = T @ T.T

    def _rate1(self, Y1t_rho):
        return self._TT @ super()._rate1(Y1t_rho)


@pytest.fixture(scope="module")
def paper_runs(paper, base, robots):
    _, actual = robots
    scenario = load_scenario(actual, "setpoint")
    q0 = scenario.initial_configuration(actual)
    runs = {}
    for name, controller in (("paper", pa.AdaptiveBackstepping(paper)),
                             ("emulated", _EmulatedPaperLaw(base, paper.adapted_map))):
        runs[name] = pa.simulate(actual, controller, scenario.reference, 2.0, q0=q0, progress=False)
    return runs


def test_paper_law_is_the_base_law_with_its_rate_times_T_Tt(paper_runs, paper):
    own, emulated = paper_runs["paper"], paper_runs["emulated"]
    assert own.completed and emulated.completed
    np.testing.assert_allclose(paper.to_base(own.estimates[:, :14]), emulated.estimates[:, :12],
                               rtol=0, atol=1e-12 * np.abs(emulated.estimates[:, :12]).max())
    np.testing.assert_allclose(own.tau, emulated.tau, rtol=0, atol=1e-10)
    # and it is not the base-parameter law: the rates differ by T Tᵀ ≠ I
    assert np.abs(own.estimates[-1, :14] - own.estimates[0, :14]).max() > 1e-4


def test_null_space_part_of_the_paper_estimates_never_moves(paper_runs, paper):
    """dθ̂1/dt = −Tᵀ Y_bᵀ ρ / β1 lies in the range of Tᵀ: the estimates' part in null(T) is constant."""
    estimates = paper_runs["paper"].estimates[:, :14]
    _, singular, vt = np.linalg.svd(paper.adapted_map)
    null = vt[np.sum(singular > 1e-10 * singular[0]):]
    assert null.shape == (2, 14)
    drift = (estimates - estimates[0]) @ null.T
    assert np.abs(drift).max() <= 1e-14 * np.abs(estimates).max()
    assert np.abs(estimates[-1] - estimates[0]).max() > 1e-4  # while the estimates do move


def test_paper_lyapunov_function_loses_the_dissipated_energy(paper_runs, paper, robots):
    """V with θ̃1 in the paper's 14 coordinates: V(0) − V(T) = ∫(k1|e|² + k2|ρ|²)dt within 2 %."""
    _, actual = robots
    result = paper_runs["paper"]
    V = lyapunov(result, actual, paper)
    e, rho = result.signals["e"], result.signals["rho"]
    rate = np.sum(e * e, axis=1) + np.sum(rho * rho, axis=1)
    dissipated = np.sum(0.5 * (rate[1:] + rate[:-1]) * np.diff(result.t))
    assert np.max(np.diff(V)) <= 1e-9 * V[0]
    assert V[0] - V[-1] == pytest.approx(dissipated, rel=0.02)


def test_without_adapted_the_parametrization_is_the_base_one(base, robots):
    _, actual = robots
    assert base.adapted is None and base.adapted_map is None
    assert base.dynamic_parameter_names == base.base_parameter_names
    theta = base.dynamic_parameters(actual)
    assert np.array_equal(base.to_base(theta), theta)
    assert np.array_equal(base.base_parameters(actual), theta)


def test_adapted_names_are_checked(robots):
    nominal, _ = robots
    with pytest.raises(pa.NameNotFoundError, match=re.escape('Lifted parameter "m[XY]*l11" is not in \'five_bar\'; '
                                                             "lifted parameters are: m[AB]*l11, ")):
        pa.LinearParametrization(nominal, ["l11", "l21"], adapted=[*PAPER_THETA1_LIFTED, "m[XY]*l11"])
    message = ("the dynamics of 'five_bar' depend on the lifted parameter(s) m[DE]*l21, which adapted leaves out, "
               "so Y1 T cannot represent them; add them to adapted, or pass adapted=None to adapt the 12 base "
               "parameters")
    with pytest.raises(pa.ParametrizationError, match=re.escape(message)):
        pa.LinearParametrization(nominal, ["l11", "l21"], adapted=PAPER_THETA1_LIFTED[:-1])
    with pytest.raises(pa.InvalidInputError, match="adapted names no parameter; give some of the lifted parameters"):
        pa.LinearParametrization(nominal, ["l11", "l21"], adapted=[])
    with pytest.raises(pa.InvalidInputError, match=re.escape("adapted names a lifted parameter twice: m[AB]*l11")):
        pa.LinearParametrization(nominal, ["l11", "l21"], adapted=[*PAPER_THETA1_LIFTED, "m[AB]*l11"])


def test_to_base_checks_its_size(paper):
    message = "theta1 must have 14 entries (last axis), got shape (12,)"
    with pytest.raises(pa.InvalidInputError, match=re.escape(message)):
        paper.to_base(np.zeros(12))


def test_metrics_report_the_identifiable_part_of_the_paper_estimates(paper_runs, paper, base, robots):
    """Both laws start from the nominal robot, so T θ̂1(0) is the base law's θ̂1(0), and the emulated law keeps
    T θ̂1(t) on the paper law's path."""
    _, actual = robots
    own = pa.compute_metrics(paper_runs["paper"], actual, paper)
    emulated = pa.compute_metrics(paper_runs["emulated"], actual, base)
    assert emulated.theta1_base_error_norm == emulated.theta1_error_norm
    assert own.theta1_base_initial_error_norm == pytest.approx(emulated.theta1_initial_error_norm, rel=1e-12)
    assert own.theta1_base_error_norm == pytest.approx(emulated.theta1_error_norm, rel=1e-9)
    assert own.theta1_error_norm != own.theta1_base_error_norm  # 14 coordinates against 12

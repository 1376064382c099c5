"""Regressors: exactness against the reduced dynamics, and the physics of lifting.

* ``dynamic_regressor(q, v, w, ẇ) @ π == M1 ẇ + C1 w + G1`` (reduced dynamics of
  the same robot) for a reference ``w`` different from the velocity, every robot.
* The polarized Slotine–Li tree regressor equals ``M a_r + C(q, v) w_r + g`` with
  ``C`` from ``pin.computeCoriolisMatrix`` at arbitrary (unconstrained) q.
* LinearParametrization: a regressor built from the *nominal* robot reproduces the
  torques and task velocities of another robot (the truth) whose uncertain lengths
  and masses differ, at the truth's measured states. Which other lengths may differ
  too is physics, tested both ways:

  - five-bar, uniform rods: all of them (distal lengths and base width cancel);
  - five-bar, general inertias: the distal lengths enter through P (design §2);
  - 3-RRR: the platform radius enters J_T and P (vertex positions on the platform);
  - Delta: the forearm lengths enter through the angular velocities of the small
    U-joint crosses, which are not rods (an effect proportional to their mass).

* The regressor does not depend on the uncertain lengths' values in the description.
* Construction errors name the offending parameter.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pinocchio as pin
import pytest
from conftest import ROBOTS_DIR, assembled_configurations, shipped_robot

from parallel_adaptive import (
    InvalidInputError,
    LinearParametrization,
    NameNotFoundError,
    ParametrizationError,
    load_robot,
)
from parallel_adaptive.dynamics import reduced as dyn
from parallel_adaptive.dynamics import regressors
from parallel_adaptive.identification.base_parameters import GAP_MARGIN, nearest_fractions, split_at_gap
from parallel_adaptive.model.closed_loop import ClosedLoopModel
from parallel_adaptive.model.lie_groups import LieGroupCorrection

N_STATES = 5
SEED = 57
EXACT = 1e-10  # relative, the robot's own regressor
LIFTED = 1e-9  # relative, a nominal-built regressor against the truth
BROKEN = 1e-6  # relative error above which a claim is clearly false

#: Per robot: the uncertain proximal lengths, other values for them, and the known
#: lengths that physically enter the closed-loop model (must equal the truth's).
PROXIMAL = {
    "five_bar": (["l11", "l21"], {"l11": 0.17, "l21": 0.23}, []),
    "three_rrr": (["l1_1", "l1_2", "l1_3"], {"l1_1": 0.17, "l1_2": 0.19, "l1_3": 0.185}, ["r_platform"]),
    "delta": (["la_1", "la_2", "la_3"], {"la_1": 0.19, "la_2": 0.21, "la_3": 0.205}, ["lf_1", "lf_2", "lf_3"]),
    "delta_ss": (["la_1", "la_2", "la_3"], {"la_1": 0.24, "la_2": 0.26, "la_3": 0.255}, ["lf_1", "lf_2", "lf_3"]),
}


def require_robot(name: str) -> None:
    if not (ROBOTS_DIR / name).is_dir():
        pytest.skip(f"robots/{name} does not exist yet")


def relative_error(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def truth_states(truth, seed: int = SEED):
    """(q, v, v_a, w, ẇ) of the truth: assembled configurations, random velocities and references."""
    rng = np.random.default_rng(seed)
    states = []
    for q in assembled_configurations(truth, N_STATES, seed):
        v_active = rng.standard_normal(truth.n_active)
        w, w_dot = rng.standard_normal(truth.n_active), rng.standard_normal(truth.n_active)
        states.append((q, truth.velocity(q, v_active), v_active, w, w_dot))
    return states


def true_torques(truth, q, v_active, w, w_dot) -> np.ndarray:
    reduced = dyn.reduced_dynamics(truth, truth.create_data(), q, v_active)
    return reduced.M1 @ w_dot + reduced.C1 @ w + reduced.G1


def worst_errors(par, truth, seed: int = SEED, offset: bool = False, lifted: bool = False) -> tuple[float, float]:
    """Worst relative errors against the truth of ``Y1 θ1`` (torques) and of ``Y7 θ7``
    (task velocities), at the truth's states.

    ``offset``: compare ``Y7 θ7 + J_0 v_a`` instead, for uncertain lengths that leave
    a part of ``J_T`` that does not depend on them.
    ``lifted``: use the lifted regressor and parameters, without the base-parameter
    reduction (whose relations hold to its ``reduction_residual`` only).
    """
    theta1, theta7 = par.dynamic_parameters(truth), par.kinematic_parameters(truth)
    lifted_theta = par.lifted_parameters(truth)
    dynamic = kinematic = 0.0
    for q, v, v_active, w, w_dot in truth_states(truth, seed):
        tau = true_torques(truth, q, v_active, w, w_dot)
        if lifted:
            predicted = par.lifted_dynamic_regressor(q, v, w, w_dot) @ lifted_theta
        else:
            predicted = par.dynamic_regressor(q, v, w, w_dot) @ theta1
        dynamic = max(dynamic, relative_error(predicted, tau))
        x_dot = truth.task_jacobian(q) @ v_active
        predicted = par.kinematic_regressor(q, v_active) @ theta7
        if offset:
            predicted = predicted + par.task_jacobian_basis(q)[0] @ v_active
        kinematic = max(kinematic, relative_error(predicted, x_dot))
    return dynamic, kinematic


# -- module-scoped robots and parametrizations (each built once) ----------------------------
def nominal(name: str):
    return load_robot(name, "nominal")


@pytest.fixture(scope="module")
def parametrization():
    """``parametrization(name, inertia="rods", shifted=False)``: the LinearParametrization
    of the nominal robot over its proximal lengths, built once per module.

    ``shifted``: built from a nominal robot whose proximal lengths have other values.
    """
    built = {}

    def get(name: str, inertia: str = "rods", shifted: bool = False) -> LinearParametrization:
        key = (name, inertia, shifted)
        if key not in built:
            uncertain, other_values, _ = PROXIMAL[name]
            robot = nominal(name).with_parameters(**other_values) if shifted else nominal(name)
            built[key] = LinearParametrization(robot, uncertain, inertia=inertia)
        return built[key]

    return get


# -- the robot's own regressor ------------------------------------------------------------------
def test_dynamic_regressor_is_exact_for_the_robots_own_model(robot):
    data = robot.create_data()
    pi = regressors.inertial_parameters(robot)
    assert pi.shape == (10 * (robot.model.njoints - 1),)
    for q, v, v_active, w, w_dot in truth_states(robot):
        assert np.linalg.norm(w - v_active) > 0.1  # a reference that is not the velocity
        Y1 = regressors.dynamic_regressor(robot, data, q, v, w, w_dot)
        assert Y1.shape == (robot.n_active, pi.size)
        tau = true_torques(robot, q, v_active, w, w_dot)
        assert relative_error(Y1 @ pi, tau) <= EXACT, (Y1 @ pi, tau)


def test_slotine_li_polarization_matches_christoffel_coriolis(robot):
    """Y_SL π = M a_r + C(q, v) w_r + g at random configurations of the open tree."""
    model = robot.model
    data = model.createData()
    oracle = model.createData()
    pi = regressors.inertial_parameters(robot)
    rng = np.random.default_rng(SEED + 1)
    for _ in range(N_STATES):
        q = pin.integrate(model, pin.neutral(model), rng.uniform(-np.pi, np.pi, model.nv))
        v, w_r, a_r = (rng.standard_normal(model.nv) for _ in range(3))
        Y = regressors.slotine_li_regressor(model, data, q, v, w_r, a_r)
        M = pin.crba(model, oracle, q)
        M = np.triu(M) + np.triu(M, 1).T
        C = pin.computeCoriolisMatrix(model, oracle, q, v)
        g = pin.computeGeneralizedGravity(model, oracle, q)
        expected = M @ a_r + C @ w_r + g
        assert relative_error(Y @ pi, expected) <= EXACT
        # the known bug, Y(q, w_r, a_r), gives C(q, w_r) w_r instead: it differs here
        wrong = pin.computeJointTorqueRegressor(model, data, q, w_r, a_r) @ pi
        if model.nv > 1:
            assert relative_error(wrong, expected) > BROKEN


def lie_group_tree() -> pin.Model:
    """A chain of ball, planar, free-flyer, revolute and translation joints, random inertias.

    (Pinocchio 4.1's ``computeCoriolisMatrix`` is not Christoffel-consistent on the
    joints whose motion subspace depends on q, universal and spherical ZYX: neither
    ``C v = c`` nor the skew symmetry of ``Ṁ − 2C`` holds there, so they are no oracle.)
    """
    rng = np.random.default_rng(SEED + 5)
    model = pin.Model()
    joints = [pin.JointModelFreeFlyer(), pin.JointModelSpherical(), pin.JointModelRX(), pin.JointModelPlanar(),
              pin.JointModelRY(), pin.JointModelTranslation(), pin.JointModelSpherical()]
    parent = 0
    for index, joint in enumerate(joints):
        placement = pin.SE3(pin.exp3(rng.standard_normal(3)), rng.uniform(-0.3, 0.3, 3))
        parent = model.addJoint(parent, joint, placement, f"j{index}")
        rotation = pin.exp3(rng.standard_normal(3))
        principal = rng.uniform(0.01, 0.1, 3)
        inertia = rotation @ np.diag([principal[1] + principal[2], principal[0] + principal[2],
                                      principal[0] + principal[1]]) @ rotation.T
        model.appendBodyToJoint(parent, pin.Inertia(rng.uniform(0.5, 2.0), rng.uniform(-0.1, 0.1, 3), inertia),
                                pin.SE3.Identity())
    return model


def test_slotine_li_regressor_is_exact_on_lie_group_joints():
    """Ball, planar and free-flyer joints: the velocity is a twist whose components do not
    commute, and Pinocchio's C is not the polarization of c(u) = C(q, u) u; the
    regressor with its correction matches C, the polarization alone does not."""
    model = lie_group_tree()
    data, oracle = model.createData(), model.createData()
    pi = np.concatenate([model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)])
    correction = LieGroupCorrection(model)
    assert correction and correction.angular.shape == (2, 3) and correction.planar.shape == (1, 3)
    rng = np.random.default_rng(SEED + 6)
    for _ in range(N_STATES):
        q = pin.integrate(model, pin.neutral(model), rng.uniform(-np.pi, np.pi, model.nv))
        v, w_r, a_r = (rng.standard_normal(model.nv) for _ in range(3))
        M = pin.crba(model, oracle, q)
        M = np.triu(M) + np.triu(M, 1).T
        expected = M @ a_r + pin.computeCoriolisMatrix(model, oracle, q, v) @ w_r + pin.computeGeneralizedGravity(
            model, oracle, q)
        assert relative_error(regressors.slotine_li_regressor(model, data, q, v, w_r, a_r) @ pi, expected) <= EXACT
        twin = regressors.gravity_free(model)
        polarized = regressors.polarized_regressor(model, twin, data, q, 0.5 * (v + w_r), 0.5 * (v - w_r), a_r,
                                                   np.zeros(model.nv))
        assert relative_error(polarized @ pi, expected) > BROKEN
        # the correction is bilinear and vanishes for w_r = v (the bias c(v) is exact)
        np.testing.assert_allclose(correction.delta(v, v), 0.0, atol=1e-15)
        # batched: one v against a stack of references
        stack = np.array([w_r, -2.0 * w_r, a_r])
        np.testing.assert_allclose(correction.delta(v, stack)[1], -2.0 * correction.delta(v, w_r), atol=1e-14)


def test_slotine_li_regressor_of_revolute_trees_is_the_polarization():
    """No joint of the five-bar needs the correction: it leaves a_r as it is."""
    robot = load_robot("five_bar")
    correction = LieGroupCorrection(robot.model)
    assert not correction
    a_r = np.arange(robot.nv, dtype=float)
    assert correction.corrected(a_r, a_r, a_r) is a_r


# -- LinearParametrization, five-bar -------------------------------------------------------------
def test_five_bar_rods_nominal_regressors_reproduce_the_actual_robot(parametrization):
    par = parametrization("five_bar", "rods")
    actual = load_robot("five_bar", "actual")
    # everything differs: masses, the uncertain l11, l21 and the known l12, l22, l0
    assert all(actual.parameters[k] != par.robot.parameters[k] for k in ("l11", "l12", "l21", "l0"))
    dynamic, kinematic = worst_errors(par, actual)
    assert dynamic <= LIFTED, f"torques: relative error {dynamic:.3e}"
    assert kinematic <= LIFTED, f"task velocities: relative error {kinematic:.3e}"
    assert np.array_equal(par.kinematic_parameters(actual), [0.18, 0.21])


def test_five_bar_general_inertias_reproduce_a_truth_with_other_proximal_lengths_and_masses(parametrization):
    par = parametrization("five_bar", "general")
    actual = load_robot("five_bar", "actual")
    truth = nominal("five_bar").with_parameters(l11=0.18, l21=0.21, masses=actual.masses)
    dynamic, kinematic = worst_errors(par, truth)
    assert dynamic <= LIFTED, f"torques: relative error {dynamic:.3e}"
    assert kinematic <= LIFTED


def test_five_bar_general_inertias_fail_when_a_distal_length_differs(parametrization):
    """With general inertias l12 enters the dynamics through P (as 1/l12): a regressor
    built with the nominal l12 cannot reproduce a truth whose l12 differs."""
    par = parametrization("five_bar", "general")
    actual = load_robot("five_bar", "actual")
    truth = nominal("five_bar").with_parameters(l11=0.18, l21=0.21, l12=0.19, masses=actual.masses)
    dynamic, kinematic = worst_errors(par, truth)
    assert dynamic > BROKEN, f"expected a wrong regressor, got relative error {dynamic:.3e}"
    assert kinematic <= LIFTED  # J_T depends on the proximal lengths only


def test_five_bar_rods_report(parametrization):
    par = parametrization("five_bar", "rods")
    report = par.report
    assert report.degree == 2
    assert report.lifting_residual <= 1e-8
    assert report.kinematic_residual <= 1e-8 and report.kinematic_offset <= 1e-8  # J_T = Y7 θ7 exactly
    assert report.nonlinear_kinematic == ()
    # 4 rod masses × 6 monomials of degree <= 2 in (l11, l21), less the constant monomial:
    # every velocity scales with l11 or l21, so no term of the dynamics is free of them
    assert report.pruned_monomials == ("1",)
    assert report.pruning_reason.startswith("the coefficients of 1 vanish") and "left out" in report.pruning_reason
    # A_p does not depend on the proximal lengths; each row uses 3 of the 5 monomials
    assert report.kinematics_mode == "affine anchors, shared A_p"
    assert report.kinematics_reason.startswith("A_p and its rate do not depend on the uncertain lengths")
    assert report.row_supports_reason.startswith("one system per row: each row uses at most 3 of the 5 monomials")
    assert report.n_lifted == 4 * 5
    assert report.rank == par.n_dynamic == len(par.dynamic_parameter_names)
    assert par.kinematic_parameter_names == ["l11", "l21"]
    print(f"\nfive_bar rods: rank {report.rank} of {report.n_lifted}; base parameters:")
    for name in par.dynamic_parameter_names:
        print("   ", name)


def test_five_bar_general_report(parametrization):
    par = parametrization("five_bar", "general")
    report = par.report
    assert report.degree == 2
    assert report.n_lifted == 4 * 10 * 6
    assert report.rank == par.n_dynamic == len(par.dynamic_parameter_names)
    print(f"\nfive_bar general: rank {report.rank} of {report.n_lifted}; base parameters:")
    for name in par.dynamic_parameter_names:
        print("   ", name)


# -- LinearParametrization, every robot with proximal lengths --------------------------------------
@pytest.mark.parametrize("name, inertia", [*[(n, "rods") for n in sorted(PROXIMAL)], ("five_bar", "general")])
def test_rank_matches_an_independent_svd(name, inertia, parametrization):
    """The number of base parameters equals the rank of lifted regressors stacked over
    fresh states of robots whose uncertain lengths are drawn at random (SVD, clear gap)."""
    require_robot(name)
    par = parametrization(name, inertia)
    uncertain, _, _ = PROXIMAL[name]
    robot = par.robot
    rng = np.random.default_rng(SEED + 2)
    rows = []
    needed = 2 * par.report.rank // robot.n_active + 10
    while len(rows) < needed:
        lengths = par.nominal_lengths * (1.0 + 0.08 * rng.uniform(-1.0, 1.0, len(uncertain)))
        truth = robot.with_parameters(lengths=dict(zip(uncertain, lengths, strict=True)))
        for q, v, _, w, w_dot in truth_states(truth, seed=int(rng.integers(2**31)))[:2]:
            rows.append(par.lifted_dynamic_regressor(q, v, w, w_dot))
    W = np.vstack(rows)
    norms = np.linalg.norm(W, axis=0)
    W = W[:, norms > 1e-9 * norms.max()] / norms[norms > 1e-9 * norms.max()]
    s = np.linalg.svd(W, compute_uv=False)
    rank = par.report.rank
    assert s[rank - 1] > 1e-6 * s[0], f"singular values around the rank: {s[rank - 3 : rank + 3]}"
    if rank < s.size:
        assert s[rank] < 1e-10 * s[0], f"singular values around the rank: {s[rank - 3 : rank + 3]}"


@pytest.mark.parametrize("name, inertia", [*[(n, "rods") for n in sorted(PROXIMAL)], ("five_bar", "general")])
def test_base_columns_do_not_depend_on_the_random_states(name, inertia, parametrization):
    """The base parameters are a property of the mechanism: other random states (another
    seed) must give the same count and the same columns, with both decisions clear
    of the tolerance by the documented margin. If the choice among dependent columns
    followed round-off, other states would change it as another machine would."""
    require_robot(name)
    par = parametrization(name, inertia)
    other = LinearParametrization(par.robot, par.uncertain, inertia=inertia, seed=7)
    assert np.array_equal(other.base_columns, par.base_columns)
    # the relations between columns: least squares to the samples' accuracy, and the
    # same to the bit where they are simple ratios (the five-bar's and the Delta's rods)
    assert np.abs(other.base_map - par.base_map).max() <= 1e-9
    if name in ("five_bar", "delta"):
        assert np.array_equal(other.base_map, par.base_map)
    for report in (par.report, other.report):
        decision = report.rank_decision
        assert decision.rows >= 2 * report.rank
        for gap in (decision.zero_columns, decision.dependence):
            assert gap.zero <= report.rank_tolerance / GAP_MARGIN
            assert gap.nonzero >= report.rank_tolerance * GAP_MARGIN


def test_rank_decision_without_a_clear_gap_is_refused():
    """A tolerance inside the spread of the independent columns' distances leaves no
    clear gap: construction must stop and say what to change."""
    robot = load_robot("five_bar", "nominal")
    with pytest.raises(ParametrizationError, match="no clear gap in .* rank tolerance 1.0e-01; change rank_tolerance"):
        LinearParametrization(robot, ["l11", "l21"], rank_tolerance=0.1)
    with pytest.raises(ParametrizationError, match="no clear gap"):
        split_at_gap(np.array([1.0, 1e-9, 1e-14]), 1e-9, "values")
    keep, gap = split_at_gap(np.array([1.0, 1e-3, 1e-14, 0.0]), 1e-9, "values")
    assert keep.tolist() == [True, True, False, False] and (gap.zero, gap.nonzero) == (1e-14, 1e-3)


@pytest.mark.parametrize("name", ["three_rrr", "delta", "delta_ss"])
def test_rods_nominal_regressors_reproduce_a_truth(name, parametrization):
    """Masses and all lengths as the actual robot's, except the known lengths that enter."""
    require_robot(name)
    par = parametrization(name)
    _, _, entering = PROXIMAL[name]
    actual = load_robot(name, "actual")
    truth = actual.with_parameters(lengths={k: par.robot.parameters[k] for k in entering})
    dynamic, kinematic = worst_errors(par, truth)
    assert dynamic <= LIFTED, f"torques: relative error {dynamic:.3e}"
    assert kinematic <= LIFTED, f"task velocities: relative error {kinematic:.3e}"
    report = par.report
    assert report.degree == 2
    assert report.rank == par.n_dynamic == len(par.dynamic_parameter_names)
    print(f"\n{name} rods: degree {report.degree}, rank {report.rank} of {report.n_lifted}; base parameters:")
    for base in par.dynamic_parameter_names:
        print("   ", base)


def test_three_rrr_platform_radius_enters_the_closed_loop_model(parametrization):
    """The vertices' positions on the platform enter J_T and P: a nominal platform
    radius gives wrong task velocities and torques for the actual robot."""
    require_robot("three_rrr")
    par = parametrization("three_rrr")
    actual = load_robot("three_rrr", "actual")
    assert actual.parameters["r_platform"] != par.robot.parameters["r_platform"]
    dynamic, kinematic = worst_errors(par, actual)
    assert dynamic > BROKEN and kinematic > BROKEN, (dynamic, kinematic)


def test_delta_forearm_lengths_enter_through_the_u_joint_crosses(parametrization):
    """Delta with rods: at measured angles the forearm lengths cancel for the rods, but
    not for the small U-joint crosses and terminal bodies (general inertias): the
    error of a nominal-forearm regressor on the actual robot is proportional to their mass.
    The lifted regressor is used: it is exact to round-off, while the Delta's base
    reduction holds to about 1e-9 only, the size of the effect at a tenth of the mass."""
    require_robot("delta")
    par = parametrization("delta")
    actual = load_robot("delta", "actual")
    small = {
        link: mass
        for link, mass in actual.masses.items()
        if link not in {u.name for u in par.units if u.kind == "rod"} and link != "platform_plate"
    }
    assert small and all(mass <= 0.05 for mass in small.values())
    full, _ = worst_errors(par, actual, lifted=True)
    tenth, _ = worst_errors(par, actual.with_parameters(masses={k: 0.1 * m for k, m in small.items()}), lifted=True)
    assert full > 1e-10, full  # clearly above round-off (about 1e-8 with the URDF masses)
    assert tenth == pytest.approx(0.1 * full, rel=0.3), (full, tenth)


@pytest.mark.parametrize("name", sorted(PROXIMAL))
def test_regressor_does_not_depend_on_the_uncertain_values_in_the_description(name, parametrization):
    require_robot(name)
    a = parametrization(name)
    b = parametrization(name, shifted=True)
    assert a.report.rank == b.report.rank
    assert a.lifted_names == b.lifted_names
    actual = load_robot(name, "actual")
    same_base = np.array_equal(a.base_columns, b.base_columns)
    print(f"\n{name}: base columns {'identical' if same_base else 'differ'} between the two descriptions")
    for q, v, v_active, w, w_dot in truth_states(actual):
        lifted = a.lifted_dynamic_regressor(q, v, w, w_dot)
        assert relative_error(b.lifted_dynamic_regressor(q, v, w, w_dot), lifted) <= LIFTED
        if same_base:
            assert relative_error(b.dynamic_regressor(q, v, w, w_dot), a.dynamic_regressor(q, v, w, w_dot)) <= LIFTED
        # either way both predict the same torques for the same truth
        tau_a = a.dynamic_regressor(q, v, w, w_dot) @ a.dynamic_parameters(actual)
        tau_b = b.dynamic_regressor(q, v, w, w_dot) @ b.dynamic_parameters(actual)
        assert relative_error(tau_b, tau_a) <= LIFTED
        Y7 = a.kinematic_regressor(q, v_active)
        assert relative_error(b.kinematic_regressor(q, v_active), Y7) <= LIFTED


# -- lengths that enter in other ways ----------------------------------------------------------------
def test_base_width_enters_nothing_in_the_five_bar():
    """l0 (half the base width) does not enter the five-bar's closed-loop model at measured
    angles: as an uncertain parameter it is accepted with a warning (its Y7 column is zero,
    its estimate cannot move), and the nominal-built regressor reproduces a truth with
    another l0."""
    robot = nominal("five_bar")
    with pytest.warns(UserWarning, match=r"uncertain parameter\(s\) l0 of 'five_bar' do not change J_T at measured "
                      r"joint values: Y7 has nothing to adapt them from"):
        par = LinearParametrization(robot, ["l0"], inertia="rods")
    assert par.report.kinematic_without_effect == ("l0",)
    assert par.report.kinematic_offset == pytest.approx(1.0)  # J_T = J_0, no l0 part
    actual = load_robot("five_bar", "actual")
    truth = robot.with_parameters(l0=0.105, masses=actual.masses)
    dynamic, _ = worst_errors(par, truth)
    assert dynamic <= LIFTED
    for q, _, v_active, _, _ in truth_states(truth):
        assert np.abs(par.kinematic_regressor(q, v_active)).max() <= 1e-12
        assert relative_error(par.task_jacobian(q, [0.105]), truth.task_jacobian(q)) <= LIFTED
    with pytest.warns(UserWarning, match="l0"):
        general = LinearParametrization(robot, ["l0"], inertia="general")
    assert general.report.lifting_residual <= 1e-8


def test_distal_length_with_general_inertias_is_not_polynomial():
    with pytest.raises(
        ParametrizationError,
        match=r"l12 \(residual .*\) do not enter the dynamics of 'five_bar' "
        r"as a polynomial of degree <= 3",
    ):
        LinearParametrization(nominal("five_bar"), ["l12"], inertia="general")


def test_three_rrr_platform_radius_is_not_polynomial():
    require_robot("three_rrr")
    with pytest.raises(ParametrizationError, match=r"r_platform \(residual .*\) do not enter the dynamics"):
        LinearParametrization(nominal("three_rrr"), ["l1_1", "r_platform"])


def test_rods_model_needs_rods():
    with pytest.raises(ParametrizationError, match='robot "double_pendulum" declares no rods; use inertia="general"'):
        LinearParametrization(shipped_robot("double_pendulum"), ["l1"])


def test_double_pendulum_general_lifting_is_exact():
    robot = shipped_robot("double_pendulum")
    par = LinearParametrization(robot, ["l1"], inertia="general")
    assert par.report.degree == 2
    assert par.report.kinematic_offset > 0.1  # the tip's offset on link 2 does not depend on l1
    truth = robot.with_parameters(l1=0.12, masses={"link2": 0.3})
    dynamic, kinematic = worst_errors(par, truth, offset=True)
    assert dynamic <= LIFTED and kinematic <= LIFTED
    for q, _, _, _, _ in truth_states(truth):
        assert relative_error(par.task_jacobian(q, [0.12]), truth.task_jacobian(q)) <= LIFTED


# -- bad inputs --------------------------------------------------------------------------------------
def test_unknown_uncertain_name():
    with pytest.raises(NameNotFoundError) as info:
        LinearParametrization(nominal("five_bar"), ["l11", "l13"])
    assert str(info.value) == 'Parameter "l13" is not in five_bar; parameters are: l0, l11, l12, l21, l22'
    assert info.value.name == "l13"


def test_bad_construction_arguments():
    robot = nominal("five_bar")
    with pytest.raises(InvalidInputError, match=r"uncertain parameters are listed twice"):
        LinearParametrization(robot, ["l11", "l11"])
    with pytest.raises(InvalidInputError, match=r'inertia must be "rods" or "general", got \'solid\''):
        LinearParametrization(robot, ["l11"], inertia="solid")


def test_regressor_inputs_are_checked(parametrization):
    par = parametrization("five_bar")
    robot = par.robot
    q = robot.default_configuration()
    v = robot.velocity(q, [0.1, 0.2])
    w = np.zeros(2)
    with pytest.raises(InvalidInputError, match=r"q must have shape \(4,\), got shape \(3,\)"):
        par.dynamic_regressor(q[:3], v, w, w)
    with pytest.raises(InvalidInputError, match=r"v must have shape \(4,\), got shape \(2,\)"):
        par.dynamic_regressor(q, v[:2], w, w)
    with pytest.raises(InvalidInputError, match=r"w must have shape \(2,\), got shape \(3,\)"):
        par.dynamic_regressor(q, v, np.zeros(3), w)
    with pytest.raises(InvalidInputError, match=r"w_dot holds NaN"):
        par.dynamic_regressor(q, v, w, np.array([np.nan, 0.0]))
    with pytest.raises(InvalidInputError, match=r"v_active must have shape \(2,\)"):
        par.kinematic_regressor(q, np.zeros(4))
    with pytest.raises(InvalidInputError, match=r"theta7 must have shape \(2,\)"):
        par.task_jacobian(q, [0.2])
    with pytest.raises(InvalidInputError, match=r"q must have shape \(4,\)"):
        regressors.dynamic_regressor(robot, robot.create_data(), q[:2], v, w, w)


def test_off_manifold_state_is_rejected(parametrization):
    par = parametrization("five_bar")
    robot = par.robot
    rng = np.random.default_rng(SEED + 3)
    q = robot.default_configuration()
    passive = [robot.model.joints[robot.model.getJointId(n)].idx_q for n in robot.passive_joints]
    q[passive] = rng.uniform(-np.pi, np.pi, len(passive))
    residual = float(np.abs(robot.constraint_residual(q)).max())
    assert residual > par.manifold_tolerance  # the draw is really off the mechanism
    with pytest.raises(InvalidInputError, match=r"q is off the mechanism: closure residual"):
        par.dynamic_regressor(q, np.zeros(robot.nv), np.zeros(2), np.zeros(2))


def test_coriolis_matrix_on_joints_where_pinocchio_is_wrong():
    """Universal and ZYX ball joints beside ball, planar and revolute ones: C by polarization.

    Oracles: ``Ṁ = C + Cᵀ`` with ``Ṁ`` by central differences of the mass matrix along
    ``q ⊕ t v``, and ``C v`` the velocity terms of the gravity-free RNEA.
    """
    rng = np.random.default_rng(SEED + 7)
    model = pin.Model()
    parent = 0
    for index, joint in enumerate([pin.JointModelUniversal(pin.XAxis, pin.YAxis), pin.JointModelSphericalZYX(),
                                   pin.JointModelSpherical(), pin.JointModelRX(), pin.JointModelPlanar()]):
        parent = model.addJoint(parent, joint, pin.SE3(pin.exp3(rng.standard_normal(3)), rng.uniform(-0.3, 0.3, 3)),
                                f"j{index}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    tree = ClosedLoopModel("chain", model, (), np.array([0]), np.array([0]), np.arange(1, model.nv), None, ())
    assert tree.coriolis_by_polarization
    data, twin = model.createData(), regressors.gravity_free(model)
    for _ in range(N_STATES):
        q = pin.integrate(model, pin.neutral(model), rng.uniform(-1.0, 1.0, model.nv))
        v = rng.standard_normal(model.nv)
        C = dyn.coriolis_matrix(tree, data, q, v)
        h = 1e-6

        def mass(x):
            M = pin.crba(model, data, x)
            return np.triu(M) + np.triu(M, 1).T

        M_dot = (mass(pin.integrate(model, q, h * v)) - mass(pin.integrate(model, q, -h * v))) / (2 * h)
        assert np.abs(M_dot - C - C.T).max() <= 1e-7 * max(1.0, np.abs(M_dot).max())
        bias = pin.rnea(twin, twin.createData(), q, v, np.zeros(model.nv))
        np.testing.assert_allclose(C @ v, bias, atol=1e-12 * max(1.0, np.abs(bias).max()))
        pinocchio = pin.computeCoriolisMatrix(model, data, q, v)
        assert np.abs(pinocchio @ v - bias).max() > 1e-3 * np.abs(bias).max()  # why the polarization is needed


def test_the_sampling_of_a_parametrization_passes_its_own_state_check():
    """A distal link and the base radius of the 3-RRR: truths drawn ±10 % around the nominal leave
    the nominal loops open by up to 57 mm, more than a quarter of the shorter length (45 mm, the
    former tolerance); every such state must pass ``evaluate``'s check, and an unassembled one not."""
    from parallel_adaptive.identification.lifting import random_states

    robot = nominal("three_rrr")
    try:
        with pytest.warns(UserWarning, match="r_base of 'three_rrr' do not change J_T"):  # at measured angles
            par = LinearParametrization(robot, ["l1_2", "r_base"], inertia="rods")
    except ParametrizationError as error:  # the lengths may be refused by the lifting: then say so
        pytest.fail(f"the lengths are refused: {error}")
    assert par.manifold_tolerance > 0.25 * min(robot.parameters["l1_2"], robot.parameters["r_base"])
    for state in random_states(robot, par.uncertain, 8, np.random.default_rng(SEED + 9)):
        par.evaluate(state.q, state.v)  # raises if the check trips
    off = pin.integrate(robot.model, robot.default_configuration(), np.full(robot.nv, 0.8))
    with pytest.raises(InvalidInputError, match="q is off the mechanism"):
        par.evaluate(off, np.zeros(robot.nv))


def test_the_relations_snap_to_the_fractions_python_finds():
    """The base relations' snapping: the nearest fraction of denominator ≤ 24 is Fraction.limit_denominator's."""
    rng = np.random.default_rng(4)
    values = np.concatenate([3.0 * rng.standard_normal(5000), [1 / 3, -2 / 7 + 1e-9, 0.5, 5 / 24, 1e-12, 0.0, -1.0]])
    expected = [float(Fraction(x).limit_denominator(24)) for x in values.tolist()]
    np.testing.assert_array_equal(nearest_fractions(values.reshape(3, -1), 24).ravel(), expected)


def test_constructions_in_threads_restore_the_blas_threads_when_all_are_done():
    """The one-thread BLAS limit of overlapping constructions is lifted once, by the last to finish."""
    from concurrent.futures import ThreadPoolExecutor

    from threadpoolctl import threadpool_info

    def blas_threads():
        return [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"]

    before = blas_threads()
    robot = nominal("five_bar")
    with ThreadPoolExecutor(3) as pool:
        for _ in range(2):
            list(pool.map(lambda names: LinearParametrization(robot, names, inertia="rods"),
                          [["l11"], ["l21"], ["l11", "l21"]]))
    assert blas_threads() == before

"""Each optimised per-step path against the straightforward path it replaces.

The fast paths must give the same numbers: to 1e-12 for single evaluations, and to
the integrator's accuracy for the two plants over a run.
"""

import copy
import pickle
from fractions import Fraction

import numpy as np
import pinocchio as pin
import pytest
from oracles import kinematics as oracle
from oracles import lifting as lifting_oracle
from oracles import regressors as regressor_oracle

import parallel_adaptive as pa
from parallel_adaptive import linalg
from parallel_adaptive.dynamics import regressors as rg
from parallel_adaptive.identification import construction as construction_module
from parallel_adaptive.identification import lifting_checks
from parallel_adaptive.identification.lifting import monomial_name, sample_batch
from parallel_adaptive.kinematics import state as ks
from parallel_adaptive.simulation import ClosedLoopPlant

ROBOTS = ["five_bar", "three_rrr", "delta", "double_pendulum", "delta_ss"]


def _state(robot, seed=0):
    rng = np.random.default_rng(seed)
    q0 = robot.default_configuration()
    q = robot.forward_kinematics(q0[robot.idx_q_active] + rng.uniform(-0.05, 0.05, robot.n_active), q0)
    v_active = rng.normal(size=robot.n_active)
    return q, v_active, robot.velocity(q, v_active)


@pytest.mark.parametrize("name", ROBOTS)
def test_closed_loop_state_matches_the_straightforward_path(name):
    robot = pa.load_robot(name)
    q, v_active, v = _state(robot)
    P, Pdot, J_T, J_T_dot = ks.compute_state(robot, robot.create_data(), q, v, check=True)
    P_ref, Pdot_ref = oracle.dependency(robot, robot.model.createData(), q, v)
    assert np.abs(P - P_ref).max() <= 1e-12 * max(1.0, np.abs(P_ref).max())
    assert np.abs(Pdot - Pdot_ref).max() <= 1e-12 * max(1.0, np.abs(Pdot_ref).max())
    if robot.task_dim:
        J_ref, J_dot_ref = oracle.task_jacobian(robot, robot.model.createData(), q, v)
        assert np.abs(J_T - J_ref).max() <= 1e-12
        assert np.abs(J_T_dot - J_dot_ref).max() <= 1e-12 * max(1.0, np.abs(J_dot_ref).max())
        assert np.abs(J_T - robot.task_jacobian(q)).max() <= 1e-12
        assert np.abs(J_T_dot @ v_active - robot.task_jacobian_time_variation(q, v_active)).max() <= 1e-12


@pytest.mark.parametrize("name", ROBOTS)
def test_closed_loop_positions_match_the_straightforward_path(name):
    robot = pa.load_robot(name)
    q, _, _ = _state(robot, seed=5)
    P, J_T = ks.compute_positions(robot, robot.create_data(), q, check=True)
    P_ref, _ = oracle.dependency(robot, robot.model.createData(), q, v_active=np.zeros(robot.n_active))
    assert np.abs(P - P_ref).max() <= 1e-12 * max(1.0, np.abs(P).max())
    assert np.abs(robot.dependency_matrix(q) - P_ref).max() <= 1e-12 * max(1.0, np.abs(P).max())
    if robot.task_dim:
        J_ref, _ = oracle.task_jacobian(robot, robot.model.createData(), q, v_active=np.zeros(robot.n_active))
        assert np.abs(J_T - J_ref).max() <= 1e-12
        # the measured task values come from the end-effector placed by that pass
        measurement = ClosedLoopPlant(robot).measure(0.0, q, np.zeros(robot.n_active))
        x_ref = oracle.task_values(robot, robot.model.createData(), q)
        assert np.abs(measurement.x - x_ref).max() <= 1e-12
        assert np.abs(robot.end_effector(q) - x_ref).max() <= 1e-12


@pytest.mark.parametrize("name", ROBOTS)
def test_closed_loop_velocity_matches_the_straightforward_path(name):
    robot = pa.load_robot(name)
    q, v_active, _ = _state(robot, seed=6)
    v, x_dot = ks.compute_velocity(robot, robot.create_data(), q, v_active, check=True)
    P, _ = oracle.dependency(robot, robot.model.createData(), q, v_active=v_active)
    assert np.abs(v - P @ v_active).max() <= 1e-12 * max(1.0, np.abs(v).max())
    if robot.task_dim:
        J_T, _ = oracle.task_jacobian(robot, robot.model.createData(), q, v_active=v_active)
        assert np.abs(x_dot - J_T @ v_active).max() <= 1e-12 * max(1.0, np.abs(x_dot).max())
    else:
        assert x_dot is None


@pytest.mark.parametrize("name", ROBOTS)
def test_two_call_polarization_matches_three_call(name):
    robot = pa.load_robot(name)
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(1)
    q = pin.randomConfiguration(model) if name != "double_pendulum" else rng.uniform(-1, 1, model.nq)
    v, w, a = rng.normal(size=(3, model.nv))
    fast = rg.slotine_li_regressor(model, data, q, v, w, a)
    slow = regressor_oracle.slotine_li_regressor(model, data, q, v, w, a)
    assert np.abs(fast - slow).max() <= 1e-12 * max(1.0, np.abs(slow).max())


# (robot, uncertain lengths, whether they leave A_p the same for every sample model)
LIFTINGS = [
    ("five_bar", ["l11", "l21"], True),
    ("five_bar", ["l11", "l12"], False),  # a distal length enters A_p: one inverse per sample
    ("three_rrr", None, True),
    ("delta", None, True),  # rotation rows of the closures
    ("double_pendulum", ["l1"], False),  # no closures
]


# a distal length of the five-bar does not enter J_T at measured angles (v_C ⊥ C − B whatever |BC|):
# the parametrization warns that Y7 cannot adapt it (tested in test_regressors.py)
@pytest.mark.filterwarnings("ignore:uncertain parameter\\(s\\) l12 of 'five_bar' do not change J_T")
@pytest.mark.parametrize(("name", "uncertain", "shared"), LIFTINGS)
def test_parametrization_fast_evaluation_matches_reference(name, uncertain, shared):
    robot = pa.load_robot(name, "nominal") if name != "double_pendulum" else pa.load_robot(name)
    if uncertain is None:
        uncertain = [p for p in robot.parameters if p.startswith(("l1_", "la_"))]
    inertia = "rods" if robot.description.rods else "general"
    par = pa.LinearParametrization(robot, uncertain, inertia=inertia)
    assert par.report.kinematics_mode == ("affine anchors, shared A_p" if shared else "affine anchors")
    truth = pa.load_robot(name) if name != "double_pendulum" else robot
    q, v_active, v = _state(truth)
    fast, slow = par.evaluate(q, v), lifting_oracle.evaluate(par, q, v)
    for a, b in ((fast.P, slow.P), (fast.Pdot, slow.Pdot), (fast.jacobian_basis, slow.jacobian_basis),
                 (fast.jacobian_rate_basis, slow.jacobian_rate_basis)):
        assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max())
    w, w_dot = np.random.default_rng(2).normal(size=(2, robot.n_active))
    Y_fast = par.dynamic_regressor(q, v, w, w_dot, evaluation=fast)
    Y_slow = par.lifted_dynamic_regressor(q, v, w, w_dot, evaluation=slow)[:, par.base_columns]
    assert np.abs(Y_fast - Y_slow).max() <= 1e-12 * max(1.0, np.abs(Y_slow).max())


ROW_WISE = {"five_bar": ["l11", "l21"], "three_rrr": ["l1_1", "l1_2", "l1_3"], "delta": ["la_1", "la_2", "la_3"]}


@pytest.mark.parametrize("name", sorted(ROW_WISE))
def test_row_wise_lifting_matches_one_system_over_all_monomials(name):
    """Row i of ``Y1(ℓ) Φ(ℓ)`` carries only ℓ_i times an affine function of ℓ, so one
    Vandermonde system per row needs k + 1 sample models instead of one per monomial.
    Both liftings must give the torques of the truth's own closed-loop regressor (its
    model, its inertias), and the same base regressor."""
    uncertain = ROW_WISE[name]
    robot = pa.load_robot(name, "nominal")
    rows = pa.LinearParametrization(robot, uncertain)
    full = pa.LinearParametrization(robot, uncertain, row_supports=False)
    k = len(uncertain)
    assert full.report.row_monomials is None and full.report.sample_models == len(full.exponents)
    assert rows.report.sample_models == k + 1 < full.report.sample_models
    for i, support in enumerate(rows.report.row_monomials):
        assert set(support) == {monomial_name(uncertain, e) for e in rows.exponents if e[i] > 0}
    assert np.array_equal(rows.base_columns, full.base_columns) and np.array_equal(rows.base_map, full.base_map)
    rng = np.random.default_rng(8)
    for _ in range(3):
        lengths = rows.nominal_lengths * (1.0 + 0.1 * rng.uniform(-1.0, 1.0, k))
        truth = robot.with_parameters(lengths=dict(zip(uncertain, lengths, strict=True)))
        q, _, v = _state(truth, seed=int(rng.integers(1000)))
        w, w_dot = rng.normal(size=(2, robot.n_active))
        data = truth.create_data()
        torques = rg.dynamic_regressor(truth, data, q, v, w, w_dot) @ rg.inertial_parameters(truth)
        for par in (rows, full):  # about 1e-15 (rows) and 1e-14 (all monomials)
            lifted = par.lifted_dynamic_regressor(q, v, w, w_dot) @ par.lifted_parameters(truth)
            assert np.abs(lifted - torques).max() <= 1e-12 * np.abs(torques).max()
        # single columns carry the round-off of the larger Vandermonde system (cond ~3e3 against ~80): up to 8e-13
        Y_rows, Y_full = (par.dynamic_regressor(q, v, w, w_dot) for par in (rows, full))
        assert np.abs(Y_rows - Y_full).max() <= 1e-11 * np.abs(Y_full).max()


def test_row_wise_lifting_falls_back_when_its_check_fails(monkeypatch):
    """Supports read wrongly (row 0 said to use one monomial) fail the check against
    direct evaluations; the lifting over all monomials is kept as it was, and the
    report says why."""
    robot = pa.load_robot("five_bar", "nominal")
    full = pa.LinearParametrization(robot, ROW_WISE["five_bar"], row_supports=False)
    reduce_to_base = construction_module.reduce_to_base

    def wrong_supports(*args, **kwargs):
        base = reduce_to_base(*args, **kwargs)
        base.monomial_norms[0, 1:] = 0.0
        return base

    monkeypatch.setattr(construction_module, "reduce_to_base", wrong_supports)
    par = pa.LinearParametrization(robot, ROW_WISE["five_bar"])
    assert "the row-wise lifting fails its check" in par.report.row_supports_reason
    assert par.report.row_monomials is None and par.report.sample_models == full.report.sample_models
    q, _, v = _state(pa.load_robot("five_bar"))
    w, w_dot = np.random.default_rng(9).normal(size=(2, robot.n_active))
    assert np.array_equal(par.dynamic_regressor(q, v, w, w_dot), full.dynamic_regressor(q, v, w, w_dot))


def test_kinematics_falls_back_to_every_sample_and_says_so(monkeypatch):
    """When no anchored evaluation agrees with every sample's (here: an agreement
    tolerance that nothing meets), the batch evaluates every sample, the report
    names the mode and what was tried, and the regressor is the fast one's."""
    robot = pa.load_robot("five_bar", "nominal")
    fast = pa.LinearParametrization(robot, ROW_WISE["five_bar"])
    monkeypatch.setattr(lifting_checks, "AGREEMENT", -1.0)
    par = pa.LinearParametrization(robot, ROW_WISE["five_bar"])
    report = par.report
    assert fast.report.kinematics_mode == "affine anchors, shared A_p" and report.kinematics_mode == "every sample"
    assert "'affine anchors, shared A_p' differs" in report.kinematics_reason
    assert "'affine anchors' differs" in report.kinematics_reason
    assert report.kinematics_reason.endswith("every sample evaluated")
    assert par._batch.mode.anchors is None
    q, _, v = _state(pa.load_robot("five_bar"))
    w, w_dot = np.random.default_rng(12).normal(size=(2, robot.n_active))
    Y, Y_fast = par.dynamic_regressor(q, v, w, w_dot), fast.dynamic_regressor(q, v, w, w_dot)
    assert np.abs(Y - Y_fast).max() <= 1e-12 * np.abs(Y_fast).max()


def test_regressor_calls_leave_out_the_joints_that_support_no_used_body():
    """No base parameter of the Delta's rods lifting lives on the legs' end links
    (the base columns come first in the lifted order, and the end links' rods are
    dependent on the others): the torque-regressor calls run on a tree without
    those joints and must give the regressor of the full trees (the straightforward
    path)."""
    robot = pa.load_robot("delta", "nominal")
    par = pa.LinearParametrization(robot, ROW_WISE["delta"])
    model = par._batch.regressor_models[0]
    left_out = set(robot.model.names[1:]) - {model.names[j] for j in range(1, model.njoints)}
    assert left_out == {"leg1_wrist_2", "leg2_wrist_2", "leg3_wrist_2"}
    assert model.nv == robot.nv - 3
    q, _, v = _state(pa.load_robot("delta"), seed=5)
    w, w_dot = np.random.default_rng(11).normal(size=(2, robot.n_active))
    fast = par.dynamic_regressor(q, v, w, w_dot)
    evaluation = lifting_oracle.evaluate(par, q, v)
    slow = par.lifted_dynamic_regressor(q, v, w, w_dot, evaluation=evaluation)[:, par.base_columns]
    assert np.abs(fast - slow).max() <= 1e-12 * np.abs(slow).max()


@pytest.mark.parametrize("affine", [True, False])
def test_rotation_rows_in_the_closure_frame_match_the_world_frame_ones(affine):
    # the Delta's welds fix all rotations, so the lifting takes their rows in the
    # world frame; the closure-frame rows R₂ᵀ(ω₁ − ω₂), kept for closures that fix
    # only some rotations, must give the same P, Ṗ and regressor
    robot = pa.load_robot("delta", "nominal")
    par = pa.LinearParametrization(robot, [p for p in robot.parameters if p.startswith("la_")])
    fast = par._batch
    assert fast._world_rotation_rows
    q, _, v = _state(pa.load_robot("delta"))
    w, w_dot = np.random.default_rng(6).normal(size=(2, robot.n_active))
    world = par.evaluate(q, v)
    Y_world = par.dynamic_regressor(q, v, w, w_dot, evaluation=world)
    batch = fast if affine else sample_batch(par.lifting)  # every sample evaluated
    assert batch.mode.name == ("affine anchors, shared A_p" if affine else "every sample")
    batch._world_rotation_rows = False
    dependency, bases = batch.evaluate(q, v)
    for a, b in ((world.dependency, dependency), (world.jacobian_bases, bases)):
        assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max())
    Y_local = fast.regressor(q, v, dependency, w, w_dot)
    assert np.abs(Y_world - Y_local).max() <= 1e-12 * max(1.0, np.abs(Y_local).max())


def _copied(value, how):
    """``value``, or its copy by ``copy.deepcopy`` or a pickle round trip."""
    if how == "deepcopy":
        return copy.deepcopy(value)
    return pickle.loads(pickle.dumps(value)) if how == "pickle" else value


@pytest.mark.parametrize("how", ["original", "deepcopy", "pickle"])
@pytest.mark.parametrize("name", ROBOTS)
def test_placement_views_match_the_fetched_placements(name, how):
    """The residual and task values read from a data's views, made once, follow every
    later pass, in a copy too (its views must be of the copied pin.Data)."""
    robot = pa.load_robot(name)
    data = _copied(robot.create_data(), how)  # made before any pass
    q0, _, _ = _state(robot)
    rng = np.random.default_rng(4)
    # unassembled configurations around the assembled one (rotation errors well below π)
    for q in [q0] + [pin.integrate(robot.model, q0, rng.uniform(-0.5, 0.5, robot.model.nv)) for _ in range(20)]:
        ks.compute_placements(robot, data, q)
        expected = oracle.closure_residual(robot, robot.model.createData(), q)
        scale = max(1.0, float(np.abs(expected).max(initial=0.0)))
        np.testing.assert_allclose(ks.closure_residual(robot, data), expected, rtol=0, atol=1e-12 * scale)
        if robot.ee_frame_id is not None:
            np.testing.assert_array_equal(ks.task_values(robot, data), oracle.task_values(robot,
                                                                                      robot.model.createData(), q))
    # the assembled state: the residual is round-off, as the straightforward path has it
    ks.compute_placements(robot, data, q0)
    assert np.abs(ks.closure_residual(robot, data)).max(initial=0.0) < 1e-12


@pytest.mark.parametrize("how", ["original", "deepcopy", "pickle"])
@pytest.mark.parametrize("name", ["three_rrr", "delta"])
def test_closure_rows_follow_every_pass(name, how):
    """``A`` and ``Ȧ`` of a data (its second frames' rotations read from views made
    with it, or made again in a copy) against the straightforward rows, at
    configurations where those rotations are not the identity: P alone hides a
    stale R₂ for welds."""
    robot = pa.load_robot(name)
    data = _copied(robot.create_data(), how)
    q0, _, _ = _state(robot)
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = pin.integrate(robot.model, q0, rng.uniform(-0.5, 0.5, robot.model.nv))
        v = rng.normal(size=robot.model.nv)
        ks.compute_state(robot, data, q, v)
        expected = oracle.constraint_jacobian(robot, robot.model.createData(), q)
        expected_rate = oracle.constraint_jacobian_rate(robot, robot.model.createData(), q, v)
        np.testing.assert_allclose(data.A, expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(data.Adot, expected_rate, rtol=0, atol=1e-12 * max(1.0, np.abs(expected_rate).max()))


@pytest.mark.parametrize("name", ["five_bar", "delta"])
def test_projected_plant_step_matches_reduced_step(name):
    robot = pa.load_robot(name)
    q, v_active, v = _state(robot, seed=3)
    plant = ClosedLoopPlant(robot)
    tau = 0.05 * np.random.default_rng(4).normal(size=robot.n_active)
    q_reduced, v_reduced = plant.step(q, v_active, tau, 1e-3)
    q_projected, v_projected = plant.step_projected(q, v_active, tau, 1e-3, v=v)
    # both are fourth-order one-step methods: one step differs by O(dt^5)
    assert np.abs(pin.difference(robot.model, q_reduced, q_projected)).max() <= 1e-10
    assert np.abs(v_reduced - v_projected).max() <= 1e-8
    assert np.abs(robot.constraint_residual(q_projected)).max() <= 1e-12


def test_projected_and_reduced_plants_agree_over_a_run():
    robot = pa.load_robot("five_bar")
    hanging = robot.forward_kinematics(np.radians([-100, -80]), q_guess=np.radians([-100, 70, -80, -70]))
    kwargs = dict(duration=1.0, dt=1e-3, q0=hanging, v_active0=[0.5, -0.3], progress=False)
    projected = pa.simulate(robot, lambda t, q, v: np.zeros(2), integrator="rk4", **kwargs)
    reduced = pa.simulate(robot, lambda t, q, v: np.zeros(2), integrator="rk4-reduced", **kwargs)
    assert projected.completed and reduced.completed
    # two different fourth-order methods: they agree to their own global error (~1e-9 after 1 s)
    assert np.abs(projected.q - reduced.q).max() <= 1e-8
    assert np.abs(projected.v - reduced.v).max() <= 1e-7


@pytest.mark.parametrize("n", [1, 2, 3, 12])
def test_small_lapack_helpers_match_numpy(n):
    rng = np.random.default_rng(n)
    for _ in range(20):  # random matrices: both signs of det, and row swaps in the LU
        M = rng.normal(size=(n, n))
        inverse, bound = linalg.inverse_with_bound(M)
        assert np.abs(inverse - np.linalg.inv(M)).max() <= 1e-10 * np.abs(inverse).max()
        sigma = np.linalg.svd(M, compute_uv=False)
        assert bound <= sigma[-1] * (1 + 1e-12) and bound >= sigma[-1] / np.sqrt(n) * (1 - 1e-12)
        same, orientation = linalg.inverse_and_orientation(M)
        assert np.array_equal(same, inverse) and orientation == np.sign(np.linalg.det(M))
        rhs = rng.normal(size=n)
        assert np.abs(linalg.solve(M, rhs) - np.linalg.solve(M, rhs)).max() <= 1e-10 * max(1.0, np.abs(rhs).max())
    singular = np.zeros((n, n))
    assert linalg.inverse_with_bound(singular) == (None, 0.0)
    assert linalg.inverse_and_orientation(singular) == (None, 0.0)
    assert linalg.inverse_bound_orientation(singular) == (None, 0.0, 0.0)
    assert linalg.solve(singular, np.ones(n)) is None


def _exact_inverse(M):
    """The exact inverse and determinant of a float matrix, in rationals."""
    n = M.shape[0]
    A = [[Fraction(float(x)) for x in row] + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(M)]
    det = Fraction(1)
    for k in range(n):  # Gauss–Jordan, exact
        p = next(i for i in range(k, n) if A[i][k] != 0)
        if p != k:
            A[k], A[p] = A[p], A[k]
            det = -det
        det *= A[k][k]
        pivot = A[k][k]
        A[k] = [x / pivot for x in A[k]]
        for i in range(n):
            if i != k and A[i][k] != 0:
                factor = A[i][k]
                A[i] = [x - factor * y for x, y in zip(A[i], A[k], strict=True)]
    return np.array([[float(x) for x in row[n:]] for row in A]), float(det)


def _gamma(k):
    u = np.finfo(float).eps / 2
    return k * u / (1 - k * u)


def _adjugate_error_bound(M, exact_inverse, exact_det):
    """A rigorous first-order bound on ``|X − M⁻¹|`` for the adjugate inverse X.

    Each 3×3 cofactor ``xy − zw`` is off by at most ``γ₂(|xy| + |zw|)`` (2×2 cofactors
    are entries, exact); the determinant, expanded along row 0, by at most
    ``γ₆ Σ_j |m_0j| C⁺_0j`` where ``C⁺`` are the cofactors of ``|M|`` with ``+``
    (``γ₂ Σ |m_0j||m_1k|`` for 2×2, ``u`` for 1×1); the reciprocal and the products
    add ``γ₂ |X|``. Then ``|X − M⁻¹| ≤ (δC + |M⁻¹| δdet) / (|det| − δdet) + γ₂ |X|``.
    """
    n = M.shape[0]
    A = np.abs(M)
    if n == 1:
        return _gamma(1) * np.abs(exact_inverse) * 1.01
    if n == 2:
        cofactor_error = np.zeros((2, 2))
        det_error = _gamma(2) * (A[0, 0] * A[1, 1] + A[0, 1] * A[1, 0])
    else:
        plus = np.empty((3, 3))  # C⁺_ij: the 2×2 minors of |M| with + instead of −
        for i in range(3):
            rows = [r for r in range(3) if r != i]
            for j in range(3):
                cols = [c for c in range(3) if c != j]
                plus[i, j] = A[rows[0], cols[0]] * A[rows[1], cols[1]] + A[rows[0], cols[1]] * A[rows[1], cols[0]]
        cofactor_error = _gamma(2) * plus.T  # the inverse holds the transposed cofactors
        det_error = _gamma(6) * float(A[0] @ plus[0])
    denominator = abs(exact_det) - det_error
    assert denominator > 0  # the bound is meaningful only away from singularity
    bound = (cofactor_error + np.abs(exact_inverse) * det_error) / denominator
    return 1.01 * (bound + _gamma(2) * np.abs(exact_inverse) * (1 + bound.max()))


@pytest.mark.parametrize("n", [1, 2, 3])
def test_adjugate_inverse_within_its_error_bound(n):
    """Up to 3×3 the inverse, its bound and the determinant's sign come from the
    cofactors. Against the exact (rational) inverse of the same floats, they must
    stay within the adjugate's rounding-error bound, also close to a singularity;
    the LAPACK path must give the exact determinant's sign."""
    rng = np.random.default_rng(10 + n)
    U, _, Vt = np.linalg.svd(rng.normal(size=(n, n)))
    matrices = [rng.normal(size=(n, n)) for _ in range(50)]
    matrices += [U @ np.diag(np.geomspace(1.0, sigma, n)) @ Vt for sigma in (1e-3, 1e-6, 1e-9)]
    for M in matrices:
        inverse, bound, orientation = linalg.inverse_bound_orientation(M)
        exact, det = _exact_inverse(M)
        error_bound = _adjugate_error_bound(M, exact, det)
        assert np.all(np.abs(inverse - exact) <= error_bound)
        # 1/‖M⁻¹‖_F, from the same cofactors: relative error within the entries' bound
        exact_bound = 1.0 / np.linalg.norm(exact)
        relative = np.linalg.norm(error_bound) / np.linalg.norm(exact) + _gamma(12)
        assert abs(bound - exact_bound) <= 1.01 * relative * exact_bound
        assert orientation == np.sign(det)
        assert linalg._lapack_inverse_and_orientation(M)[1] == np.sign(det)
        assert np.array_equal(linalg.inverse_with_bound(M)[0], inverse)
    # not finite: the LAPACK path decides, as for larger matrices
    nan = np.full((n, n), np.nan)
    inverse, bound, _ = linalg.inverse_bound_orientation(nan)
    assert bound == 0.0 and (inverse is None or np.isnan(inverse).all())
